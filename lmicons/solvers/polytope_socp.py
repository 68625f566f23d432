"""Memberships in a growing balanced *complex* polytope: ``min sum |c_k| : V c = w`` over C.

The complex invariant-polytope algorithm (:mod:`lmicons.search.polytope_growth`, Guglielmi,
Wirth and Zennaro, "Complex polytope extremality results for families of matrices", SIAM J.
Matrix Anal. Appl. 27(3), 721-743, 2005) asks, for many points ``w`` of ``C^N``, whether ``w``
lies in ``absco(V) = {V c : c in C^M, sum |c_k| <= 1}`` while the vertex set ``V`` grows.
Its gauge is a second-order cone program (SOCP): with ``c_k = a_k + i b_k``,

    minimize sum_k t_k  subject to  V c = w (2N real equations),  |(a_k, b_k)| <= t_k,

whose dual is ``maximize Re(z^H w) subject to |z^H v_k| <= 1`` for every vertex. Any ``z``
gives the lower bound ``|z^H w| / max_k |z^H v_k|`` (weak duality), any representation the
upper bound ``sum |c_k|``. :class:`ComplexAbscoNorm` answers them all with
:class:`lmicons.solvers.polytope_lp.AbscoNorm`'s strategy, the cone in place of the simplex:

* **stored duals as lower bounds.** Every optimal solve leaves its dual ``z``, kept with its
  scale ``s = max_k |z^H v_k|`` (updated as vertices arrive): a point with
  ``|z^H w| / s`` above the threshold is outside with no solve at all.
* **an active set, warm from the best dual.** The SOCP is solved on a few vertices only (at
  first those nearly active on the stored dual with the best bound: the support of the
  optimum is among them, at most ``2 N`` vertices), then *priced* against every vertex in
  one ``N x M`` product: the vertices with ``|z^H v_k| > 1`` enter, the unused ones leave,
  until the dual is feasible (optimal) or a bound decides the threshold. Each restricted
  solve is Clarabel's interior point method on ``3 |S|`` variables (well under a millisecond
  of solver time at ``|S| = 30``), called directly, not through cvxpy, whose compilation
  would cost more than the solve.
* **a fallback.** After :attr:`ComplexAbscoNorm.max_rounds` rounds, the whole SOCP.

Why cones and not polygons: replacing the disc ``|c_k| <= t_k`` by a regular ``p``-gon turns
each membership into an LP (the real polytope of the ``p`` rotated copies of every vertex in
``R^(2N)``, which :class:`~lmicons.solvers.polytope_lp.AbscoNorm` solves warm), but its gauge
exceeds the complex one by up to ``1 / cos(pi / p)``, and the orbit of a leading eigenvector
``e^(i k phi) v`` lies on the boundary of the complex polytope: a polygonal growth adds those
points as new vertices until the margin of the scaled maps absorbs ``1 / cos(pi / p) - 1``.
Measured (benchmarks/bench_complex_membership.py, the same cycle, maps and start): on a directed
8-ring with a random digraph 5e-7 below the crossing the cones close with 126 complex vertices in
3.4 s, while 8-, 16- and 64-gons pass the 3000 real vertices of the budget; 1e-3 below the
crossing 8- and 16-gons close with about 2240 real vertices (280-560 complex ones), the cones
with 122; on four agents whose limit is one complex mode, 6 complex vertices against 1176 real
ones (8-gons, 50 generations).

Nothing here is trusted by a certificate: the exact step
(:mod:`lmicons.search.polytope_exact`) re-solves every membership over ``Q[i]`` and
:func:`lmicons.proofs.polytope.verify_absco` re-checks it.
"""

from __future__ import annotations

import math

import clarabel
import numpy as np
import scipy.linalg
import scipy.sparse as sp

from .polytope_lp import Membership

__all__ = ["ComplexAbscoNorm", "socp_norm"]

# Clarabel's tolerances for the restricted solves (gap and feasibility)
_TOL = 1e-11
# a dual is feasible (the solve optimal) when max_k |z^H v_k| <= 1 + this
_DTOL = 1e-9
# a coefficient counts as used when |c_k| exceeds this times the largest one
_USED = 1e-11
_NONE = np.zeros(0, dtype=np.int64)


def _settings() -> clarabel.DefaultSettings:
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.max_threads = 1
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = _TOL
    st.max_iter = 100
    return st


_SETTINGS: clarabel.DefaultSettings | None = None


