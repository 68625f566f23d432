"""DT communication delays (issue 26): the lifted history, every kind on it, and the oracles.

Oracles, computed here independently of lmicons (numpy on the whole lifted state, polynomial
roots):

* one undirected graph, relative structure: ``x(k+1) = x(k) - a x(k - d)`` is stable iff
  ``0 < a < 2 cos(d pi / (2d + 1))`` (Levin and May, Ecology 57, 1976), so
  ``h* = 2 cos(d pi / (2d + 1)) / lambda_max``;
* one digraph: the limit from the roots of ``z^(d+1) - z^d + h mu = 0`` over the nonzero
  Laplacian eigenvalues ``mu`` (bisection on ``h`` with numpy's roots);
* the neighbours structure: the spectral radius of the lifted map on the whole history modulo
  the common value (a basis from scipy);
* switching: brute-force products of the lifted maps; never CERTIFIED above a checked
  counterexample;
* ``d = 0`` is today's model, the same objects and answers.
"""

from __future__ import annotations

import io
import json
import math
from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg as sla
from conftest import laplacian_float
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons import Agent, ArgumentError, Delay, GraphSet, Verdict
from lmicons.cli.commands import main


# ---------------------------------------------------------------------------- oracles
def _lifted(gs: GraphSet, h: float, d: int, structure: str = "relative", agent=None):
    """The lifted DT maps on the whole history, built from the adjacency matrices."""
    n = gs.n
    p = 1 if agent is None else agent.p
    out = []
    for Ad in gs.adjacency:
        A = np.array([[float(w) for w in row] for row in Ad])
        L = laplacian_float(Ad)
        N0 = n * p
        M = np.zeros((N0 * (d + 1), N0 * (d + 1)))
        if structure == "neighbours":
            M[:n, :n] = np.eye(n) - h * np.diag(A.sum(axis=1))
            M[:n, d * n:] = h * A
        elif agent is None:
            M[:n, :n] = np.eye(n)
            M[:n, d * n:] = -h * L
        else:
            Aa = np.array(agent.A, float)
            BK = np.array(agent.BK, float)
            M[:N0, :N0] = np.eye(N0) + h * np.kron(np.eye(n), Aa)
            M[:N0, d * N0:] = -h * np.kron(L, BK)
        for b in range(1, d + 1):
            M[b * N0:(b + 1) * N0, (b - 1) * N0:b * N0] = np.eye(N0)
        out.append(M)
    return out


def _quotient_basis(gs: GraphSet, d: int, structure: str, p: int = 1) -> np.ndarray:
    """Orthonormal rows of the lifted disagreement (scipy's null spaces)."""
    if structure == "neighbours":
        return sla.null_space(np.ones((1, gs.n * (d + 1)))).T
    Q = np.kron(sla.null_space(np.ones((1, gs.n))).T, np.eye(p))
    return np.kron(np.eye(d + 1), Q)


def _radius(gs, h, d, structure="relative", agent=None, word=None) -> float:
    maps = _lifted(gs, h, d, structure, agent)
    W = _quotient_basis(gs, d, structure, 1 if agent is None else agent.p)
    T = np.eye(W.shape[1])
    for s in word if word is not None else [0]:
        T = maps[s] @ T
    return float(max(abs(np.linalg.eigvals(W @ T @ W.T))))


def _levin_may(d: int, lam_max: float) -> float:
    return 2 * math.cos(d * math.pi / (2 * d + 1)) / lam_max


def _digraph_limit(mus, d: int) -> float:
    """The smallest h where some root of z^(d+1) - z^d + h mu = 0 leaves the unit disk."""
    def stable(h: float) -> bool:
        return all(max(abs(np.roots([1, -1] + [0] * (d - 1) + [h * m]))) < 1 for m in mus)
    lo, hi = 0.0, 1.0
    while stable(hi):
        hi *= 2
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


