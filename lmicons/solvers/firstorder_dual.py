"""The dual side of the first-order CQLF solver: weights ``Z_s`` that bound ``h`` from above.

:func:`_dual_search` maximises, over the product spectraplex, the smoothed
``lambda_min(-(A(W) - g B(W)))`` by accelerated projected gradient and returns the best weights
as a :class:`DualSearch`: floating point, a proposal. The bound counts only once
:func:`lmicons.search.dualproof.prove_no_cqlf` has proved it exactly. Used by
:meth:`lmicons.solvers.firstorder.FirstOrderCQLF.dual_search` (this module imports it not).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla

from .firstorder_blocks import _Smoother
from .lmi import _sym

__all__ = ["DualSearch"]


def _simplex_projection(v: np.ndarray, total: float = 1.0) -> np.ndarray:
    """Euclidean projection of a vector onto ``{x >= 0, sum x = total}``."""
    u = np.sort(v)[::-1]
    css = np.cumsum(u) - total
    idx = np.arange(1, len(u) + 1)
    cond = u - css / idx > 0
    r = int(idx[cond][-1])
    theta = css[r - 1] / r
    return np.maximum(v - theta, 0.0)


def _spectraplex_projection(Ws: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Projection onto ``{W_s >= 0, sum_s trace W_s = 1}`` (Frobenius norm)."""
    eig = [np.linalg.eigh(_sym(W)) for W in Ws]
    lam = _simplex_projection(np.concatenate([w for w, _ in eig]))
    out, i = [], 0
    for w, U in eig:
        lw = lam[i:i + len(w)]
        i += len(w)
        keep = lw > 0
        out.append((U[:, keep] * lw[keep]) @ U[:, keep].T)
    return out


@dataclass(frozen=True)
class DualSearch:
    """Result of :meth:`FirstOrderCQLF.dual_search` (floating point: a proposal).

    Attributes
    ----------
    h_bound : float or None
        ``h_D(Z) = lambda_max(A(Z), B(Z))`` of the best weights (unscaled ``h``): no CQLF
        exists above it once :func:`lmicons.search.maxh.prove_no_cqlf` has proved it.
    duals : tuple of numpy.ndarray
        The weights ``Z_s >= 0`` (orthonormal basis), one per graph.
    iterations : int
    seconds : float
    """

    h_bound: float | None
    duals: tuple[np.ndarray, ...] = field(repr=False)
    iterations: int = 0
    seconds: float = 0.0


def _dual_level(Ls: Sequence[np.ndarray], Ws: Sequence[np.ndarray]) -> float:
    """``lambda_max(A(W), B(W))`` (scaled units), ``inf`` when ``B`` is not > 0."""
    A = sum(L @ W + W @ L.T for L, W in zip(Ls, Ws, strict=True))
    B = sum(L @ W @ L.T for L, W in zip(Ls, Ws, strict=True))
    try:
        w = sla.eigh(_sym(A), _sym(B), eigvals_only=True, check_finite=False)
    except (np.linalg.LinAlgError, ValueError):
        return math.inf
    v = float(w[-1])
    return v if math.isfinite(v) else math.inf


