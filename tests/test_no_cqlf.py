"""The proved upper end of the bracket: exact dual (infeasibility) certificates.

A valid `verify_no_cqlf(gs, H, V)` says no P > 0 satisfies every DT LMI at any h >= H. The
tests compare it with independent facts: the same matrix checked with Fraction-only leading
minors, primal certificates (a CQLF below H must not contradict it), and the search results.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from conftest import is_pd_sylvester, lrat_exact, mat_mul, transpose

import lmicons
from lmicons import Verdict
from lmicons.model.subspace import orthonormal_reduced
from lmicons.proofs.verify import verify_lmis, verify_no_cqlf
from lmicons.search.maxh import dual_h_bound, prove_no_cqlf

RTOL = 1e-6


def minus_c_oracle(gs, h, factors):
    """-C(h) from Fractions only, with Z_s = V_s V_s^T and Lrat_s from the exact weights."""
    k = gs.n - 1
    C = [[Fraction(0)] * k for _ in range(k)]
    for A, V in zip(gs.adjacency, factors, strict=True):
        n = gs.n
        L = [[(sum(A[i], Fraction(0)) if i == j else 0) - A[i][j] for j in range(n)]
             for i in range(n)]
        Lr = lrat_exact(L)
        Z = mat_mul(V, transpose(V))
        LZ = mat_mul(Lr, Z)
        LZLt = mat_mul(LZ, transpose(Lr))
        for i in range(k):
            for j in range(k):
                C[i][j] += LZ[i][j] + LZ[j][i] - h * LZLt[i][j]
    return [[-x for x in row] for row in C]


def test_identity_dual_on_path3_matches_the_oracle():
    """Z = I on path-3: -C(h) is positive definite exactly when the Fraction oracle says so,
    on both sides of the threshold lambda_max(A, B) = 2.0787 (rational basis)."""
    gs = lmicons.GraphSet.example("path-3")
    V = [[[Fraction(1), Fraction(0)], [Fraction(0), Fraction(1)]]]
    for h in (Fraction(1), Fraction(2), Fraction(207, 100), Fraction(209, 100), Fraction(3)):
        assert verify_no_cqlf(gs, h, V).valid == is_pd_sylvester(minus_c_oracle(gs, h, V))
    assert not verify_no_cqlf(gs, Fraction(207, 100), V).valid
    assert verify_no_cqlf(gs, Fraction(209, 100), V).valid


def test_bad_dual_inputs_are_invalid():
    """Wrong number of factors, wrong sizes and h <= 0 give an invalid result, not a crash."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    V = [[[Fraction(1)]] * 4]
    assert not verify_no_cqlf(gs, Fraction(1), V).valid                 # one factor, two graphs
    assert not verify_no_cqlf(gs, Fraction(1), [[[Fraction(1)]]] * 2).valid   # 1 x 1, need 4 x r
    assert not verify_no_cqlf(gs, Fraction(0), [V[0], V[0]]).valid


@pytest.fixture(scope="module")
def pair_result():
    return lmicons.max_certified_h(lmicons.GraphSet.example("directed-switching-pair"),
                                   degree=2)


def test_bracket_has_a_proved_upper_end(pair_result):
    """directed-switching-pair: h_lo (certified) < h_hi_proved (no CQLF, proved) < h_nec, and
    the proved end is within 1e-3 of h_lo (a tight proof, not just h_nec)."""
    r = pair_result
    assert r.verdict is Verdict.CERTIFIED
    assert r.h_hi_proved_basis == "no-cqlf"
    assert r.no_cqlf_check is not None and r.no_cqlf_check.valid
    assert r.h_lo < r.h_hi_proved < r.h_nec
    assert r.h_hi_proved < r.h_lo * (1 + 1e-3)
    assert r.h_lo <= r.h_hi <= r.h_hi_proved
    d = r.to_dict()
    assert d["h_hi_proved_basis"] == "no-cqlf" and d["no_cqlf_check"]["valid"] is True


def test_no_primal_certificate_above_the_proved_end(pair_result):
    """The certificate's own P (any P, in fact) fails the exact LMI check at the proved end,
    and certify() with a quadratic V there is never CERTIFIED (a polynomial V may be: the
    dual proof is about the CQLF method only)."""
    r = pair_result
    cert = r.certificate
    H = Fraction(r.h_hi_proved)
    assert not verify_lmis(cert.graph_set, H, Fraction(0), Fraction(1), cert.P).valid
    assert lmicons.certify(cert.graph_set, H, degree=2).verdict is not Verdict.CERTIFIED
    poly = lmicons.certify(cert.graph_set, H, degree=4)
    assert poly.verdict is Verdict.CERTIFIED and poly.certificate.degree == 4


def test_prove_no_cqlf_from_solver_duals_bounds_certify():
    """Duals from a solve just above the CQLF limit prove a bound H; certify() at H fails and
    certify() a little below the certified h_lo succeeds: the two proofs are consistent."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    r = lmicons.max_certified_h(gs, degree=2)
    prob = lmicons.solvers.lmi.CQLFProblem(list(orthonormal_reduced(gs)), ct=False, dt=True)
    out = prob.solve(h=r.h_lo * 1.001, p_margin=False)
    assert out.accurate and out.margin < 0
    bound = dual_h_bound(out.dt_duals, list(orthonormal_reduced(gs)))
    assert bound is not None and r.h_lo < bound < r.h_lo * 1.001 * (1 + 1e-6)
    H, res = prove_no_cqlf(gs, bound, out.dt_duals, RTOL)
    assert H is not None and res.valid
    assert lmicons.certify(gs, H, degree=2).verdict is not Verdict.CERTIFIED
    assert lmicons.certify(gs, Fraction(r.h_lo) * Fraction(999, 1000), degree=2).verdict is \
        Verdict.CERTIFIED


def test_undirected_sets_use_h_nec_as_the_proved_end():
    """Where h* = h_nec no dual certificate is needed: the proved end is h_nec itself."""
    r = lmicons.max_certified_h(lmicons.GraphSet.example("paper-example-2"))
    assert r.h_hi_proved_basis == "h_nec" and r.h_hi_basis == "h_nec"
    assert r.h_hi_proved == pytest.approx(r.h_nec, rel=1e-12)
    assert r.no_cqlf_check is None


def test_dual_bound_is_valid_for_any_psd_multiplier():
    """dual_h_bound of random PSD Z is an upper bound of the largest CQLF h (never below the
    certified h_lo), for a set where the CQLF limit is interior."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    lbars = list(orthonormal_reduced(gs))
    h_lo = lmicons.max_certified_h(gs, degree=2).h_lo
    rng = np.random.default_rng(7)
    for _ in range(20):
        Zs = []
        for _ in lbars:
            B = rng.standard_normal((4, 4))
            Zs.append(B @ B.T)
        bound = dual_h_bound(Zs, lbars)
        assert bound is None or bound >= h_lo * (1 - 1e-9)
