"""certify(): CERTIFIED / DISPROVED / INCONCLUSIVE at one h, with exact boundaries."""

from __future__ import annotations

import json
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
from conftest import (
    h_nec_oracle,
    has_spanning_tree_oracle,
    independent_check,
    independent_check_certificate,
    laplacian_exact,
    mat_mul,
    switching_products_spectral_radius,
)

import lmicons
from lmicons import ArgumentError, Verdict, certify

CERTIFIED, DISPROVED, INCONCLUSIVE = Verdict.CERTIFIED, Verdict.DISPROVED, Verdict.INCONCLUSIVE


def assert_certified(r, h):
    """A CERTIFIED result carries a valid certificate for exactly the requested h."""
    assert r.verdict is CERTIFIED, r.reason
    assert r.disproof is None
    assert r.certificate is not None
    assert r.certificate.h == Fraction(h)
    assert r.certificate.check().valid
    assert lmicons.check(r.certificate).valid
    assert independent_check_certificate(r.certificate)


# ---------------------------------------------------------------------------- the paper
def test_paper_example_1_at_0_4056_is_certified(example):
    """Paper Example 1 at h = 0.4056 is certified; the certificate re-checks exactly and
    passes an independent Fraction-only check."""
    r = certify(example("paper-example-1"), "0.4056")
    assert_certified(r, Fraction(4056, 10000))
    assert r.h_exact == Fraction(4056, 10000)


def test_paper_example_2_at_0_01_is_certified(example):
    """Paper Example 2 (three undirected graphs) at h = 0.01 is certified, by P = I."""
    r = certify(example("paper-example-2"), "0.01")
    assert_certified(r, Fraction(1, 100))
    assert r.sdp_solves == 0


@pytest.mark.parametrize("h", [0.4056, "0.4056", Fraction(507, 1250), "507/1250",
                               Decimal("0.4056"), " 0.4056 "])
def test_h_is_read_exactly_from_float_str_fraction(example, h):
    """A float 0.4056 means 4056/10000 exactly, like the string and the Fraction."""
    r = certify(example("paper-example-1"), h)
    assert r.h_exact == Fraction(4056, 10000)
    assert r.verdict is CERTIFIED
    assert r.certificate.h == Fraction(4056, 10000)


# ---------------------------------------------------------------------------- disproofs
@pytest.mark.parametrize("h", ["0.001", "0.3", "1", "5"])
def test_two_leaders_is_disproved_at_every_h(example, h):
    """A graph without spanning tree (checked with networkx) disproves consensus at any h."""
    gs = example("two-leaders")
    assert not has_spanning_tree_oracle(gs.adjacency[1])
    r = certify(gs, h)
    assert r.verdict is DISPROVED
    assert r.certificate is None
    assert r.disproof.kind == "no-spanning-tree" and r.disproof.graph == "G2"


def test_path3_exact_boundary_two_thirds_is_disproved(example):
    """At h = 2/3, I - hL has the eigenvalue 1 - (2/3) 3 = -1 exactly (checked with
    Fractions on the eigenvector (1, -2, 1)), so consensus fails; just below it holds."""
    gs = example("path-3")
    L = laplacian_exact(gs.adjacency[0])
    v = [[Fraction(1)], [Fraction(-2)], [Fraction(1)]]
    h = Fraction(2, 3)
    A = [[(1 if i == j else 0) - h * L[i][j] for j in range(3)] for i in range(3)]
    assert mat_mul(A, v) == [[-x[0]] for x in v]
    r = certify(gs, h)
    assert r.verdict is DISPROVED
    assert r.disproof.kind == "dt-mode-not-converging"
    assert_certified(certify(gs, h - Fraction(1, 10**6)), h - Fraction(1, 10**6))


