"""The path-complete LMIs: the cvxpy model (its numbers, edge matrices and own levels: pcterms).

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

:class:`PathCompleteProblem` declares once per graph set and graph

    maximise t  subject to  E_e / h >= t N_e  (every edge),  P_u >= t N_u  (every node),
                            sum_u trace(P_u) = nodes * N,

with cvxpy Parameters for ``c``, ``b``, ``h`` and the normalizers (DPP), generators scaled by
``sigma = max_s ||Lbar_s||``, solved through :func:`lmicons.solvers.lmi.solve_sdp` (Clarabel).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import cvxpy as cp
import numpy as np

from .firstorder import FO_CROSSOVER
from .lmi import SolveOutcome, _sym, solve_sdp
from .pcfirstorder import FirstOrderPathComplete
from .pcterms import (
    NumEdge,
    _normalized,
    edge_terms,
    normalizers,
    own_h_pieces,
    own_kappa_pieces,
    pieces_condition,
)

#: below :data:`lmicons.solvers.firstorder.FO_CROSSOVER` agents, ``solver="auto"`` takes Clarabel
# while
#: ``edges (n - 1)^2`` stays within this (measured: order 3 on 20 agents with 3 graphs,
#: 81 edges of 19 x 19, solves in 5-20 s each and takes the ring-with-chords bracket from
#: 5.4% to 3.7%; above it a solve costs minutes)
CLARABEL_MAX_EDGE_WORK = 30_000

__all__ = ["PathCompleteProblem", "edge_terms", "make_pc_problem", "normalizers",
           "own_h_pieces", "own_kappa_pieces", "pieces_condition"]


# ---------------------------------------------------------------------------- the model
class PathCompleteProblem:
    """The path-complete margin problem for a graph set and a labelled graph (Clarabel).

    Parameters
    ----------
    lbars : sequence of numpy.ndarray
        Reduced generators ``Lbar_s`` (orthonormal basis).
    nodes : int
        Number of nodes (pieces).
    edges : sequence of (u, v, s)
        ``s`` indexes ``lbars``.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.proofs.pathcomplete import de_bruijn
    >>> from lmicons.model.subspace import orthonormal_reduced
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> g = de_bruijn(gs.graph_names, 1)
    >>> idx = {s: i for i, s in enumerate(gs.graph_names)}
    >>> prob = PathCompleteProblem(orthonormal_reduced(gs), len(g.nodes),
    ...                            [(u, v, idx[s]) for u, v, s in g.edges])
    >>> out = prob.solve(h=0.7)
    >>> out.status, out.margin > 0, out.P.shape
    ('optimal', True, (2, 4, 4))

    Notes
    -----
    ``nodes`` symmetric ``N x N`` variables and ``edges + nodes`` PSD blocks of size ``N``:
    the interior-point cost grows much faster than the number of edges. Measured
    (benchmarks/bench_pathcomplete.py, load 2-6 on 2 cores), a whole rung of 5 solves at De
    Bruijn order 3: 5 s at n = 10 and 19 s at n = 15 (m = 3), 9 s at n = 20 and 124 s at
    n = 30 (m = 2); order 4, n = 10, m = 3: 33-45 s. The first solve includes cvxpy's
    compilation (about 10 s for 81 edges at n = 10). Above that, the first-order solver
    (:mod:`lmicons.solvers.pcfirstorder`).
    """

    label = "path-complete SDP (Clarabel, cvxpy)"
    #: eigenvalue floor of the Dinkelbach normalizers (relative); 1e-3 and 1e-1 took 12 and
    #: 11 solves from the same start on a 10-agent ring with chords (order 3)
    normalizer_floor = 1e-3

    def __init__(self, lbars: Sequence[np.ndarray], nodes: int,
                 edges: Sequence[NumEdge]) -> None:
        lbars = [np.asarray(L, dtype=float) for L in lbars]
        self.k = k = lbars[0].shape[0]
        self.sigma = max(float(np.linalg.norm(L, 2)) for L in lbars) or 1.0
        self.lbars = [L / self.sigma for L in lbars]
        self.nodes, self.edges = int(nodes), [tuple(e) for e in edges]
        self._Ps = [cp.Variable((k, k), symmetric=True) for _ in range(self.nodes)]
        self._t = cp.Variable()
        self._h = cp.Parameter(nonneg=True, value=1.0)
        self._b = cp.Parameter(nonneg=True, value=1.0)
        self._c = cp.Parameter(value=0.0)
        self._NP = [cp.Parameter((k, k), symmetric=True, value=np.eye(k))
                    for _ in range(self.nodes)]
        self._Ne = [cp.Parameter((k, k), symmetric=True, value=np.eye(k)) for _ in self.edges]
        cons = [sum(cp.trace(P) for P in self._Ps) == self.nodes * k]
        cons += [P >> self._t * N for P, N in zip(self._Ps, self._NP, strict=True)]
        for (u, v, s), N in zip(self.edges, self._Ne, strict=True):
            L, Pu, Pv = self.lbars[s], self._Ps[u], self._Ps[v]
            blk = self._c * Pu + L.T @ Pv + Pv @ L - self._h * (L.T @ Pv @ L)
            if u != v:
                blk = blk + self._b * (Pu - Pv)
            cons.append(_sym(blk) >> self._t * N)
        self.problem = cp.Problem(cp.Maximize(self._t), cons)
        self.solves = 0

    def _set_levels(self, h: float | None, kappa: float) -> dict[str, float]:
        if h is None or not h > 0:
            raise ValueError("the edge blocks need h > 0")
        hs = h * self.sigma
        p = {"h": hs, "c": (kappa - 1.0) / hs, "b": 1.0 / hs}
        self._h.value, self._c.value, self._b.value = p["h"], p["c"], p["b"]
        return p

    def blocks(self, Ps: np.ndarray, *, h: float, kappa: float = 1.0) -> list[np.ndarray]:
        """The edge blocks ``E_e / h`` at numeric pieces (scaled units), one per edge."""
        p = self._set_levels(h, kappa)
        out = []
        for u, v, s in self.edges:
            L, Pu, Pv = self.lbars[s], Ps[u], Ps[v]
            blk = p["c"] * Pu + L.T @ Pv + Pv @ L - p["h"] * (L.T @ Pv @ L)
            if u != v:
                blk = blk + p["b"] * (Pu - Pv)
            out.append(_sym(blk))
        return out

    def solve(self, *, h: float | None = None, rho: float = 0.0, kappa: float = 1.0,
              center: np.ndarray | None = None, d_level: dict[str, float] | None = None,
              max_calls: int = 2, coarse: bool = False, p_margin: bool = True) -> SolveOutcome:
        """Solve the margin problem at ``(h, kappa)`` (the engine's interface).

        Parameters
        ----------
        h, kappa : float
            Levels (``rho`` must be 0: no CT blocks in this kind).
        center : numpy.ndarray, optional
            Previous pieces ``(nodes, N, N)``: scaled Dinkelbach normalizers
            (:func:`normalizers`) and ``P_u >= 0``. Without it, ``N = I`` everywhere (and
            ``P_u >= t I`` when ``p_margin``).
        d_level : dict, optional
            Derivatives of ``h`` and ``c`` with respect to the searched level.
        max_calls, coarse
            As for :func:`lmicons.solvers.lmi.solve_sdp`.
        p_margin : bool
            Without ``center``: ``P_u >= t I`` (default) or only ``P_u >= 0``.

        Returns
        -------
        SolveOutcome
            ``P`` the stacked pieces (orthonormal basis, total trace ``nodes * N``).
        """
        if rho:
            raise ValueError("path-complete certificates claim no CT rate (rho must be 0)")
        k = self.k
        p = self._set_levels(h, kappa)
        eye, zero = np.eye(k), np.zeros((k, k))
        if center is None:
            for N in self._NP:
                N.value = eye if p_margin else zero
            for N in self._Ne:
                N.value = eye
        else:
            Pk = _normalized(np.asarray(center, dtype=float))
            d = d_level or {}
            ds = {"h": d.get("h", 0.0) * self.sigma, "c": d.get("c", 0.0) / self.sigma}
            norms, moving = normalizers(Pk, self.lbars, self.edges, h=p["h"], kappa=kappa,
                                        d_level=ds, floor=self.normalizer_floor)
            if not moving:
                norms = [_sym(B) for B in self.blocks(Pk, h=float(h), kappa=kappa)]
            scale = max(float(np.linalg.norm(N, 2)) for N in norms) or 1.0
            for par, N in zip(self._Ne, norms, strict=True):
                par.value = _sym(N) / scale
            for N in self._NP:
                N.value = zero
        t0 = time.perf_counter()
        status, calls = solve_sdp(self.problem, k, max_calls, coarse)
        seconds = time.perf_counter() - t0
        self.solves += calls
        t = self._t.value
        vals = [P.value for P in self._Ps]
        if t is None or any(V is None or not np.all(np.isfinite(V)) for V in vals):
            return SolveOutcome(status, None, None, seconds, calls)
        Ps = np.stack([_sym(np.asarray(V, dtype=float)) for V in vals])
        return SolveOutcome(status, float(t), Ps, seconds, calls)


def make_pc_problem(lbars: Sequence[np.ndarray], nodes: int, edges: Sequence[NumEdge], *,
                    solver: str = "auto", **first_order: Any) -> Any:
    """The path-complete margin problem: Clarabel for small problems, first order above.

    Parameters
    ----------
    lbars, nodes, edges
        As for :class:`PathCompleteProblem`.
    solver : {"auto", "clarabel", "first-order"}
        ``"auto"``: Clarabel while ``n < FO_CROSSOVER = 36`` agents (the CQLF's crossover)
        and ``edges * (n - 1)^2 <= 2 * 10^4`` (De Bruijn order 3: m = 3 up to n = 16, m = 2
        up to n = 36; order 2, m = 3 up to n = 28), the first-order solver
        (:class:`lmicons.solvers.pcfirstorder.FirstOrderPathComplete`) otherwise. Measured on rings
        with chords (m = 2, n = 30): Clarabel order 3 in 132 s reached 1.9% below h_fals,
        the first-order solver 6.3% in 10 s (budget-bound, still climbing).
    **first_order
        Options of the first-order solver (``budget_iters``, ``max_iters``, ``threads``).

    Returns
    -------
    PathCompleteProblem or FirstOrderPathComplete
        Both have ``solve(h=..., kappa=..., center=..., d_level=...) -> SolveOutcome``.

    Raises
    ------
    ValueError
        Unknown ``solver``.

    Examples
    --------
    >>> lb = [np.eye(3)]
    >>> type(make_pc_problem(lb, 1, [(0, 0, 0)])).__name__
    'PathCompleteProblem'
    >>> type(make_pc_problem(lb, 1, [(0, 0, 0)], solver="first-order")).__name__
    'FirstOrderPathComplete'
    """
    if solver not in ("auto", "clarabel", "first-order"):
        raise ValueError(f"solver must be 'auto', 'clarabel' or 'first-order', got {solver!r}")
    N = np.asarray(lbars[0]).shape[0]
    big = N + 1 >= FO_CROSSOVER or len(edges) * N * N > CLARABEL_MAX_EDGE_WORK
    if solver == "first-order" or (solver == "auto" and big):
        return FirstOrderPathComplete(lbars, nodes, edges, **first_order)
    return PathCompleteProblem(lbars, nodes, edges)
