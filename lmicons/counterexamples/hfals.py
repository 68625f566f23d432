"""The upper end of the bracket: ``h_fals``, the crossing of the best switching cycle found.

The true limit ``h*`` of the sampling period is where the joint spectral radius of the DT
maps crosses 1 (CT flows never grow faster, see ``proofs/README.md``), and for most small
families it is the crossing ``rho(Pi(h*)) = 1`` of one spectrum-maximizing cycle ``Pi``.
:func:`smallest_falsified_h` walks down to it: it finds the fastest-growing cycle at the top
of the bracket (:func:`lmicons.counterexamples.bestcycle.best_cycle`), moves it down to its own
crossing, proves divergence there exactly (:func:`lmicons.counterexamples.cycles.check_cycle`), and
at that ``h`` searches again for a cycle that beats it, until none does within the work budget.

Every ``h_fals`` it reports is a rigorously checked cycle; every budget counts work
(products examined, searches, rigorous checks), never seconds, unless a ``time_limit`` is
asked for (then the result says so).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.linalg
from threadpoolctl import threadpool_limits

from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..model.subspace import BALL_ENCLOSURE_MAX_DIM, orthonormal_reduced
from ..proofs.counterexample import Counterexample
from ..proofs.exact import round_up, to_level
from .bestcycle import BestCycle, _norm_matrix, best_cycle
from .cycles import check_cycle, cycle_str
from .smp import SMP_MAX_LENGTH

__all__ = ["FalsifiedH", "smallest_falsified_h", "MAX_CHECKS"]

#: rigorous checks allowed in one :func:`smallest_falsified_h` call by default
MAX_CHECKS = 40
# a cycle beats another when its growth per step is larger by this relative margin
_BEAT = 1e-9
# candidates whose crossing is located (float bisection) after one search
_CROSSINGS = 5
# float crossing: grid points scanned from lo (the first crossing, for cycles whose radius
# is not monotone in h), then bisection steps
_GRID = 32
_BISECT = 60
_OPTIONS = ("max_length", "max_products", "norm", "modes", "taus", "max_level",
            "max_candidates")


@dataclass(frozen=True)
class FalsifiedH:
    """Result of :func:`smallest_falsified_h`. Unpacks as ``(counterexample, runs)``.

    Attributes
    ----------
    counterexample : Counterexample or None
        The checked counterexample at the smallest ``h`` found (its ``h`` is ``h_fals``).
    runs : tuple of BestCycle
        Every cycle search made, in order.
    checks : int
        Rigorous checks made.
    products : int
        Products examined, all searches together.
    settled : bool
        The last search, at ``h_fals``, found no cycle that beats the counterexample's.
    settled_length : int
        ... among every cycle of up to this many steps (0 if not settled).
    exhaustive : bool
        Settled, and that search reached its ``max_length``.
    time_limited : bool
        The explicit ``time_limit`` cut the iteration (the result then depends on the
        machine's speed and load).
    budget_hit : bool
        A work budget (searches, checks, or the last search's products) ended it.
    reason : str
    seconds : float
    """

    counterexample: Counterexample | None
    runs: tuple[BestCycle, ...]
    checks: int
    products: int
    settled: bool
    settled_length: int
    exhaustive: bool
    time_limited: bool
    budget_hit: bool
    reason: str
    seconds: float

    def __iter__(self):  # noqa: ANN204 - the historical (counterexample, runs) pair
        yield self.counterexample
        yield list(self.runs)

    @property
    def h_fals(self) -> Fraction | None:
        """The exact ``h`` of the counterexample (None when none was found)."""
        return None if self.counterexample is None else self.counterexample.h

    @property
    def searches(self) -> int:
        """Cycle searches made."""
        return len(self.runs)


class _Cycles:
    """Floating-point spectral radii of cycles as functions of ``h`` (CT durations fixed)."""

    def __init__(self, gs: GraphSet) -> None:
        self.k = gs.dim
        self.lbars = dict(zip(gs.graph_names, orthonormal_reduced(gs), strict=True))
        self.flows: dict[tuple, np.ndarray] = {}

    def radius(self, cycle: Sequence[tuple], h: float) -> float:
        k = self.k
        T = np.eye(k)
        with np.errstate(all="ignore"):
            for s in cycle:
                if s[0] == "DT":
                    T = T - h * (self.lbars[s[1]] @ T)
                else:
                    if s not in self.flows:
                        self.flows[s] = scipy.linalg.expm(-float(s[2]) * self.lbars[s[1]])
                    T = self.flows[s] @ T
            if not np.all(np.isfinite(T)):
                return math.inf
            return float(max(abs(np.linalg.eigvals(T)))) if k else 0.0

    def growth(self, cycle: Sequence[tuple], h: float) -> float:
        with threadpool_limits(limits=1, user_api="blas"):
            return self.radius(cycle, h) ** (1.0 / len(cycle))

    def crossing(self, cycle: Sequence[tuple], lo: float, hi: float) -> float:
        """The first ``h`` in ``[lo, hi]`` with ``rho >= 1`` (a grid from ``lo``, then
        bisection; one graph's DT map: ``min 2 Re(lambda) / |lambda|^2`` directly);
        ``rho(hi) >= 1`` is assumed."""
        with threadpool_limits(limits=1, user_api="blas"):    # the same floats anywhere
            if all(s[0] == "DT" for s in cycle) and len({s[1] for s in cycle}) == 1:
                lam = np.linalg.eigvals(self.lbars[cycle[0][1]]) if self.k else np.zeros(0)
                if len(lam) and np.min(np.abs(lam)) <= 1e-12 * max(np.max(np.abs(lam)), 1.0):
                    return lo   # no spanning tree: |1 - h 0| = 1 at every h
                if len(lam):    # |1 - h lambda| >= 1 iff h >= 2 Re(lambda) / |lambda|^2
                    return min(max(float(np.min(2 * lam.real / np.abs(lam) ** 2)), lo), hi)
            return self._crossing(cycle, lo, hi)

    def _crossing(self, cycle: Sequence[tuple], lo: float, hi: float) -> float:
        a = lo
        for j in range(1, _GRID + 1):
            b = lo + (hi - lo) * j / _GRID
            if self.radius(cycle, b) >= 1:
                break
            a = b
        else:
            b = hi
        if self.radius(cycle, a) >= 1:
            return a
        for _ in range(_BISECT):
            mid = 0.5 * (a + b)
            if self.radius(cycle, mid) >= 1:
                b = mid
            else:
                a = mid
            if b - a <= 1e-13 * b:
                break
        return b


def _pruning_norm(gs: GraphSet, lo: Fraction, norm: Any) -> Any:
    """The search's norm: a matrix as given (the Euclidean norm if it is not numerically
    positive definite, e.g. a certificate's ``P`` at a Jordan block: the norm only prunes),
    else ``"auto"`` / ``"sdp"`` solved once at ``lo``."""
    if isinstance(norm, str) or norm is None:
        P, _ = _norm_matrix(gs, lo, norm)
        return "identity" if P is None else P
    try:
        return _norm_matrix(gs, lo, norm)[0]
    except ArgumentError:
        P = np.asarray(norm, dtype=float)
        if P.shape != (gs.dim, gs.dim):
            raise
        return "identity"


def smallest_falsified_h(
    gs: GraphSet,
    lo: object,
    hi: object,
    *,
    rtol: float = 1e-3,
    max_searches: int = 12,
    max_checks: int = MAX_CHECKS,
    time_limit: float | None = None,
    progress: Callable[[BestCycle, Counterexample | None], None] | None = None,
    budget: float | None = None,
    **search_options: Any,
) -> FalsifiedH:
    """The smallest ``h`` in ``(lo, hi]`` at which a checked counterexample was found: the
    crossing of the best switching cycle found (a spectrum-maximizing cycle candidate).

    Parameters
    ----------
    gs : GraphSet
    lo : rational-like
        Below it nothing is searched (e.g. the certified ``h_lo``, where no cycle diverges).
    hi : rational-like
        Top of the bracket (e.g. a rational just above ``h_nec``, where a single DT mode
        diverges).
    rtol : float
        Stop once ``(h_fals - lo) / h_fals <= rtol`` (the bracket is closed).
    max_searches : int
        Cycle searches allowed (work budget).
    max_checks : int
        Rigorous checks allowed (work budget; default :data:`MAX_CHECKS`).
    time_limit : float, optional
        Seconds. Default None: the budgets count work only and the result is the same on
        any machine and under any load. With a limit, the search running when it ends
        stops, the best checked counterexample so far is returned, and ``time_limited``
        says whether the limit cut anything.
    progress : callable, optional
        Called after every search with its :class:`lmicons.counterexamples.bestcycle.BestCycle` and
        the best counterexample so far.
    budget : float, optional
        Deprecated alias of ``time_limit`` (it counted seconds; a DeprecationWarning).
    **search_options
        For :func:`lmicons.counterexamples.bestcycle.best_cycle`: ``max_length`` (default 16),
        ``max_products`` (per search; default :func:`lmicons.counterexamples.smp.product_budget` of
        ``n - 1``, about ``2e8 / ((n-1)^3 + 1000)`` products), ``norm`` (default ``"auto"``: the
        least-violating CQLF at ``lo``, one SDP, for ``n <= 31``; a matrix is used as given,
        or the Euclidean norm if it is not numerically positive definite),
        ``modes`` (default ``"DT"``), ``taus``, ``max_level``, ``max_candidates``.

    Returns
    -------
    FalsifiedH
        Unpacks as ``(counterexample, runs)``: the checked counterexample at the smallest
        ``h`` found (None if none) and the searches made.

    Raises
    ------
    ArgumentError
        ``lo >= hi``, bad budgets or unknown options.

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("path-3")                  # h_nec = 2/3
    >>> cex, runs = smallest_falsified_h(gs, "0.6", "0.7", rtol=1e-6)
    >>> abs(float(cex.h) - 2 / 3) < 1e-9, cex.check().valid
    (True, True)
    >>> r = smallest_falsified_h(lmicons.GraphSet.example("directed-switching-pair"),
    ...                          "0.75", "0.9")
    >>> float(r.h_fals) <= 0.80586, len(r.counterexample.cycle), r.settled
    (True, 16, True)

    Notes
    -----
    1. The single DT modes at ``hi`` are checked (no search); the most unstable one that
       diverges is the first counterexample. Otherwise a search at ``hi`` names one.
    2. The counterexample's cycle is moved down to its own crossing ``rho(T(h)) = 1``
       (floating point: a grid from ``lo``, then bisection; the CT durations stay fixed),
       rounded up to 12 significant digits (with small upward steps if needed) and checked
       exactly there.
    3. At that ``h`` the best cycle is sought again, pruned against the counterexample's own
       growth (:func:`lmicons.counterexamples.bestcycle.best_cycle` with ``lower``): the crossings
       of the cycles that beat it are located and the lowest one that passes its check is the next
       counterexample (step 2). When none beats it, the iteration has *settled*: no cycle of
       up to ``settled_length`` steps grows faster at ``h_fals`` (floating point).

    The JSR of the DT maps is monotone in ``h`` (``A(h') = (1 - h'/h) I + (h'/h) A(h)``), so
    the limit is one crossing, and the walk down can only stop above it. Cost: at most
    ``max_searches`` searches of ``max_products`` products each, ``max_checks`` rigorous
    checks and ``5 (32 + 60)`` cycle products per search for the crossings.
    """
    t_start = time.perf_counter()
    if budget is not None:
        warnings.warn("smallest_falsified_h(budget=...) is deprecated: budgets count work "
                      "now; use time_limit= for a wall-clock limit", DeprecationWarning,
                      stacklevel=2)
        if time_limit is None:
            time_limit = budget
    if time_limit is not None and (isinstance(time_limit, bool) or not isinstance(
            time_limit, (int, float)) or not time_limit > 0):
        raise ArgumentError(f"time_limit must be a positive number of seconds or None, got "
                            f"{time_limit!r}")
    for name, v in (("max_searches", max_searches), ("max_checks", max_checks)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ArgumentError(f"{name} must be an integer >= 1, got {v!r}")
    unknown = sorted(set(search_options) - set(_OPTIONS))
    if unknown:
        raise ArgumentError(f"unknown option(s) {', '.join(unknown)} for the cycle search; "
                            f"valid: {', '.join(_OPTIONS)}, and time_limit (seconds)")
    loq, hiq = to_level(lo, "lo"), to_level(hi, "hi")
    if loq >= hiq:
        raise ArgumentError(f"lo = {float(loq):.10g} must be below hi = {float(hiq):.10g}")
    if gs.dim > BALL_ENCLOSURE_MAX_DIM:     # no cycle could be checked rigorously
        return FalsifiedH(None, (), 0, 0, False, 0, False, False, False,
                          f"no counterexample search at dimension {gs.dim}: no rigorous "
                          f"check of a cycle is made above {BALL_ENCLOSURE_MAX_DIM}",
                          time.perf_counter() - t_start)
    opts = {key: v for key, v in search_options.items()     # None: the default (for norm:
            if v is not None or key == "norm"}               # the Euclidean norm)
    opts.setdefault("max_length", SMP_MAX_LENGTH)
    opts.setdefault("modes", "DT")
    opts.setdefault("max_candidates", 10)
    norm = opts.pop("norm", "auto")
    deadline = None if time_limit is None else t_start + float(time_limit)
    cyc = _Cycles(gs)
    runs: list[BestCycle] = []
    checks = [0]

    def timed_out() -> bool:
        return deadline is not None and time.perf_counter() > deadline

    def at_crossing(cycle: tuple, top: Fraction) -> Counterexample | None:
        """Check ``cycle`` at its own crossing below ``top`` (rounded up, small steps)."""
        cross = cyc.crossing(cycle, float(loq), float(top))
        for bump in (1e-10, 1e-8, 1e-6):
            hr = max(round_up(cross * (1 + bump), 12), loq)
            if hr >= top or checks[0] >= max_checks:
                return None
            checks[0] += 1
            c = check_cycle(gs, hr, cycle)
            if c.valid:
                return Counterexample(gs, hr, tuple(cycle), c)
        return None

    # 1. single DT modes: each one's own crossing (closed form), lowest first; at hi if none
    best: Counterexample | None = None
    singles = [(("DT", g),) for g in gs.graph_names]
    for cycle in sorted(singles, key=lambda c: cyc.crossing(c, float(loq), float(hiq))):
        best = at_crossing(cycle, hiq)
        if best is not None:
            break
    if best is None:
        k = gs.dim
        radius = {g: float(max(abs(np.linalg.eigvals(np.eye(k) - float(hiq) * Lb))))
                  if k else 0.0 for g, Lb in cyc.lbars.items()}
        for g in sorted(gs.graph_names, key=lambda g: -radius[g]):
            if checks[0] >= max_checks:
                break
            checks[0] += 1
            c = check_cycle(gs, hiq, [("DT", g)])
            if c.valid:
                best = Counterexample(gs, hiq, (("DT", g),), c)
                break
    # 2-3. search at the counterexample's h for a cycle that beats it; move that one down to
    # its own crossing, check it there; again, until none beats it
    last: BestCycle | None = None
    while True:
        if best is not None and best.h - loq <= Fraction(rtol) * best.h:
            stop = "closed"
            break
        if timed_out():
            stop = "time"
            break
        if len(runs) >= max_searches:
            stop = "searches"
            break
        if checks[0] >= max_checks:
            stop = "checks"
            break
        h = hiq if best is None else best.h
        lower = 1.0 if best is None else cyc.growth(best.cycle, float(h))
        left = None if deadline is None else max(deadline - time.perf_counter(), 1e-3)
        if "norm" not in opts:       # resolved once, at lo (one SDP for "auto" / "sdp")
            opts["norm"] = _pruning_norm(gs, loq, norm)
        last = best_cycle(gs, h, lower=lower, time_limit=left, **opts)
        runs.append(last)
        found = None
        beat = [c for c, g in zip(last.cycles, last.growths, strict=True)
                if g > lower * (1 + _BEAT) and g >= 1]
        if beat:
            order = sorted((cyc.crossing(c, float(loq), float(h)), i)
                           for i, c in enumerate(beat[:_CROSSINGS]))
            for _, i in order:
                cex = at_crossing(beat[i], h)
                if cex is not None and (best is None or cex.h < best.h):
                    found = cex
                    break
        if progress is not None:
            progress(last, found or best)
        if found is None:
            stop = ("time" if last.time_limited else "settled" if not beat
                    else "checks" if checks[0] >= max_checks else "unproved")
            break
        best = found
    return _result(best, runs, checks[0], stop, last, time.perf_counter() - t_start)


def _result(best: Counterexample | None, runs: list[BestCycle], checks: int, stop: str,
            last: BestCycle | None, seconds: float) -> FalsifiedH:
    products = sum(r.products for r in runs)
    settled = stop == "settled" and best is not None
    length = last.searched_length if settled and last is not None else 0
    exhaustive = bool(settled and last is not None and last.exhaustive)
    work = f"{len(runs)} searches, {products} products examined, {checks} rigorous checks"
    if best is None:
        head = "no checked counterexample found"
    else:
        head = (f"h_fals = {float(best.h):.12g}: the cycle {cycle_str(best.cycle)} "
                f"({len(best.cycle)} steps) does not converge there ({best.evidence.method})")
    why = {
        "closed": "the bracket is closed to rtol",
        "settled": (f"no cycle of up to {length} steps grows faster there (floating point"
                    + (", exhaustive)" if exhaustive else
                       "; the work budget ended the last search)")),
        "time": "the time limit cut the search (the result depends on the machine)",
        "searches": "the budget of searches ended the iteration before it settled",
        "checks": "the budget of rigorous checks ended the iteration before it settled",
        "unproved": "cycles that grow faster in floating point failed their rigorous checks",
    }[stop]
    if best is None and stop == "settled":
        depth = last.searched_length if last is not None else 0
        why = f"no cycle of up to {depth} steps grows at hi"
    reason = f"{head}; {why} ({work})"
    return FalsifiedH(best, tuple(runs), checks, products, settled, length, exhaustive,
                      stop == "time", stop in ("searches", "checks") or bool(
                          stop == "settled" and last is not None and last.budget_hit),
                      reason, seconds)