def test_directed_ring_exact_boundary_one_is_disproved(example):
    """At h = 1 the DT map of the directed 6-ring is a permutation (checked with
    Fractions): it never converges. h = 0.999 is certified."""
    gs = example("directed-ring-6")
    L = laplacian_exact(gs.adjacency[0])
    A = [[(1 if i == j else 0) - L[i][j] for j in range(6)] for i in range(6)]
    assert all(sorted(row) == [0, 0, 0, 0, 0, 1] for row in A)
    assert all(sorted(col) == [0, 0, 0, 0, 0, 1] for col in zip(*A, strict=True))
    r = certify(gs, 1)
    assert r.verdict is DISPROVED and r.disproof.mode == "DT"
    assert_certified(certify(gs, "0.999"), Fraction(999, 1000))


@pytest.mark.parametrize(("name", "h"), [
    ("star-5", "0.4"), ("star-5", "0.41"), ("leader-chain-4", "2"),
    ("paper-example-1", "0.8112"), ("paper-example-2", "0.4155"), ("path-3", "0.7"),
    ("directed-switching-pair", "0.82"), ("directed-ring-6", "1.5"), ("path-3", "100"),
])
def test_h_at_or_above_h_nec_is_disproved(example, name, h):
    """For h >= h_nec (numpy; exact boundaries for star 2/5 and the chain's 2) some DT
    mode alone does not converge: DISPROVED, never CERTIFIED."""
    gs = example(name)
    if name not in ("star-5", "leader-chain-4"):
        assert float(Fraction(h)) >= h_nec_oracle(gs.laplacians)
    r = certify(gs, h)
    assert r.verdict is DISPROVED
    assert r.certificate is None


@pytest.mark.parametrize(("name", "h"), [
    ("star-5", "0.399"), ("leader-chain-4", "1.9"), ("paper-example-1", "0.8111"),
    ("paper-example-2", "0.4154"),
])
def test_h_just_below_h_nec_is_certified_for_the_paper_theorems(example, name, h):
    """Undirected sets and single digraphs: every h < h_nec is certified (Thms 1-3)."""
    gs = example(name)
    assert float(Fraction(h)) < h_nec_oracle(gs.laplacians) or name == "leader-chain-4"
    assert_certified(certify(gs, h), Fraction(h))


# ---------------------------------------------------------------------------- rates
def test_paper_rate_formula_counterexample(example):
    """path-3 at h = 0.6: the paper's k = 0.16 is DISPROVED (the true factor is
    max((1-0.6)^2, (1-1.8)^2) = 0.64 by numpy); kappa = 0.65 is CERTIFIED."""
    gs = example("path-3")
    lam = np.linalg.eigvalsh(gs.laplacians[0])[1:]
    true_factor = float(np.max((1 - 0.6 * lam) ** 2))
    assert true_factor == pytest.approx(0.64)
    bad = certify(gs, "0.6", kappa="0.16")
    assert bad.verdict is DISPROVED
    assert bad.disproof.kind == "dt-factor-too-low"
    good = certify(gs, "0.6", kappa="0.65")
    assert_certified(good, Fraction(3, 5))
    assert good.certificate.kappa == Fraction(65, 100)


def test_kappa_exactly_at_the_true_factor_is_not_certified(example):
    """kappa = 0.64 = rho(I - hL)^2 cannot be certified by a strict LMI (any P > 0 with
    kappa P - A^T P A > 0 forces rho(A)^2 < kappa)."""
    r = certify(example("path-3"), "0.6", kappa="0.64")
    assert r.verdict is not CERTIFIED


def test_ct_rate_below_and_above_lambda_2(example):
    """path-3 has lambda_2 = 1: rho_c = 0.99 is certified, rho_c = 1.01 disproved."""
    gs = example("path-3")
    ok = certify(gs, "0.6", rho_c="0.99")
    assert_certified(ok, Fraction(3, 5))
    assert ok.certificate.rho_c == Fraction(99, 100)
    bad = certify(gs, "0.6", rho_c="1.01")
    assert bad.verdict is DISPROVED and bad.disproof.kind == "ct-rate-too-high"