def _dual_ascent(Ls: Sequence[np.ndarray], g: float, Ws: list[np.ndarray], cap: int,
                 smoother: _Smoother, deadline: float | None, Ci: np.ndarray | None = None
                 ) -> tuple[list[np.ndarray], float, int]:
    """Maximise the smoothed ``lambda_min(-C^{-1} (A(W) - g B(W)) C^{-T})`` over the
    product spectraplex (accelerated projected gradient; ``C = I`` or the Cholesky factor
    of a previous ``B(W_k)``). Returns the best ``W``, its value and the iterations used;
    a positive value means (in floating point) ``h_D(W) < g``."""
    k = Ls[0].shape[0]
    Ci = np.eye(k) if Ci is None else Ci

    def forward(W: Sequence[np.ndarray]) -> np.ndarray:
        S = np.zeros((k, k))
        for L, Z in zip(Ls, W, strict=True):
            LZ = L @ Z
            S += LZ + LZ.T - g * (LZ @ L.T)
        return -_sym(Ci @ S @ Ci.T)

    def grad(U: np.ndarray, w: np.ndarray) -> list[np.ndarray]:
        V = Ci.T @ U                        # E' = C^{-T} E C^{-1} = V diag(w) V^T
        out = []
        for L in Ls:
            LtV = L.T @ V
            F = (LtV * w) @ V.T
            out.append(-_sym(F + F.T - g * ((LtV * w) @ LtV.T)))
        return out

    X0 = forward(Ws)
    size = float(np.linalg.norm(X0, 2)) or 1.0
    lo0 = float(np.linalg.eigvalsh(X0)[0])
    mu = 0.02 * max(abs(lo0), 1e-2 * size)
    lip = size / mu
    x = [W.copy() for W in Ws]
    y = [W.copy() for W in Ws]
    tk = 1.0
    best, best_W = -math.inf, [W.copy() for W in Ws]
    best_s, anchor = -math.inf, [W.copy() for W in Ws]
    g_prev = y_prev = None
    last_gain, halvings, it = 0, 0, 0
    for it in range(1, cap + 1):
        lo, smooth, weights = smoother([forward(y)], mu)
        U, w = weights[0]
        if lo > best:
            if lo > best + 1e-2 * mu:
                last_gain = it
            best, best_W = lo, [Z.copy() for Z in y]
        if not math.isfinite(smooth) or smooth < best_s - 1e-3 * mu:
            y, x, tk, lip, g_prev = ([Z.copy() for Z in anchor], [Z.copy() for Z in anchor],
                                     1.0, 2.0 * lip, None)
            continue
        if smooth > best_s:
            best_s, anchor = smooth, [Z.copy() for Z in y]
        gr = grad(U, w)
        if g_prev is not None:
            num = sum(float(np.vdot(a - b, a - b)) for a, b in zip(gr, g_prev, strict=True))
            den = sum(float(np.vdot(a - b, a - b)) for a, b in zip(y, y_prev, strict=True))
            if den > 0 and num > 0:
                lip = max(0.8 * lip, math.sqrt(num / den))
        g_prev, y_prev = gr, y
        x_new = _spectraplex_projection([Z + G / lip for Z, G in zip(y, gr, strict=True)])
        if sum(float(np.vdot(G, a - b)) for G, a, b in zip(gr, x_new, x, strict=True)) < 0:
            tk = 1.0
        t_next = 0.5 * (1 + math.sqrt(1 + 4 * tk * tk))
        beta = (tk - 1) / t_next
        y = [a + beta * (a - b) for a, b in zip(x_new, x, strict=True)]
        # momentum can leave the cone: keep y feasible
        if beta > 0:
            y = _spectraplex_projection(y)
        x, tk = x_new, t_next
        if it % 10 == 0:
            if best > 0 and it - last_gain >= 20:
                break
            if deadline is not None and time.perf_counter() > deadline:
                break
            if it - last_gain >= 20:
                halvings += 1
                if halvings > 10:
                    break
                mu *= 0.5
                lip *= 2.0
                tk, best_s, last_gain = 1.0, -math.inf, it
                y, x, g_prev = ([Z.copy() for Z in best_W], [Z.copy() for Z in best_W], None)
                anchor = [Z.copy() for Z in best_W]
    return best_W, best, it


def _dual_search(prob: Any, h: float, start: Sequence[np.ndarray] | None,
                 max_iters: int, deadline: float | None) -> DualSearch:
    """The dual search of ``prob`` (a :class:`lmicons.solvers.firstorder.FirstOrderCQLF`: its
    ``k``, ``lbars``, ``sigma``, ``dual_iterations``) at ``h``, warm-started from ``start``
    (internal)."""
    t0 = time.perf_counter()
    k, m = prob.k, len(prob.lbars)
    Ls = prob.lbars
    if start is None:
        Ws = [np.eye(k) / (k * m) for _ in range(m)]
    else:
        Ws = [_sym(np.asarray(Z, dtype=float)) for Z in start]
        tot = sum(float(np.trace(Z)) for Z in Ws) or 1.0
        # mix with a little of the identity: B(W) > 0 and every direction gets a weight
        Ws = _spectraplex_projection([0.9 * Z / tot + 0.1 * np.eye(k) / (k * m) for Z in Ws])
    smoother = _Smoother(1, k)
    target = h * prob.sigma
    # plain ascent at the target level first, then scaled Dinkelbach steps on the dual
    # level h_D(W) = lambda_max(A(W), B(W)): normalised by B(W_k), jump to each W's level
    Ws, _, its = _dual_ascent(Ls, target, Ws, max_iters // 2, smoother, deadline)
    level = _dual_level(Ls, Ws)
    best_W, best_level = Ws, level
    while its < max_iters and best_level > target:
        if deadline is not None and time.perf_counter() > deadline:
            break
        B = sum(L @ W @ L.T for L, W in zip(Ls, best_W, strict=True))
        try:
            C = np.linalg.cholesky(_sym(B))
        except np.linalg.LinAlgError:
            break
        scale = math.sqrt(max(float(np.linalg.norm(B, 2)), 1e-300))
        Ci = sla.solve_triangular(C / scale, np.eye(k), lower=True)
        Ws, val, used = _dual_ascent(Ls, best_level, best_W, min(200, max_iters - its),
                                     smoother, deadline, Ci)
        its += used
        level = _dual_level(Ls, Ws)
        if not level < best_level * (1 - 1e-6):
            break
        best_W, best_level = Ws, level
    prob.dual_iterations += its
    hb = best_level / prob.sigma if math.isfinite(best_level) else None
    return DualSearch(hb, tuple(best_W), its, time.perf_counter() - t0)