# ---------------------------------------------------------------------------- the oracles
@pytest.mark.parametrize("name", ["path-3", "star-5"])
@pytest.mark.parametrize("d", [1, 2, 3])
def test_undirected_relative_delay_limit_is_levin_may(name, d):
    gs = GraphSet.example(name)
    lam = max(max(np.linalg.eigvalsh(laplacian_float(A))) for A in gs.adjacency)
    h_star = _levin_may(d, lam)
    r = lmicons.max_certified_h(gs, delay=Delay(d=d), rtol=1e-6)
    assert r.verdict is Verdict.CERTIFIED and r.pointwise
    assert r.h_lo <= h_star <= r.h_fals and (r.h_fals - r.h_lo) / r.h_fals < 1e-5
    assert r.certificate.check().valid and r.counterexample.check().valid
    assert f"delay of {d} step" in r.certificate.claim


@pytest.mark.parametrize("d", [1, 2])
def test_one_digraph_delay_limit_from_the_characteristic_roots(d):
    gs = GraphSet.example("paper-example-1")
    ev = np.linalg.eigvals(laplacian_float(gs.adjacency[0]))
    mus = ev[np.argsort(np.abs(ev))][1:]
    h_star = _digraph_limit(mus, d)
    r = lmicons.max_certified_h(gs, delay=f"d={d}", rtol=1e-6)
    assert r.h_lo <= h_star * (1 + 1e-9) and h_star <= r.h_fals * (1 + 1e-9)
    assert (r.h_fals - r.h_lo) / r.h_fals < 1e-5


def test_no_delay_is_todays_model_exactly():
    gs = GraphSet.example("directed-switching-pair")
    assert gs.with_delay(Delay(d=0)) is gs and gs.with_delay(None) is gs
    a = lmicons.certify(gs, "0.7")
    b = lmicons.certify(gs, "0.7", delay=Delay(d=0))
    assert a.certificate.P == b.certificate.P and "delay" not in b.certificate.to_dict()[
        "graph_set"]


@pytest.mark.parametrize("h,expect", [("0.6", Verdict.CERTIFIED), ("0.7", Verdict.DISPROVED)])
def test_neighbours_structure_against_the_lifted_map(h, expect):
    gs = GraphSet.example("path-3")
    rho = _radius(gs, float(Fraction(h)), 1, "neighbours")
    assert (rho < 1) == (expect is Verdict.CERTIFIED)
    r = lmicons.certify(gs, h, delay=Delay(d=1, structure="neighbours"))
    assert r.verdict is expect
    ev = r.certificate.check() if r.certificate is not None else r.counterexample or r.disproof
    assert ev


def test_agents_with_a_relative_delay_against_the_lifted_map():
    gs = GraphSet.example("paper-example-1")
    di = Agent.double_integrator(1, 2)
    for h, d in (("0.2", 1), ("0.35", 1), ("0.12", 2)):
        rho = _radius(gs, float(Fraction(h)), d, agent=di)
        r = lmicons.certify(gs, h, agent=di, delay=f"d={d}")
        if rho < 1 - 1e-6:
            assert r.verdict is Verdict.CERTIFIED and r.certificate.check().valid
        elif rho > 1 + 1e-6:
            assert r.verdict is Verdict.DISPROVED


def test_the_largest_delay_in_steps_at_h():
    gs = GraphSet.example("path-3")                   # lambda_max = 3
    for h in ("0.25", "0.15", "0.1"):
        want = max(d for d in range(0, 40) if float(Fraction(h)) * 3 < 2 * math.cos(
            d * math.pi / (2 * d + 1)))
        r = lmicons.max_delay(gs, h=h)
        assert (r.d_lo, r.d_fals) == (want, want + 1)
        assert all(c.check().valid for c in r.certificates)


# ---------------------------------------------------------------------------- switching
@given(st.integers(0, 10 ** 6), st.sampled_from([1, 2]), st.sampled_from(["relative",
                                                                           "neighbours"]))
