"""The dwell-time LMIs in floating point: edge maps, own levels, and the cvxpy model.

A tuple of pieces ``P_u`` (one per node of a switch graph,
:func:`lmicons.model.dwell.dwell_graph`; orthonormal basis, stacked ``(nodes, N, N)``)
certifies at ``h`` when every edge block ``P_u - M_e^T P_v M_e`` and every flow block
``Lbar_g^T P_u + P_u Lbar_g`` is positive definite. The DT maps ``M_e = A_r^k``
(``A_r = I - h Lbar_r``) depend on ``h`` through a polynomial of degree ``k``; the CT maps
``expm(-Lbar_r tau)``, the identity and the flows do not. Unlike a path-complete or CQLF
block, a ``K``-step block is not concave in ``h``: the set of ``h`` a tuple certifies need not
be an interval, so :func:`own_h_dwell` returns the upper end of the stretch that holds the
level a candidate was solved at, and every claim is proved at its own ``h``.

:class:`DwellProblem` declares once per graph set, model and variant

    maximise t  subject to  P_u - M_e^T P_v M_e >= t N_e   (every edge),
                            Lbar_g^T P_u + P_u Lbar_g >= t N_f   (every flow),
                            P_u >= t N_u,   sum_u trace(P_u) = nodes * N,

with the ``h``-dependent congruences as cvxpy Parameters ``(M^T kron M^T)`` acting on
``vec(P_v)`` (DPP: one compilation, re-solved at every ``h``), generators scaled by
``sigma = max_s ||Lbar_s||``, solved through :func:`lmicons.solvers.lmi.solve_sdp` (Clarabel).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ..model.dwell import DwellGraph
from .lmi import SolveOutcome, _sym, solve_sdp
from .pcterms import _chol_ok, largest_ok

__all__ = ["DwellProblem", "NumericGraph", "own_h_dwell", "numeric_graph"]

# relative margin the h-independent blocks (CT edges, identity edges, flows) must keep to
# count: they do not gain from backing off h, so they must survive the 52-bit rounding as is
_FIXED_MARGIN = 1e-9


class NumericGraph:
    """A switch graph with floating-point maps (orthonormal basis, unscaled generators).

    Attributes
    ----------
    nodes : int
    dt_edges : list of (u, v, s, k)
        Edges with the map ``A_s^k`` (``s`` indexes the graphs).
    fixed_edges : list of (u, v, M)
        Edges with an ``h``-independent map ``M`` (CT exponential or identity).
    flows : list of (u, s)
    """

    def __init__(self, graph: DwellGraph, names: Sequence[str],
                 lbars: Sequence[np.ndarray]) -> None:
        index = {g: i for i, g in enumerate(names)}
        self.lbars = [np.asarray(L, dtype=float) for L in lbars]
        self.N = self.lbars[0].shape[0]
        self.nodes = len(graph.nodes)
        self.dt_edges: list[tuple[int, int, int, int]] = []
        self.fixed_edges: list[tuple[int, int, np.ndarray]] = []
        flows_cache: dict[tuple, np.ndarray] = {}
        for u, v, M in graph.edges:
            if M[0] == "A":
                self.dt_edges.append((u, v, index[M[1]], int(M[2])))
            elif M[0] == "E":
                key = (M[1], M[2])
                if key not in flows_cache:
                    flows_cache[key] = sla.expm(-float(M[2]) * self.lbars[index[M[1]]])
                self.fixed_edges.append((u, v, flows_cache[key]))
            else:
                self.fixed_edges.append((u, v, np.eye(self.N)))
        self.flows = [(u, index[g]) for u, g in graph.flows]
        self.powers = sorted({(s, k) for _, _, s, k in self.dt_edges})

    def dt_maps(self, h: float) -> dict[tuple[int, int], np.ndarray]:
        """``A_s(h)^k`` for every ``(s, k)`` the graph uses."""
        out = {}
        for s, k in self.powers:
            out[(s, k)] = np.linalg.matrix_power(np.eye(self.N) - h * self.lbars[s], k)
        return out

    def fixed_blocks(self, Ps: np.ndarray) -> list[np.ndarray]:
        """The ``h``-independent blocks at the pieces (edges, then flows)."""
        out = [_sym(Ps[u] - M.T @ Ps[v] @ M) for u, v, M in self.fixed_edges]
        out += [_sym(self.lbars[s].T @ Ps[u] + Ps[u] @ self.lbars[s]) for u, s in self.flows]
        return out

    def dt_blocks(self, Ps: np.ndarray, h: float) -> list[np.ndarray]:
        maps = self.dt_maps(h)
        cache: dict[tuple[int, int, int], np.ndarray] = {}
        out = []
        for u, v, s, k in self.dt_edges:
            if (v, s, k) not in cache:
                M = maps[(s, k)]
                cache[(v, s, k)] = M.T @ Ps[v] @ M
            out.append(_sym(Ps[u] - cache[(v, s, k)]))
        return out


def numeric_graph(graph: DwellGraph, names: Sequence[str],
                  lbars: Sequence[np.ndarray]) -> NumericGraph:
    """:class:`NumericGraph` of a switch graph."""
    return NumericGraph(graph, names, lbars)


def own_h_dwell(Ps: np.ndarray, ng: NumericGraph, *, near: float | None = None,
                hi: float, grid: int = 48) -> float:
    """The upper end of the stretch of ``h`` in ``(0, hi]`` holding ``near`` (or, without it,
    the highest point of a grid) at which the pieces numerically certify.

    Every piece and every ``h``-independent block must be positive definite with a relative
    margin (:data:`_FIXED_MARGIN`), else nothing is certified; then the ``K``-step and decay
    blocks are tested by Cholesky, scanning up from the start by steps growing 4x and
    bisecting to ``1e-12`` relative.

    Returns
    -------
    float
        ``-inf`` when the pieces certify no ``h`` tried.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.dwell import Dwell, dwell_graph
    >>> gs = GraphSet.example("path-3")                         # undirected: h_nec = 2/3
    >>> g = dwell_graph(gs.graph_names, Dwell(2, ct=False), "dt")
    >>> ng = numeric_graph(g, gs.graph_names, [np.diag([1.0, 3.0])])
    >>> round(own_h_dwell(np.stack([np.eye(2)]), ng, hi=1.0), 9)
    0.666666667
    """
    if not all(_chol_ok(_sym(P)) for P in Ps):
        return -math.inf
    if not all(_chol_ok(B, _FIXED_MARGIN) for B in ng.fixed_blocks(Ps)):
        return -math.inf

    def ok(h: float) -> bool:
        return h > 0 and all(_chol_ok(B) for B in ng.dt_blocks(Ps, h))

    start = near if near is not None and 0 < near <= hi and ok(near) else None
    if start is None:
        pts = [hi * (j + 1) / grid for j in range(grid)]
        good = [p for p in pts if ok(p)]
        if not good:
            return -math.inf
        start = good[-1]
    return largest_ok(ok, start, hi)


def _psd_floor(N: np.ndarray, floor: float) -> np.ndarray:
    w, U = np.linalg.eigh(_sym(N))
    top = float(w[-1])
    if top <= 0:
        return np.zeros_like(N)
    return _sym((U * np.maximum(w, floor * top)) @ U.T)


class DwellProblem:
    """The dwell margin problem for a graph set, a model and a switch-graph variant.

    Parameters
    ----------
    ng : NumericGraph
        The switch graph with its maps (unscaled generators).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.dwell import Dwell, dwell_graph
    >>> from lmicons.model.subspace import orthonormal_reduced
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> g = dwell_graph(gs.graph_names, Dwell(2), "memory")
    >>> prob = DwellProblem(numeric_graph(g, gs.graph_names, orthonormal_reduced(gs)))
    >>> out = prob.solve(h=0.79)                      # above the CQLF limit 0.7507
    >>> out.status, out.margin > 0, out.P.shape
    ('optimal', True, (4, 4, 4))

    Notes
    -----
    ``nodes`` symmetric ``N x N`` variables, one PSD block of size ``N`` per edge, flow and
    node; one ``N^2 x N^2`` parameter per distinct DT map (``2m`` of them). At ``n = 5``,
    ``m = 2`` one solve takes 10-40 ms.
    """

    label = "dwell SDP (Clarabel, cvxpy)"

    def __init__(self, ng: NumericGraph) -> None:
        self.ng = ng
        k = self.k = ng.N
        self.sigma = max(float(np.linalg.norm(L, 2)) for L in ng.lbars) or 1.0
        self._Ps = [cp.Variable((k, k), symmetric=True) for _ in range(ng.nodes)]
        self._t = cp.Variable()
        self._K = {p: cp.Parameter((k * k, k * k), value=np.eye(k * k)) for p in ng.powers}
        self._NP = [cp.Parameter((k, k), symmetric=True, value=np.eye(k))
                    for _ in range(ng.nodes)]
        self._Nd = [cp.Parameter((k, k), symmetric=True, value=np.eye(k)) for _ in ng.dt_edges]
        nfix = len(ng.fixed_edges) + len(ng.flows)
        self._Nf = [cp.Parameter((k, k), symmetric=True, value=np.eye(k)) for _ in range(nfix)]
        cons = [sum(cp.trace(P) for P in self._Ps) == ng.nodes * k]
        cons += [P >> self._t * N for P, N in zip(self._Ps, self._NP, strict=True)]
        conj: dict[tuple[int, int, int], Any] = {}
        for (u, v, s, kk), N in zip(ng.dt_edges, self._Nd, strict=True):
            if (v, s, kk) not in conj:
                conj[(v, s, kk)] = cp.reshape(self._K[(s, kk)] @ cp.vec(self._Ps[v], order="F"),
                                              (k, k), order="F")
            cons.append(_sym(self._Ps[u] - conj[(v, s, kk)]) >> self._t * N)
        fixed = [self._Ps[u] - M.T @ self._Ps[v] @ M for u, v, M in ng.fixed_edges]
        fixed += [(ng.lbars[s].T / self.sigma) @ self._Ps[u]
                  + self._Ps[u] @ (ng.lbars[s] / self.sigma) for u, s in ng.flows]
        cons += [_sym(B) >> self._t * N for B, N in zip(fixed, self._Nf, strict=True)]
        self.problem = cp.Problem(cp.Maximize(self._t), cons)
        self.solves = 0

    def _set_h(self, h: float) -> dict[tuple[int, int], np.ndarray]:
        maps = self.ng.dt_maps(h)
        for p, par in self._K.items():
            M = maps[p]
            par.value = np.kron(M.T, M.T)
        return maps

    def _normalizers(self, Pk: np.ndarray, h: float, maps: dict, floor: float = 1e-3
                     ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Scaled Dinkelbach normalizers at the previous pieces: ``-dB_e/dh`` for the DT
        blocks (made positive semidefinite by an eigenvalue floor), and a multiple of ``I``
        for the blocks that do not move with ``h`` (so that they keep a margin)."""
        ng = self.ng
        dt = []
        for _u, v, s, kk in ng.dt_edges:
            A = np.eye(self.k) - h * ng.lbars[s]
            M = maps[(s, kk)]
            dM = -kk * ng.lbars[s] @ np.linalg.matrix_power(A, kk - 1)
            X = dM.T @ Pk[v] @ M
            dt.append(_psd_floor(X + X.T, floor))
        scale = max((float(np.linalg.norm(N, 2)) for N in dt), default=1.0) or 1.0
        dt = [N / scale for N in dt]
        fixed = [0.1 * np.eye(self.k)] * (len(ng.fixed_edges) + len(ng.flows))
        return dt, fixed

    def solve(self, *, h: float | None = None, rho: float = 0.0, kappa: float = 1.0,
              center: np.ndarray | None = None, d_level: dict[str, float] | None = None,
              max_calls: int = 2, coarse: bool = False, p_margin: bool = True) -> SolveOutcome:
        """Solve the margin problem at ``h`` (the engine's interface).

        Parameters
        ----------
        h : float
            The level (``rho`` must be 0 and ``kappa`` 1: consensus only).
        center : numpy.ndarray, optional
            Previous pieces: scaled Dinkelbach normalizers and ``P_u >= 0``. Without it,
            ``N = I`` everywhere (``P_u >= t I`` when ``p_margin``).
        d_level, max_calls, coarse
            As for :meth:`lmicons.solvers.pclmi.PathCompleteProblem.solve`.

        Returns
        -------
        SolveOutcome
            ``P`` the stacked pieces (orthonormal basis, total trace ``nodes * N``).
        """
        if rho or kappa != 1:
            raise ValueError("dwell certificates claim consensus only (rho = 0, kappa = 1)")
        if h is None or not h > 0:
            raise ValueError("the dwell blocks need h > 0")
        k = self.k
        maps = self._set_h(float(h))
        eye, zero = np.eye(k), np.zeros((k, k))
        if center is None:
            for N in self._NP:
                N.value = eye if p_margin else zero
            for N in self._Nd + self._Nf:
                N.value = eye
        else:
            Pk = np.asarray(center, dtype=float)
            Pk = Pk * (Pk.shape[0] * k / float(sum(np.trace(P) for P in Pk)))
            dt, fixed = self._normalizers(Pk, float(h), maps)
            for par, N in zip(self._Nd, dt, strict=True):
                par.value = N
            for par, N in zip(self._Nf, fixed, strict=True):
                par.value = N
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