def test_margins_for_p_identity_match_eigenvalues(example):
    """With P = I on path-3, the DT margin at h = 0.6, kappa = 0.65 is
    min_i (kappa - (1 - h lambda_i)^2) = 0.01 and the CT margin 2 (lambda_2 - rho_c)."""
    gs = example("path-3")
    r = certify(gs, "0.6", rho_c="0.5", kappa="0.65")
    assert r.verdict is CERTIFIED
    lam = np.linalg.eigvalsh(gs.laplacians[0])[1:]
    assert r.margins["DT P3"] == pytest.approx(float(np.min(0.65 - (1 - 0.6 * lam) ** 2)))
    assert r.margins["CT P3"] == pytest.approx(2 * (float(lam[0]) - 0.5))
    assert r.margins["P"] == pytest.approx(1.0)


# ---------------------------------------------------------------------------- SDP
def test_directed_switching_pair_needs_the_sdp(example):
    """At h = 0.7 the closed-form candidates fail (INCONCLUSIVE without SDP) and the SDP
    certificate re-checks exactly."""
    gs = example("directed-switching-pair")
    no_sdp = certify(gs, "0.7", use_sdp=False)
    assert no_sdp.verdict is INCONCLUSIVE
    assert "SDP" in no_sdp.reason
    r = certify(gs, "0.7")
    assert_certified(r, Fraction(7, 10))
    assert r.sdp_solves >= 1


def test_directed_switching_pair_beyond_the_cqlf(example):
    """At h = 0.76 < h_nec no CQLF exists (CQLF limit about 0.7507) and no switching cycle
    diverges: with a quadratic V only the answer is INCONCLUSIVE (not DISPROVED); by default
    the ladder certifies it (its first rung above the CQLF, an invariant polytope; with
    method="sos" a quartic V), and every DT switching product of up to 6 steps then has
    spectral radius < 1 (numpy brute force)."""
    gs = example("directed-switching-pair")
    assert h_nec_oracle(gs.laplacians) > 0.76
    r = certify(gs, "0.76", degree=2)
    assert r.verdict is INCONCLUSIVE
    assert r.certificate is None and r.disproof is None and r.counterexample is None
    r = certify(gs, "0.76")
    assert_certified(r, Fraction(76, 100))
    assert type(r.certificate).__name__ == "PolytopeCertificate"     # the ladder's first rung
    r = certify(gs, "0.76", method="sos")
    assert_certified(r, Fraction(76, 100))
    assert r.certificate.degree == 4
    assert switching_products_spectral_radius(gs.laplacians, 0.76, 6) < 1


def test_no_certificate_where_a_switching_cycle_diverges(example):
    """At h = 0.81 < h_nec a short DT switching cycle of the pair has spectral radius > 1
    (brute force with numpy), so no CQLF can exist: certify must not say CERTIFIED."""
    gs = example("directed-switching-pair")
    assert h_nec_oracle(gs.laplacians) > 0.81
    assert switching_products_spectral_radius(gs.laplacians, 0.81, 6) > 1.005
    assert certify(gs, "0.81").verdict is not CERTIFIED


# ---------------------------------------------------------------------------- arguments
@pytest.mark.parametrize(("kwargs", "word"), [
    ({"h": 0}, "h"), ({"h": -0.1}, "h"), ({"h": float("nan")}, "h"), ({"h": "nan"}, "h"),
    ({"h": float("inf")}, "h"), ({"h": "abc"}, "h"), ({"h": True}, "h"), ({"h": None}, "h"),
    ({"h": 0.1, "kappa": 0}, "kappa"), ({"h": 0.1, "kappa": 1.5}, "kappa"),
    ({"h": 0.1, "kappa": -0.5}, "kappa"), ({"h": 0.1, "kappa": "nan"}, "kappa"),
    ({"h": 0.1, "rho_c": -0.1}, "rho_c"), ({"h": 0.1, "rho_c": "inf"}, "rho_c"),
])
def test_bad_arguments_raise_argument_error(example, kwargs, word):
    """h <= 0, NaN or non-numbers, kappa outside (0, 1] and rho_c < 0 raise ArgumentError
    naming the argument."""
    h = kwargs.pop("h")
    with pytest.raises(ArgumentError, match=word):
        certify(example("path-3"), h, **kwargs)


