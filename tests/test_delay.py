"""CT switching with a communication delay (issue 26): the model, the Lyapunov-Krasovskii
certificate (its derivation against simulated trajectories, its exact check, tampering), the
single-mode counterexamples (Krawczyk enclosures, tampering), the oracles of Olfati-Saber and
Murray (undirected pi / (2 lambda_max), digraphs (pi/2 - |arg mu|) / |mu|), tau = 0, the
neighbours structure, the CLI, and random sets (never certified above a counterexample)."""

from __future__ import annotations

import copy
import io
import json
import math
from fractions import Fraction

import numpy as np
import pytest
from conftest import float_matrix, graph_set_specs, laplacian_exact
from hypothesis import given, settings

import lmicons
from lmicons import Delay, Verdict
from lmicons.cli.commands import main
from lmicons.errors import ArgumentError, CertificateError
from lmicons.model.delay import as_delay, parse_delay
from lmicons.proofs.delay import DelayCertificate
from lmicons.proofs.delay_lk import lk_maps
from lmicons.proofs.delay_root import DelayCounterexample
from lmicons.search.delay import certify_delay, max_delay

PATH3 = "path-3"


# ---------------------------------------------------------------------------- oracles
def limit_oracle(A) -> float:
    """``min (pi/2 - |arg mu|) / |mu|`` over the nonzero Laplacian eigenvalues (numpy)."""
    L = float_matrix(laplacian_exact(A))
    ev = np.linalg.eigvals(L)
    ev = ev[np.argsort(np.abs(ev))][1:]          # drop the zero eigenvalue
    return float(min((math.pi / 2 - abs(np.angle(mu))) / abs(mu) for mu in ev))


def legendre(j: int, theta: np.ndarray, tau: float) -> np.ndarray:
    return np.polynomial.legendre.Legendre.basis(j)(2 * theta / tau + 1)


def simulate(gs, structure: str, tau: float, steps: int, periods: int, rng,
             switch_every: int | None = None):
    """Heun's method on the grid ``t_i = i tau / steps`` (the delay on the grid), a random
    history, modes switched every ``switch_every`` steps at random. Returns the times, the
    states x (n-vectors) and their derivatives."""
    n = gs.n
    Ls = [np.array(L, dtype=float) for L in gs.laplacians]
    h = tau / steps
    total = steps * (periods + 1)
    x = np.zeros((total + 1, n))
    dx = np.zeros((total + 1, n))
    x[: steps + 1] = rng.normal(size=(steps + 1, n)).cumsum(axis=0) * 0.05 + rng.normal(size=n)
    mode = 0

    def f(L, xt, xd):
        if structure == "relative":
            return -L @ xd
        D = np.diag(np.diag(L))
        return -D @ xt + (D - L) @ xd

    for i in range(steps, total):
        if switch_every and (i - steps) % switch_every == 0:
            mode = int(rng.integers(len(Ls)))
        L = Ls[mode]
        k1 = f(L, x[i], x[i - steps])
        pred = x[i] + h * k1
        k2 = f(L, pred, x[i + 1 - steps])
        x[i + 1] = x[i] + 0.5 * h * (k1 + k2)
        dx[i] = k1
    dx[total] = f(Ls[mode], x[total], x[total - steps])
    return h, x, dx


def functional(cert, h, x, dx, i, steps):
    """V at grid point i, from its definition (trapezoid rule over the window)."""
    maps = lk_maps(cert.graph_set, cert.structure, cert.order)
    tau = float(cert.tau)
    n, N = cert.graph_set.n, cert.order
    E = np.hstack([np.eye(n - 1), -np.ones((n - 1, 1))])
    P, Q, R = (np.array(M, dtype=float) for M in (cert.P, cert.Q, cert.R))
    win = x[i - steps: i + 1]
    dwin = dx[i - steps: i + 1]
    theta = np.linspace(-tau, 0, steps + 1)
    wts = np.full(steps + 1, h)
    wts[0] = wts[-1] = h / 2
    if cert.structure == "relative":
        z, u = win @ E.T, dwin @ E.T
    else:
        z, u = win, dwin
    y = win @ E.T
    Om = [(wts * legendre(j, theta, tau)) @ z for j in range(N)]
    if cert.structure == "neighbours" and N:
        Om[0] = Om[0] - tau * win[-1]
    eta = np.concatenate([y[-1]] + Om)
    assert eta.shape[0] == maps.dim_eta
    V = eta @ P @ eta + (wts * np.einsum("ij,jk,ik->i", y, Q, y)).sum()
    V += tau * (wts * (theta + tau) * np.einsum("ij,jk,ik->i", u, R, u)).sum()
    return V


