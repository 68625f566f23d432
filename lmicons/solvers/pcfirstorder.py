"""The path-complete margin problem by the first-order method of :mod:`lmicons.solvers.firstorder`.

The variable is a tuple of pieces ``P_u`` (stacked ``(nodes, N, N)``) with
``sum_u trace P_u = nodes * N``; one block per edge,

    M_e(P) = c P_u + b (P_u - P_v) + Lbar_s^T P_v + P_v Lbar_s - h Lbar_s^T P_v Lbar_s

(the edge condition divided by ``h``, as in :mod:`lmicons.solvers.pclmi`), normalized
``X_e = C_e^{-1} M_e C_e^{-T}`` by the plain (``I``) or scaled Dinkelbach normalizers
``N_e = C_e C_e^T`` (:func:`lmicons.solvers.pclmi.normalizers`), plus ``P_u`` itself per node for
plain margins. The smoothed margin ``-mu log sum_e tr exp(-X_e / mu)`` is maximised by the same
accelerated gradient ascent as the CQLF (:class:`lmicons.solvers.firstorder.FirstOrderCQLF`, whose
``_ascend`` this class reuses): the gradient of edge ``e`` lands on the slices ``u`` and ``v``,
so an iteration costs one (partial) eigendecomposition and a few ``N x N`` products per edge,
``O(edges N^3)``, and no ``N^2 x N^2`` object is formed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from .firstorder import FirstOrderCQLF, _block, _Smoother, default_budget
from .lmi import SolveOutcome, _sym
from .pcterms import _normalized, normalizers

__all__ = ["FirstOrderPathComplete", "default_pc_budget"]


def default_pc_budget(n: int, edges: int, m: int) -> int:
    """First-order iterations a whole path-complete search may spend: the CQLF's budget
    (:func:`lmicons.solvers.firstorder.default_budget`) scaled by ``m / edges`` (an iteration costs
    ``edges / m`` times a CQLF iteration), at least 400.

    Examples
    --------
    >>> default_pc_budget(100, 3, 3), default_pc_budget(100, 27, 3)
    (6000, 666)
    """
    return max(400, int(default_budget(n) * m / max(edges, 1)))


@dataclass
class _EdgeBlock:
    """``X = C^{-1} M(P) C^{-T}`` with ``M(P) = a_u P_u + a_v P_v + L^T P_v + P_v L
    - g L^T P_v L`` (``L`` None: ``M(P) = a_u P_u``, a node's own block)."""

    u: int
    v: int
    L: np.ndarray | None
    a_u: float
    a_v: float
    g: float
    Ci: np.ndarray
    K: np.ndarray | None

    def forward(self, Ps: np.ndarray) -> np.ndarray:
        Ci = self.Ci
        X = self.a_u * (Ci @ (Ps[self.u] @ Ci.T))
        if self.K is not None:
            PCt = Ps[self.v] @ Ci.T
            if self.a_v:
                X = X + self.a_v * (Ci @ PCt)
            Y = self.K.T @ PCt
            X = X + Y + Y.T
            if self.g:
                X = X - self.g * (self.K.T @ (Ps[self.v] @ self.K))
        return _sym(X)

    def accumulate(self, grad: np.ndarray, U: np.ndarray, w: np.ndarray) -> None:
        V = self.Ci.T @ U
        Wp = (V * w) @ V.T                    # C^{-T} W C^{-1}
        grad[self.u] += self.a_u * Wp
        if self.K is not None:
            out = self.a_v * Wp if self.a_v else 0.0
            KU = self.K @ U
            LW = (KU * w) @ V.T
            out = out + LW + LW.T
            if self.g:
                out = out - self.g * ((KU * w) @ KU.T)
            grad[self.v] += out


def _edge_block(k: int, u: int, v: int, L: np.ndarray | None, a_u: float, a_v: float,
                g: float, N: np.ndarray | None) -> _EdgeBlock:
    base = _block(k, L, 0.0, 0.0, N)          # the Cholesky inverse and L C^{-T}
    return _EdgeBlock(u, v, L, a_u, a_v, g, base.Ci, base.K)


class FirstOrderPathComplete(FirstOrderCQLF):
    """The path-complete margin problem solved by smoothed eigenvalue ascent (the interface
    of :class:`lmicons.solvers.pclmi.PathCompleteProblem`).

    Parameters
    ----------
    lbars : sequence of numpy.ndarray
        Reduced generators (orthonormal basis).
    nodes : int
    edges : sequence of (u, v, s)
    max_iters : int
        Iterations per solve.
    budget_iters : int, optional
        Iterations over the life of the object (default :func:`default_pc_budget`); a solve
        past it returns ``"solver_error"``.
    threads : int
        BLAS threads (default 1, see :class:`lmicons.solvers.firstorder.FirstOrderCQLF`).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.proofs.pathcomplete import de_bruijn
    >>> from lmicons.model.subspace import orthonormal_reduced
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> g = de_bruijn(gs.graph_names, 1)
    >>> idx = {s: i for i, s in enumerate(gs.graph_names)}
    >>> prob = FirstOrderPathComplete(orthonormal_reduced(gs), len(g.nodes),
    ...                               [(u, v, idx[s]) for u, v, s in g.edges])
    >>> out = prob.solve(h=0.7)
    >>> out.status, out.margin > 0, out.P.shape
    ('optimal', True, (2, 4, 4))

    Notes
    -----
    As for the CQLF: a positive margin makes the pieces a proposal (checked exactly later),
    a non-positive one is no claim (``claims_infeasibility = False``). No dual weights are
    returned (``dt_duals`` is None: no Farkas bound for this kind yet).
    """

    label = "path-complete first-order (smoothed eigenvalue ascent)"
    #: eigenvalue floor of the Dinkelbach normalizers, relative to the largest. Order 1 in
    #: the same work: relabelled-ring-100 0.6583 / 0.6552 / 0.6513 with 1e-3 / 1e-2 / 0.1; a
    #: 30-agent ring with chords started from the first-order CQLF 0.7702 / 0.7703 / 0.7713,
    #: started from Clarabel's (more accurate, at its boundary) 0.7585 / - / 0.7728.
    normalizer_floor = 1e-3

    def __init__(self, lbars: Sequence[np.ndarray], nodes: int,
                 edges: Sequence[tuple[int, int, int]], *, max_iters: int = 400,
                 budget_iters: int | None = None, threads: int = 1) -> None:
        n = np.asarray(lbars[0]).shape[0] + 1
        if budget_iters is None:
            budget_iters = default_pc_budget(n, len(edges), len(lbars))
        super().__init__(lbars, ct=False, dt=True, max_iters=max_iters,
                         budget_iters=budget_iters, threads=threads)
        self.nodes = int(nodes)
        self.edges = [tuple(e) for e in edges]

    def _pc_levels(self, h: float | None, kappa: float) -> dict[str, float]:
        if h is None or not h > 0:
            raise ValueError("the edge blocks need h > 0")
        hs = h * self.sigma
        return {"h": hs, "c": (kappa - 1.0) / hs, "b": 1.0 / hs}

    def _specs(self, p: dict[str, float]) -> list[tuple[int, int, np.ndarray, float, float]]:
        out = []
        for u, v, s in self.edges:
            a_u = p["c"] + (p["b"] if u != v else 0.0)
            a_v = -p["b"] if u != v else 0.0
            out.append((u, v, self.lbars[s], a_u, a_v))
        return out

    def blocks(self, P: np.ndarray, *, h: float | None = None, rho: float = 0.0,
               kappa: float = 1.0) -> list[np.ndarray]:
        """The edge blocks ``M_e`` at numeric pieces (scaled units), one per edge."""
        p = self._pc_levels(h, kappa)
        k = self.k
        return [_edge_block(k, u, v, L, a_u, a_v, p["h"], None).forward(P)
                for u, v, L, a_u, a_v in self._specs(p)]

    def _pc_blocks(self, p: dict[str, float], kappa: float, center: np.ndarray | None,
                   d_level: dict[str, float] | None, p_margin: bool) -> list[_EdgeBlock]:
        k = self.k
        specs = self._specs(p)
        if center is None:
            out = [_edge_block(k, u, v, L, a_u, a_v, p["h"], None)
                   for u, v, L, a_u, a_v in specs]
            if p_margin:
                out += [_edge_block(k, u, u, None, 1.0, 0.0, 0.0, None)
                        for u in range(self.nodes)]
            return out
        Pk = _normalized(np.asarray(center, dtype=float))
        d = d_level or {}
        ds = {"h": d.get("h", 0.0) * self.sigma, "c": d.get("c", 0.0) / self.sigma}
        norms, moving = normalizers(Pk, self.lbars, self.edges, h=p["h"], kappa=kappa,
                                    d_level=ds, floor=self.normalizer_floor)
        if not moving:
            norms = [_edge_block(k, u, v, L, a_u, a_v, p["h"], None).forward(Pk)
                     for u, v, L, a_u, a_v in specs]
        scale = max(float(np.linalg.norm(N, 2)) for N in norms) or 1.0
        return [_edge_block(k, u, v, L, a_u, a_v, p["h"], N / scale)
                for (u, v, L, a_u, a_v), N in zip(specs, norms, strict=True)]

    def _tangent(self, g: np.ndarray) -> np.ndarray:
        mean = float(sum(np.trace(gu) for gu in g)) / (self.nodes * self.k)
        return g - mean * np.eye(self.k)[None, :, :]

    def _dual_value(self, grad: np.ndarray) -> float:
        """Floating-point bound on the margin used to stop early: ``phi(P) <= <grad, P>``
        (the smoothing weights), at most ``nodes N max_u lambda_max(grad_u)`` for pieces
        ``P_u >= 0`` with total trace ``nodes N``."""
        return self.nodes * self.k * max(float(np.linalg.eigvalsh(gu)[-1]) for gu in grad)

    def solve(self, *, h: float | None = None, rho: float = 0.0, kappa: float = 1.0,
              center: np.ndarray | None = None, d_level: dict[str, float] | None = None,
              max_calls: int = 2, coarse: bool = False, p_margin: bool = True,
              max_iters: int | None = None, target: float | None = None) -> SolveOutcome:
        """Maximise the margin at ``(h, kappa)`` (see
        :meth:`lmicons.solvers.pclmi.PathCompleteProblem.solve`; ``max_iters`` and ``target`` as for
        :meth:`lmicons.solvers.firstorder.FirstOrderCQLF.solve`).

        Returns
        -------
        SolveOutcome
            ``P`` the stacked pieces; ``"solver_error"`` when the iteration budget is spent.
        """
        if rho:
            raise ValueError("path-complete certificates claim no CT rate (rho must be 0)")
        t0 = time.perf_counter()
        self.solves += 1
        left = self.budget_iters - self.iterations
        if left <= 0:
            return SolveOutcome("solver_error", None, None, 0.0, 1)
        cap = min(left, int(max_iters or self.max_iters) // (2 if coarse else 1))
        p = self._pc_levels(h, kappa)
        blocks = self._pc_blocks(p, kappa, center, d_level, p_margin and center is None)
        k = self.k
        if self._smoother is None or len(self._smoother.rank) != len(blocks):
            self._smoother = _Smoother(len(blocks), k)
        start = center if center is not None else self._P
        if start is None:
            P = np.stack([np.eye(k)] * self.nodes)
        else:
            P = _normalized(np.asarray(start, dtype=float))
        with threadpool_limits(limits=self.threads, user_api="blas"):
            res = self._ascend(blocks, P, cap, target)    # type: ignore[arg-type]
        self.iterations += res.iterations
        res.seconds = time.perf_counter() - t0
        self.last = res
        Pb = np.stack([_sym(Pu) for Pu in res.extra["P"]])
        self._P = Pb
        value = res.value if math.isfinite(res.value) else None
        return SolveOutcome("optimal" if value is not None else "solver_error", value, Pb,
                            res.seconds, 1)
