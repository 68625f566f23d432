"""The large-n path: the first-order CQLF solver, its dual search and their exact proofs."""

from __future__ import annotations

import time
from fractions import Fraction

import numpy as np
import pytest

import lmicons
from lmicons.counterexamples.falsify import smallest_falsified_h
from lmicons.model.subspace import orthonormal_reduced
from lmicons.proofs.exact import round_up
from lmicons.proofs.verify import verify_no_cqlf
from lmicons.search.maxh import own_h, prove_no_cqlf
from lmicons.solvers.firstorder import FirstOrderCQLF, default_budget, make_cqlf_problem
from lmicons.solvers.lmi import CQLFProblem


def ring_with_chords(n: int, chords, copies: int = 3, seed: int = 0) -> lmicons.GraphSet:
    """A directed ring plus chords (v listens to u for each (u, v)) and relabelled copies."""
    rng = np.random.default_rng(seed)
    A = np.zeros((n, n))
    for i in range(n):
        A[i, (i - 1) % n] = 1.0
    for u, v in chords:
        A[v, u] = 1.0
    mats = [A]
    for _ in range(copies - 1):
        p = rng.permutation(n)
        mats.append(A[np.ix_(p, p)])
    return lmicons.GraphSet.from_adjacency(mats, name=f"ring-{n}-chords")


@pytest.fixture(scope="module")
def chords8():
    return ring_with_chords(8, [(0, 3), (5, 1)], seed=2)


@pytest.fixture(scope="module")
def brackets(chords8):
    """The same set bracketed by both paths (rtol 1e-2 first order, 1e-6 Clarabel)."""
    fo = lmicons.max_certified_h(chords8, rtol=1e-2, falsify=False, solver="first-order",
                                 degree=2)
    ip = lmicons.max_certified_h(chords8, rtol=1e-6, falsify=False, solver="clarabel", degree=2)
    return fo, ip


def test_make_cqlf_problem_switches_at_the_crossover():
    lb = orthonormal_reduced(lmicons.GraphSet.example("path-3"))
    assert isinstance(make_cqlf_problem(lb, ct=False, dt=True), CQLFProblem)
    big = [np.eye(40) * 2.0]
    assert isinstance(make_cqlf_problem(big, ct=False, dt=True), FirstOrderCQLF)
    assert isinstance(make_cqlf_problem(big, ct=False, dt=True, solver="clarabel"),
                      CQLFProblem)
    with pytest.raises(ValueError, match="solver"):
        make_cqlf_problem(lb, ct=False, dt=True, solver="scs")
    with pytest.raises(lmicons.ArgumentError, match="solver"):
        lmicons.max_certified_h(lmicons.GraphSet.example("path-3"), solver="mosek")
    assert default_budget(30) > default_budget(100) > default_budget(300) >= 1000


def test_first_order_margin_agrees_with_clarabel(chords8):
    """Plain margin at one h: the first-order P is a real candidate (its own level is above
    the h it was solved at when the margin is positive), Clarabel's optimum bounds it."""
    lb = list(orthonormal_reduced(chords8))
    fo = FirstOrderCQLF(lb, ct=False, dt=True)
    ip = CQLFProblem(lb, ct=False, dt=True)
    h = 0.5 * lmicons.analytic_bounds(chords8).h_nec
    a, b = fo.solve(h=h), ip.solve(h=h)
    assert a.status == "optimal" and b.accurate
    assert b.margin > 0
    assert 0 < a.margin <= b.margin * (1 + 1e-6)     # Clarabel's t is the optimum
    assert own_h(a.P, lb) > h


def test_first_order_bracket_matches_clarabel(brackets):
    """Both brackets are proved and consistent: each lower end lies below the other's proved
    upper end, and the first-order ends are within a few rtol of Clarabel's."""
    fo, ip = brackets
    assert fo.verdict.name == ip.verdict.name == "CERTIFIED"
    assert fo.certificate.check().valid and ip.certificate.check().valid
    assert "first-order" in fo.certificate.method
    assert fo.h_lo <= ip.h_hi_proved and ip.h_lo <= fo.h_hi_proved
    assert fo.h_lo >= ip.h_lo * (1 - 3e-2)
    assert fo.h_hi_proved <= ip.h_hi_proved * (1 + 0.25)
    if fo.h_hi_proved_basis == "no-cqlf":
        assert fo.no_cqlf_check is not None and fo.no_cqlf_check.valid
        assert any(s.kind == "dual" for s in fo.trace)