@settings(max_examples=5)
def test_switching_with_delays_is_bracketed_soundly(seed, d, structure):
    gs = lmicons.random_graph_set("random-directed", 3, 2, p=0.7, seed=seed)
    if not gs.has_spanning_trees:
        return
    r = lmicons.max_certified_h(gs, delay=Delay(d=d, structure=structure), rtol=1e-4,
                                degree=2)
    if r.verdict is not Verdict.CERTIFIED:
        return
    assert r.certificate.check().valid
    # brute force: every product of up to 5 lifted maps at h_lo converges (on the quotient)
    maps = _lifted(gs, r.h_lo, d, structure)
    W = _quotient_basis(gs, d, structure)
    best, level = 0.0, [np.eye(W.shape[1])]
    for k in range(1, 6):
        level = [M @ T for T in level for M in maps]
        best = max(best, max(max(abs(np.linalg.eigvals(W @ T @ W.T))) ** (1 / k)
                             for T in level))
    assert best < 1 + 1e-9
    if r.counterexample is not None:
        cex = r.counterexample
        word = [gs.graph_names.index(s[1]) for s in cex.cycle]
        assert _radius(gs, float(cex.h), d, structure, word=word) >= 1 - 1e-9
        assert lmicons.certify(gs, cex.h, delay=Delay(d=d, structure=structure)).verdict \
            is not Verdict.CERTIFIED


def test_delay_files_record_the_delay_and_tampering_fails(tmp_path):
    gs = GraphSet.example("directed-switching-pair")
    r = lmicons.max_certified_h(gs, delay="d=1", rtol=1e-5, degree=2)
    # h_fals is the crossing of its own cycle (the search walks down to it): the lifted
    # product diverges at h_fals and converges just below (independent lifted maps)
    cex = r.counterexample
    word = [gs.graph_names.index(s[1]) for s in cex.cycle]
    assert _radius(gs, float(cex.h), 1, word=word) >= 1 - 1e-12
    assert _radius(gs, float(cex.h) * (1 - 1e-7), 1, word=word) < 1
    d = r.certificate.to_dict()
    assert d["graph_set"]["delay"]["d"] == 1 and d["graph_set"]["h"] == d["h"]
    path = tmp_path / "c.json"
    r.certificate.save(path)
    assert lmicons.check(path).valid
    edits = {
        "d": lambda t: t["graph_set"]["delay"].update(d=2),
        "structure": lambda t: t["graph_set"]["delay"].update(structure="neighbours"),
        "set h": lambda t: t["graph_set"].update(h="41/100"),
        "file h": lambda t: t.update(h="41/100"),
        "dropped": lambda t: t["graph_set"].pop("delay"),
        "weight": lambda t: t["graph_set"]["graphs"]["G1"]["adjacency"][1].__setitem__(0, "2"),
    }
    for what, edit in edits.items():
        t = json.loads(json.dumps(d))
        edit(t)
        (tmp_path / "t.json").write_text(json.dumps(t))
        try:
            valid = lmicons.check(tmp_path / "t.json").valid
        except lmicons.LmiconsError:
            valid = False
        assert not valid, what


def test_mixed_switching_with_a_delay_is_not_covered():
    gs = GraphSet.example("path-3")
    r = lmicons.certify(gs, "0.1", delay=Delay(d=1, ct=True))
    assert r.verdict is Verdict.INCONCLUSIVE and "not covered" in r.reason
    m = lmicons.max_certified_h(gs, delay=Delay(d=1, tau="1/10"))
    assert m.verdict is Verdict.INCONCLUSIVE and "not covered" in m.reason
    with pytest.raises(ArgumentError, match="not covered"):
        lmicons.find_counterexample(gs, "0.1", delay="d=1,ct=true")
    with pytest.raises(ArgumentError, match="neighbours"):
        lmicons.certify(gs, "0.1", agent="double-integrator", delay="d=1,structure=neighbours")


