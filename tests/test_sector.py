"""The paper's nonlinear protocol (sector-bounded couplings): certificates, the closed form,
the linear case, disproofs, simulation, tampering and the command line.

Oracles are independent of lmicons: numpy spectra for the closed form
``min_s 2 / (gamma2 lambda_n(L_s))`` and ``h_nec``, a Fraction-only re-implementation of the
S-procedure check written from the protocol's definition, matrix exponentials for the linear
couplings, and direct loops over the arcs for the DT steps.
"""

from __future__ import annotations

import copy
import io
import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from conftest import (
    SDP_EXAMPLES,
    as_fractions,
    graph_set_specs,
    h_nec_oracle,
    is_pd_sylvester,
    mat_mul,
    switching_products_spectral_radius,
    transpose,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons import ArgumentError, Sector, Verdict
from lmicons.cli.commands import main
from lmicons.proofs.exact import float_above, float_below, fraction_str

HALF = Sector("1/2", 1)


# ---------------------------------------------------------------------------- oracles
def closed_form_oracle(laplacians, gamma2) -> float:
    """``min_s 2 / (gamma2 lambda_n(L_s))`` with numpy's symmetric eigensolver."""
    return min(2.0 / (float(gamma2) * float(np.linalg.eigvalsh(np.asarray(L))[-1]))
               for L in laplacians)


def independent_sector_check(d) -> bool:
    """Re-prove a sector certificate *file dictionary* with Fractions only.

    From the protocol: with ``y_i = x_i - x_n`` and one variable ``w_e = f(x_v - x_u)`` per pair
    ``u < v`` that communicates, ``y' = Hr w`` where column ``e`` of ``H`` is
    ``a_uv e_u - a_vu e_v`` (``f`` odd) and ``z = Cr y``. Then ``-(CT form + S)`` and
    ``-(DT form + S)`` must be positive definite (Sylvester), ``P > 0``, multipliers >= 0.
    """
    nodes = d["graph_set"]["nodes"]
    n, k = len(nodes), len(nodes) - 1
    g1, g2 = Fraction(d["sector"]["gamma1"]), Fraction(d["sector"]["gamma2"])
    h, rho, kap = Fraction(d["h"]), Fraction(d["rho_c"]), Fraction(d["kappa"])
    P = as_fractions(d["P"])
    if not is_pd_sylvester(P):
        return False
    for gname, g in d["graph_set"]["graphs"].items():
        A = as_fractions(g["adjacency"])
        pairs = [(u, v) for u in range(n) for v in range(u + 1, n) if A[u][v] + A[v][u] > 0]
        m = d["multipliers"][gname]
        assert [nodes.index(a) for a, _ in m["edges"]] == [u for u, _ in pairs]
        E = len(pairs)
        Hf = [[Fraction(0)] * E for _ in range(n)]
        Cr = [[Fraction(0)] * k for _ in range(E)]
        for e, (u, v) in enumerate(pairs):
            Hf[u][e], Hf[v][e] = A[u][v], -A[v][u]
            if v < k:
                Cr[e][v] = Fraction(1)
            if u < k:
                Cr[e][u] = Fraction(-1)
        Hr = [[Hf[i][e] - Hf[n - 1][e] for e in range(E)] for i in range(k)]
        for kind in ("CT", "DT"):
            lam = [Fraction(x) for x in m[kind]]
            if any(x < 0 for x in lam):
                return False
            PH = mat_mul(P, Hr)
            if kind == "CT":
                X = [[2 * rho * P[i][j] for j in range(k)] for i in range(k)]
                Y = PH
                Z = [[Fraction(0)] * E for _ in range(E)]
            else:
                X = [[(1 - kap) * P[i][j] for j in range(k)] for i in range(k)]
                Y = [[h * x for x in row] for row in PH]
                HPH = mat_mul(transpose(Hr), PH)
                Z = [[h * h * x for x in row] for row in HPH]
            CL = [[Cr[e][i] * lam[e] for e in range(E)] for i in range(k)]   # Cr^T Lambda
            CLC = mat_mul(CL, Cr)
            N = [[Fraction(0)] * (k + E) for _ in range(k + E)]
            for i in range(k):
                for j in range(k):
                    N[i][j] = -(X[i][j] - g1 * g2 * CLC[i][j])
                for e in range(E):
                    N[i][k + e] = N[k + e][i] = -(Y[i][e] + (g1 + g2) / 2 * CL[i][e])
            for e in range(E):
                for f in range(E):
                    N[k + e][k + f] = -(Z[e][f] - (lam[e] if e == f else 0))
            if not is_pd_sylvester(N):
                return False
    return True


def sound_sector_certificate(cert, gs, sector=HALF) -> None:
    """A sector certificate proves its claim: lmicons' check, the independent check, its
    graph set and sector, and (as every linear gain in the sector is in the class) stable
    switching products of the linear DT maps at gamma h for gamma = gamma1, mid, gamma2."""
    assert cert is not None
    assert lmicons.check(cert).valid
    d = cert.to_dict()
    assert independent_sector_check(d)
    assert cert.graph_set == gs and cert.sector == sector
    laps = gs.laplacians
    for g in (sector.gamma1, sector.mean, sector.gamma2):
        assert switching_products_spectral_radius(laps, float(g * cert.h), 3) < 1


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def ex1_max_h():
    return lmicons.max_certified_h(lmicons.GraphSet.example("paper-example-1"), sector=HALF)


@pytest.fixture(scope="module")
def pair_max_h():
    return lmicons.max_certified_h(lmicons.GraphSet.example("directed-switching-pair"),
                                   sector=HALF)


@pytest.fixture(scope="module")
def ex2_max_h():
    return lmicons.max_certified_h(lmicons.GraphSet.example("paper-example-2"), sector=HALF)


# ---------------------------------------------------------------------------- Sector
def test_sector_is_exact_validated_and_public():
    """Sector reads exactly, compares, and is exported."""
    assert "Sector" in lmicons.__all__ and "SectorCertificate" in lmicons.__all__
    s = Sector(0.5, "1")
    assert s.gamma1 == Fraction(1, 2) and s.gamma2 == 1 and not s.is_linear
    assert Sector.parse(" 1/2 , 1 ") == s == Sector(Fraction(1, 2), 1)
    assert Sector(2, 2).is_linear
    assert s.contains(Sector("0.6", "0.9")) and not s.contains(Sector("0.4", 1))


@pytest.mark.parametrize("args", [(0, 1), (-1, 1), (1, "1/2"), ("nan", 1), (1, "inf"),
                                  ("a", 1), (True, 1), (1, "1e400"), ("1e-400", 1)])
def test_bad_sector_is_an_argument_error(args):
    """Invalid sectors raise ArgumentError (a ValueError) naming the problem."""
    with pytest.raises(ArgumentError, match="sector"):
        Sector(*args)


@pytest.mark.parametrize("text", ["0.5", "0.5,1,2", "", ",1", "x,y"])
def test_bad_sector_text(text):
    with pytest.raises(ArgumentError, match="sector"):
        Sector.parse(text)


@pytest.mark.parametrize("name", sorted(lmicons.model.sector.COUPLINGS))
def test_builtin_couplings_are_odd_and_in_the_sector(name):
    """Every built-in coupling is odd, zero only at 0, and within the sector (numpy grid)."""
    s = Sector("0.3", "1.7")
    f = s.coupling(name)
    z = np.concatenate([np.geomspace(1e-6, 1e3, 2000), np.linspace(0.01, 20, 2000)])
    v = f(z)
    assert np.all(v >= 0.3 * z * (1 - 1e-12)) and np.all(v <= 1.7 * z * (1 + 1e-12))
    assert np.allclose(f(-z), -v, rtol=1e-15, atol=0)
    assert f(np.zeros(1))[0] == 0 and np.all(v > 0)


def test_unknown_coupling():
    with pytest.raises(ArgumentError, match="built-in couplings: tanh"):
        HALF.coupling("cube")


@given(graph_set_specs(min_n=2, max_n=6, trees=None))
def test_edge_form_reproduces_the_laplacian(spec):
    """H C = -L (numpy), and the rational Hr, Cr are E H R and C R in y_i = x_i - x_n."""
    gs = spec.graph_set()
    n = gs.n
    for ef, L in zip(lmicons.model.sector.edge_forms(gs), spec.laplacians(), strict=True):
        assert np.allclose(ef.H() @ ef.C(), -L)
        Cr, Hr = ef.rational()
        Er = np.hstack([np.eye(n - 1), -np.ones((n - 1, 1))])
        assert np.allclose(np.array(Hr.tolist(), dtype=float).reshape(n - 1, ef.E),
                           Er @ ef.H())
        assert np.allclose(np.array(Cr.tolist(), dtype=float).reshape(ef.E, n - 1),
                           ef.C()[:, : n - 1])


# ---------------------------------------------------------------------------- closed form
def test_paper_example_2_closed_form_and_corollary_1(ex2_max_h):
    """Example 2 with (1/2, 1): h_lo within 1e-6 of min_s 2/(gamma2 lambda_n) (numpy) with no
    SDP, exactly checked, DISPROVED just above; Corollary 1's bound is half of it."""
    r = ex2_max_h
    gs = lmicons.GraphSet.example("paper-example-2")
    limit = closed_form_oracle(gs.laplacians, 1)
    assert r.verdict is Verdict.CERTIFIED and r.sdp_solves == 0
    assert limit * (1 - 1e-6) <= float(r.certificate.h) < limit
    assert r.h_hi >= limit and r.h_hi <= limit * (1 + 1e-12)
    assert "no SDP" in r.reason and "exact limit" in r.reason
    sound_sector_certificate(r.certificate, gs)
    assert r.paper_theorem == "Corollary 1"
    assert r.paper_bound == pytest.approx(0.5 * limit, rel=1e-12)     # gamma1/gamma2^2 = 1/2
    assert r.h_fals is not None and r.counterexample.check().valid
    above = lmicons.certify(gs, Fraction(limit * (1 + 1e-6)), sector=HALF)
    assert above.verdict is Verdict.DISPROVED and above.disproof.kind == "dt-mode-not-converging"


@given(graph_set_specs(min_n=3, max_n=6, max_m=3, trees=True, undirected=True),
       st.sampled_from([Sector("1/2", 1), Sector("1/10", 3), Sector("9/10", 1)]))
@settings(max_examples=SDP_EXAMPLES)
def test_undirected_sets_reach_the_closed_form(spec, sector):
    """Random connected undirected sets: h_lo within 1e-6 of the numpy closed form, no SDP,
    the certificate passes the independent check, and certify is DISPROVED 1e-6 above."""
    gs = spec.graph_set()
    limit = closed_form_oracle(spec.laplacians(), sector.gamma2)
    r = lmicons.max_certified_h(gs, sector=sector, falsify=False)
    assert r.verdict is Verdict.CERTIFIED and r.sdp_solves == 0
    assert limit * (1 - 1e-6) <= float(r.certificate.h) < limit
    assert independent_sector_check(r.certificate.to_dict())
    above = lmicons.certify(gs, Fraction(limit * (1 + 1e-6)), sector=sector, falsify=False)
    assert above.verdict is Verdict.DISPROVED


# ---------------------------------------------------------------------------- linear case
@pytest.mark.parametrize(("name", "h"), [("paper-example-1", "0.4056"), ("path-3", "0.6"),
                                         ("directed-switching-pair", "0.7"),
                                         ("directed-switching-pair", "0.81"),
                                         ("switching-chains-3", "0.6")])
def test_unit_linear_sector_is_todays_certify(name, h):
    """gamma1 = gamma2 = 1 gives today's verdict, P and method exactly."""
    gs = lmicons.GraphSet.example(name)
    a, b = lmicons.certify(gs, h, degree=2), lmicons.certify(gs, h, sector=Sector(1, 1))
    assert a.verdict is b.verdict and a.method == b.method and a.margins == b.margins
    if a.certificate is not None:
        assert a.certificate.P == b.certificate.P and b.certificate.h == a.certificate.h
        assert b.certificate.check().valid
    if a.counterexample is not None:
        assert a.counterexample.cycle == b.counterexample.cycle
        assert b.counterexample.check().valid


def test_linear_sector_scales_h_and_rates_exactly():
    """Gain 2: the linear system at 2h. max-h (CQLF) is today's divided by 2 exactly, rates
    times 2."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    a = lmicons.max_certified_h(gs, falsify=False, degree=2)
    b = lmicons.max_certified_h(gs, sector=Sector(2, 2), falsify=False, degree=2)
    c = lmicons.max_certified_h(gs, sector=Sector(1, 1), falsify=False, degree=2)
    assert b.certificate.h == a.certificate.h / 2 and b.certificate.P == a.certificate.P
    assert c.certificate.h == a.certificate.h and c.h_lo == a.h_lo and c.h_hi == a.h_hi
    assert b.certificate.check().valid and b.sector == Sector(2, 2)
    ra = lmicons.max_decay_rate(gs, "0.5")
    rb = lmicons.max_decay_rate(gs, "0.25", sector=Sector(2, 2))
    assert rb.certificate.rho_c == 2 * ra.certificate.rho_c
    assert rb.certificate.kappa == ra.certificate.kappa and rb.certificate.check().valid


@pytest.mark.parametrize("gain", [Fraction(1), Fraction(2)])
def test_linear_sector_climbs_the_linear_ladder(gain, tmp_path):
    """sector=(g, g) is the linear protocol at gain g, ladder included: the same h_lo (scaled
    by 1/g) as the linear default max-h, its certificate wrapped (not recomputed), every rung
    of the ladder scaled; and the wrapper re-checks from its file."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    lin = lmicons.max_certified_h(gs)
    sec = lmicons.max_certified_h(gs, sector=Sector(gain, gain))
    assert lin.kind != "cqlf"                  # the linear default climbs past the CQLF
    assert sec.kind == lin.kind and sec.degree == lin.degree
    assert sec.certificate.h * gain == lin.certificate.h
    assert sec.h_lo == float_below(lin.certificate.h / gain)
    assert sec.h_fals == float_above(lin.counterexample.h / gain)
    inner = getattr(sec.certificate, "linear", None)

    def proof(c):       # what the check reads (not the timestamps)
        return {k: v for k, v in c.to_dict().items() if k not in ("provenance", "claim")}

    assert inner is not None and proof(inner) == proof(lin.certificate)   # wrapped, same proof
    assert [st.name for st in sec.ladder] == [st.name for st in lin.ladder]
    for a, b in zip(lin.ladder, sec.ladder, strict=True):
        if a.h_lo is not None:
            assert b.h_lo <= a.h_lo / float(gain) * (1 + 1e-15)
    d = sec.certificate.to_dict()
    back = lmicons.load_certificate(sec.certificate.save(tmp_path / "wrapped.json"))
    assert isinstance(back, type(sec.certificate)) and back.check().valid
    # tampering: the wrapper at another h, or around a certificate at another h, fails
    bad = dict(d, h=fraction_str(sec.certificate.h * 2))
    assert not type(sec.certificate).from_dict(bad).check().valid
    certified = lmicons.certify(gs, sec.certificate.h, sector=Sector(gain, gain))
    assert certified.verdict is Verdict.CERTIFIED


def test_linear_sector_h_fals_is_its_counterexample_rounded_up():
    """Regression: for a gain g != 1, max-h reported h_fals as float_above(h_fals_linear / g)
    of the linear float, not float_above of its counterexample's h (cex.h / g, a 12-digit
    decimal over g): 0.2687057607543334 for 0.26870576075433333 at g = 3 on the pair, so a
    sweep row never trusted itself (h_fals is not h_fals_exact rounded up) and --verify
    reported a mismatch. Both ends are now the files' h rounded outward."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    for g in (Fraction(3), Fraction(11, 3)):
        r = lmicons.max_certified_h(gs, sector=Sector(g, g), degree=2, rtol=1e-3)
        assert r.counterexample is not None and r.counterexample.check().valid
        assert r.h_fals == float_above(r.counterexample.h)
        assert r.h_lo == float_below(r.certificate.h) and r.h_lo < r.h_fals


def test_linear_sector_disproof_keeps_its_evidence():
    """A DISPROVED linear-sector claim carries the linear disproof (gain 1 included)."""
    gs = lmicons.GraphSet.example("path-3")                     # h_nec = 2/3
    for g in (1, 2):
        r = lmicons.certify(gs, Fraction(7, 10) / g, sector=Sector(g, g))
        assert r.verdict is Verdict.DISPROVED
        assert r.disproof is not None or r.counterexample is not None


def _forged_wrappers(tmp_path):
    """Linear-sector wrappers around proofs that are NOT certificates of the linear protocol
    at gamma h, on path-3 (h_nec = 2/3: the linear protocol diverges at h = 7/10 and h = 1,
    numpy's spectrum of I - h L says so): a checked counterexample at 7/10, and a valid sector
    certificate of [1/4, 1/2] at 1 (it proves the gains 1/4..1/2, i.e. the linear system at
    h' <= 1/2, nothing about f(z) = z at 1)."""
    from lmicons.proofs.linear_sector import LinearSectorCertificate

    gs = lmicons.GraphSet.example("path-3")
    for h in (Fraction(7, 10), Fraction(1)):      # the claims are false (independent oracle)
        assert max(abs(np.linalg.eigvals(np.eye(3) - float(h) * gs.laplacians[0]))) > 1
    cex = lmicons.find_counterexample(gs, "0.7").counterexample
    sec = lmicons.certify(gs, "1", sector=(Fraction(1, 4), Fraction(1, 2))).certificate
    assert cex.check().valid and sec.check().valid            # each is a true proof itself
    out = []
    for h, inner in ((Fraction(7, 10), cex), (Fraction(1), sec)):
        w = LinearSectorCertificate(Sector(1, 1), h, inner)
        out.append((w, w.save(tmp_path / f"forged-{type(inner).__name__}.json")))
    return out


def test_linear_sector_wrapper_rejects_a_proof_that_is_not_linear(tmp_path):
    """Regression: the wrapper took any kind of proof file, so a counterexample (whose valid
    check proves divergence) or a sector certificate of another sector passed as the proof of
    consensus of f(z) = z. Both are rejected in memory and from the file (exit 1)."""
    for w, path in _forged_wrappers(tmp_path):
        res = w.check()
        assert not res.valid and "not a certificate of the linear protocol" in res.reason
        assert not lmicons.check(path).valid
        with pytest.raises(lmicons.CertificateError, match="linear protocol"):
            lmicons.load_certificate(path)
        assert main(["check", str(path)]) == 1


def _fast_wrappers():
    """Linear-sector wrappers (gain 2) around a stochastic certificate of the chain-and-ring
    set and the hand-built polytope certificate of path-3 (I - Lrat/2 maps e_1, e_2, e_1 + e_2
    into absco / 2), through protocol.wrap_certificate."""
    from lmicons.proofs.polytope import PolytopeCertificate
    from lmicons.search.protocol import wrap_certificate

    F = Fraction
    n = 6
    chain = [[0] * n for _ in range(n)]
    ring = [[0] * n for _ in range(n)]
    for i in range(1, n):
        chain[i][i - 1] = ring[i][i - 1] = 1
    ring[0][n - 1] = 1
    cr = lmicons.GraphSet.from_adjacency([chain, ring], names=["chain", "ring"])
    sto, _ = lmicons.stochastic_certificate(cr, "9/10")
    pol = PolytopeCertificate(lmicons.GraphSet.example("path-3"), F(1, 2), F(1, 2),
                              ((F(1), F(0)), (F(0), F(1)), (F(1), F(1))),
                              (("P3", ((0, 0, F(1, 2)), (0, F(-1, 2), 0), (F(1, 2), 0, 0))),))
    return [wrap_certificate(c, Sector(2, 2), c.h / 2) for c in (sto, pol)]


def _wrapper_tamper(d, how):
    d = copy.deepcopy(d)
    inner = d["linear"]
    if how == "sector-nonlinear":
        d["sector"] = {"gamma1": "1", "gamma2": "2"}
    elif how == "sector-gain":
        d["sector"] = {"gamma1": "3", "gamma2": "3"}
    elif how == "h":
        d["h"] = str(Fraction(d["h"]) * (1 + Fraction(1, 10**9)))
    elif how == "h-zero":
        d["h"] = "0"
    elif how == "both-h":                     # outer and inner moved together: inner fails
        d["h"] = str(Fraction(d["h"]) * 3)
        inner["h"] = str(Fraction(inner["h"]) * 3)
    elif how == "inner-weight":
        g = next(iter(inner["graph_set"]["graphs"].values()))["adjacency"]
        i, j = next((i, j) for i, r in enumerate(g) for j, x in enumerate(r) if x != "0")
        g[i][j] = str(Fraction(g[i][j]) * 3)
    elif how == "inner-counterexample":
        inner["format"] = "lmicons-counterexample/1"
    elif how == "inner-sector":
        inner["format"] = "lmicons-sector-certificate/1"
    elif how == "nested":
        d["linear"] = copy.deepcopy(d)
    elif how == "inner-no-format":
        del inner["format"]
    elif how == "no-linear":
        del d["linear"]
    elif how == "float-h":
        d["h"] = float(Fraction(d["h"]))
    return d


WRAPPER_TAMPER = ["sector-nonlinear", "sector-gain", "h", "h-zero", "both-h", "inner-weight",
                  "inner-counterexample", "inner-sector", "nested", "inner-no-format",
                  "no-linear", "float-h"]


@pytest.mark.parametrize("how", WRAPPER_TAMPER)
def test_tampering_with_a_linear_sector_wrapper_fails(how, tmp_path):
    """Review: every part of a lmicons-linear-sector-certificate/1 file matters: the sector
    (linear, its gain), h (against the wrapped h / gamma), the wrapped certificate (its own
    exact check, and its kind: never a counterexample, a sector certificate or a wrapper).
    Each change makes `lmicons check` exit 1; the untouched files re-check (exit 0)."""
    for k, w in enumerate(_fast_wrappers()):
        assert type(w).__name__ == "LinearSectorCertificate" and w.check().valid
        f = w.save(tmp_path / f"w{k}.json")
        assert main(["check", str(f)], stdout=io.StringIO(), stderr=io.StringIO()) == 0
        d = json.loads(f.read_text())
        bad = tmp_path / f"bad{k}.json"
        bad.write_text(json.dumps(_wrapper_tamper(d, how)))
        assert not lmicons.check(bad).valid, how
        assert main(["check", str(bad)], stdout=io.StringIO(), stderr=io.StringIO()) == 1

# ---------------------------------------------------------------------------- directed
def test_paper_example_1_bracket(ex1_max_h):
    """Example 1 with (1/2, 1): at least the S-procedure's 0.7513, below h_nec / gamma2
    (numpy); the certificate passes the independent check."""
    r = ex1_max_h
    gs = lmicons.GraphSet.example("paper-example-1")
    h_nec = h_nec_oracle(gs.laplacians)
    assert r.verdict is Verdict.CERTIFIED and r.sdp_solves > 0 and r.paper_bound is None
    assert 0.7513 <= r.h_lo <= r.h_fals <= h_nec * (1 + 1e-9)
    assert r.h_nec == pytest.approx(h_nec, rel=1e-9)
    sound_sector_certificate(r.certificate, gs)
    assert r.h_hi_basis == "s-procedure" and r.h_hi >= r.h_lo


def test_directed_switching_pair_bracket(pair_max_h):
    """The pair with (1/2, 1): h_lo >= the note's 0.65217, h_fals < h_nec by a checked cycle
    of f = z whose linear transition matrix numpy sees at spectral radius >= 1."""
    r = pair_max_h
    gs = lmicons.GraphSet.example("directed-switching-pair")
    h_nec = h_nec_oracle(gs.laplacians)
    assert 0.65217 <= r.h_lo < r.h_fals < h_nec
    cex = r.counterexample
    assert isinstance(cex, lmicons.SectorCounterexample) and cex.check().valid
    assert cex.gain == 1 and cex.sector == HALF
    n = gs.n
    maps = {g: np.eye(n) - float(cex.h) * L for g, L in zip(gs.graph_names, gs.laplacians,
                                                             strict=True)}
    T = np.eye(n)
    for step in cex.cycle:
        T = maps[step[1]] @ T
    Q = np.linalg.svd(np.ones((1, n)))[2][1:]
    assert max(abs(np.linalg.eigvals(Q @ T @ Q.T))) >= 1 - 1e-12
    sound_sector_certificate(r.certificate, gs)
    assert lmicons.certify(gs, cex.h, sector=HALF).verdict is not Verdict.CERTIFIED


def test_find_counterexample_with_a_sector_scales_durations():
    """The search for f = gamma2 z: a cycle at h of the gain-2 protocol is the linear cycle at
    2h with CT durations doubled (expm oracle)."""
    gs = lmicons.GraphSet.example("path-3")                       # h_nec = 2/3
    r = lmicons.find_counterexample(gs, "0.34", sector=Sector(1, 2), taus=["1/4"])
    assert r.verdict is Verdict.DISPROVED and r.sector == Sector(1, 2)
    assert r.taus == (Fraction(1, 4),) and r.h_exact == Fraction(34, 100)
    cex = r.counterexample
    assert cex.gain == 2 and cex.check().valid and cex.linear_h == Fraction(68, 100)
    assert lmicons.find_counterexample(gs, "0.3", sector=Sector(1, 2)).verdict \
        is Verdict.INCONCLUSIVE
    L = gs.laplacians[0]
    for step in cex.cycle:
        if step[0] == "CT":
            A = sla.expm(-2 * float(step[2]) * L)
            assert np.allclose(A, sla.expm(-float(cex.linear_cycle()[0][2]) * L))


# ---------------------------------------------------------------------------- soundness
@given(graph_set_specs(min_n=3, max_n=4, max_m=2, trees=True),
       st.sampled_from([Sector("1/2", 1), Sector("1/4", 2)]),
       st.sampled_from([Fraction(1, 3), Fraction(4, 5), Fraction(19, 20), Fraction(101, 100),
                        Fraction(3, 2)]))
@settings(max_examples=SDP_EXAMPLES)
def test_sector_verdicts_are_sound(spec, sector, t):
    """certify(sector=): CERTIFIED only with a certificate that re-checks (lmicons and the
    independent check) and whose linear gains have stable switching products; never
    CERTIFIED (but DISPROVED) where a linear gain in the sector has a diverging DT mode."""
    gs = spec.graph_set()
    h_nec = h_nec_oracle(spec.laplacians())
    h = Fraction(h_nec * float(t) / float(sector.gamma2)).limit_denominator(10**6)
    r = lmicons.certify(gs, h, sector=sector, falsify_max_length=4)
    diverging = float(sector.gamma2 * h) >= h_nec * (1 + 1e-6)
    if diverging:
        assert r.verdict is Verdict.DISPROVED
    if r.verdict is Verdict.CERTIFIED:
        assert r.certificate.h == h
        sound_sector_certificate(r.certificate, gs, sector)
    if r.verdict is Verdict.DISPROVED and r.counterexample is not None:
        assert r.counterexample.check().valid


def test_no_spanning_tree_is_disproved_for_every_sector():
    gs = lmicons.GraphSet.example("two-leaders")
    assert lmicons.certify(gs, "0.1", sector=HALF).disproof.kind == "no-spanning-tree"
    assert lmicons.max_certified_h(gs, sector=HALF).verdict is Verdict.DISPROVED


# ---------------------------------------------------------------------------- simulation

@pytest.mark.parametrize("name", ["tanh", "sat", "rational", "wavy", "upper", "lower"])
def test_simulations_stay_under_the_certified_bound(name, ex1_max_h, ex2_max_h):
    """At the largest certified h (Example 1: S-procedure, Example 2: closed form), runs of
    several sector functions under random switching keep V under the bound (V(0): plain
    consensus certificates)."""
    for r in (ex1_max_h, ex2_max_h):
        cert = r.certificate
        gs = cert.graph_set
        x0 = np.random.default_rng(3).normal(size=gs.n) * 4
        sched = lmicons.Schedule.random(gs, 5, segments=24)
        sim = lmicons.simulate(gs, cert.h, sched, x0, coupling=name, sector=HALF,
                               certificate=cert)
        assert sim.bound_respected and sim.coupling is not None
        assert np.all(np.diff(sim.V) <= 1e-12 * sim.V[:-1])
        assert sim.disagreement[-1] < sim.disagreement[0]


def test_simulation_under_a_rate_certificate():
    """A sector rate certificate: V(0) exp(-2 rho_c t_c) kappa^t_d bounds V for the tanh and
    wavy couplings."""
    gs = lmicons.GraphSet.example("paper-example-1")
    rate = lmicons.max_decay_rate(gs, "0.5", sector=HALF, rtol=1e-4)
    cert = rate.certificate
    assert rate.verdict is Verdict.CERTIFIED and cert.check().valid
    assert cert.rho_c > 0 and cert.kappa < 1 and rate.alpha <= rate.alpha_limit
    for name in ("tanh", "wavy"):
        sim = lmicons.simulate(gs, "0.5", lmicons.Schedule.random(gs, 2, segments=20),
                               coupling=name, sector=HALF, certificate=cert)
        assert sim.bound_respected and sim.bound_ratio <= 1 + 1e-9


def test_simulation_matches_independent_integration():
    """DT steps are x_i + h sum_j a_ij f(x_j - x_i) (a direct loop); a CT segment of the
    linear coupling gamma2 z is expm(-gamma2 L tau) x (scipy)."""
    gs = lmicons.GraphSet.example("paper-example-1")
    A, L = gs.adjacency_arrays[0], gs.laplacians[0]
    x0 = np.array([3.0, -1.0, 0.5, 2.0, -2.0])
    f = HALF.tanh_coupling()
    sim = lmicons.simulate(gs, "0.5", [("DT", "G")], x0, coupling="tanh", sector=HALF)
    want = np.array([x0[i] + 0.5 * sum(A[i, j] * f(np.array([x0[j] - x0[i]]))[0]
                                       for j in range(5)) for i in range(5)])
    assert np.allclose(sim.segment_states[:, 1], want, rtol=0, atol=1e-15)
    sim = lmicons.simulate(gs, "0.5", [("CT", "G", "1.5")], x0, coupling="upper",
                           sector=Sector("1/2", 2))
    assert np.allclose(sim.segment_states[:, 1], sla.expm(-2 * 1.5 * L) @ x0, rtol=1e-9,
                       atol=1e-10)


def test_coupling_outside_the_sector_is_refused():
    """A coupling with values outside the sector, or not odd, is an ArgumentError."""
    gs = lmicons.GraphSet.example("path-3")
    with pytest.raises(ArgumentError, match="leaves the class"):
        lmicons.simulate(gs, "0.3", [("DT", "P3")], coupling=lambda z: 2 * z, sector=HALF)
    with pytest.raises(ArgumentError, match="leaves the class"):
        lmicons.simulate(gs, "0.3", [("CT", "P3", 1)],
                         coupling=lambda z: 0.75 * z + 0.1 * z * z, sector=HALF)
    with pytest.raises(ArgumentError, match="needs sector"):
        lmicons.simulate(gs, "0.3", [("DT", "P3")], coupling=lambda z: z)
    cert = lmicons.certify(gs, "0.3", sector=HALF).certificate
    with pytest.raises(ArgumentError, match="does not contain"):
        lmicons.simulate(gs, "0.3", [("DT", "P3")], coupling="tanh", sector=Sector("1/4", 1),
                         certificate=cert)


# ---------------------------------------------------------------------------- tampering
def _tampered(tmp_path, cert, change, name="t.json"):
    d = copy.deepcopy(cert.to_dict())
    change(d)
    p = tmp_path / name
    p.write_text(json.dumps(d), encoding="utf-8")
    return lmicons.check(p)


def _bump_weight(d):
    """Raise one weight by 10%: for an undirected set, in the graph with the largest lambda_n,
    on the edge where the top eigenvector varies most (so lambda_n grows)."""
    graphs = d["graph_set"]["graphs"]
    undirected = not d["graph_set"].get("directed", True)

    def lap(g):
        a = np.array([[float(Fraction(v)) for v in row] for row in g["adjacency"]])
        return np.diag(a.sum(axis=1)) - a

    name = max(graphs, key=lambda g: np.linalg.eigvalsh(lap(graphs[g]))[-1]) if undirected \
        else next(iter(graphs))
    A = graphs[name]["adjacency"]
    pairs = [(i, j) for i, row in enumerate(A) for j, v in enumerate(row) if v != "0"]
    if undirected:
        v = np.linalg.eigh(lap(graphs[name]))[1][:, -1]
        pairs.sort(key=lambda ij: -abs(v[ij[0]] - v[ij[1]]))
    i, j = pairs[0]
    A[i][j] = str(Fraction(A[i][j]) * Fraction(11, 10))
    if undirected:
        A[j][i] = A[i][j]


def _first_graph(d):
    return next(iter(d["multipliers"]))


TAMPERS = {
    "P": lambda d: d["P"][0].__setitem__(0, str(Fraction(d["P"][0][0]) * Fraction(1, 2))),
    "multiplier zero": lambda d: d["multipliers"][_first_graph(d)]["DT"].__setitem__(0, "0"),
    "multiplier negative": lambda d: d["multipliers"][_first_graph(d)]["CT"].__setitem__(
        0, "-" + d["multipliers"][_first_graph(d)]["CT"][0]),
    "sector": lambda d: d["sector"].__setitem__("gamma2", "11/10"),
    "h": lambda d: d.__setitem__("h", str(Fraction(d["h"]) * Fraction(1001, 1000))),
    "weight": _bump_weight,
    "gamma1 lower": lambda d: d["sector"].__setitem__(
        "gamma1", str(Fraction(d["sector"]["gamma1"]) / 4)),     # a wider class
    "rho_c": lambda d: d.__setitem__("rho_c", "1"),
    "kappa": lambda d: d.__setitem__("kappa", "1/100"),
}


@pytest.mark.parametrize("what", sorted(TAMPERS))
@pytest.mark.parametrize("which", ["closed form", "S-procedure"])
def test_tampering_with_a_sector_certificate_fails(tmp_path, what, which, ex1_max_h, ex2_max_h):
    """Each part of a sector certificate matters: P, a multiplier, the sector (either end),
    h, the rates, a weight."""
    cert = (ex2_max_h if which == "closed form" else ex1_max_h).certificate
    p = cert.save(tmp_path / "ok.json")
    assert lmicons.check(p).valid
    res = _tampered(tmp_path, cert, TAMPERS[what])
    assert not res.valid, res.reason


def test_malformed_sector_certificates(tmp_path, ex2_max_h):
    """Edges that do not match the graph, missing multipliers, a bad sector: clear errors."""
    cert = ex2_max_h.certificate

    def edges(d):
        d["multipliers"]["a"]["edges"] = d["multipliers"]["a"]["edges"][::-1]
    res = _tampered(tmp_path, cert, edges)
    assert not res.valid and "do not match" in res.reason
    res = _tampered(tmp_path, cert, lambda d: d["multipliers"].pop("a"))
    assert not res.valid and "no multipliers for graph 'a'" in res.reason
    res = _tampered(tmp_path, cert, lambda d: d["sector"].__setitem__("gamma1", "2"))
    assert not res.valid and "gamma1 <= gamma2" in res.reason
    res = _tampered(tmp_path, cert, lambda d: d["multipliers"]["a"]["CT"].pop())
    assert not res.valid and "multipliers for" in res.reason


def test_tampering_with_a_sector_counterexample_fails(tmp_path, pair_max_h):
    """A gain outside the sector (either side), a narrower sector, a smaller h, another cycle
    or lighter weights make the counterexample invalid."""
    cex = pair_max_h.counterexample
    p = cex.save(tmp_path / "cex.json")
    assert lmicons.check(p).valid
    d = cex.to_dict()

    def lighter(d):
        for A in (g["adjacency"] for g in d["graph_set"]["graphs"].values()):
            for row in A:
                row[:] = [str(Fraction(x) / 2) for x in row]

    for change in (lambda d: d.__setitem__("gain", "11/10"),
                   lambda d: d.__setitem__("gain", "1/4"),
                   lambda d: d["sector"].__setitem__("gamma2", "9/10"),
                   lambda d: d.__setitem__("cycle", [["DT", "G1"]]),
                   lighter,
                   lambda d: d.__setitem__("h", str(Fraction(d["h"]) * Fraction(9, 10)))):
        e = copy.deepcopy(d)
        change(e)
        q = tmp_path / "bad.json"
        q.write_text(json.dumps(e), encoding="utf-8")
        assert not lmicons.check(q).valid


# ---------------------------------------------------------------------------- CLI
def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def test_cli_issue_targets(tmp_path):
    """certify paper-example-2 --h 0.4 --sector 0.5,1: CERTIFIED with a file check re-proves;
    --h 0.42: DISPROVED."""
    f = tmp_path / "s.json"
    code, out, err = run("certify", "paper-example-2", "--h", "0.4", "--sector", "0.5,1",
                         "--save", str(f))
    assert code == 0 and out.startswith("CERTIFIED: paper-example-2 at h = 2/5, every "
                                        "coupling f in the sector [1/2, 1]")
    assert json.loads(f.read_text())["format"] == "lmicons-sector-certificate/1"
    code, out, _ = run("check", str(f))
    assert code == 0 and out.startswith("VALID") and "For every odd f" in out
    code, out, _ = run("certify", "paper-example-2", "--h", "0.42", "--sector", "0.5,1")
    assert code == 1 and out.startswith("DISPROVED")


@pytest.mark.parametrize("bad", ["1,0.5", "0.5", "a,b", "0,1"])
@pytest.mark.parametrize("cmd", [["certify", "path-3", "--h", "0.3"], ["max-h", "path-3"],
                                 ["rate", "path-3", "--h", "0.3"],
                                 ["falsify", "path-3", "--h", "0.3"],
                                 ["simulate", "path-3", "--h", "0.3"]])
def test_cli_bad_sector_is_one_line_exit_2(cmd, bad):
    code, out, err = run(*cmd, "--sector", bad)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("lmicons: error: sector:")


def test_cli_max_h_rate_falsify_json():
    """max-h / rate / falsify --sector: the sector and Corollary 1 in the JSON output."""
    code, out, _ = run("max-h", "paper-example-2", "--sector", "0.5,1", "--json", "--quiet")
    d = json.loads(out)
    assert code == 0 and d["sector"] == {"gamma1": "1/2", "gamma2": "1"}
    assert d["paper_theorem"] == "Corollary 1" and d["sdp_solves"] == 0
    assert d["certificate"]["format"] == "lmicons-sector-certificate/1"
    code, out, _ = run("rate", "path-3", "--h", "0.3", "--sector", "0.5,1", "--json", "--quiet",
                       "--rtol", "1e-3")
    assert code == 0 and json.loads(out)["sector"]["gamma1"] == "1/2"
    code, out, _ = run("falsify", "path-3", "--h", "0.7", "--sector", "0.5,1", "--json")
    d = json.loads(out)
    assert code == 1 and d["counterexample"]["format"] == "lmicons-sector-counterexample/1"


def test_cli_check_reads_a_sector_counterexample(tmp_path):
    f = tmp_path / "cex.json"
    code, _, err = run("falsify", "path-3", "--h", "0.34", "--sector", "1,2", "--save", str(f))
    assert code == 1 and "counterexample written" in err
    code, out, _ = run("check", str(f))
    assert code == 0 and out.startswith("PROVED") and "does NOT reach consensus" in out
    d = json.loads(f.read_text())
    d["gain"] = "3"
    f.write_text(json.dumps(d), encoding="utf-8")
    code, out, _ = run("check", str(f))
    assert code == 1 and "outside the sector" in out


def test_cli_simulate_with_a_coupling(tmp_path):
    """simulate --sector 0.5,1 --coupling tanh --plot: the figure and the bound respected."""
    png = tmp_path / "run.png"
    code, out, err = run("simulate", "paper-example-2", "--h", "0.4", "--sector", "0.5,1",
                         "--coupling", "tanh", "--segments", "10", "--plot", str(png))
    assert code == 0 and png.stat().st_size > 10000
    assert "f(z) = 1/2 z + 1/2 tanh(z)" in out and "respected" in out
    code, _, err = run("simulate", "path-3", "--h", "0.3", "--coupling", "tanh")
    assert code == 2 and "--coupling needs --sector" in err
    code, _, err = run("simulate", "path-3", "--h", "0.3", "--sector", "0.5,1",
                       "--coupling", "cube")
    assert code == 2 and err.count("\n") == 1 and "unknown coupling" in err


def test_proofs_folder_has_the_sector_certificate():
    """proofs/ holds the paper-example-2 sector certificate: within 1e-6 of the numpy closed
    form, twice Corollary 1's bound."""
    p = Path(__file__).resolve().parent.parent / "proofs" / "paper-example-2-sector-max-h.json"
    cert = lmicons.load_certificate(p)
    assert isinstance(cert, lmicons.SectorCertificate) and cert.check().valid
    assert independent_sector_check(json.loads(p.read_text()))
    limit = closed_form_oracle(cert.graph_set.laplacians, cert.sector.gamma2)
    assert cert.sector == HALF and limit * (1 - 1e-6) <= float(cert.h) < limit
    cor1 = float(cert.sector.gamma1 / cert.sector.gamma2 ** 2) * min(
        2 / float(np.linalg.eigvalsh(L)[-1]) for L in cert.graph_set.laplacians)
    assert math.isclose(float(cert.h) / cor1, 2.0, rel_tol=1e-6)