# ---------------------------------------------------------------------------- the model
def test_delay_model_validates_and_round_trips():
    d = Delay(tau="0.1", structure="neighbours")
    assert d.tau == Fraction(1, 10) and d.d is None and d.ct
    assert Delay.from_dict(d.to_dict()) == d
    assert Delay(d=3, ct=False).to_dict() == {"d": 3, "tau": None, "structure": "relative",
                                              "ct": False}
    assert parse_delay("d=2") == Delay(d=2)
    assert parse_delay(" tau = 1/4 , structure = neighbours ") == Delay(tau=Fraction(1, 4),
                                                                        structure="neighbours")
    assert parse_delay("d=1,ct=false") == Delay(d=1, ct=False)
    assert as_delay({"tau": "0.5"}).tau == Fraction(1, 2)
    assert str(Delay(d=2, tau=1)) == "CT delay tau = 1, DT delay d = 2 (relative)"


@pytest.mark.parametrize("kwargs, msg", [
    ({}, "needs d"),
    ({"d": -1}, "integer >= 0"),
    ({"d": 1.5}, "integer >= 0"),
    ({"d": True}, "integer >= 0"),
    ({"tau": "-0.1"}, ">= 0"),
    ({"tau": "x"}, "tau"),
    ({"tau": 1, "structure": "both"}, "structure"),
    ({"tau": 1, "ct": False}, "ct=False"),
    ({"tau": 1, "ct": "yes"}, "ct must be"),
])
def test_delay_model_rejects_bad_values(kwargs, msg):
    with pytest.raises(ArgumentError, match=msg) as exc:
        Delay(**kwargs)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("text, msg", [
    ("tau", "key=value"), ("tau=0.1,tau=0.2", "twice"), ("h=1", "unknown key 'h'"),
    ("d=two", "integer"), ("", "expected d=STEPS"), ("tau=1,ct=maybe", "ct must be"),
])
def test_the_cli_form_names_the_bad_entry(text, msg):
    with pytest.raises(ArgumentError, match=msg) as exc:
        parse_delay(text)
    assert str(exc.value).startswith("--delay: ")