def test_delayed_runs_follow_the_lifted_recursion():
    gs = GraphSet.example("directed-switching-pair")
    cert = lmicons.certify(gs, "0.3", delay="d=1").certificate
    sched = lmicons.Schedule.random(gs, 4, segments=20, p_dt=1.0)
    run = lmicons.simulate(gs, "0.3", sched, certificate=cert, delay="d=1")
    maps = dict(zip(gs.graph_names, _lifted(gs, 0.3, 1), strict=True))
    X = np.tile(np.arange(1.0, 6.0), 2)               # the constant initial history
    for seg in sched:
        X = maps[seg.graph] @ X
    assert np.allclose(run.segment_states[:, -1], X[:5], atol=1e-12)
    assert run.bound_respected and "history" in run.model
    with pytest.raises(ArgumentError, match="DT segments only"):
        lmicons.simulate(gs, "0.3", [("CT", "G1", 1)], delay="d=1")


def test_delayed_runs_with_a_polytope_certificate():
    """Near the limit the certificate of the lifted family is a polytope norm: the run draws
    V = ||y||^2 of it, equal at the start to an independent LP gauge of the constant history
    (y = (x_i - x_n) in each of the d + 1 blocks), and under the certified bound."""
    from conftest import polytope_norm_squared_oracle

    gs = GraphSet.example("directed-switching-pair")
    r = lmicons.max_certified_h(gs, delay="d=1", method="polytope")
    cert = r.certificate
    assert cert is not None and hasattr(cert, "vertices") and cert.check().valid
    sched = lmicons.Schedule.random(gs, 2, segments=30, p_dt=1.0)
    x0 = np.arange(1.0, 6.0)
    run = lmicons.simulate(gs, cert.h, sched, x0=x0, certificate=cert, delay="d=1")
    y = np.tile(x0[:-1] - x0[-1], 2)
    assert run.V[0] == pytest.approx(polytope_norm_squared_oracle(cert)(y), rel=1e-7)
    assert run.bound_respected and run.V[-1] < run.V[0]


def test_cli_delays():
    out = io.StringIO()
    assert main(["certify", "directed-switching-pair", "--h", "0.3", "--delay", "d=1",
                 "--json"], stdout=out, stderr=io.StringIO()) == 0
    assert "DT delay d = 1" in json.loads(out.getvalue())["model"]
    out = io.StringIO()
    assert main(["max-delay", "path-3", "--h", "0.25", "--json"], stdout=out,
                stderr=io.StringIO()) == 0
    assert (json.loads(out.getvalue())["d_lo"], json.loads(out.getvalue())["d_fals"]) == (1, 2)
    err = io.StringIO()
    assert main(["max-h", "path-3", "--delay", "d=-1"], stdout=io.StringIO(), stderr=err) == 2
    assert err.getvalue().count("\n") == 1


# ---------------------------------------------------------------------------- review fixes
def test_the_sector_kinds_refuse_agents_and_delays():
    from lmicons.proofs.linear_sector import LinearSectorCertificate

    gs = GraphSet.from_adjacency([[[0, 1], [1, 0]]], name="k2")
    ag = Agent([[1]], [[1]], [[1]])
    cert = lmicons.certify(gs.with_agent(ag), "1/2").certificate
    wrapped = LinearSectorCertificate(lmicons.Sector("1/2", "1/2"), Fraction(1), cert)
    assert not wrapped.check().valid and "single integrators" in wrapped.check().reason


def test_pointwise_max_h_reports_only_what_is_proved_above():
    tri = Agent([[0, 1, 0], [0, 0, 1], [0, 0, 0]], [[0], [0], [1]], [["1/2", "3/2", 2]],
                discretization="zoh")
    r = lmicons.max_certified_h(GraphSet.example("directed-switching-pair"), agent=tri,
                                rtol=1e-3, degree=2)
    if r.h_fals is not None:
        assert r.h_hi == r.h_fals and r.h_hi_basis == "h_fals"
        assert r.counterexample.check().valid


def test_agent_entries_out_of_range_and_bounds_of_pointwise_families():
    with pytest.raises(lmicons.AgentError, match="floating-point range"):
        Agent([["1e400"]], [[1]], [[1]])
    gs = GraphSet.example("path-3").with_agent("double-integrator:kp=1,kv=1,zoh")
    with pytest.raises(ArgumentError, match="give h"):
        lmicons.analytic_bounds(gs)
    assert lmicons.analytic_bounds(gs, "0.5").h_nec > 0
