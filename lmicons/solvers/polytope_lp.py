"""Memberships in a growing symmetric polytope: the LP ``min sum |c| : V c = w`` many times.

The invariant-polytope algorithm (:mod:`lmicons.search.polytope_growth`) asks, for thousands of
points ``w``, whether ``w`` lies in ``absco(V) = {V c : sum |c| <= 1}`` while the vertex set
``V`` (``N`` rows, ``M`` columns, ``N <= ~20`` and ``M`` in the thousands) grows. One
:class:`AbscoNorm` answers them all, instead of one LP from scratch each:

* **facets as lower bounds.** Every solve leaves its dual ``z`` (``|v_j . z| <= 1`` for every
  vertex, ``w . z`` the norm): a facet of the polytope, kept with its basis and its scale
  ``s = max_j |v_j . z|`` (updated as vertices arrive). Each gives the lower bound
  ``|w . z| / s <= ||w||_V`` (weak duality) for every later point: a point above the
  threshold is outside with no LP at all.
* **warm simplex from the best facet.** Otherwise the basis of the facet with the best bound
  starts the solve: a dual simplex when it is still a facet (every pivot keeps the vertices
  on its side, ``w . z`` rises; an exit as soon as it passes the threshold), else a primal
  simplex on the ``2 M`` signed columns ``+-v_j`` (any ``N`` independent vertices with the
  signs of ``B^-1 w`` are primal feasible; Dantzig's rule scaled by the column norm, Bland's
  after a run of degenerate pivots; an exit as soon as ``sum |c|`` is below the threshold).
  A pivot prices all columns with one ``N x M`` product; from the best facet a few pivots,
  often none, are needed.
* **a check of every answer, and HiGHS behind it.** An optimal simplex answer is returned
  only if it verifies in floats: the representation solves ``V c = w`` to a tiny residual (so
  ``sum |c|`` bounds the norm from above) and the dual is feasible (so ``w . z`` bounds it
  from below), the two within ``1e-9``; an early exit returns the one-sided bound that
  decided. Anything else (no basis yet, a pivot limit, a failed check) goes to SciPy's HiGHS
  (:func:`lp_norm`) from scratch.

Measured on the 1574 vertices of a 10-agent polytope (``N = 9``), 600 images of vertices, CPU
time per membership: SciPy's ``linprog`` 14.9 ms, one ``highspy`` model kept warm (only the
right-hand side changing, dual simplex from the previous basis) 3.4 ms - HiGHS spends about
that on every run at this size even without a pivot - and :class:`AbscoNorm` 1.1 ms from
cold facets (15 pivots each), less once facets are known.

Nothing here is trusted by a certificate: the exact step of
:func:`lmicons.search.invariant_polytope.build_polytope` re-solves every membership over the
rationals and :func:`lmicons.proofs.polytope.verify_polytope` re-checks it; a wrong float answer can
only cost vertices or a certificate, never soundness.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.optimize

__all__ = ["AbscoNorm", "Membership", "lp_norm"]

# primal feasibility (relative to max |w|) and dual feasibility of the simplex
_PTOL = 1e-12
_DTOL = 1e-10
# a simplex answer is accepted when its two bounds agree to this (relative)
_AGREE = 1e-9
# refactor the basis inverse every this many pivots
_REFACTOR = 16


def _lp_norm_dual(V: np.ndarray, w: np.ndarray
                  ) -> tuple[float, np.ndarray | None, np.ndarray | None]:
    M = V.shape[1]
    if M == 0:
        return (0.0, np.zeros(0), None) if not np.any(w) else (math.inf, None, None)
    res = scipy.optimize.linprog(
        np.ones(2 * M), A_eq=np.hstack([V, -V]), b_eq=w, bounds=(0, None), method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
    if res.status != 0 or res.x is None:
        return math.inf, None, None
    y = getattr(getattr(res, "eqlin", None), "marginals", None)
    return float(res.fun), res.x[:M] - res.x[M:], None if y is None else np.asarray(y)


def lp_norm(V: np.ndarray, w: np.ndarray) -> tuple[float, np.ndarray | None]:
    """``min sum |c|`` subject to ``V c = w`` with SciPy's HiGHS, from scratch.

    Parameters
    ----------
    V : (N, M) array
    w : (N,) array

    Returns
    -------
    (float, numpy.ndarray or None)
        The norm and the optimal ``c``; ``(inf, None)`` when ``w`` is not in the span of ``V``.

    Examples
    --------
    >>> V = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    >>> round(lp_norm(V, np.array([0.5, 0.5]))[0], 12), lp_norm(V[:, :1], np.ones(2))[0]
    (0.5, inf)
    """
    val, c, _ = _lp_norm_dual(V, w)
    return val, c


class Membership:
    """One answered membership ``w in absco(V)``: a value and, when there is one, a
    representation ``w = sum_i coef_i v_{cols_i}`` on at most ``N`` vertices.

    Attributes
    ----------
    value : float
        ``||w||_V`` when ``exact``; otherwise the bound that decided the question: a lower
        bound above ``outside_above`` (``how == "bound"``, no representation) or an upper
        bound below ``inside_below`` (``sum |coef|``).
    cols : numpy.ndarray of int
        The support (vertex indices); empty for a lower bound.
    coef : numpy.ndarray
        The signed coefficients on ``cols``.
    how : str
        ``"bound"`` (a facet proved the norm above the threshold), ``"inside"`` (a
        representation proved it below), ``"facet"`` (a stored facet was optimal at once),
        ``"dual"`` / ``"primal"`` (simplex pivots), ``"highs"`` (SciPy's HiGHS), ``"vertex"``
        (set by the caller: the point became a vertex).
    exact : bool
        Whether ``value`` is the norm (to the LP tolerances) rather than a one-sided bound.
    """

    __slots__ = ("value", "cols", "coef", "how", "exact")

    def __init__(self, value: float, cols: np.ndarray, coef: np.ndarray, how: str,
                 exact: bool = True) -> None:
        self.value, self.cols, self.coef, self.how, self.exact = value, cols, coef, how, exact

    def dense(self, M: int) -> np.ndarray:
        """The coefficients as a dense vector of length ``M``."""
        c = np.zeros(M)
        c[self.cols] = self.coef
        return c


_NONE = np.zeros(0, dtype=np.int64)


class AbscoNorm:
    """The norm ``||w||_V = min{sum |c| : V c = w}`` of a growing set of vertices.

    Parameters
    ----------
    N : int
        The dimension.
    max_pivots : int, optional
        Simplex pivots per solve before HiGHS takes over (default ``40 + 4 N``).

    Attributes
    ----------
    M : int
        Vertices so far.
    K : int
        Facets stored.
    counts : dict
        Work: answers by ``how`` and the simplex ``"pivots"``.

    Examples
    --------
    The cross-polytope of the unit vectors in the plane, then ``(1, 1)`` added:

    >>> P = AbscoNorm(2)
    >>> P.add(np.array([1.0, 0.0])), P.add(np.array([0.0, 1.0]))
    (0, 1)
    >>> round(P.norm(np.array([0.5, -0.25])).value, 12)
    0.75
    >>> P.add(np.array([1.0, 1.0]))
    2
    >>> m = P.norm(np.array([1.0, 1.0]))
    >>> round(m.value, 12), (m.dense(3).round(12) + 0.0).tolist()      # a basis: N columns
    (1.0, [0.0, 0.0, 1.0])
    >>> P.norm(np.array([3.0, 0.0]), outside_above=1.0).how     # a stored facet: no pivot
    'bound'
    """

    def __init__(self, N: int, *, max_pivots: int | None = None) -> None:
        self.N = N
        self.M = 0
        self._V = np.zeros((N, 64))
        self._norms = np.zeros(64)
        # facets: dual vectors z (rows), scales s = max_j |v_j . z|, bases (signed columns)
        self._Z = np.zeros((64, N))
        self._s = np.zeros(64)
        self._bcols = np.zeros((64, N), dtype=np.int64)
        self._bsign = np.zeros((64, N))
        self.K = 0
        self._seen: set[bytes] = set()
        self._rank_basis: np.ndarray | None = None
        self.max_pivots = 40 + 4 * N if max_pivots is None else max_pivots
        self._npiv = 0                                  # pivots since the last refactoring
        self._out: float | None = None                  # the thresholds of the current solve
        self._in: float | None = None
        self.counts = dict.fromkeys(("bound", "inside", "facet", "dual", "primal", "highs",
                                     "pivots"), 0)

    # ------------------------------------------------------------------ vertices
    @property
    def V(self) -> np.ndarray:
        """The ``N x M`` matrix of the vertices (a view)."""
        return self._V[:, :self.M]

    def add(self, v: np.ndarray) -> int:
        """Add a vertex; returns its index. Every facet's scale is updated."""
        if self._V.shape[1] == self.M:
            self._V = np.hstack([self._V, np.zeros_like(self._V)])
            self._norms = np.concatenate([self._norms, np.zeros_like(self._norms)])
        j = self.M
        self._V[:, j] = v
        self._norms[j] = float(np.linalg.norm(v))
        self.M += 1
        if self.K:
            np.maximum(self._s[:self.K], np.abs(self._Z[:self.K] @ v), out=self._s[:self.K])
        if self._rank_basis is not None and self._rank_basis.size < self.N:
            self._rank_basis = None          # the span may have grown: recompute on demand
        return j

    def subset(self, keep: np.ndarray) -> tuple[AbscoNorm, np.ndarray]:
        """The norm of the vertices ``keep`` (a boolean mask) as a new :class:`AbscoNorm`,
        with the facets whose bases use only them; and the map from old vertex indices to
        new ones (-1 for the vertices dropped)."""
        new = AbscoNorm(self.N, max_pivots=self.max_pivots)
        idx = np.flatnonzero(keep)
        for j in idx:
            new.add(self._V[:, j])
        remap = np.full(self.M, -1, dtype=np.int64)
        remap[idx] = np.arange(idx.size)
        ok = np.flatnonzero(keep[self._bcols[:self.K]].all(axis=1))
        if ok.size and new.M:
            scales = np.max(np.abs(self._Z[ok] @ new.V), axis=1)
            for k, sk in zip(ok, scales, strict=True):
                new._store(self._Z[k], float(sk), remap[self._bcols[k]], self._bsign[k])
        new.counts = dict(self.counts)
        return new, remap

    # ------------------------------------------------------------------ bounds
    def lower(self, W: np.ndarray) -> np.ndarray:
        """Lower bounds ``max_k |w . z_k| / s_k`` on the norms of the columns of ``W``
        (0 where no facet is known)."""
        W = np.atleast_2d(W.T).T
        if not self.K:
            return np.zeros(W.shape[1])
        return np.max(np.abs(self._Z[:self.K] @ W) / self._s[:self.K, None], axis=0)

    # ------------------------------------------------------------------ solves
    def norm(self, w: np.ndarray, *, outside_above: float | None = None,
             inside_below: float | None = None, exclude: np.ndarray | None = None
             ) -> Membership:
        """``||w||_V`` with a representation on at most ``N`` vertices, or the first bound
        that decides ``w`` against a threshold.

        Parameters
        ----------
        w : (N,) array
        outside_above : float, optional
            Stop as soon as a lower bound exceeds this (``how == "bound"``).
        inside_below : float, optional
            Stop as soon as a representation with ``sum |c|`` at most this is found
            (``how == "inside"``).
        exclude : boolean array of length ``M``, optional
            Vertices not to use: the norm of the polytope of the others.

        Returns
        -------
        Membership
        """
        self._out, self._in = outside_above, inside_below
        start = None
        if self.K:
            r = np.abs(self._Z[:self.K] @ w) / self._s[:self.K]
            k = int(np.argmax(r))
            if outside_above is not None and r[k] > outside_above:
                # also a bound for the smaller polytope of the vertices not excluded
                return self._bound(float(r[k]))
            if exclude is not None:
                r = np.where(exclude[self._bcols[:self.K]].any(axis=1), -1.0, r)
                k = int(np.argmax(r))
            if r[k] >= 0:
                sgn = 1.0 if float(self._Z[k] @ w) >= 0 else -1.0
                start = (self._bcols[k].copy(), sgn * self._bsign[k], k, sgn)
        if start is None and exclude is None and self._default_basis() is not None:
            start = (self._rank_basis.copy(), np.ones(self.N), -1, 1.0)
        got = None if start is None else self._solve(w, *start, exclude)
        return self._highs(w, exclude) if got is None else got

    def _bound(self, value: float) -> Membership:
        self.counts["bound"] += 1
        return Membership(value, _NONE, np.zeros(0), "bound", exact=False)

    def _default_basis(self) -> np.ndarray | None:
        """``N`` independent vertices (pivoted QR), or None when the vertices do not span."""
        if self._rank_basis is None:
            cols = _NONE
            if self.M >= self.N:
                _, R, piv = scipy.linalg.qr(self.V / np.maximum(self._norms[:self.M], 1e-300),
                                            mode="economic", pivoting=True)
                d = np.abs(np.diag(R))
                if int(np.sum(d > 1e-9 * d[0])) == self.N:
                    cols = piv[:self.N].astype(np.int64)
            self._rank_basis = cols
        return self._rank_basis if self._rank_basis.size == self.N else None

    def _solve(self, w: np.ndarray, cols: np.ndarray, sign: np.ndarray, facet: int,
               orient: float, exclude: np.ndarray | None) -> Membership | None:
        """From the basis ``sign * V[:, cols]`` (stored facet ``facet`` with orientation
        ``orient``, or -1): the dual simplex when the facet is still a facet, else the
        primal simplex; None on trouble."""
        scale = max(float(np.max(np.abs(w))), 1e-300)
        try:
            Binv = np.linalg.inv(self.V[:, cols] * sign)
        except np.linalg.LinAlgError:
            return None
        x = Binv @ w
        if facet >= 0 and self._s[facet] <= 1 + _DTOL:
            if np.all(x >= 0):
                # the ray w leaves the polytope through this facet: optimal at once
                got = self._finish(w, cols, sign, orient * self._Z[facet], self._s[facet],
                                   scale, "facet", exclude, store=False)
                if got is not None:
                    return got
            got = self._dual(w, cols, sign, Binv, x, scale, exclude)
            if got is not None:
                return got
        # flip the columns whose coefficient is negative: the basis becomes primal feasible
        flip = np.where(x < 0, -1.0, 1.0)
        return self._primal(w, cols.copy(), sign * flip, Binv * flip[:, None], x * flip,
                            scale, exclude)

    def _early(self, w: np.ndarray, cols: np.ndarray, sign: np.ndarray, x: np.ndarray,
               y: np.ndarray, q: np.ndarray, exclude: np.ndarray | None) -> Membership | None:
        """A threshold already decided by the current basis: its representation (an upper
        bound) or its dual scaled to feasibility (a lower bound). The basis is stored as a
        facet when its dual is feasible."""
        aq = np.abs(q) if exclude is None else np.where(exclude, 0.0, np.abs(q))
        s = float(np.max(aq))
        got = None
        if self._in is not None:
            up = float(np.sum(np.abs(x)))
            if up <= self._in:
                self.counts["inside"] += 1
                got = Membership(up, cols.copy(), x * sign, "inside", exact=False)
        if got is None and self._out is not None:
            low = float(w @ y) / max(s, 1e-300)
            if low > self._out:
                got = self._bound(low)
        if got is not None and exclude is None and s <= 1 + _DTOL:
            self._store(y, s, cols, sign)
        return got

    def _dual(self, w: np.ndarray, cols: np.ndarray, sign: np.ndarray, Binv: np.ndarray,
              x: np.ndarray, scale: float, exclude: np.ndarray | None) -> Membership | None:
        """Dual simplex from a dual feasible basis (a stored facet that is still a facet):
        every pivot keeps all vertices on the facet's side and raises ``w . z``."""
        N, M, V = self.N, self.M, self.V
        cols, sign = cols.copy(), sign.copy()
        ones = np.ones(N)
        pivots = 0
        while True:
            y = Binv.T @ ones
            q = y @ V
            early = self._early(w, cols, sign, x, y, q, exclude)
            if early is not None:
                self.counts["pivots"] += pivots
                return early
            r = int(np.argmin(x))
            if x[r] >= -_PTOL * scale:
                break
            if pivots >= self.max_pivots:
                return None
            p = Binv[r] @ V
            ap = np.abs(p)
            cand = ap > 1e-9 * max(float(np.max(ap)), 1e-300)
            if exclude is not None:
                cand &= ~exclude
            cand[cols] = False
            cand[cols[r]] = True             # it may come back with the other sign
            # the reduced cost of the column -sign(p) v_j, and the dual ratio test (Harris:
            # among the near-minimal ratios the largest pivot)
            d = np.maximum(1.0 + np.sign(p) * q, 0.0)
            ratio = np.full(M, np.inf)
            ratio[cand] = d[cand] / ap[cand]
            tmin = float(np.min(ratio))
            if not math.isfinite(tmin):
                return None
            near = np.flatnonzero(ratio <= tmin + _DTOL / np.maximum(ap, 1e-300))
            e = int(near[np.argmax(ap[near])])
            se = -1.0 if p[e] > 0 else 1.0
            Binv = self._pivot(Binv, cols, sign, r, e, se)
            if Binv is None:
                return None
            pivots += 1
            x = Binv @ w
        self.counts["pivots"] += pivots
        return self._finish(w, cols, sign, None, 0.0, scale, "dual", exclude)

    def _primal(self, w: np.ndarray, cols: np.ndarray, sign: np.ndarray, Binv: np.ndarray,
                x: np.ndarray, scale: float, exclude: np.ndarray | None) -> Membership | None:
        """Revised primal simplex from a primal feasible basis (``x >= 0``): Dantzig's rule
        scaled by the column norm, Bland's rule after a run of degenerate pivots."""
        N, M, V = self.N, self.M, self.V
        ones = np.ones(N)
        blocked = np.zeros(M, dtype=bool) if exclude is None else exclude.copy()
        blocked[cols] = True
        pivots = degenerate = 0
        while True:
            y = Binv.T @ ones
            q = y @ V
            early = self._early(w, cols, sign, x, y, q, exclude)
            if early is not None:
                self.counts["pivots"] += pivots
                return early
            g = (np.abs(q) - 1.0) / np.maximum(self._norms[:M], 1e-300)
            g[blocked] = -1.0
            bland = degenerate > 2 * N
            if bland:
                cand = np.flatnonzero(g > _DTOL)
                e = int(cand[0]) if cand.size else -1
            else:
                e = int(np.argmax(g))
                e = e if g[e] > _DTOL else -1
            if e < 0:
                break
            if pivots >= self.max_pivots:
                return None
            se = 1.0 if q[e] > 0 else -1.0
            d = Binv @ (se * V[:, e])
            pos = d > 1e-12 * max(float(np.max(np.abs(d))), 1e-300)
            if not pos.any():
                return None                                        # unbounded: impossible
            ratios = np.full(N, np.inf)
            ratios[pos] = x[pos] / d[pos]
            t = float(np.min(ratios))
            ties = np.flatnonzero(ratios <= t + 1e-14 * scale)
            r = int(ties[np.argmin(cols[ties])]) if bland else int(ties[np.argmax(d[ties])])
            degenerate = degenerate + 1 if t <= 1e-14 * scale else 0
            blocked[cols[r]] = exclude is not None and bool(exclude[cols[r]])
            blocked[e] = True
            Binv = self._pivot(Binv, cols, sign, r, e, se)
            if Binv is None:
                return None
            pivots += 1
            x = np.maximum(Binv @ w, 0.0)
        self.counts["pivots"] += pivots
        return self._finish(w, cols, sign, None, 0.0, scale, "primal", exclude)

    def _pivot(self, Binv: np.ndarray, cols: np.ndarray, sign: np.ndarray, r: int, e: int,
               se: float) -> np.ndarray | None:
        """Column ``se * v_e`` replaces basis position ``r`` (in place on ``cols, sign``);
        the new inverse (an eta update, refactored every ``_REFACTOR`` pivots)."""
        d = Binv @ (se * self._V[:, e])
        if abs(d[r]) < 1e-12:
            return None
        cols[r], sign[r] = e, se
        self._npiv += 1
        if self._npiv % _REFACTOR == 0:
            try:
                return np.linalg.inv(self.V[:, cols] * sign)
            except np.linalg.LinAlgError:
                return None
        pr = Binv[r] / d[r]
        Binv = Binv - np.outer(d, pr)
        Binv[r] = pr
        return Binv

    def _finish(self, w: np.ndarray, cols: np.ndarray, sign: np.ndarray, z: np.ndarray | None,
                s: float, scale: float, how: str, exclude: np.ndarray | None,
                store: bool = True) -> Membership | None:
        """The optimal answer if it verifies in floats: ``x >= 0`` (to the tolerance),
        ``B x = w`` to a tiny residual, and the dual bound ``w . z / s`` within ``_AGREE``
        of ``sum x``; the facet is stored for later starts and bounds."""
        B = self.V[:, cols] * sign
        try:
            x = np.linalg.solve(B, w)
            if z is None:
                z = np.linalg.solve(B.T, np.ones(self.N))
                q = np.abs(z @ self.V)
                if exclude is not None:
                    q[exclude] = 0.0
                s = float(np.max(q))
        except np.linalg.LinAlgError:
            return None
        if np.min(x) < -1e-9 * max(float(np.max(x)), 1e-300):
            return None
        if float(np.max(np.abs(B @ x - w))) > 1e-11 * scale:
            return None
        upper = float(np.sum(np.abs(x)))
        lower = float(w @ z) / max(s, 1.0)
        if not upper - lower <= _AGREE * max(upper, 1.0):
            return None
        self.counts[how] += 1
        if store and exclude is None:
            self._store(z, s, cols, sign)
        return Membership(upper, cols.copy(), x * sign, how)

    def _store(self, z: np.ndarray, s: float, cols: np.ndarray, sign: np.ndarray) -> None:
        key = np.sort(cols * 2 + (sign < 0)).tobytes()
        alt = np.sort(cols * 2 + (sign > 0)).tobytes()
        if key in self._seen or alt in self._seen:
            return
        self._seen.add(key)
        if self._Z.shape[0] == self.K:
            grow = self._Z.shape[0]
            self._Z = np.vstack([self._Z, np.zeros((grow, self.N))])
            self._s = np.concatenate([self._s, np.zeros(grow)])
            self._bcols = np.vstack([self._bcols, np.zeros((grow, self.N), dtype=np.int64)])
            self._bsign = np.vstack([self._bsign, np.zeros((grow, self.N))])
        k = self.K
        self._Z[k], self._s[k], self._bcols[k], self._bsign[k] = z, s, cols, sign
        self.K += 1

    def _highs(self, w: np.ndarray, exclude: np.ndarray | None = None) -> Membership:
        self.counts["highs"] += 1
        active = np.arange(self.M) if exclude is None else np.flatnonzero(~exclude)
        val, c, y = _lp_norm_dual(self.V[:, active], w)
        if c is None:
            return Membership(math.inf, _NONE, np.zeros(0), "highs")
        big = float(np.max(np.abs(c))) if c.size else 0.0
        keep = np.flatnonzero(np.abs(c) > 1e-13 * max(big, 1e-300))
        cols, c = active[keep].astype(np.int64), c[keep]
        if cols.size == self.N and y is not None and exclude is None:
            self._store(y, float(np.max(np.abs(y @ self.V))), cols, np.sign(c))
        return Membership(val, cols, c, "highs")