# ---------------------------------------------------------------------------- the functional
@pytest.mark.parametrize("structure, name, tau, switching", [
    ("relative", PATH3, "0.45", False),
    ("relative", "paper-example-2", "0.3", True),
    ("neighbours", "paper-example-2", "0.8", True),
])
def test_the_functional_decreases_along_simulated_trajectories(structure, name, tau,
                                                               switching):
    """The derivation, independently: V computed from its definition along trajectories of
    the delay system (Heun's method, random switching) never increases, and decays."""
    gs = lmicons.GraphSet.example(name)
    r = certify_delay(gs, Delay(tau=tau, structure=structure), order=1)
    assert r.verdict is Verdict.CERTIFIED
    cert = r.certificate
    steps = 200
    rng = np.random.default_rng(7)
    h, x, dx = simulate(gs, structure, float(cert.tau), steps, 12, rng,
                        switch_every=37 if switching else None)
    Vs = [functional(cert, h, x, dx, i, steps)
          for i in range(2 * steps, x.shape[0], steps // 4)]
    assert min(Vs) > 0
    assert all(b <= a * (1 + 1e-4) for a, b in zip(Vs, Vs[1:], strict=False)), Vs
    assert Vs[-1] < 0.5 * Vs[0]


def test_the_legendre_moments_of_u_are_psi_zeta():
    """``Psi_k zeta = int l_k(theta) u(t + theta) dtheta`` (the Bessel terms), numerically."""
    gs = lmicons.GraphSet.example("paper-example-2")
    tau, steps, N = 0.3, 400, 3
    h, x, dx = simulate(gs, "relative", tau, steps, 4, np.random.default_rng(3))
    from lmicons.proofs.delay_lk import lk_blocks

    maps = lk_maps(gs, "relative", N)
    b = lk_blocks(maps)
    n = gs.n
    E = np.hstack([np.eye(n - 1), -np.ones((n - 1, 1))])
    i = 3 * steps
    theta = np.linspace(-tau, 0, steps + 1)
    wts = np.full(steps + 1, h)
    wts[0] = wts[-1] = h / 2
    y = x[i - steps: i + 1] @ E.T
    u = dx[i - steps: i + 1] @ E.T
    w = [(wts * legendre(j, theta, tau)) @ y / tau for j in range(N)]
    zeta = np.concatenate([y[-1], y[0]] + w)
    for kk, Psi in enumerate(b.Psi):
        lhs = float_matrix(Psi.tolist()) @ zeta
        rhs = (wts * legendre(kk, theta, tau)) @ u
        assert np.allclose(lhs, rhs, atol=1e-4 * max(1, np.abs(rhs).max())), (kk, lhs, rhs)


# ---------------------------------------------------------------------------- oracles
@pytest.mark.parametrize("name", ["path-3", "star-5", "paper-example-2", "directed-ring-6",
                                  "paper-example-1"])
def test_single_mode_limits_are_olfati_saber_murray(name):
    gs = lmicons.GraphSet.example(name)
    r = max_delay(gs, max_solves=1)
    for m, A in zip(r.mode_limits, gs.adjacency, strict=True):
        exact = limit_oracle(A)
        assert m.lo <= Fraction(exact) * (1 + Fraction(1, 10**12))
        assert m.hi >= Fraction(exact) * (1 - Fraction(1, 10**12))
        assert abs(m.tau_star - exact) < 1e-12 * exact
        if gs.undirected:
            lam = max(np.linalg.eigvalsh(np.array(laplacian_exact(A), dtype=float)))
            assert abs(m.tau_star - math.pi / (2 * lam)) < 1e-12


@pytest.mark.parametrize("name, order", [("path-3", 2), ("star-5", 1),
                                         ("directed-ring-6", 1), ("paper-example-1", 1)])
def test_one_graph_bracket_closes_on_the_exact_limit(name, order):
    """One graph: tau_lo certified below the exact limit, tau_fals just above it, both proved
    (the certificate never claims above it)."""
    gs = lmicons.GraphSet.example(name)
    exact = limit_oracle(gs.adjacency[0])
    r = max_delay(gs, order=order)
    assert r.verdict is Verdict.CERTIFIED
    assert r.certificate.check().valid and r.counterexample.check().valid
    assert r.certificate.tau_from == 0
    assert float(r.certificate.tau) < exact < float(r.counterexample.tau)
    assert float(r.counterexample.tau) < exact * (1 + 1e-8)
    assert r.tau_lo > 0.995 * exact
    assert r.counterexample.kind == "root" and r.counterexample.growth > 0


@pytest.mark.parametrize("name", ["path-3", "directed-ring-6"])
def test_counterexample_just_above_certificate_just_below(name):
    gs = lmicons.GraphSet.example(name)
    exact = Fraction(limit_oracle(gs.adjacency[0]))
    above = certify_delay(gs, exact * (1 + Fraction(1, 10**6)))
    assert above.verdict is Verdict.DISPROVED and above.counterexample.check().valid
    below = certify_delay(gs, exact * Fraction(99, 100))
    assert below.verdict is Verdict.CERTIFIED and below.certificate.check().valid
    # the certificate does not stretch above the limit: its check fails there
    c = below.certificate
    moved = DelayCertificate(c.graph_set, c.structure, c.order, exact * (1 + Fraction(1, 10**6)),
                             c.tau_from, c.P, c.Q, c.R)
    assert not moved.check().valid


def test_tau_zero_is_the_undelayed_switching():
    # undirected (P = I is a CQLF of the CT modes) and directed sets with a CQLF
    for name in ("paper-example-2", "directed-switching-pair", "leader-chain-4"):
        gs = lmicons.GraphSet.example(name)
        undelayed = lmicons.certify(gs, "0.01")      # the CT modes are part of it
        r = certify_delay(gs, 0)
        assert undelayed.verdict is Verdict.CERTIFIED
        assert r.verdict is Verdict.CERTIFIED and r.certificate.tau == 0
        assert r.certificate.check().valid
    # no spanning tree: both disproved, by the same mode
    gs = lmicons.GraphSet.example("two-leaders")
    assert lmicons.certify(gs, "0.01").verdict is Verdict.DISPROVED
    for structure in ("relative", "neighbours"):
        r = certify_delay(gs, Delay(tau=0, structure=structure))
        assert r.verdict is Verdict.DISPROVED and r.counterexample.kind == "kernel"
        assert r.counterexample.check().valid
        assert max_delay(gs, structure=structure).verdict is Verdict.DISPROVED


def test_switching_never_exceeds_the_smallest_single_mode():
    gs = lmicons.GraphSet.example("paper-example-2")
    r = max_delay(gs)
    limits = [limit_oracle(A) for A in gs.adjacency]
    assert r.verdict is Verdict.CERTIFIED
    assert abs(r.tau_nec - min(limits)) < 1e-12
    assert r.tau_lo < min(limits) < r.tau_fals < min(limits) * (1 + 1e-8)
    assert r.fraction > 0.8                      # the target of issue 26 on this set
    assert r.counterexample.graph == gs.graph_names[int(np.argmin(limits))]


# ---------------------------------------------------------------------------- neighbours
def test_neighbours_structure_has_no_single_mode_counterexample():
    gs = lmicons.GraphSet.example("paper-example-2")
    r = max_delay(gs, structure="neighbours", max_solves=6)
    assert all(math.isinf(m.tau_star) for m in r.mode_limits)
    assert r.counterexample is None and r.tau_fals is None and math.isinf(r.tau_nec)
    assert r.verdict is Verdict.CERTIFIED and r.certificate.check().valid
    # a neighbours certificate claims its tau alone: asking for an interval fails
    c = r.certificate
    assert c.tau_from == c.tau
    wide = DelayCertificate(c.graph_set, c.structure, c.order, c.tau, Fraction(0), c.P, c.Q,
                            c.R)
    assert not wide.check().valid and "one delay" in wide.check().reason
    # numerically: det(s I + D - e^{-s tau} A) has no root with Re s > 0 on a grid (the
    # Gershgorin argument of proofs/README.md), for a tau far beyond the relative limit
    L = np.array(gs.laplacians[0])
    D = np.diag(np.diag(L))
    A = D - L
    for s in (0.05 + 1j * w for w in np.linspace(-5, 5, 41)):
        M = s * np.eye(gs.n) + D - np.exp(-s * 3.0) * A
        assert abs(np.linalg.det(M)) > 1e-6


def test_neighbours_beyond_the_relative_limit():
    gs = lmicons.GraphSet.example(PATH3)              # relative limit pi/6 = 0.52
    r = certify_delay(gs, Delay(tau=2, structure="neighbours"))
    assert r.verdict is Verdict.CERTIFIED and r.certificate.check().valid
    assert certify_delay(gs, 2).verdict is Verdict.DISPROVED


# ---------------------------------------------------------------------------- tampering
@pytest.fixture(scope="module")
def relative_files():
    gs = lmicons.GraphSet.example("paper-example-2")
    cert = certify_delay(gs, "0.3").certificate
    cex = certify_delay(gs, "0.33").counterexample
    return cert.to_dict(), cex.to_dict()


def _reload(kind, d):
    try:
        return kind.from_dict(d).check().valid
    except CertificateError:
        return False


def test_the_files_round_trip_through_lmicons_check(tmp_path, relative_files):
    cd, xd = relative_files
    for d, kind in ((cd, DelayCertificate), (xd, DelayCounterexample)):
        p = tmp_path / "f.json"
        p.write_text(json.dumps(d))
        assert lmicons.check(p).valid
        assert isinstance(lmicons.load_certificate(p), kind)


def _bump(M, i, j, delta):
    M = copy.deepcopy(M)
    M[i][j] = str(Fraction(M[i][j]) + delta)
    if i != j:
        M[j][i] = M[i][j]
    return M


def test_tampering_with_any_part_of_a_certificate_fails(relative_files):
    cd, _ = relative_files
    assert _reload(DelayCertificate, cd)
    tampered = []
    for key in ("P", "Q", "R"):
        M = cd[key]
        big = max(abs(Fraction(v)) for r in M for v in r)
        d = dict(cd)
        d[key] = _bump(M, 0, 0, -2 * big if key != "P" else -50 * big)
        tampered.append(d)
        d = dict(cd)
        d[key] = _bump(M, 0, 1, 3 * big)
        tampered.append(d)
    for key, value in (("tau", "0.4"), ("tau_from", "0.35"), ("order", 2), ("order", 0),
                       ("structure", "neighbours"), ("tau", "-1"), ("order", "1")):
        d = dict(cd)
        d[key] = value
        tampered.append(d)
    d = copy.deepcopy(cd)                           # heavier weights: faster modes
    for g in d["graph_set"]["graphs"].values():
        g["adjacency"] = [[str(3 * Fraction(v)) for v in row] for row in g["adjacency"]]
    tampered.append(d)
    d = copy.deepcopy(cd)                           # asymmetric P
    d["P"][0][1] = str(Fraction(d["P"][0][1]) + 1)
    tampered.append(d)
    for d in tampered:
        assert not _reload(DelayCertificate, d), {k: d[k] for k in ("tau", "order")}


def test_tampering_with_any_part_of_a_counterexample_fails(relative_files):
    _, xd = relative_files
    assert _reload(DelayCounterexample, xd)
    tampered = []
    for key, f in (("re", lambda v: -v), ("re", lambda v: v + Fraction(1, 100)),
                   ("im", lambda v: v + Fraction(1, 100)), ("radius", lambda v: 10 ** 14 * v),
                   ("radius", lambda v: Fraction(0))):
        d = copy.deepcopy(xd)
        d["root"][key] = str(f(Fraction(d["root"][key])))
        tampered.append(d)
    for key, value in (("tau", "0.3"), ("graph", "a"), ("graph", "zz"), ("kind", "kernel"),
                       ("kind", "cycle"), ("structure", "neighbours"), ("root", None)):
        d = copy.deepcopy(xd)
        d[key] = value
        tampered.append(d)
    d = copy.deepcopy(xd)                           # lighter weights: slower modes
    for g in d["graph_set"]["graphs"].values():
        g["adjacency"] = [[str(Fraction(v) / 2) for v in row] for row in g["adjacency"]]
    tampered.append(d)
    for d in tampered:
        assert not _reload(DelayCounterexample, d)


def test_a_kernel_counterexample_needs_a_graph_without_spanning_tree():
    gs = lmicons.GraphSet.example("two-leaders")
    r = certify_delay(gs, "0.1")
    d = r.counterexample.to_dict()
    assert _reload(DelayCounterexample, d)
    ok = lmicons.GraphSet.example(PATH3)
    d2 = dict(d, graph_set=ok.to_dict(), graph=ok.graph_names[0])
    assert not _reload(DelayCounterexample, d2)


# ---------------------------------------------------------------------------- API / CLI
def test_agents_are_not_covered():
    gs = lmicons.GraphSet.example(PATH3).with_agent(lmicons.Agent.double_integrator())
    for call in (lambda: certify_delay(gs, "0.1"), lambda: max_delay(gs)):
        with pytest.raises(ArgumentError, match="not covered"):
            call()


def test_bad_arguments():
    gs = lmicons.GraphSet.example(PATH3)
    with pytest.raises(ArgumentError, match="DT delays"):
        certify_delay(gs, Delay(d=2))
    with pytest.raises(ArgumentError, match="disagrees"):
        certify_delay(gs, "tau=0.1,structure=neighbours", structure="relative")
    with pytest.raises(ArgumentError, match="order"):
        max_delay(gs, order=9)
    with pytest.raises(ArgumentError, match="structure"):
        max_delay(gs, structure="both")


def test_cli_max_delay(tmp_path):
    out, err = io.StringIO(), io.StringIO()
    assert main(["max-delay", PATH3, "--json", "--quiet"], stdout=out, stderr=err) == 0
    d = json.loads(out.getvalue())
    assert d["verdict"] == "CERTIFIED" and d["tau_lo"] < math.pi / 6 < d["tau_fals"]
    f = tmp_path / "c.json"
    out = io.StringIO()
    assert main(["max-delay", PATH3, "--delay", "tau=0.53", "--save-counterexample", str(f)],
                stdout=out, stderr=io.StringIO()) == 1
    assert out.getvalue().startswith("DISPROVED")
    assert main(["check", str(f)], stdout=io.StringIO(), stderr=io.StringIO()) == 0
    for args, msg in ((["--delay", "tau"], "key=value"), (["--delay", "d=2"], "tau=TIME"),
                      (["--delay", "tau=1,structure=neighbours", "--structure", "relative"],
                       "disagrees")):
        err = io.StringIO()
        assert main(["max-delay", PATH3, *args], stdout=io.StringIO(), stderr=err) == 2
        assert msg in err.getvalue() and err.getvalue().count("\n") == 1


# ---------------------------------------------------------------------------- random sets
@given(graph_set_specs(min_n=3, max_n=5, max_m=2, trees=None))
@settings(max_examples=10)
def test_never_certified_above_a_checked_counterexample(spec):
    gs = spec.graph_set()
    r = max_delay(gs, max_solves=6)
    if not spec.all_spanning_trees():
        assert r.verdict is Verdict.DISPROVED and r.counterexample.check().valid
        assert r.counterexample.kind == "kernel"
        return
    limits = [limit_oracle(A) for A in spec.mats]
    assert abs(r.tau_nec - min(limits)) <= 1e-9 * min(limits)
    assert r.counterexample is not None and r.counterexample.check().valid
    if r.certificate is not None:
        assert r.certificate.check().valid
        assert r.certificate.tau < r.counterexample.tau
        assert float(r.certificate.tau) < min(limits)
        # certify at the counterexample's tau: never CERTIFIED
        assert certify_delay(gs, r.counterexample.tau, max_solves=2).verdict \
            is not Verdict.CERTIFIED
