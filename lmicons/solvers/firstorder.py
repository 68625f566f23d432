"""A first-order CQLF solver for large n: smoothed eigenvalue optimization, no N^2 x N^2 matrix.

Interior-point solvers pay for a dense Newton system in the ``N (N + 1) / 2`` entries of ``P``
(``N = n - 1``): about ``N^6`` work per iteration, minutes at n = 50. This module solves the
same problems with a handful of ``N x N`` eigendecompositions and matrix products per
iteration (``O(m N^3)``), so that directed switching sets of n = 100-300 agents can be
searched (docs/DESIGN.md section 4, "Large n").

**Primal** (:class:`FirstOrderCQLF`, the same ``solve`` interface as
:class:`lmicons.solvers.lmi.CQLFProblem`). At fixed levels the margin problem is

    maximise  phi(P) = min_i lambda_min(N_i^{-1/2} M_i(P) N_i^{-1/2})   over  trace P = N,

with the blocks ``M_i`` of :mod:`lmicons.solvers.lmi` (DT ``c P + F - h G``, CT ``F - 2 rho P``, and
``P`` itself for plain margins) and normalizers ``N_i > 0`` (``I``, or the scaled Dinkelbach
normalizers of a previous iterate). ``phi`` is concave; it is replaced by its smoothing
``phi_mu(P) = -mu log sum_i tr exp(-X_i / mu)`` (``X_i`` the normalized blocks), whose gradient
is ``sum_i M_i^*(N_i^{-1/2} W_i N_i^{-1/2})`` with the *smoothing weights*
``W_i = exp(-X_i / mu) / Z`` (PSD, total trace 1), and maximised by Nesterov's accelerated
gradient with adaptive restarts, a secant estimate of the curvature and a decreasing ``mu``.
Each solve is warm-started from the last ``P``.

**Dual** (:meth:`FirstOrderCQLF.dual_search`). Weights ``Z_s >= 0`` on the DT blocks with
``C(h) = sum_s (Lbar_s Z_s + Z_s Lbar_s^T) - h sum_s Lbar_s Z_s Lbar_s^T < 0`` prove that no
CQLF exists at ``h`` or above (:func:`lmicons.proofs.verify.verify_no_cqlf`); the smallest such
``h`` for given ``Z`` is ``h_D(Z) = lambda_max(A(Z), B(Z))``. The dual search minimises ``h_D`` over
the product of spectraplexes by the mirror image of the primal search: scaled Dinkelbach
subproblems ``min lambda_max(A(Z) - g_k B(Z), B(Z_k))`` (smoothed, accelerated projected
gradient) with jumps to each iterate's own level ``h_D``, started from the primal smoothing
weights. Floating point only proposes: :func:`lmicons.search.maxh.prove_no_cqlf` proves the bound
exactly.

Cost: per iteration one (partial) symmetric eigendecomposition and 4-6 dense products per
block; memory a few ``N x N`` arrays per block (no ``N^2 x N^2`` object anywhere).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from .firstorder_blocks import _Block, _block, _Smoother, _sym_stack
from .firstorder_dual import DualSearch, _dual_search
from .lmi import SolveOutcome, _sym, ct_block, dt_block, lyapunov_terms

__all__ = ["FirstOrderCQLF", "DualSearch", "FO_CROSSOVER", "make_cqlf_problem"]

# Below this many agents Clarabel (interior point) is used, above it the first-order solver
# (measured crossover, benchmarks/bench_large_n.py: at n = 30, m = 3 one Clarabel solve
# costs about 2 s and the whole first-order search about as much; at n = 40, 14 s).
FO_CROSSOVER = 36
# the smoothing parameter mu is multiplied by _MU_FACTOR after _STALL iterations without gain
_STALL = 20
_MU_FACTOR = 0.5


def make_cqlf_problem(lbars: Sequence[np.ndarray], *, ct: bool, dt: bool,
                      solver: str = "auto") -> Any:
    """The margin problem for a graph set: Clarabel below the crossover, first order above.

    Parameters
    ----------
    lbars : sequence of numpy.ndarray
        Reduced generators ``Lbar_s`` (orthonormal basis).
    ct, dt : bool
        Which blocks.
    solver : {"auto", "clarabel", "first-order"}
        ``"auto"`` chooses Clarabel for ``n < FO_CROSSOVER`` agents and the first-order
        solver from there on.

    Returns
    -------
    CQLFProblem or FirstOrderCQLF
        Both have ``solve(h=..., center=..., d_level=..., ...) -> SolveOutcome``.

    Raises
    ------
    ValueError
        Unknown ``solver``.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.subspace import orthonormal_reduced
    >>> lb = orthonormal_reduced(GraphSet.example("path-3"))
    >>> type(make_cqlf_problem(lb, ct=False, dt=True)).__name__
    'CQLFProblem'
    >>> type(make_cqlf_problem(lb, ct=False, dt=True, solver="first-order")).__name__
    'FirstOrderCQLF'
    """
    from .lmi import CQLFProblem  # noqa: PLC0415 - avoid building cvxpy models needlessly

    if solver not in ("auto", "clarabel", "first-order"):
        raise ValueError(f"solver must be 'auto', 'clarabel' or 'first-order', got {solver!r}")
    n = np.asarray(lbars[0]).shape[0] + 1
    if solver == "first-order" or (solver == "auto" and n >= FO_CROSSOVER):
        return FirstOrderCQLF(lbars, ct=ct, dt=dt)
    return CQLFProblem(lbars, ct=ct, dt=dt)


def default_budget(n: int) -> int:
    """Primal iterations a whole search may spend on ``n`` agents (the dual searches get
    up to as much again): ``6000 (100 / n)^0.85``, between 1000 and 20000, i.e. about the
    same time at every size (one iteration costs ``O(m n^3)``: about 5 ms at n = 100 and
    80 ms at n = 300 for m = 3 on one core), well within a minute at n = 100 and five
    minutes at n = 300.

    Examples
    --------
    >>> default_budget(50), default_budget(100), default_budget(300)
    (10815, 6000, 2358)
    """
    return int(min(20000, max(1000, 6000 * (100.0 / n) ** 0.85)))


@dataclass
class _Run:
    """Statistics of the last first-order run (for the trace and the benchmark)."""

    iterations: int = 0
    value: float = -math.inf
    dual: float = math.inf
    mu: float = 0.0
    seconds: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)


class FirstOrderCQLF:
    """The CQLF margin problem solved by a first-order method (same interface as
    :class:`lmicons.solvers.lmi.CQLFProblem`).

    Parameters
    ----------
    lbars : sequence of numpy.ndarray
        Reduced generators ``Lbar_s`` (orthonormal basis).
    ct, dt : bool
        Include the CT / DT blocks.
    max_iters : int
        Iterations per :meth:`solve` (a solve stops earlier when it has a decision).
    budget_iters : int, optional
        Primal iterations over the life of the object: the whole search's work cap
        (default :func:`default_budget`). A solve past it returns ``"solver_error"`` (no
        information). The dual searches of :func:`lmicons.search.maxh.max_certified_h` get up to
        as much again (a sixth per target).
    threads : int
        BLAS threads during the iterations (threadpoolctl). Default 1: on a shared 2-core
        machine two OpenBLAS threads per process made eigendecompositions 5-50x slower
        (spinning threads under load), one thread was never more than 1.5x slower idle.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.subspace import orthonormal_reduced
    >>> prob = FirstOrderCQLF(orthonormal_reduced(GraphSet.example("path-3")), ct=False, dt=True)
    >>> out = prob.solve(h=0.6)
    >>> out.status, out.margin > 0
    ('optimal', True)

    Notes
    -----
    A returned ``"optimal"`` means only that the ascent ran: a positive ``margin`` makes the
    returned ``P`` a proposal (checked exactly later); a non-positive one is no claim that
    no CQLF exists (``claims_infeasibility = False``: the engine never lowers a proved or
    claimed upper end on it; the upper end comes from the dual search, proved exactly).
    ``dt_duals`` are the smoothing weights. ``"solver_error"``: the iteration budget is
    spent. As for Clarabel, the generators are scaled by ``sigma = max_s ||Lbar_s||_2``
    inside.
    """

    solver_name = "first-order"
    label = "first-order (smoothed eigenvalue ascent)"
    # for the search engine: a negative margin is no claim that no CQLF exists, and the
    # own-level chain goes on while a solve gains more than min_step * rtol
    claims_infeasibility = False
    min_step = 0.05

    def __init__(self, lbars: Sequence[np.ndarray], *, ct: bool, dt: bool,
                 max_iters: int = 400, budget_iters: int | None = None,
                 threads: int = 1) -> None:
        if not (ct or dt):
            raise ValueError("a CQLF problem needs CT or DT blocks")
        lbars = [np.asarray(L, dtype=float) for L in lbars]
        self.k = lbars[0].shape[0]
        self.sigma = max(float(np.linalg.norm(L, 2)) for L in lbars) or 1.0
        self.lbars = [L / self.sigma for L in lbars]
        self.ct, self.dt = ct, dt
        if budget_iters is None:
            budget_iters = default_budget(self.k + 1)
        self.max_iters, self.budget_iters = int(max_iters), int(budget_iters)
        self.threads = int(threads)
        self.iterations = 0
        self.dual_iterations = 0
        self.solves = 0
        self.last = _Run()
        self._P: np.ndarray | None = None      # warm start
        self._smoother: _Smoother | None = None
        self._lip: float | None = None
        self._mu: float | None = None
        self.last_duals: tuple[np.ndarray, ...] | None = None

    def dual_search(self, h: float, start: Sequence[np.ndarray] | None = None,
                    max_iters: int | None = None, deadline: float | None = None
                    ) -> DualSearch:
        """Weights ``Z_s >= 0`` on the DT blocks with a small dual level ``h_D(Z)``, aimed
        at ``h`` (a floating-point proposal; :func:`lmicons.search.maxh.prove_no_cqlf` proves it).

        Parameters
        ----------
        h : float
            Target: the search stops once ``h_D(Z) <= h`` and then keeps lowering ``h_D``
            by scaled Dinkelbach steps while its iterations last.
        start : sequence of numpy.ndarray, optional
            Initial weights (e.g. :attr:`last_duals`, the smoothing weights of the last
            solve), mixed with 10% of ``I``; default ``I``.
        max_iters : int, optional
            Iterations (default a third of the budget, within half of it in total).
        deadline : float, optional
            A ``time.perf_counter()`` value to stop at.

        Returns
        -------
        DualSearch
        """
        its = max_iters or max(100, min(self.budget_iters // 3,
                                        self.budget_iters // 2 - self.dual_iterations))
        with threadpool_limits(limits=self.threads, user_api="blas"):
            return _dual_search(self, h, start, its, deadline)

    def describe_last(self) -> str:
        """One line on the last solve, for the search trace."""
        return (f"first-order: {self.last.iterations} iterations (total {self.iterations}), "
                f"mu {self.last.mu:.2g}")

    # -- levels (the same scaling as CQLFProblem)
    def _levels(self, h: float | None, rho: float, kappa: float) -> dict[str, float]:
        if self.dt and (h is None or h <= 0):
            raise ValueError("DT blocks need h > 0")
        hs = 0.0 if h is None else h * self.sigma
        cs = 0.0 if h is None else (kappa - 1.0) / h / self.sigma
        return {"h": hs, "c": cs, "rho": rho / self.sigma}

    def blocks(self, P: np.ndarray, *, h: float | None = None, rho: float = 0.0,
               kappa: float = 1.0) -> list[np.ndarray]:
        """The LMI blocks at a numeric ``P`` (scaled units; CT blocks first, then DT)."""
        p = self._levels(h, rho, kappa)
        out = []
        if self.ct:
            out += [_sym(ct_block(L, P, p["rho"])) for L in self.lbars]
        if self.dt:
            out += [_sym(dt_block(L, P, p["h"], p["c"])) for L in self.lbars]
        return out

    def _make_blocks(self, p: dict[str, float], center: np.ndarray | None,
                     d_level: dict[str, float] | None, p_margin: bool) -> list[_Block]:
        k = self.k
        specs: list[tuple[np.ndarray | None, float, float, str]] = []
        if self.ct:
            specs += [(L, -2.0 * p["rho"], 0.0, "ct") for L in self.lbars]
        if self.dt:
            specs += [(L, p["c"], p["h"], "dt") for L in self.lbars]
        if center is None:
            out = [_block(k, L, a, g, None) for L, a, g, _ in specs]
            if p_margin:
                out.append(_block(k, None, 1.0, 0.0, None))
            return out
        Pk = _sym(np.asarray(center, dtype=float))
        Pk = Pk * (k / np.trace(Pk))
        d = d_level or {}
        ds = {"h": d.get("h", 0.0) * self.sigma, "rho": d.get("rho", 0.0) / self.sigma,
              "c": d.get("c", 0.0) / self.sigma}
        norms = []
        for L, _a, _g, kind in specs:
            if kind == "ct":
                moving = ds["rho"] != 0
                N = 2.0 * ds["rho"] * Pk if moving else _sym(ct_block(L, Pk, p["rho"]))
            else:
                moving = ds["h"] != 0 or ds["c"] != 0
                F, G = lyapunov_terms(L, Pk)
                N = (ds["h"] * G - ds["c"] * Pk) if moving else _sym(dt_block(L, Pk, p["h"],
                                                                             p["c"]))
            norms.append(_sym(N))
        scale = max(float(np.linalg.norm(N, 2)) for N in norms) or 1.0
        return [_block(k, L, a, g, N / scale) for (L, a, g, _), N in zip(specs, norms,
                                                                       strict=True)]

    # -- the smoothed objective
    def _evaluate(self, blocks: list[_Block], P: np.ndarray, mu: float
                  ) -> tuple[float, float, np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        assert self._smoother is not None
        Xs = [b.forward(P) for b in blocks]
        lo, smooth, weights = self._smoother(Xs, mu)
        grad = np.zeros_like(P)
        for b, (U, w) in zip(blocks, weights, strict=True):
            if len(w):
                b.accumulate(grad, U, w)
        grad = _sym_stack(grad)
        return lo, smooth, grad, weights

    def _tangent(self, g: np.ndarray) -> np.ndarray:
        """The gradient projected on the tangent space of ``trace P = N``."""
        eye = getattr(self, "_eye", None)
        if eye is None or eye.shape[0] != self.k:
            eye = self._eye = np.eye(self.k)
        return g - (np.trace(g) / self.k) * eye

    def _dual_value(self, grad: np.ndarray) -> float:
        """Upper bound on the margin from the smoothing weights: for ``P >= 0`` with
        ``trace P = N``, ``phi(P) <= <grad, P> <= N lambda_max(grad)``."""
        return self.k * float(np.linalg.eigvalsh(grad)[-1])

    def solve(self, *, h: float | None = None, rho: float = 0.0, kappa: float = 1.0,
              center: np.ndarray | None = None, d_level: dict[str, float] | None = None,
              max_calls: int = 2, coarse: bool = False, p_margin: bool = True,
              max_iters: int | None = None, target: float | None = None) -> SolveOutcome:
        """Maximise the margin at the given levels (see :class:`lmicons.solvers.lmi.CQLFProblem`).

        Parameters
        ----------
        h, rho, kappa, center, d_level, p_margin
            As for :meth:`lmicons.solvers.lmi.CQLFProblem.solve`.
        max_calls, coarse
            Accepted for the interface; ``coarse`` halves the iteration cap.
        max_iters : int, optional
            Iteration cap of this solve (default the object's ``max_iters``).
        target : float, optional
            Stop as soon as the margin exceeds it (default: a positive margin that is no
            longer improving, or the dual bound below zero).

        Returns
        -------
        SolveOutcome
            ``status`` ``"optimal"`` when the ascent ran (``margin`` its smoothed value at
            ``P``: positive, a candidate; otherwise no claim), ``dt_duals`` the smoothing
            weights; ``"solver_error"`` when the iteration budget is spent.
        """
        t0 = time.perf_counter()
        self.solves += 1
        left = self.budget_iters - self.iterations
        if left <= 0:
            return SolveOutcome("solver_error", None, None, 0.0, 1)
        cap = min(left, int(max_iters or self.max_iters) // (2 if coarse else 1))
        p = self._levels(h, rho, kappa)
        blocks = self._make_blocks(p, center, d_level, p_margin and center is None)
        k = self.k
        if self._smoother is None or len(self._smoother.rank) != len(blocks):
            self._smoother = _Smoother(len(blocks), k)
        start = center if center is not None else self._P
        P = np.eye(k) if start is None else _sym(np.asarray(start, dtype=float))
        P = P * (k / np.trace(P))
        with threadpool_limits(limits=self.threads, user_api="blas"):
            res = self._ascend(blocks, P, cap, target)
        self.iterations += res.iterations
        res.seconds = time.perf_counter() - t0
        self.last = res
        Pb = res.extra["P"]
        self._P = Pb
        duals = None
        if self.dt:
            ws = res.extra["weights"]
            nct = len(self.lbars) if self.ct else 0
            duals = tuple(
                _sym(blocks[nct + s].Ci.T @ ((U * w) @ U.T) @ blocks[nct + s].Ci)
                for s, (U, w) in enumerate(ws[nct:nct + len(self.lbars)]))
        if duals is not None:
            self.last_duals = duals
        return SolveOutcome("optimal", res.value, Pb, res.seconds, 1, duals)

    def _ascend(self, blocks: list[_Block], P0: np.ndarray, cap: int,
                target: float | None) -> _Run:
        """Accelerated gradient ascent on the smoothed margin over ``trace P = N``."""
        k = self.k
        run = _Run()
        Xs = [b.forward(P0) for b in blocks]
        size = max(float(np.linalg.norm(X, 2)) for X in Xs)
        max(3, len(blocks) * k)
        lo0 = min(float(np.linalg.eigvalsh(X)[0]) for X in Xs)
        mu = min(max(0.02 * max(abs(lo0), 1e-2 * size), 1e-9 * size), 0.05 * size)
        lip = size / mu if self._lip is None or self._mu is None else self._lip * self._mu / mu
        x = P0.copy()
        y = x.copy()
        tk = 1.0
        best_lo, best_P, best_w = -math.inf, x.copy(), None
        best_smooth, anchor = -math.inf, x.copy()
        g_prev = y_prev = None
        dual = math.inf
        last_gain = 0
        halvings = 0
        for it in range(1, cap + 1):
            lo, smooth, g, weights = self._evaluate(blocks, y, mu)
            run.iterations = it
            if not (math.isfinite(lo) and math.isfinite(smooth)):
                y, x, tk, lip = anchor.copy(), anchor.copy(), 1.0, 4.0 * lip
                g_prev = None
                continue
            if lo > best_lo:
                if lo > best_lo + 1e-2 * mu:
                    last_gain = it
                best_lo, best_P, best_w = lo, y.copy(), weights
            if smooth < best_smooth - 1e-3 * mu:
                # the step overshot: back to the best point, stronger curvature, no momentum
                y, x, tk, lip = anchor.copy(), anchor.copy(), 1.0, 2.0 * lip
                g_prev = None
                continue
            if smooth > best_smooth:
                best_smooth, anchor = smooth, y.copy()
            gp = self._tangent(g)
            if g_prev is not None:
                dy, dg = y - y_prev, gp - g_prev
                den = float(np.vdot(dy, dy))
                if den > 0:
                    est = math.sqrt(float(np.vdot(dg, dg)) / den)
                    if math.isfinite(est) and est > 0:
                        lip = max(0.8 * lip, est)
            g_prev, y_prev = gp, y
            x_new = y + gp / lip
            if float(np.vdot(gp, x_new - x)) < 0:
                tk = 1.0
            t_next = 0.5 * (1 + math.sqrt(1 + 4 * tk * tk))
            y = x_new + ((tk - 1) / t_next) * (x_new - x)
            x, tk = x_new, t_next
            if it % 10 == 0:
                # the smoothing weights bound the optimum: t* <= N lambda_max(grad)
                dual = min(dual, self._dual_value(g))
                if dual < 0 and best_lo <= 0:
                    break  # no positive margin exists (floating-point dual bound)
                if target is not None and best_lo >= target:
                    break
                if it - last_gain >= _STALL:
                    if best_lo > 0 and halvings >= 2:
                        break  # a positive margin that no longer improves
                    halvings += 1
                    if halvings > 10:
                        break
                    new_mu = _MU_FACTOR * mu
                else:
                    new_mu = mu
                if new_mu != mu:
                    lip *= mu / new_mu
                    mu = new_mu
                    tk, best_smooth, last_gain = 1.0, -math.inf, it
                    y, x, g_prev = best_P.copy(), best_P.copy(), None
                    anchor = best_P.copy()
        self._lip, self._mu = lip, mu
        run.value, run.dual, run.mu = best_lo, dual, mu
        if best_w is None:
            best_w = self._evaluate(blocks, best_P, mu)[3]
        run.extra = {"P": _sym_stack(best_P), "weights": best_w}
        return run
