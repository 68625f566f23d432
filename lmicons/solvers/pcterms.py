"""The path-complete conditions in numbers: edge matrices, own levels, normalizers.

A tuple of pieces ``P_u`` (one per node of a labelled graph, orthonormal basis, stacked as an
array of shape ``(nodes, N, N)``) certifies at ``(h, kappa)`` when every piece is positive
definite and every edge ``(u, v, s)`` has ``E_e = kappa P_u - A_s^T P_v A_s > 0`` with
``A_s = I - h Lbar_s``. Divided by ``h`` (as :mod:`lmicons.solvers.lmi` divides the CQLF's DT
blocks) the edge block is affine in the parameters ``c = (kappa - 1) / h``, ``b = 1 / h``
and ``h``::

    E_e / h = c P_u + b (P_u - P_v) + Lbar_s^T P_v + P_v Lbar_s - h Lbar_s^T P_v Lbar_s

(the ``b`` term vanishes on self-loops: order 0 is the CQLF model). For fixed pieces
``E_e(h) = (kappa P_u - P_v) + h F_v - h^2 G_v`` is concave in ``h`` (``G_v >= 0``), so the set
of ``h`` a tuple certifies is an interval; its upper end is the tuple's own level
(:func:`own_h_pieces`), the smallest DT factor at fixed ``h`` its own rate
(:func:`own_kappa_pieces`).

The cvxpy model (:class:`lmicons.solvers.pclmi.PathCompleteProblem`) and the first-order solver
(:mod:`lmicons.solvers.pcfirstorder`) both build on these; this module imports neither.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import scipy.linalg as sla

from .lmi import _sym

__all__ = ["NumEdge", "largest_ok", "edge_terms", "normalizers", "own_h_pieces", "own_kappa_pieces",
           "pieces_condition"]

NumEdge = tuple[int, int, int]   # (u, v, index of the mode)


# ---------------------------------------------------------------------------- numerics
def _chol_ok(X: np.ndarray, margin: float = 0.0) -> bool:
    """Whether ``X`` (less ``margin ||X||_2 I``) has a Cholesky factor: a float screen only."""
    try:
        if margin > 0:
            X = X - margin * float(np.linalg.norm(X, 2)) * np.eye(X.shape[0])
        np.linalg.cholesky(X)
        return True
    except np.linalg.LinAlgError:
        return False


def largest_ok(ok: Callable[[float], bool], start: float, hi: float, *, rtol: float = 1e-12,
               floor: float = 1e-15, max_halvings: int = 60) -> float:
    """The end of the interval ``{h in [start, hi]: ok(h)}`` (``ok(start)`` holds): a scan up
    from ``start`` by steps growing 4x (the first ``max(1e-6 |start|, floor)``), then
    bisection until the bracket is within ``rtol max(|end|, floor)`` (at most
    ``max_halvings`` halvings).

    A float estimate of a candidate's own level (its exact check comes later); shared by the
    path-complete, dwell and polynomial candidates.

    Examples
    --------
    >>> round(largest_ok(lambda h: h * h <= 2.0, 0.5, 10.0), 9)
    1.414213562
    >>> largest_ok(lambda h: True, 0.5, 3.0)
    3.0
    """
    good, step, bad = start, max(1e-6 * abs(start), floor), None
    while good + step < hi:
        if ok(good + step):
            good += step
            step *= 4
        else:
            bad = good + step
            break
    if bad is None:
        if ok(hi):
            return hi
        bad = hi
    for _ in range(max_halvings):
        if bad - good <= rtol * max(abs(bad), floor):
            break
        mid = 0.5 * (good + bad)
        if ok(mid):
            good = mid
        else:
            bad = mid
    return good


def pieces_condition(Ps: np.ndarray) -> float:
    """``max_u lambda_max(P_u) / min_u lambda_min(P_u)``: the condition number of the
    block-diagonal of the pieces (``inf`` when some piece is not positive definite).

    Examples
    --------
    >>> pieces_condition(np.stack([np.eye(2), 4 * np.eye(2)]))
    4.0
    """
    lo, hi = math.inf, 0.0
    for P in Ps:
        w = np.linalg.eigvalsh(_sym(P))
        lo, hi = min(lo, float(w[0])), max(hi, float(w[-1]))
    return hi / lo if lo > 0 else math.inf


def edge_terms(Ps: np.ndarray, lbars: Sequence[np.ndarray], edges: Sequence[NumEdge],
               kappa: float = 1.0) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``(C0, C1, C2)`` per edge with ``E_e(h) = C0 + h C1 - h^2 C2``:
    ``C0 = kappa P_u - P_v``, ``C1 = Lbar_s^T P_v + P_v Lbar_s``, ``C2 = Lbar_s^T P_v Lbar_s``.

    Examples
    --------
    >>> C0, C1, C2 = edge_terms(np.stack([np.eye(1)]), [np.array([[3.0]])], [(0, 0, 0)])[0]
    >>> C0.tolist(), C1.tolist(), C2.tolist()
    ([[0.0]], [[6.0]], [[9.0]])
    """
    shared: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
    out = []
    for u, v, s in edges:
        if (v, s) not in shared:
            L, P = lbars[s], Ps[v]
            LtP = L.T @ P
            shared[(v, s)] = (_sym(LtP + LtP.T), _sym(LtP @ L))
        C1, C2 = shared[(v, s)]
        out.append((_sym(kappa * Ps[u] - Ps[v]), C1, C2))
    return out