def socp_norm(V: np.ndarray, w: np.ndarray
              ) -> tuple[float, np.ndarray, np.ndarray] | None:
    """``min sum |c_k|`` subject to ``V c = w`` over ``C`` (Clarabel, one SOCP).

    Parameters
    ----------
    V : (N, M) complex array
    w : (N,) complex array

    Returns
    -------
    (float, numpy.ndarray, numpy.ndarray) or None
        ``sum |c_k|``, the optimal ``c`` (length ``M``) and the dual ``z`` (length ``N``,
        ``Re(z^H w)`` the optimal value, ``|z^H v_k| <= 1``); None when Clarabel does not
        solve it (``w`` outside the span of ``V``, or numerical trouble).

    Examples
    --------
    >>> V = np.array([[1.0, 1j], [0.0, 1.0]])
    >>> val, c, z = socp_norm(V, np.array([1.0 + 1j, 1.0]))     # c = (1, 1): 1 + 1 = 2
    >>> round(val, 8), round(float(np.real(np.vdot(z, [1 + 1j, 1]))), 8)
    (2.0, 2.0)
    >>> socp_norm(V[:, :1], np.array([0.0, 1.0])) is None       # not in the span
    True
    """
    global _SETTINGS
    N, M = V.shape
    if M == 0:
        return None
    Vr, Vi = np.ascontiguousarray(V.real), np.ascontiguousarray(V.imag)
    # variables (t_k, a_k, b_k) for k = 1..M; equations [Vr -Vi; Vi Vr] (a; b) = (Re w; Im w)
    Aeq = np.zeros((2 * N, 3 * M))
    Aeq[:N, 1::3], Aeq[:N, 2::3] = Vr, -Vi
    Aeq[N:, 1::3], Aeq[N:, 2::3] = Vi, Vr
    A = sp.vstack([sp.csc_matrix(Aeq), -sp.identity(3 * M, format="csc")], format="csc")
    b = np.concatenate([w.real, w.imag, np.zeros(3 * M)])
    q = np.zeros(3 * M)
    q[0::3] = 1.0
    cones = [clarabel.ZeroConeT(2 * N)] + [clarabel.SecondOrderConeT(3)] * M
    if _SETTINGS is None:
        _SETTINGS = _settings()
    sol = clarabel.DefaultSolver(sp.csc_matrix((3 * M, 3 * M)), q, A, b, cones,
                                 _SETTINGS).solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    x = np.asarray(sol.x)
    y = np.asarray(sol.z)[:2 * N]
    c = x[1::3] + 1j * x[2::3]
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(y))):
        return None
    return float(np.sum(np.abs(c))), c, -(y[:N] + 1j * y[N:])


