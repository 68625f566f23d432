"""The float side of the invariant-polytope algorithm: growing the polytope.

:class:`Growth` grows ``absco(V)`` from a cycle's eigenvector orbit (:func:`orbit`) under the
scaled maps ``B_s`` (Guglielmi and Protasov, Found. Comput. Math. 13(1), 37-97, 2013): every
generation tests the images of the newest vertices, most likely outside first (by the lower
bounds of the membership engine), and keeps those outside as new vertices, until none is
outside or a work budget (vertices, generations, membership tests) is spent. The same growth
serves both fields: real vertices with real coefficients (the LPs of
:class:`lmicons.solvers.polytope_lp.AbscoNorm`) and complex vertices with complex coefficients,
the balanced complex polytopes of Guglielmi, Wirth and Zennaro (SIAM J. Matrix Anal. Appl.
27(3), 2005), whose memberships are the SOCPs of
:class:`lmicons.solvers.polytope_socp.ComplexAbscoNorm`. For every vertex and mode it keeps the
representation of the image found when it was tested, which the exact step
(:mod:`lmicons.search.polytope_exact`) re-solves exactly; once invariant, :meth:`Growth.prune`
drops the vertices strictly inside the others (Mejstrik, "Improved invariant polytope algorithm
and applications", ACM TOMS 46(3), 2020).

Everything here is floating point: a proposal that the exact step checks.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..solvers.polytope_lp import AbscoNorm, Membership
from ..solvers.polytope_socp import ComplexAbscoNorm

__all__ = ["Growth", "complement", "orbit", "work_summary"]

# a vertex is dropped as interior when its norm in the polytope of the others is <= 1 - this
_INTERIOR = 1e-9


def _same_up_to_phase(x: np.ndarray, u: np.ndarray) -> bool:
    """``x = e^(i theta) u`` (``x = +-u`` for real vectors), to rounding."""
    d = np.vdot(u, x)
    phase = d / abs(d) if abs(d) > 0 else 1.0
    return bool(np.max(np.abs(x - phase * u)) <= 1e-9 * np.max(np.abs(x)))


def orbit(B: Sequence[np.ndarray], idx: Sequence[int], v0: np.ndarray) -> list[np.ndarray]:
    """``v0`` and its images along the cycle (the leading eigenvectors of its shifts), each
    once up to a unimodular factor (a sign for real vectors)."""
    verts = [v0]
    x = v0
    for i in idx[:-1]:
        x = B[i] @ x
        if not any(_same_up_to_phase(x, u) for u in verts):
            verts.append(x)
    return verts


class Growth:
    """The float growth of a symmetric polytope under the maps ``B``.

    Parameters
    ----------
    B : sequence of (N, N) arrays
        The maps, scaled so that the candidate cycle has spectral radius 1.
    max_vertices, max_generations, max_lps : int
        The work budget (``max_lps`` counts membership tests).
    tol : float
        An image of norm ``<= 1 + tol`` counts as inside.
    complex : bool
        Complex vertices and coefficients (:class:`ComplexAbscoNorm`, SOCPs) instead of
        real ones (:class:`AbscoNorm`, LPs).

    Attributes
    ----------
    poly : AbscoNorm or ComplexAbscoNorm
        The vertices (the columns of ``poly.V``) and the membership engine.
    reps : list of dict
        ``reps[s][j]``: the representation of ``B[s] v_j`` found when it was tested (a
        :class:`lmicons.solvers.polytope_lp.Membership`).
    lps, generations, dropped : int
        Membership tests, generations grown, vertices dropped by :meth:`prune`.

    Examples
    --------
    The rotation by a quarter turn: the orbit of ``e_1`` is invariant at once.

    >>> R = np.array([[0.0, -1.0], [1.0, 0.0]])
    >>> g = Growth([R], max_vertices=10, max_generations=5, max_lps=50, tol=1e-10)
    >>> g.grow(g.add(orbit([R], [0, 0, 0, 0], np.array([1.0, 0.0])))), g.poly.M
    (None, 2)

    Notes
    -----
    Dropping interior vertices is done once, when the polytope is invariant. Dropping each
    generation's new vertices as soon as they are interior (so that their images need no
    test) was measured and not kept: on a 10-agent ring with chords 6 of 2114 vertices were
    interior right after their generation, 534 at the end - the early vertices are the ones
    that later vertices swallow.
    """

    def __init__(self, B: Sequence[np.ndarray], *, max_vertices: int, max_generations: int,
                 max_lps: int, tol: float, complex: bool = False) -> None:
        self.B = list(B)
        self.complex = complex
        self.poly: AbscoNorm | ComplexAbscoNorm = (ComplexAbscoNorm if complex else
                                                   AbscoNorm)(B[0].shape[0])
        self.reps: list[dict[int, Membership]] = [{} for _ in self.B]
        self.max_vertices, self.max_generations = max_vertices, max_generations
        self.max_lps, self.tol = max_lps, tol
        self.lps = 0
        self.generations = 0
        self.dropped = 0

    def add(self, vs: Sequence[np.ndarray]) -> list[int]:
        return [self.poly.add(v) for v in vs]

    def grow(self, new: list[int]) -> str | None:
        """Grow ``absco(V)`` by the images of the vertices ``new`` until none is outside;
        None when invariant, else why it stopped (a budget)."""
        tol = self.tol
        for _ in range(self.max_generations):
            self.generations += 1
            poly = self.poly
            X = poly.V[:, new]
            W = np.hstack([Bs @ X for Bs in self.B])
            src = [(s, j) for s in range(len(self.B)) for j in new]
            # the images most likely outside first: they may swallow the rest
            order = np.argsort(-poly.lower(W), kind="stable")
            nxt: list[int] = []
            for t in order:
                if self.lps >= self.max_lps:
                    return f"LP budget spent ({self.max_lps} LPs, {poly.M} vertices)"
                w = W[:, t]
                m = poly.norm(w, outside_above=1 + tol)
                self.lps += 1
                s, j = src[t]
                if m.value > 1 + tol:
                    k = poly.add(w)
                    m = Membership(1.0, np.array([k]), np.array([1.0]), "vertex")
                    nxt.append(k)
                    if self.max_vertices < poly.M:
                        return (f"vertex budget spent (more than {self.max_vertices} vertices "
                                f"after {self.generations} generation(s))")
                self.reps[s][j] = m
            if not nxt:
                return None
            new = nxt
        return (f"generation budget spent ({self.max_generations} generations, "
                f"{self.poly.M} vertices)")

    def prune(self) -> int:
        """Drop every vertex strictly inside the polytope of the others (one membership
        each, while the LP budget lasts) and re-solve the images whose representations used
        them; the number dropped (0 when the budget or rounding does not allow it: the
        polytope is kept as it was)."""
        poly = self.poly
        gone = np.zeros(poly.M, dtype=bool)
        for j in range(poly.M):
            if self.lps >= self.max_lps:
                break
            gone[j] = True
            # a vertex on a known facet is answered by the bound, without pivots
            m = poly.norm(poly.V[:, j], outside_above=1 - _INTERIOR,
                          inside_below=1 - _INTERIOR, exclude=gone)
            self.lps += 1
            gone[j] = m.value <= 1 - _INTERIOR
        redo = sum(1 for old in self.reps for j, m in old.items()
                   if not gone[j] and (not m.cols.size or gone[m.cols].any()))
        if not gone.any() or self.lps + redo > self.max_lps:
            return 0
        new, remap = poly.subset(~gone)
        reps: list[dict[int, Membership]] = []
        for Bs, old in zip(self.B, self.reps, strict=True):
            out: dict[int, Membership] = {}
            for j, m in old.items():
                if gone[j]:
                    continue
                if m.cols.size and not gone[m.cols].any():
                    out[int(remap[j])] = Membership(m.value, remap[m.cols], m.coef, m.how)
                    continue
                # substituting the dropped vertices never raises a coefficient sum, so the
                # re-solved image is inside up to rounding (the exact step has the room)
                m2 = new.norm(Bs @ new.V[:, remap[j]], inside_below=1 + self.tol)
                self.lps += 1
                if not m2.value <= 1 + 2 * self.tol:
                    return 0
                out[int(remap[j])] = m2
            reps.append(out)
        self.poly, self.reps = new, reps
        self.dropped = int(gone.sum())
        return self.dropped


def complement(V: np.ndarray, N: int) -> np.ndarray:
    """An orthonormal basis (columns) of the complement of the span of the columns of ``V``."""
    U, sv, _ = np.linalg.svd(V, full_matrices=V.shape[1] < N)
    rank = int(np.sum(sv > 1e-9 * sv[0])) if len(sv) else 0
    return U[:, rank:N]


def work_summary(counts: dict[str, int]) -> str:
    """The membership tests by how they were answered, in words."""
    if "socp" in counts:
        return (f"{counts['bound']} outside by a stored dual, {counts['inside']} inside by a "
                f"representation, {counts['socp']} by active-set SOCPs ({counts['rounds']} "
                f"restricted Clarabel solves in all), {counts['full']} by the whole SOCP")
    return (f"{counts['bound']} outside by a facet, {counts['inside']} inside by a "
            f"representation, {counts['facet']} optimal on a known facet, "
            f"{counts['dual'] + counts['primal']} by warm dual/primal simplex "
            f"({counts['pivots']} pivots in all), {counts['highs']} by HiGHS")