def own_h_pieces(Ps: np.ndarray, lbars: Sequence[np.ndarray], edges: Sequence[NumEdge], *,
                 kappa: float = 1.0, near: float | None = None, hi: float) -> float:
    """The upper end of the interval of ``h`` in ``(0, hi]`` at which the pieces certify
    (every piece and every edge matrix numerically positive definite: Cholesky).

    Parameters
    ----------
    Ps : numpy.ndarray
        Pieces, shape ``(nodes, N, N)``, orthonormal basis.
    lbars : sequence of numpy.ndarray
        Reduced generators (the same units as ``hi``).
    edges : sequence of (u, v, s)
        ``s`` indexes ``lbars``.
    kappa : float
        The DT factor of the edge conditions.
    near : float, optional
        A level inside the interval if known (the level a solve was posed at): the search
        scans up from it. Otherwise (or if it is not inside) a point inside is sought first
        by golden-section search on the concave ``min_e lambda_min(E_e(h))``.
    hi : float
        The largest ``h`` of interest (returned when the pieces certify it).

    Returns
    -------
    float
        ``-inf`` when the pieces certify no ``h`` in ``(0, hi]``.

    Examples
    --------
    >>> Lb = [np.array([[1.0, 0.0], [0.0, 3.0]])]
    >>> round(own_h_pieces(np.stack([np.eye(2)]), Lb, [(0, 0, 0)], hi=10.0), 9)   # 2/3
    0.666666667

    Notes
    -----
    The set is an interval because each ``E_e(h)`` is concave in ``h``. Scan up from the
    inner point by steps growing 4x, then bisection to ``1e-12`` relative: 30-60 tests of
    ``E`` Cholesky factorizations, ``O(E N^3)`` each.
    """
    if not all(_chol_ok(_sym(P)) for P in Ps):
        return -math.inf
    terms = edge_terms(Ps, lbars, edges, kappa)
    scales = [max(float(np.linalg.norm(C0, 2)) + float(np.linalg.norm(C1, 2)) * hi
                  + float(np.linalg.norm(C2, 2)) * hi * hi, 1e-300) for C0, C1, C2 in terms]
    order = list(range(len(terms)))

    def ok(h: float) -> bool:
        for j, i in enumerate(order):
            C0, C1, C2 = terms[i]
            if not _chol_ok(C0 + h * C1 - (h * h) * C2):
                order.insert(0, order.pop(j))   # test the last failing edge first next time
                return False
        return True

    def g(h: float) -> float:
        return min(float(np.linalg.eigvalsh(C0 + h * C1 - (h * h) * C2)[0]) / sc
                   for (C0, C1, C2), sc in zip(terms, scales, strict=True))

    start = near if near is not None and 0 < near <= hi and ok(near) else None
    if start is None:
        # golden section on the concave g over (0, hi], stopping at the first positive value
        a, b = 0.0, hi
        r = (math.sqrt(5) - 1) / 2
        x1, x2 = b - r * (b - a), a + r * (b - a)
        g1, g2 = g(x1), g(x2)
        for _ in range(60):
            if max(g1, g2) > 0:
                break
            if g1 < g2:
                a, x1, g1 = x1, x2, g2
                x2 = a + r * (b - a)
                g2 = g(x2)
            else:
                b, x2, g2 = x2, x1, g1
                x1 = b - r * (b - a)
                g1 = g(x1)
        cand = x1 if g1 >= g2 else x2
        if not (max(g1, g2) > 0 and ok(cand)):
            return -math.inf
        start = cand
    return largest_ok(ok, start, hi)


