"""The invariant-polytope algorithm (float proposal) and its exact rounding.

Given a candidate switching cycle ``Pi`` of DT steps (a spectrum-maximizing product, found
by a cycle search) at ``h``, :func:`build_polytope` grows the absolutely convex hull of the
orbit of ``Pi``'s leading eigenvector under the scaled maps ``B_s = A_s / rho(Pi)^(1/k)``
(``A_s = I - h Lrat_s``, basis ``y_i = x_i - x_n``), one membership LP per image of a new
vertex, until no image leaves the polytope (Guglielmi and Protasov, "Exact computation of
joint spectral characteristics of linear operators", Found. Comput. Math. 13(1), 37-97,
2013; Mejstrik, "Improved invariant polytope algorithm and applications", ACM TOMS 46(3),
2020), and drops the vertices that ended up inside the others
(:class:`lmicons.search.polytope_growth.Growth`; the LPs share one warm engine,
:class:`lmicons.solvers.polytope_lp.AbscoNorm`). It then rounds the vertices to dyadic rationals and
re-solves, for every vertex ``v_j`` and mode ``s``, the membership ``A_s v_j = sum_k c_k v_k``
exactly over the rationals on the support of the representation the growth found for that
image (completed to a basis when it has fewer than ``N`` vertices), and takes ``lambda`` as a
short rational just above the largest exact sum ``sum_k |c_k|``. The result is a
:class:`lmicons.proofs.polytope.PolytopeCertificate`, valid only if its exact check passes.

:func:`lmicons.search.polytope.max_h_polytope` builds the polytope below a cycle's crossing
and brackets the limit with the cycle itself.

Where it does not apply the functions return no certificate and say why: a complex or
non-dominant leading eigenvalue of the cycle (a directed ring; complex balanced polytopes are
not implemented), ``rho(Pi(h)) >= 1``, a work budget spent (vertices, generations, LPs - never
seconds), or rounding without room below 1.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from ..counterexamples.cycles import cycle_str, parse_cycle
from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..model.subspace import rational_reduced
from ..proofs.complex_polytope import ComplexPolytopeCertificate
from ..proofs.exact import float_above, fraction_str, round_up
from ..proofs.exact import to_level as _to_level
from ..proofs.jsonio import now
from ..proofs.polytope import PolytopeCertificate
from .polytope_exact import ExactPolytope, exact_step
from .polytope_growth import Growth, complement, orbit, work_summary

__all__ = ["PolytopeAttempt", "build_polytope", "cycle_crossing", "leading_eigenvalue",
           "polytope_certificate"]

# a leading eigenvalue counts as real when |Im| <= this times its modulus, and as dominant
# when every other eigenvalue has modulus <= (1 - _GAP) times it
_REAL = 1e-10
_GAP = 1e-6
# options of lmicons.search.polytope.max_h_polytope that a single build ignores
_SEARCH_OPTIONS = ("max_attempts", "widen")


def _float_lrat(gs: GraphSet) -> list[np.ndarray]:
    N = gs.dim
    return [np.array([float(v) for v in L.entries()], dtype=float).reshape(N, N)
            for L in rational_reduced(gs)]


def _dt_indices(gs: GraphSet, cycle: Any) -> tuple[tuple, list[int]]:
    steps = parse_cycle(gs, cycle)
    if any(s[0] != "DT" for s in steps):
        raise ArgumentError("the polytope candidate must be a cycle of DT steps only, got "
                            f"{cycle_str(steps)}")
    index = {g: i for i, g in enumerate(gs.graph_names)}
    return steps, [index[s[1]] for s in steps]


def _product(maps: Sequence[np.ndarray], idx: Sequence[int]) -> np.ndarray:
    T = np.eye(maps[0].shape[0])
    for i in idx:
        T = maps[i] @ T
    return T


def _radius(lrats: Sequence[np.ndarray], idx: Sequence[int], h: float) -> float:
    N = lrats[0].shape[0]
    with np.errstate(all="ignore"):
        T = _product([np.eye(N) - h * L for L in lrats], idx)
        if not np.all(np.isfinite(T)):
            return math.inf
        return float(max(abs(np.linalg.eigvals(T))))


def leading_eigenvalue(gs: GraphSet, h: object, cycle: Any
                       ) -> tuple[complex, float, np.ndarray | None, str]:
    """The leading eigenvalue of a DT cycle's transition matrix and whether it is usable.

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
    cycle : iterable of ``("DT", graph)`` steps

    Returns
    -------
    (complex, float, numpy.ndarray or None, str)
        The leading eigenvalue ``mu`` of ``T = A_k ... A_1`` (basis ``y_i = x_i - x_n``), the
        ratio ``|mu_2| / |mu|`` of the next modulus to it (for a complex pair: the next one
        after ``conj(mu)``), its eigenvector (2-norm 1; real for a real ``mu``, complex for a
        complex pair, then for ``mu`` with ``Im mu > 0``) when ``mu`` is strictly dominant
        (else None), and a sentence saying which.

    Examples
    --------
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> mu, ratio, v, why = leading_eigenvalue(gs, "0.8", [("DT", "G1"), ("DT", "G2")])
    >>> v is not None and not np.iscomplexobj(v), round(mu.imag, 12)
    (True, 0.0)
    >>> ring = GraphSet.example("directed-ring-6")     # 1 - h (1 - w), |.| = cos(pi/6)
    >>> mu, ratio, v, why = leading_eigenvalue(ring, "0.5", [("DT", "ring")])
    >>> round(abs(mu), 6), round(ratio, 6), np.iscomplexobj(v), why[:26]
    (0.866025, 0.57735, True, 'complex, simple leading pa')
    """
    hq = _to_level(h, "h")
    _, idx = _dt_indices(gs, cycle)
    lrats = _float_lrat(gs)
    N = gs.dim
    T = _product([np.eye(N) - float(hq) * L for L in lrats], idx)
    ev, W = np.linalg.eig(T)
    order = np.argsort(-np.abs(ev))
    mu = complex(ev[order[0]])
    mod = abs(mu)
    if mod == 0 or not math.isfinite(mod):
        return mu, math.nan, None, f"the cycle's transition matrix has spectral radius {mod}"
    pair = abs(mu.imag) > _REAL * mod
    if pair:
        # the leading pair mu, conj(mu): the one with Im > 0, and the next modulus after both
        top = [t for t in order[:2] if ev[t].imag > 0] or [order[0]]
        mu = complex(ev[top[0]])
        rest = [t for t in order if abs(ev[t] - mu) > _REAL * mod
                and abs(ev[t] - mu.conjugate()) > _REAL * mod]
        ratio = float(abs(ev[rest[0]]) / mod) if rest else 0.0
        if len(rest) < N - 2:
            return mu, 1.0, None, (f"the leading pair mu = {mu:.6g} is not simple: no unique "
                                   "leading eigenvector to start from")
    else:
        ratio = float(abs(ev[order[1]]) / mod) if N > 1 else 0.0
    if ratio > 1 - _GAP:
        kind = f"pair mu = {mu:.6g}, conj(mu)" if pair else f"eigenvalue mu = {mu.real:.10g}"
        return mu, ratio, None, (f"the leading {kind} is not strictly dominant (|mu_2|/|mu| = "
                                 f"{ratio:.10g}): no unique leading eigenvector to start from")
    if pair:
        v = W[:, top[0]] / np.linalg.norm(W[:, top[0]])
        return mu, ratio, v, (f"complex, simple leading pair mu = {mu:.10g} and its "
                              f"conjugate, |mu_3|/|mu| = {ratio:.3g}")
    v = np.real(W[:, order[0]])
    v = v / np.linalg.norm(v)
    return complex(mu.real, 0.0), ratio, v, (f"real, simple leading eigenvalue mu = "
                                             f"{mu.real:.10g}, |mu_2|/|mu| = {ratio:.3g}")


def cycle_crossing(gs: GraphSet, cycle: Any, *, hi: float | None = None, grid: int = 400
                   ) -> float | None:
    """The smallest ``h`` found with ``rho(Pi(h)) >= 1`` along a DT cycle (float).

    A scan of ``grid`` points over ``(0, hi]`` finds the first point where the cycle's
    spectral radius reaches 1, then bisection refines it to about 1e-13 relative.

    Parameters
    ----------
    gs : GraphSet
    cycle : iterable of ``("DT", graph)`` steps
    hi : float, optional
        Upper end of the scan; default twice the largest single-mode limit
        ``max_s min_i 2 Re(lambda_i) / |lambda_i|^2``.
    grid : int

    Returns
    -------
    float or None
        None when ``rho(Pi(h)) < 1`` on the whole scan.

    Examples
    --------
    >>> gs = GraphSet.example("path-3")                       # h_nec = 2/3
    >>> round(cycle_crossing(gs, [("DT", "P3")]), 10)
    0.6666666667
    """
    _, idx = _dt_indices(gs, cycle)
    lrats = _float_lrat(gs)
    if hi is None:
        lims = []
        for L in lrats:
            ev = np.linalg.eigvals(L)
            ev = ev[np.abs(ev) > 1e-12]
            lims.append(min(2 * z.real / abs(z) ** 2 for z in ev) if len(ev) else 1.0)
        hi = 2.0 * max(max(lims), 1e-12)
    prev = 0.0
    for k in range(1, grid + 1):
        h = hi * k / grid
        if _radius(lrats, idx, h) >= 1:
            a, b = prev, h
            for _ in range(200):
                mid = 0.5 * (a + b)
                if _radius(lrats, idx, mid) >= 1:
                    b = mid
                else:
                    a = mid
                if b - a <= 1e-13 * b:
                    break
            return float(b)
        prev = h
    return None


@dataclass(frozen=True)
class PolytopeAttempt:
    """One build of an invariant polytope at one ``h`` (float growth and exact rounding).

    Attributes
    ----------
    h : Fraction
    certificate : PolytopeCertificate or None
        Present only when its exact check passed.
    reason : str
        What was proved, or why there is no certificate.
    vertices, generations, lps : int
        Work: the vertices kept, the generations grown, the LPs solved (growth and rounding).
    rho : float
        ``rho(Pi(h))^(1/k)`` in floats (the scaling of the maps).
    lam : float or None
        The certificate's ``lambda`` (float), when there is one.
    seconds : float
    """

    h: Fraction
    certificate: PolytopeCertificate | None = field(repr=False)
    reason: str
    vertices: int = 0
    generations: int = 0
    lps: int = 0
    rho: float = math.nan
    lam: float | None = None
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"h": fraction_str(self.h), "h_float": float(self.h),
                "certified": self.certificate is not None, "reason": self.reason,
                "vertices": self.vertices, "generations": self.generations, "lps": self.lps,
                "rho": self.rho, "lambda": self.lam, "seconds": self.seconds}


def build_polytope(
    gs: GraphSet,
    h: object,
    cycle: Any,
    *,
    max_vertices: int = 1000,
    max_generations: int = 60,
    max_lps: int = 20000,
    tol: float = 1e-10,
    bits: int = 40,
    prune: bool = True,
    margin: float = 0.9,
    max_complex_vertices: int | None = None,
) -> PolytopeAttempt:
    """Grow an invariant polytope from a candidate cycle at ``h`` and round it exactly.

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
        Read exactly; the certificate is for this ``h``.
    cycle : iterable of ``("DT", graph)`` steps
        The candidate spectrum-maximizing cycle (first step first).
    max_vertices, max_generations, max_lps : int
        Work budget of the float growth (no wall clock): vertices held, generations grown,
        membership tests (each one LP, whether a facet bound, a warm simplex or HiGHS from
        scratch answers it; the exact step solves none).
    tol : float
        An image of scaled norm ``<= 1 + tol`` is taken as inside (the exact step accounts
        for it: its unscaled coefficient sum is ``<= lambda_f (1 + tol)``).
    bits : int
        Vertices are rounded to dyadic rationals with ``bits`` significant bits.
    prune : bool
        Once the polytope is invariant, drop the vertices found strictly inside the polytope
        of the others (one membership test each; the polytope is the same set, the
        certificate smaller and its check, quadratic in the vertices, faster).
    margin : float
        The maps are scaled by ``lambda_f = r + margin (1 - r)``, between the cycle's growth
        per step ``r = rho(Pi(h))^(1/k)`` and 1. ``margin = 0`` is Guglielmi and Protasov's
        scaling (the orbit on the boundary: an extremal norm, found only when the cycle is a
        dominant spectrum-maximizing product); a positive margin lets every scaled product
        contract by ``r / lambda_f``, so the growth also ends where other products come
        close to the cycle - further below the crossing, the more so. Any ``lambda_f < 1``
        proves the claim; the rest ``(1 - margin)(1 - r)`` is the room for the rounding
        (default 0.9: on a 10-agent set of relabelled digraph copies the polytope at
        ``h = h_cross (1 - 2e-3)`` closed with 1698 vertices, with 1894 at margin 0.5 and
        not within 6000 at margin 0; nearer the crossing the margin changes little).

    max_complex_vertices : int, optional
        The vertex budget when the cycle's leading eigenvalue is a complex pair (a balanced
        complex polytope; default ``max_vertices``). Its memberships are SOCPs, about 10-20
        times an LP's cost at a few hundred vertices, and the complex polytopes that close are
        small (6-160 vertices on the rings of benchmarks/bench_exact_limit.py), so the ladder
        gives them a smaller budget.

    Returns
    -------
    PolytopeAttempt
        With the certificate (exactly checked) or the reason there is none.

    Examples
    --------
    A random directed pair whose limit is the crossing of the cycle G1 G2 G2 (about 0.6045822):

    >>> from lmicons import random_graph_set
    >>> gs = random_graph_set("random-directed", 4, 2, p="0.3", weights=[1, 2], seed=6)
    >>> a = build_polytope(gs, "0.6045", [("DT", "G1"), ("DT", "G2"), ("DT", "G2")])
    >>> a.certificate.check().valid, a.vertices, a.lam < 1
    (True, 4, True)

    Notes
    -----
    Cost: one membership test per image of a new vertex (``m`` per vertex) and one per vertex
    for the pruning, each an LP with ``2 M`` columns and ``N`` rows warm started from a stored
    facet: ``O(N M)`` per simplex pivot, a few pivots (none when a facet bound decides it);
    then ``M m`` exact ``N x N`` solves, and the certificate's check, which is
    ``O(m M^2)`` rational operations on its dense ``M x M`` coefficient rows and dominates
    from a few hundred vertices on (on a 10-agent set with 1574 vertices: growth and
    rounding 10 s, the check 27 s of CPU). Termination needs a dominant spectrum-maximizing
    cycle (Guglielmi-Protasov); otherwise a budget ends it.
    """
    t0 = time.perf_counter()
    hq = _to_level(h, "h")
    steps, idx = _dt_indices(gs, cycle)

    def fail(why: str, **kw: Any) -> PolytopeAttempt:
        return PolytopeAttempt(hq, None, why, seconds=time.perf_counter() - t0, **kw)

    mu, _, v0, why = leading_eigenvalue(gs, hq, steps)
    k = len(idx)
    r = abs(mu) ** (1.0 / k)
    if v0 is None:
        return fail(why, rho=r)
    if r >= 1:
        return fail(f"rho(Pi(h))^(1/{k}) = {r:.12g} >= 1: the cycle does not converge at h, "
                    "so no certificate exists", rho=r)
    lrats = _float_lrat(gs)
    N = gs.dim
    if not 0 <= margin < 1:
        raise ArgumentError(f"margin must be in [0, 1), got {margin}")
    cplx = bool(np.iscomplexobj(v0))
    if cplx and max_complex_vertices is not None:
        max_vertices = min(max_vertices, max_complex_vertices)
    A = [np.eye(N) - float(hq) * L for L in lrats]
    scale = r + margin * (1 - r)
    B = [a / scale for a in A]
    growth = Growth(B, max_vertices=max_vertices, max_generations=max_generations,
                    max_lps=max_lps, tol=tol, complex=cplx)
    start = orbit(B, idx, v0)
    if cplx:
        # the maps are real: the conjugate orbit belongs to conj(mu); with it the polytope
        # is its own conjugate, which a real extremal norm can always be taken to be
        start += orbit(B, idx, v0.conj())
    # the orbit in a common invariant subspace of the maps (e.g. one eigenvector of a single
    # map, or agents that some subgraph never hears): small vectors across its complement,
    # whose orbits decay into the polytope when the cycle is dominant (the extra vertices of
    # Mejstrik's algorithm), added at the start, so that the vertices span and every
    # membership test has a warm basis (without one each is a HiGHS solve from scratch:
    # 17 ms instead of about 1 at 1200 vertices in dimension 10)
    more = _across_invariant_span(B, start, N)
    extra = len(more)
    status = growth.grow(growth.add(start + more))
    if status is None and complement(growth.poly.V, N).shape[1]:
        # what the subspace test missed (rounding): the same after the growth
        scale = 1e-2 * float(np.min(np.linalg.norm(growth.poly.V, axis=0)))
        more = [scale * u for u in complement(growth.poly.V, N).T]
        extra += len(more)
        status = growth.grow(growth.add(more))
    if status is not None:
        return fail(f"no invariant polytope within the budget: {status}",
                    generations=growth.generations, lps=growth.lps, rho=r)
    grown = growth.poly.M
    if prune:
        growth.prune()
    gens, lps = growth.generations, growth.lps
    Vf = growth.poly.V.copy()
    M = Vf.shape[1]
    if np.linalg.matrix_rank(Vf) < N:
        return fail(f"the invariant polytope spans only {np.linalg.matrix_rank(Vf)} of {N} "
                    "dimensions (a common invariant subspace): its gauge is not a norm",
                    vertices=M, generations=gens, lps=lps, rho=r)
    # exact step: dyadic vertices, exact maps, every membership re-solved exactly on the
    # support the float growth found for it (no LP or SOCP is solved again)
    ex = exact_step(gs, hq, Vf, growth.reps, bits)
    stats = {"vertices": M, "generations": gens, "lps": lps, "rho": r}
    if isinstance(ex, str):
        return fail(ex, **stats)
    lam = round_up(float_above(ex.worst), 12)
    if lam >= 1:
        return fail(f"the largest exact coefficient sum is {float(ex.worst):.15g}: no room "
                    "below 1 after rounding (build further below the crossing)", **stats)
    how = ((f"balanced complex polytope (Guglielmi-Wirth-Zennaro) from the cycle's leading "
            f"eigenvectors (a complex pair), {M} complex vertices" if cplx else
            f"invariant polytope (Guglielmi-Protasov) from the cycle's leading eigenvector, "
            f"{M} vertices")
           + (f" ({extra} added across a common invariant subspace)" if extra else "")
           + (f" ({growth.dropped} of the {grown} grown dropped as interior)"
              if growth.dropped else "")
           + f", {gens} generations, {lps} membership tests "
           f"({work_summary(growth.poly.counts)}); "
           f"dyadic vertices ({bits} bits), "
           f"memberships re-solved exactly on the supports the float growth found"
           + (f" ({ex.completed} degenerate supports completed to a basis of vertices)"
              if ex.completed else "")
           + (f" ({ex.fallback} on a fixed basis of vertices)" if ex.fallback else ""))
    cert = _certificate(gs, hq, lam, ex, steps, how)
    chk = cert.check()
    if not chk.valid:
        return fail(f"the rounded polytope fails its exact check: {chk.reason}", **stats)
    return PolytopeAttempt(hq, cert, f"certified: {chk.reason}", M, gens, lps, r, float(lam),
                           time.perf_counter() - t0)


def _across_invariant_span(B: Sequence[np.ndarray], start: Sequence[np.ndarray], N: int
                           ) -> list[np.ndarray]:
    """Small vectors spanning the complement of the smallest subspace that contains
    ``start`` and is invariant under every map (none when that is the whole space)."""
    S = np.column_stack(list(start))
    d = 0
    while True:
        Y = np.hstack([S] + [b @ S for b in B])
        U, sv, _ = np.linalg.svd(Y, full_matrices=False)
        rank = int(np.sum(sv > 1e-9 * sv[0])) if len(sv) and sv[0] > 0 else 0
        if rank >= N:
            return []
        if rank == d:
            break
        S, d = U[:, :rank], rank
    scale = 1e-2 * float(np.min(np.linalg.norm(np.column_stack(list(start)), axis=0)))
    return [scale * u for u in complement(S, N).T]


def _certificate(gs: GraphSet, h: Fraction, lam: Fraction, ex: ExactPolytope, steps: tuple,
                 how: str) -> PolytopeCertificate | ComplexPolytopeCertificate:
    """The certificate of the exact data: the real kind (dense rows) or the complex one."""
    M = len(ex.re)
    if ex.im is None:
        coeffs = []
        for name, rows in ex.rows.items():
            dense = []
            for row in rows:
                c = [Fraction(0)] * M
                for k, a, _ in row:
                    c[k] = a
                dense.append(tuple(c))
            coeffs.append((name, tuple(dense)))
        return PolytopeCertificate(gs, h, lam, tuple(tuple(v) for v in ex.re), tuple(coeffs),
                                   cycle=steps, method=how, created=now())
    verts = tuple(tuple(zip(vr, vi, strict=True)) for vr, vi in zip(ex.re, ex.im, strict=True))
    coeffs_c = tuple((name, tuple(tuple((k, (a, b)) for k, a, b in row) for row in rows))
                     for name, rows in ex.rows.items())
    return ComplexPolytopeCertificate(gs, h, lam, verts, coeffs_c, cycle=steps, method=how,
                                      created=now())


def polytope_certificate(gs: GraphSet, h: object, cycle: Any, **options: Any
                         ) -> tuple[PolytopeCertificate | None, str]:
    """An exactly checked invariant-polytope certificate at ``h`` grown from ``cycle``.

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
    cycle : iterable of ``("DT", graph)`` steps
        The candidate spectrum-maximizing cycle.
    **options
        ``max_vertices``, ``max_generations``, ``max_lps``, ``tol``, ``bits``, ``prune``,
        ``margin`` (:func:`build_polytope`). The search's own options ``max_attempts`` and
        ``widen`` (:func:`lmicons.search.polytope.max_h_polytope`) are accepted and unused
        (one build at ``h``), so that one budget serves both.

    Returns
    -------
    (PolytopeCertificate or None, str)
        The certificate (its check passed) or None, and the reason.

    Examples
    --------
    A directed ring's DT map has a complex leading pair: a balanced complex polytope.

    >>> ring = GraphSet.example("directed-ring-6")
    >>> cert, why = polytope_certificate(ring, "0.5", [("DT", "ring")], max_attempts=2)
    >>> type(cert).__name__, cert.check().valid
    ('ComplexPolytopeCertificate', True)
    """
    options = {k: v for k, v in options.items() if k not in _SEARCH_OPTIONS}
    a = build_polytope(gs, h, cycle, **options)
    return a.certificate, a.reason
