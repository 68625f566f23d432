"""Property tests on random small graph sets (hypothesis): soundness of every verdict,
checked against independent oracles and against simulation of the switched system."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg as sla
from conftest import (
    SDP_EXAMPLES,
    float_matrix,
    graph_set_specs,
    h_nec_oracle,
    independent_check,
    independent_check_certificate,
    laplacian_exact,
    lrat_exact,
    polytope_norm_squared_oracle,
    rational_fraction_of,
    simulate_switched,
    switching_products_spectral_radius,
    undirected_h_star,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons import Verdict

TOL = math.log1p(1e-9)

# fractions of h_nec at which claims are tested: inside, at, and beyond the limit
H_FRACTIONS = [Fraction(1, 10), Fraction(1, 2), Fraction(9, 10), Fraction(99, 100),
               Fraction(1), Fraction(1001, 1000), Fraction(11, 10), Fraction(3)]
H_ABSOLUTE = [Fraction(1, 100), Fraction(1, 5), Fraction(1), Fraction(3)]


def assert_sound_certificate(cert, spec, h=None):
    """A certificate proves its claim: lmicons.check, an independent Fraction-only check,
    the requested h, and (as a CQLF must) stable DT switching products of length <= 3."""
    assert cert is not None
    assert lmicons.check(cert).valid
    assert independent_check_certificate(cert)
    assert [list(map(list, A)) for A in cert.graph_set.adjacency] == \
        [list(map(list, A)) for A in spec.mats]
    if h is not None:
        assert cert.h == h
    if cert.rho_c == 0 and cert.kappa == 1:
        assert switching_products_spectral_radius(spec.laplacians(), float(cert.h), 3) < 1


# ---------------------------------------------------------------------------- (a), (b)
@given(graph_set_specs(trees=None), st.sampled_from(H_FRACTIONS), st.sampled_from(H_ABSOLUTE))
def test_certify_verdicts_are_sound(spec, t, h_abs):
    """certify(): CERTIFIED only with a valid certificate for exactly the requested h;
    never CERTIFIED (always DISPROVED) when a graph lacks a spanning tree (networkx) or
    h >= h_nec (numpy, with a margin for defective spectra)."""
    gs = spec.graph_set()
    if spec.all_spanning_trees():
        h_nec = h_nec_oracle(spec.laplacians())
        h = rational_fraction_of(h_nec, t)
    else:
        h_nec, h = 0.0, h_abs
    r = lmicons.certify(gs, h)
    if r.verdict is Verdict.CERTIFIED:
        assert_sound_certificate(r.certificate, spec, h)
        assert spec.all_spanning_trees()
        assert float(h) < h_nec * (1 + 1e-4)
    if not spec.all_spanning_trees():
        assert r.verdict is Verdict.DISPROVED
        assert r.disproof.kind == "no-spanning-tree"
    elif float(h) >= h_nec * (1 + 1e-4):
        assert r.verdict is Verdict.DISPROVED
        assert r.disproof.kind == "dt-mode-not-converging"
    if spec.all_spanning_trees() and (spec.undirected or gs.m == 1) and t <= Fraction(9, 10):
        # the paper's Theorems 1-3: every h < h_nec works, and lmicons finds it
        assert r.verdict is Verdict.CERTIFIED
    if r.counterexample is not None:
        # a switching-cycle disproof: re-proved, and numpy (full n x n maps, the consensus
        # eigenvalue 1 projected out) sees the cycle's spectral radius >= 1
        assert r.verdict is Verdict.DISPROVED and r.counterexample.check().valid
        n = gs.n
        maps = dict(zip(gs.graph_names, spec.laplacians(), strict=True))
        T = np.eye(n)
        for step in r.counterexample.cycle:
            L = maps[step[1]]
            T = (np.eye(n) - float(h) * L if step[0] == "DT"
                 else sla.expm(-float(step[2]) * L)) @ T
        Q = np.linalg.svd(np.ones((1, n)))[2][1:]
        assert max(abs(np.linalg.eigvals(Q @ T @ Q.T))) >= 1 - 1e-9


@given(graph_set_specs(trees=None))
def test_max_certified_h_is_sound(spec):
    """max_certified_h(): a CERTIFIED h_lo carries a valid certificate at exactly that h
    (as a float rounded down), h_lo <= h_hi and h_lo < h_nec (numpy); undirected sets
    reach 2/lambda_n within rtol; no spanning tree means DISPROVED."""
    gs = spec.graph_set()
    r = lmicons.max_certified_h(gs, degree=2)
    if not spec.all_spanning_trees():
        assert r.verdict is Verdict.DISPROVED and r.certificate is None
        return
    h_nec = h_nec_oracle(spec.laplacians())
    if r.verdict is Verdict.INCONCLUSIVE:
        # allowed only beyond the paper's theorems (a directed switching set may have no
        # CQLF at all), and then certify() must not find one at a tiny h either
        assert not gs.undirected and gs.m > 1
        tiny = rational_fraction_of(h_nec, Fraction(1, 1000))
        assert lmicons.certify(gs, tiny).verdict is not Verdict.CERTIFIED
        return
    assert r.verdict is Verdict.CERTIFIED
    cert = r.certificate
    assert_sound_certificate(cert, spec)
    assert Fraction(r.h_lo) <= cert.h and float(cert.h) == pytest.approx(r.h_lo, rel=1e-15)
    assert r.h_lo <= r.h_hi
    assert r.h_lo < h_nec * (1 + 1e-4)
    if gs.undirected:
        oracle = undirected_h_star(spec.laplacians())
        assert r.h_lo == pytest.approx(oracle, rel=1e-6)
        assert r.sdp_solves == 0
    # the same P certifies every smaller h (P - A^T P A = h (F - h G), G >= 0)
    assert independent_check(cert.graph_set.adjacency, cert.h / 3, 0, 1, cert.P)


@given(graph_set_specs(trees=True, undirected=False), st.sampled_from([Fraction(1, 2),
                                                                        Fraction(9, 10)]))
@settings(max_examples=SDP_EXAMPLES)
def test_max_certified_h_agrees_with_certify_below_it(spec, t):
    """Below the certified h_lo a CQLF exists, so certify() at t * h_lo must not be
    DISPROVED, and is CERTIFIED."""
    gs = spec.graph_set()
    r = lmicons.max_certified_h(gs, degree=2)
    assert r.verdict is Verdict.CERTIFIED
    h = rational_fraction_of(r.h_lo, t)
    c = lmicons.certify(gs, h)
    assert c.verdict is Verdict.CERTIFIED, c.reason
    assert_sound_certificate(c.certificate, spec, h)


# ---------------------------------------------------------------------------- (c)
def spread_bound_log(sim, P, n):
    """ln of the guaranteed spread ratio 2 sqrt((n-1) cond(P) G) with G = exp(log_bound)."""
    ev = np.linalg.eigvalsh(float_matrix(P))
    return math.log(2) + 0.5 * (math.log(n - 1) + math.log(ev[-1] / ev[0]) + sim.log_bound)


@given(graph_set_specs(trees=True), st.sampled_from([Fraction(1, 5), Fraction(1, 2),
                                                     Fraction(4, 5)]),
       st.integers(0, 2**31 - 1))
@settings(max_examples=SDP_EXAMPLES)
def test_certified_rates_hold_along_simulated_trajectories(spec, t, seed):
    """For each certificate of max_decay_rate, random switching (random CT durations via
    expm, random DT steps I - hL, random graphs) from a random x0 satisfies
    V(y(t)) <= exp(-2 rho_c t_c) kappa^t_d V(y(0)) (1 + 1e-9) at every step, and the
    disagreement max(x) - min(x) shrinks as the combined-rate certificate guarantees."""
    gs = spec.graph_set()
    # below the CQLF limit (for directed switching sets it may be far below h_nec)
    h = rational_fraction_of(lmicons.max_certified_h(gs, degree=2).h_lo, t)
    r = lmicons.max_decay_rate(gs, h)
    assert r.verdict is Verdict.CERTIFIED, r.reason
    rng = np.random.default_rng(seed)
    def v_of(cert):
        """V: y^T P y, or the square of the polytope norm (an independent LP/SOCP oracle;
        the solvers' tolerance allows 1e-7 of V in place of rounding's 1e-9)."""
        if hasattr(cert, "vertices"):
            return polytope_norm_squared_oracle(cert), math.log1p(1e-7)
        return cert.P, TOL

    for cert in (r.certificate, r.rho_c_certificate, r.kappa_certificate):
        assert_sound_certificate(cert, spec, h)
        V, tol = v_of(cert)
        sim = simulate_switched(spec.mats, h, V, cert.rho_c, cert.kappa, rng,
                                segments=40, dt_block=3)
        assert sim.worst_excess <= tol
    # long run with the combined-rate certificate: the disagreement must shrink
    cert = r.certificate
    rho, kap = float(cert.rho_c), float(cert.kappa)
    assert rho > 0 and kap < 1
    dt_block = min(200, max(1, math.ceil(2 / -math.log(kap))))
    V, tol = v_of(cert)
    sim = simulate_switched(spec.mats, h, V, cert.rho_c, cert.kappa, rng, segments=80,
                            ct_scale=1 / rho, dt_block=dt_block)
    assert sim.worst_excess <= tol
    if not callable(V):     # the spread bound from cond(P): quadratic certificates
        assert sim.log_spread_ratio <= spread_bound_log(sim, cert.P, spec.n) + 1e-6
    assert sim.log_spread_ratio < math.log(1e-3)


@given(st.integers(0, 2**31 - 1))
@settings(max_examples=5)
def test_switching_pair_certificate_along_simulated_trajectories(switching_pair_max_h, seed):
    """The SDP certificate of the directed switching pair at h_lo: V never increases along
    random switching (DT steps at h_lo included), and, with a CT rate of the same P proved
    by the independent Fraction check, the disagreement shrinks by a factor 1e3."""
    cert = switching_pair_max_h.certificate
    mats = cert.graph_set.adjacency
    rng = np.random.default_rng(seed)
    sim = simulate_switched(mats, cert.h, cert.P, 0, 1, rng, segments=60, dt_block=5)
    assert sim.worst_excess <= TOL
    # CT rate of this P (generalized eigenvalues, scipy), then proved exactly
    Pf = float_matrix(cert.P)
    rho = min(float(sla.eigh(Lr.T @ Pf + Pf @ Lr, 2 * Pf, eigvals_only=True)[0])
              for Lr in (float_matrix(lrat_exact(laplacian_exact(A))) for A in mats))
    rho_q = Fraction(rho * 0.99).limit_denominator(10**6)
    assert rho_q > 0
    assert independent_check(mats, cert.h, rho_q, 1, cert.P)
    sim = simulate_switched(mats, cert.h, cert.P, rho_q, 1, rng, segments=120,
                            ct_scale=1 / float(rho_q), dt_block=5)
    assert sim.worst_excess <= TOL
    assert sim.log_spread_ratio <= spread_bound_log(sim, cert.P, 5) + 1e-6
    assert sim.log_spread_ratio < math.log(1e-3)


@given(graph_set_specs(min_n=3, max_n=5, trees=True, undirected=True),
       st.integers(0, 2**31 - 1))
@settings(max_examples=SDP_EXAMPLES)
def test_undirected_disagreement_norm_never_increases(spec, seed):
    """Undirected sets at h = 0.99 h* (h* = min 2/lambda_n, numpy): the centred norm
    ||x - mean(x)||^2, i.e. P = I - J/n in the y coordinates, is an exact certificate
    (independent Fraction check), never increases along simulated random switching, and
    certify() finds a certificate too (paper Theorems 1 and 3)."""
    h = rational_fraction_of(undirected_h_star(spec.laplacians()), Fraction(99, 100))
    n = spec.n
    P = [[(Fraction(1) if i == j else Fraction(0)) - Fraction(1, n) for j in range(n - 1)]
         for i in range(n - 1)]
    assert independent_check(spec.mats, h, 0, 1, P)
    sim = simulate_switched(spec.mats, h, P, 0, 1, np.random.default_rng(seed), segments=60,
                            dt_block=4)
    assert sim.worst_excess <= TOL
    r = lmicons.certify(spec.graph_set(), h)
    assert r.verdict is Verdict.CERTIFIED