def own_kappa_pieces(Ps: np.ndarray, lbars: Sequence[np.ndarray], edges: Sequence[NumEdge],
                     h: float) -> float:
    """The smallest DT factor the pieces certify at ``h``:
    ``max_e lambda_max(A_s^T P_v A_s, P_u)`` (``inf`` if some piece is not positive definite).

    Examples
    --------
    >>> Lb = [np.array([[1.0, 0.0], [0.0, 3.0]])]
    >>> round(own_kappa_pieces(np.stack([np.eye(2)]), Lb, [(0, 0, 0)], 0.6), 12)  # 0.8^2
    0.64
    """
    if not all(_chol_ok(_sym(P)) for P in Ps):
        return math.inf
    k = Ps.shape[1]
    out = 0.0
    done: dict[tuple[int, int], np.ndarray] = {}
    for u, v, s in edges:
        if (v, s) not in done:
            A = np.eye(k) - h * lbars[s]
            done[(v, s)] = _sym(A.T @ Ps[v] @ A)
        try:
            w = sla.eigh(done[(v, s)], _sym(Ps[u]), eigvals_only=True,
                         subset_by_index=[k - 1, k - 1])
        except (np.linalg.LinAlgError, ValueError):
            return math.inf
        out = max(out, float(w[0]))
    return out


def normalizers(Ps: np.ndarray, lbars: Sequence[np.ndarray], edges: Sequence[NumEdge], *,
                h: float, kappa: float, d_level: dict[str, float], floor: float = 1e-3
                ) -> tuple[list[np.ndarray], bool]:
    """Scaled Dinkelbach normalizers of the edge blocks at a previous iterate ``Ps``.

    The edge block (divided by ``h``) is ``B_e = c P_u + b (P_u - P_v) + F_v - h G_v`` with
    ``c = (kappa - 1) / h``, ``b = 1 / h``. Moving the searched level ``theta`` moves
    ``(h, c, b)``; the normalizer is ``-dB_e / dtheta`` at ``Ps``, made positive
    semidefinite (its eigenvalues raised to ``floor`` times the largest, which keeps
    directions along which the level does not hurt in the margin). On a self-loop
    (``P_u = P_v``) with ``theta = h`` it is ``G_v``, the CQLF's normalizer.

    Parameters
    ----------
    Ps : numpy.ndarray
        Previous pieces (any units consistent with ``lbars`` and ``h``).
    lbars, edges
        As for :func:`own_h_pieces`.
    h, kappa : float
        Current levels.
    d_level : dict
        ``"h"`` and/or ``"c"``: derivatives of ``h`` and ``c`` with respect to the level.
    floor : float
        Relative eigenvalue floor.

    Returns
    -------
    (list of numpy.ndarray, bool)
        One normalizer per edge (unscaled), and whether any of them moves with the level.
    """
    dh = d_level.get("h", 0.0)
    dc = d_level.get("c", 0.0) + (-(kappa - 1.0) / (h * h)) * dh
    db = -dh / (h * h)
    out = []
    moving = dh != 0 or dc != 0
    for u, v, s in edges:
        L = lbars[s]
        N = -dc * Ps[u]
        if u != v and db != 0:
            N = N - db * (Ps[u] - Ps[v])
        if dh != 0:
            N = N + dh * (L.T @ Ps[v] @ L)
        N = _sym(N)
        w, U = np.linalg.eigh(N)
        top = float(w[-1])
        if top <= 0:
            N = np.eye(N.shape[0]) * max(abs(float(w[0])), 1e-300) * floor
        elif float(w[0]) < floor * top:
            N = (U * np.maximum(w, floor * top)) @ U.T
        out.append(_sym(N))
    return out, moving


def _normalized(Ps: np.ndarray) -> np.ndarray:
    Ps = np.stack([_sym(P) for P in Ps])
    tot = float(sum(np.trace(P) for P in Ps))
    return Ps * (Ps.shape[0] * Ps.shape[1] / tot)