class ComplexAbscoNorm:
    """The gauge ``||w||_V = min{sum |c_k| : V c = w, c in C^M}`` of growing complex vertices.

    The interface of :class:`lmicons.solvers.polytope_lp.AbscoNorm` (``add``, ``subset``,
    ``lower``, ``norm``, ``counts``), so that :class:`lmicons.search.polytope_growth.Growth`
    grows either polytope.

    Parameters
    ----------
    N : int
        The dimension.
    max_rounds : int, optional
        Restricted solves per membership before the whole SOCP is solved (default 12).

    Attributes
    ----------
    M : int
        Vertices so far.
    K : int
        Duals stored.
    counts : dict
        Work: answers by how (``"bound"``, ``"inside"``, ``"socp"``, ``"full"``) and the
        restricted solves (``"rounds"``).

    Examples
    --------
    The unit vectors of ``C^2`` and the point ``(1 + i, 1) / 2``: its gauge is
    ``(sqrt(2) + 1) / 2``.

    >>> P = ComplexAbscoNorm(2)
    >>> P.add(np.array([1.0, 0.0])), P.add(np.array([0.0, 1.0]))
    (0, 1)
    >>> m = P.norm(np.array([0.5 + 0.5j, 0.5]))
    >>> round(m.value, 8), round((2 ** 0.5 + 1) / 2, 8)
    (1.20710678, 1.20710678)
    >>> P.norm(np.array([3.0, 0.0]), outside_above=1.0).how      # a stored dual: no solve
    'bound'
    """

    def __init__(self, N: int, *, max_rounds: int = 12) -> None:
        self.N = N
        self.M = 0
        self._V = np.zeros((N, 64), dtype=complex)
        self._Z = np.zeros((64, N), dtype=complex)
        self._s = np.zeros(64)
        self._supports: list[np.ndarray] = []
        self._seen: set[bytes] = set()
        self.K = 0
        self.max_rounds = max_rounds
        self._span: np.ndarray | None = None
        self.counts = dict.fromkeys(("bound", "inside", "socp", "full", "rounds"), 0)

    # ------------------------------------------------------------------ vertices
    @property
    def V(self) -> np.ndarray:
        """The ``N x M`` complex matrix of the vertices (a view)."""
        return self._V[:, :self.M]

    def add(self, v: np.ndarray) -> int:
        """Add a vertex; returns its index. Every stored dual's scale is updated."""
        if self._V.shape[1] == self.M:
            self._V = np.hstack([self._V, np.zeros_like(self._V)])
        j = self.M
        self._V[:, j] = v
        self.M += 1
        if self.K:
            np.maximum(self._s[:self.K], np.abs(self._Z[:self.K].conj() @ v),
                       out=self._s[:self.K])
        self._span = None
        return j

    def subset(self, keep: np.ndarray) -> tuple[ComplexAbscoNorm, np.ndarray]:
        """The gauge of the vertices ``keep`` (a boolean mask) as a new engine, with the
        stored duals rescaled to them; and the map from old vertex indices to new ones (-1
        for the vertices dropped)."""
        new = ComplexAbscoNorm(self.N, max_rounds=self.max_rounds)
        idx = np.flatnonzero(keep)
        for j in idx:
            new.add(self._V[:, j])
        remap = np.full(self.M, -1, dtype=np.int64)
        remap[idx] = np.arange(idx.size)
        if new.M:
            for k in range(self.K):
                sup = remap[self._supports[k]]
                if np.all(sup >= 0):
                    new._store(self._Z[k], sup)
        new.counts = dict(self.counts)
        return new, remap

    # ------------------------------------------------------------------ bounds
    def lower(self, W: np.ndarray) -> np.ndarray:
        """Lower bounds ``max_k |z_k^H w| / s_k`` on the gauges of the columns of ``W`` (0
        where no dual is stored)."""
        W = np.atleast_2d(np.asarray(W).T).T
        if not self.K:
            return np.zeros(W.shape[1])
        return np.max(np.abs(self._Z[:self.K].conj() @ W) / self._s[:self.K, None], axis=0)

    def _store(self, z: np.ndarray, support: np.ndarray) -> None:
        key = np.sort(support).astype(np.int64).tobytes()
        if key in self._seen or not self.M:
            return
        s = float(np.max(np.abs(z.conj() @ self.V)))
        if not s > 0:
            return
        self._seen.add(key)
        if self._Z.shape[0] == self.K:
            grow = self._Z.shape[0]
            self._Z = np.vstack([self._Z, np.zeros((grow, self.N), dtype=complex)])
            self._s = np.concatenate([self._s, np.zeros(grow)])
        self._Z[self.K], self._s[self.K] = z, s
        self._supports.append(np.asarray(support, dtype=np.int64))
        self.K += 1

    def _spanning(self) -> np.ndarray:
        """Up to ``N`` vertices spanning what the vertices span (pivoted QR)."""
        if self._span is None:
            if not self.M:
                self._span = _NONE
            else:
                V = self.V / np.maximum(np.linalg.norm(self.V, axis=0), 1e-300)
                _, R, piv = scipy.linalg.qr(V, mode="economic", pivoting=True)
                d = np.abs(np.diag(R))
                self._span = piv[:int(np.sum(d > 1e-9 * d[0]))].astype(np.int64)
        return self._span

    # ------------------------------------------------------------------ solves
    def norm(self, w: np.ndarray, *, outside_above: float | None = None,
             inside_below: float | None = None, exclude: np.ndarray | None = None
             ) -> Membership:
        """``||w||_V`` with a representation, or the first bound that decides ``w`` against
        a threshold.

        Parameters
        ----------
        w : (N,) complex array
        outside_above : float, optional
            Stop as soon as a lower bound exceeds this (``how == "bound"``).
        inside_below : float, optional
            Stop as soon as a representation with ``sum |c_k|`` at most this is found
            (``how == "inside"``).
        exclude : boolean array of length ``M``, optional
            Vertices not to use: the gauge of the polytope of the others.

        Returns
        -------
        Membership
            ``value = inf`` (with no representation) when ``w`` is outside the span.
        """
        M = self.M
        active = np.ones(M, dtype=bool) if exclude is None else ~exclude[:M]
        if not active.any():
            return Membership(0.0 if not np.any(w) else math.inf, _NONE, np.zeros(0),
                              "socp")
        start: list[int] = []
        if self.K:
            r = np.abs(self._Z[:self.K].conj() @ w) / self._s[:self.K]
            k = int(np.argmax(r))
            if outside_above is not None and r[k] > outside_above:
                self.counts["bound"] += 1   # also a bound for the polytope of fewer vertices
                return Membership(float(r[k]), _NONE, np.zeros(0), "bound", exact=False)
            q = np.where(active, np.abs(self._Z[k].conj() @ self.V) / self._s[k], -1.0)
            sup = [int(j) for j in self._supports[k] if active[j]]
            near = [int(j) for j in np.argsort(-q, kind="stable")[:2 * self.N] if q[j] > 0.5]
            start = list(dict.fromkeys(sup + near))
        if len(start) < self.N:
            size = np.maximum(np.linalg.norm(self.V, axis=0), 1e-300)
            corr = np.where(active, np.abs(self.V.conj().T @ w) / size, -1.0)
            basis = [int(j) for j in self._spanning() if active[j]]
            top = [int(j) for j in np.argsort(-corr, kind="stable")[:self.N] if corr[j] >= 0]
            start = list(dict.fromkeys(start + basis + top))
        return self._rounds(w, np.asarray(start, dtype=np.int64), active, outside_above,
                            inside_below, exclude is None)

    def _rounds(self, w: np.ndarray, S: np.ndarray, active: np.ndarray,
                outside_above: float | None, inside_below: float | None, store: bool
                ) -> Membership:
        V = self.V
        spanned = False
        for _ in range(self.max_rounds):
            self.counts["rounds"] += 1
            got = socp_norm(V[:, S], w)
            if got is None:
                if spanned:
                    break
                spanned = True
                idx = np.flatnonzero(active)
                cols = idx if idx.size <= 4 * self.N else _span_of(V, idx)
                if not _in_span(V[:, cols], w):
                    self.counts["socp"] += 1
                    return Membership(math.inf, _NONE, np.zeros(0), "socp")
                S = np.unique(np.concatenate([S, cols]))
                continue
            val, c, z = got
            q = np.where(active, np.abs(z.conj() @ V), 0.0)
            s = float(np.max(q))
            used = np.abs(c) > _USED * max(float(np.max(np.abs(c))), 1e-300)
            cols, coef = S[used], c[used]
            if inside_below is not None and val <= inside_below:
                self.counts["inside"] += 1
                return Membership(val, cols, coef, "inside", exact=False)
            low = float(np.real(np.vdot(z, w))) / max(s, 1e-300)
            if outside_above is not None and low > outside_above:
                if store:
                    self._store(z, cols)
                self.counts["bound"] += 1
                return Membership(low, _NONE, np.zeros(0), "bound", exact=False)
            if s <= 1 + _DTOL:
                if store:
                    self._store(z, cols)
                self.counts["socp"] += 1
                return Membership(val, cols, coef, "socp")
            viol = np.argsort(-q, kind="stable")[:self.N]
            viol = viol[q[viol] > 1 + _DTOL]
            S = np.unique(np.concatenate([cols, viol]))
        # the whole problem
        self.counts["full"] += 1
        idx = np.flatnonzero(active)
        got = socp_norm(V[:, idx], w)
        if got is None:
            return Membership(math.inf, _NONE, np.zeros(0), "full")
        val, c, z = got
        used = np.abs(c) > _USED * max(float(np.max(np.abs(c))), 1e-300)
        if store:
            self._store(z, idx[used])
        return Membership(val, idx[used], c[used], "full")


def _span_of(V: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """The columns ``idx`` of ``V`` that a pivoted QR picks as a basis of their span."""
    X = V[:, idx] / np.maximum(np.linalg.norm(V[:, idx], axis=0), 1e-300)
    _, R, piv = scipy.linalg.qr(X, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    return idx[piv[:int(np.sum(d > 1e-9 * d[0]))]]


def _in_span(B: np.ndarray, w: np.ndarray) -> bool:
    x, *_ = np.linalg.lstsq(B, w, rcond=None)
    return bool(np.linalg.norm(B @ x - w) <= 1e-9 * max(float(np.linalg.norm(w)), 1e-300))