def test_dual_search_certificate_is_exact_and_tamper_evident(chords8, brackets):
    """A first-order dual certificate above the limit is proved exactly; moved below the
    certified h_lo, applied to another graph set, or with a graph's weights dropped, the
    same exact check fails."""
    fo_res, ip = brackets
    lb = list(orthonormal_reduced(chords8))
    prob = FirstOrderCQLF(lb, ct=False, dt=True)
    target = ip.h_hi_proved * 1.05
    prob.solve(h=target)
    d = prob.dual_search(target, start=prob.last_duals)
    assert d.h_bound is not None and ip.h_lo < d.h_bound <= target * (1 + 1e-9)
    H, res = prove_no_cqlf(chords8, d.h_bound, d.duals, 1e-3)
    assert H is not None and res.valid
    assert float(H) >= ip.h_lo            # never below a certified CQLF
    # the factors that were proved, rebuilt the same way
    from lmicons.model.subspace import helmert_basis
    Minv = np.linalg.inv(helmert_basis(chords8.n)[:, :chords8.n - 1])
    factors = []
    for Z in d.duals:
        Zr = Minv @ Z @ Minv.T
        w, U = np.linalg.eigh(0.5 * (Zr + Zr.T))
        V = U[:, w > 1e-12 * w.max()] * np.sqrt(w[w > 1e-12 * w.max()])
        factors.append([[Fraction(float(v)) for v in row] for row in V])
    Hq = round_up(d.h_bound * (1 + 1e-3))
    assert verify_no_cqlf(chords8, Hq, factors).valid
    assert not verify_no_cqlf(chords8, Fraction(ip.certificate.h), factors).valid
    other = ring_with_chords(8, [(0, 4)], seed=5)
    assert not verify_no_cqlf(other, Hq, factors).valid
    zeroed = [factors[0], [[Fraction(0)] * len(factors[1][0]) for _ in factors[1]],
              [[Fraction(0)] * len(factors[2][0]) for _ in factors[2]]]
    assert not verify_no_cqlf(chords8, Hq, zeroed).valid


def test_first_order_is_warm_started_and_budgeted(chords8):
    """A second solve starts from the last P; a spent budget answers 'no information'."""
    lb = list(orthonormal_reduced(chords8))
    prob = FirstOrderCQLF(lb, ct=False, dt=True, budget_iters=150, max_iters=100)
    h = 0.6 * lmicons.analytic_bounds(chords8).h_nec
    a = prob.solve(h=h)
    assert prob.last.iterations <= 100
    b = prob.solve(h=h)
    assert b.margin >= a.margin - 1e-12          # warm start: never worse than the last P
    assert prob.iterations <= 150
    c = prob.solve(h=h)
    assert c.status == "solver_error" and c.P is None
    assert "iterations" in prob.describe_last()


def test_h_fals_budget_is_anytime():
    """With a tiny time limit the h_fals search stops early but what it returns is checked;
    without one it never does worse; the cut is in the result and the reason. ``budget``
    (seconds) is a deprecated alias of ``time_limit``."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    b = lmicons.analytic_bounds(gs)
    t0 = time.perf_counter()
    with pytest.warns(DeprecationWarning, match="time_limit"):
        cex0, runs0 = smallest_falsified_h(gs, "0.75", round_up(b.h_nec * (1 + 1e-9)),
                                           budget=1e-6, max_length=16)
    assert time.perf_counter() - t0 < 5.0
    cex1, runs1 = smallest_falsified_h(gs, "0.75", round_up(b.h_nec * (1 + 1e-9)),
                                       max_length=16)
    assert len(runs0) <= 1 < len(runs1)
    assert cex1 is not None and cex1.check().valid
    if cex0 is not None:
        assert cex0.check().valid and cex1.h <= cex0.h
    seen = []
    r = lmicons.max_certified_h(gs, falsify_options={"time_limit": 1e-6}, progress=seen.append,
                                degree=2)
    assert "time limit" in r.reason
    assert r.h_fals is None or r.h_fals >= r.h_lo
    assert [s.index for s in seen] == [s.index for s in r.trace]
    full = lmicons.max_certified_h(gs, degree=2)
    # the 16-step cycle G1^8 G2^2 G1 G2^5 crosses 1 at 0.8058592, and an invariant polytope
    # shows the limit is above 0.8057787 (issue 16, brute force and a float polytope)
    assert full.h_fals is not None and 0.80577 <= full.h_fals <= 0.80586
    assert "time limit" not in full.reason
    assert any(s.kind == "falsify" for s in full.trace)
    with pytest.raises(lmicons.ArgumentError, match="budget"):
        lmicons.max_certified_h(gs, falsify_options={"budget": -1})
