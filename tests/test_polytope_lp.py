"""The polytope-norm LP engine (lmicons.solvers.polytope_lp) against SciPy's HiGHS from scratch.

The oracle is ``scipy.optimize.linprog`` on ``min sum (c+ + c-) : V (c+ - c-) = w``, written
here (not lmicons' own wrapper). Every answer of :class:`AbscoNorm` must agree with it on the
membership decision and on the value, and every representation it returns must reproduce
``w``, on random growing vertex sets with the degeneracies the invariant-polytope growth
meets: repeated and opposite vertices, points on faces and on vertex rays, tiny vertices, and
vertex sets that do not span yet.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.optimize
from hypothesis import given
from hypothesis import strategies as st

from lmicons.solvers.polytope_lp import AbscoNorm


def _oracle(V: np.ndarray, w: np.ndarray) -> float:
    M = V.shape[1]
    if M == 0:
        return 0.0 if not np.any(w) else math.inf
    r = scipy.optimize.linprog(np.ones(2 * M), A_eq=np.hstack([V, -V]), b_eq=w,
                               bounds=(0, None), method="highs")
    return float(r.fun) if r.status == 0 else math.inf


def _queries(rng: np.random.Generator, V: np.ndarray, k: int) -> list[np.ndarray]:
    """Random points, vertex multiples, points on faces (convex combinations of a few signed
    vertices, scaled), and sums of vertices."""
    N, M = V.shape
    out = []
    for i in range(k):
        kind = i % 4
        if kind == 0 or M == 0:
            out.append(rng.standard_normal(N) * rng.uniform(0.1, 3))
        elif kind == 1:
            out.append(V[:, rng.integers(M)] * rng.choice([-1.5, -1.0, 0.5, 1.0, 1.0 + 1e-9]))
        elif kind == 2:
            cols = rng.choice(M, size=min(M, int(rng.integers(1, N + 1))), replace=False)
            lam = rng.dirichlet(np.ones(cols.size)) * rng.choice([0.7, 1.0, 1.3])
            out.append(V[:, cols] @ (lam * rng.choice([-1.0, 1.0], size=cols.size)))
        else:
            out.append(V[:, rng.integers(M)] + V[:, rng.integers(M)])
    return out


@given(N=st.integers(1, 7), M0=st.integers(0, 14), seed=st.integers(0, 2**32 - 1),
       special=st.sampled_from(["generic", "repeated", "lines", "tiny", "integer"]))
def test_same_answers_as_linprog(N, M0, seed, special):
    """Every membership (norm value and the decision at 1) agrees with the oracle LP, and
    every representation reproduces w with sum |c| = the value; vertices are added between
    queries (as the growth does), so warm starts from stale facets are exercised."""
    rng = np.random.default_rng(seed)
    P = AbscoNorm(N)

    def vertex() -> np.ndarray:
        if special == "integer":
            return rng.integers(-2, 3, size=N).astype(float)
        v = rng.standard_normal(N)
        if special == "lines" and N > 1:
            v[N // 2:] = 0.0                     # a common invariant subspace until later
        if special == "tiny":
            v *= 10.0 ** rng.integers(-3, 1)
        return v

    for _ in range(M0):
        P.add(vertex())
    if special == "repeated" and P.M:
        P.add(P.V[:, 0].copy())
        P.add(-P.V[:, 0])
    for step in range(4):
        V = P.V.copy()
        for w in _queries(rng, V, 12):
            # steps 0, 2: the norm itself; 1: stop at a lower bound; 3: at either bound
            thr = 1 + 1e-10
            m = P.norm(w, outside_above=thr if step % 2 else None,
                       inside_below=thr if step == 3 else None)
            ref = _oracle(V, w)
            if m.how == "bound":                       # a lower bound above the threshold
                assert not m.exact and m.cols.size == 0
                assert m.value > thr and m.value <= ref * (1 + 1e-9)
                continue
            if math.isinf(ref):
                assert math.isinf(m.value)
                continue
            if m.how == "inside":                      # a representation below it
                assert not m.exact and m.value <= thr and ref <= m.value * (1 + 1e-9)
            else:
                assert m.exact and abs(m.value - ref) <= 1e-8 * max(1.0, ref), (m.how,)
                assert (m.value <= thr) == (ref <= thr) or abs(ref - 1) < 1e-8
            assert m.cols.size <= N
            assert np.allclose(V[:, m.cols] @ m.coef, w, rtol=0,
                               atol=1e-9 * max(1.0, float(np.max(np.abs(w)))))
            assert abs(np.abs(m.coef).sum() - m.value) <= 1e-9 * max(1.0, m.value)
        for _ in range(int(rng.integers(1, 4))):
            late = special == "lines" and step >= 2          # the span grows to R^N
            P.add(vertex() + (rng.standard_normal(N) if late else 0.0))


def test_lower_bounds_are_bounds():
    """``lower`` never exceeds the oracle's norm, also after vertices were added (the facet
    scales follow the new vertices)."""
    rng = np.random.default_rng(7)
    P = AbscoNorm(5)
    for _ in range(12):
        P.add(rng.standard_normal(5))
    for _ in range(40):
        P.norm(rng.standard_normal(5))
    for _ in range(6):
        P.add(2 * rng.standard_normal(5))
    W = rng.standard_normal((5, 60))
    lb = P.lower(W)
    ref = np.array([_oracle(P.V, W[:, i]) for i in range(60)])
    assert np.all(lb <= ref * (1 + 1e-12)) and np.any(lb > 0)
    assert P.K > 0 and sum(P.counts.values()) > 0


def test_warm_simplex_does_the_work():
    """On a growing set of a few hundred vertices, most answers come from the stored facets
    and the warm simplex, not from HiGHS from scratch (and they agree with it)."""
    rng = np.random.default_rng(3)
    N = 6
    P = AbscoNorm(N)
    for _ in range(N):
        P.add(rng.standard_normal(N))
    for _ in range(300):
        w = rng.standard_normal(N)
        m = P.norm(w, outside_above=1.0)
        if m.value > 1.0:
            P.add(w)
    c = P.counts
    assert c["highs"] <= 0.05 * sum(c[k] for k in ("bound", "inside", "facet", "dual",
                                                   "primal"))
    assert c["bound"] > 0 and c["dual"] + c["primal"] > 0
    for _ in range(20):
        w = rng.standard_normal(N)
        assert abs(P.norm(w).value - _oracle(P.V, w)) <= 1e-8 * max(1, _oracle(P.V, w))


@given(N=st.integers(1, 6), M=st.integers(1, 16), seed=st.integers(0, 2**32 - 1))
def test_excluded_vertices_and_subsets(N, M, seed):
    """``exclude=`` answers for the polytope of the other vertices, and ``subset`` keeps the
    norm of the vertices kept (with the facets whose bases it keeps): both against the
    oracle on those columns only."""
    rng = np.random.default_rng(seed)
    P = AbscoNorm(N)
    for _ in range(M):
        P.add(rng.standard_normal(N))
    for w in _queries(rng, P.V.copy(), 8):
        P.norm(w)                                   # learn some facets
    gone = rng.random(M) < 0.4
    Q, remap = P.subset(~gone)
    kept = int((~gone).sum())
    assert kept == Q.M and np.all(remap[~gone] == np.arange(kept))
    assert np.all(remap[gone] == -1)
    for w in _queries(rng, P.V[:, ~gone].copy(), 8):
        ref = _oracle(P.V[:, ~gone], w)
        for m in (P.norm(w, exclude=gone), Q.norm(w)):
            if math.isinf(ref):
                assert math.isinf(m.value)
                continue
            assert abs(m.value - ref) <= 1e-8 * max(1.0, ref) and m.cols.size <= N
        e = P.norm(w, exclude=gone)
        assert not gone[e.cols].any()                # the representation avoids them