@pytest.mark.parametrize("h", ["1e400", "1e-400"])
def test_extreme_h_gives_verdict_or_argument_error(example, h):
    """An h outside the float range gives a verdict (1e400 >= h_nec: DISPROVED) or a clean
    ArgumentError, never an unrelated exception."""
    try:
        r = certify(example("path-3"), h)
    except ArgumentError:
        return
    assert r.verdict in (DISPROVED, CERTIFIED, INCONCLUSIVE)


@pytest.mark.parametrize(("graphs", "h", "kappa"), [
    ("star-5", Fraction(2, 5) - Fraction(1, 10**20), Fraction(1)),
    ("complete-3", Fraction(1, 3), Fraction(1, 10**30)),   # I - L/3 = J/3: dead-beat
])
def test_p_identity_proves_claims_below_float_resolution(example, graphs, h, kappa):
    """Undirected sets: P = I proves every h < 2/lambda_n (Thm 1) and every kappa above
    max (1 - h lambda)^2 (here 0); the independent Fraction check confirms it, so certify
    must say CERTIFIED."""
    if graphs == "complete-3":
        gs = lmicons.GraphSet.from_adjacency([[[0, 1, 1], [1, 0, 1], [1, 1, 0]]])
    else:
        gs = example(graphs)
    n = gs.n
    P = [[(Fraction(1) if i == j else Fraction(0)) - Fraction(1, n) for j in range(n - 1)]
         for i in range(n - 1)]
    assert independent_check(gs.adjacency, h, 0, kappa, P)
    assert certify(gs, h, kappa=kappa).verdict is CERTIFIED


# ---------------------------------------------------------------------------- results
def test_result_serializes_and_prints(example):
    """to_dict is JSON with the verdict and exact h; str starts with the verdict."""
    r = certify(example("paper-example-1"), "0.4056")
    d = json.loads(json.dumps(r.to_dict()))
    assert d["verdict"] == "CERTIFIED"
    assert d["h"] == "507/1250"
    assert d["certificate"]["h"] == "507/1250"
    assert str(r).startswith("CERTIFIED")
    dis = certify(example("two-leaders"), "0.1")
    d = json.loads(json.dumps(dis.to_dict()))
    assert d["verdict"] == "DISPROVED" and d["certificate"] is None
    assert d["disproof"]["kind"] == "no-spanning-tree"


# ---------------------------------------------------------------------------- switching cycles
def test_certify_disproves_by_a_switching_cycle():
    """switching-chains-3: each DT mode converges for h < 1, switching fails from h = 1/2.
    At 0.6 certify() is DISPROVED by the 2-step cycle (rho = 1.27498, numpy oracle), at 0.45
    CERTIFIED, and with falsify=False only INCONCLUSIVE."""
    import numpy as np

    gs = lmicons.GraphSet.example("switching-chains-3")
    r = lmicons.certify(gs, "0.6")
    assert r.verdict is lmicons.Verdict.DISPROVED and r.disproof is None
    assert r.counterexample.check().valid
    assert {s[1] for s in r.counterexample.cycle} == {"G1", "G2"}
    A1, A2 = (np.eye(3) - 0.6 * L for L in gs.laplacians)
    Q = np.linalg.svd(np.ones((1, 3)))[2][1:]
    assert max(abs(np.linalg.eigvals(Q @ A2 @ A1 @ Q.T))) > 1.27
    assert lmicons.certify(gs, "0.6", falsify=False).verdict is lmicons.Verdict.INCONCLUSIVE
    assert lmicons.certify(gs, "0.45").verdict is lmicons.Verdict.CERTIFIED
    assert "counterexample" in r.to_dict() and r.to_dict()["counterexample"]["h"] == "3/5"
