"""Counterexample search: switching cycles that do not converge (upper end of the bracket).

Where CQLF certification stops (directed switching sets), the true limit of ``h`` may lie
anywhere between the certified ``h_lo`` and ``h_nec``. A *switching cycle* whose transition
matrix has spectral radius ``>= 1`` on the disagreement subspace shows that consensus under
arbitrary switching is false (repeat the cycle forever). This module searches for one.

* :func:`find_growing_product` - the generic search over a finite set of matrices (a
  Gripenberg-style branch and bound): products are built level by level, left-multiplying
  one letter at a time, and a product is extended only while every one of its prefixes grows
  faster than ``target`` in a chosen ellipsoidal norm. Every cycle with spectral radius
  ``>= target`` of length ``<= max_length`` has a rotation that survives this pruning, so
  the search is complete for those lengths in floating point - unless a level had to be
  truncated (``exhaustive`` is then False), more than ``max_candidates`` products of one
  length reach the target, or a cycle sits within rounding of the target (e.g. a Jordan
  block at ``rho = 1``); and when no product survives, the finite set's joint spectral radius
  is ``<= target`` (Gripenberg's bound, in floating point).
* :func:`find_counterexample` - the search over the DT maps ``I - h Lbar_s`` and the CT
  flows ``expm(-Lbar_s tau)`` of a graph set, each floating-point candidate checked
  rigorously by :func:`lmicons.counterexamples.cycles.check_cycle` before it counts.
* :func:`smallest_falsified_h` (defined in :mod:`lmicons.counterexamples.hfals`, re-exported here):
  the smallest ``h`` with a checked counterexample, the crossing of the best cycle found by
  :func:`lmicons.counterexamples.bestcycle.best_cycle` (the spectrum-maximizing cycle search).

Every default budget counts work (products examined, rigorous checks), scaled with the size
of the set (:func:`lmicons.counterexamples.smp.product_budget`), so the same input gives the same
answer on any machine and under any load; a wall-clock limit only when asked for (``time_limit``),
and a result it cut says so (``time_limited``).

References
----------
G. Gripenberg, "Computing the joint spectral radius", Linear Algebra Appl. 234 (1996)
43-60. R. Jungers, "The Joint Spectral Radius: Theory and Applications", Springer (2009).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..model.network import mixed_delay_problem, with_model
from ..model.sector import as_sector
from ..model.subspace import BALL_ENCLOSURE_MAX_DIM
from ..proofs.counterexample import Counterexample
from ..proofs.exact import to_level
from ..results import FalsifyResult, Verdict
from ..search.protocol import at_gain_falsify
from ..solvers.work import ambient_time_limit
from ..stages import stage
from .bestcycle import _letters, _modes, _norm_matrix, default_taus
from .cycles import check_cycle, cycle_str
from .hfals import FalsifiedH, smallest_falsified_h
from .smp import _canonical as _primitive_rotation
from .smp import product_budget

__all__ = ["GrowthSearch", "find_growing_product", "find_counterexample",
           "smallest_falsified_h", "FalsifiedH", "default_taus", "MAX_LENGTH", "CYCLE_BUDGET"]

# a product is extended while every prefix grows at least this much per letter (relative
# to target): a hair below 1 so floating-point ties are kept.
_KEEP = 1.0 - 1e-9
# memory for one level's extended products (bytes); max_level is capped to stay within it
_LEVEL_BYTES = 4e8
#: find_counterexample's default longest cycle: the work budget usually ends the search first
MAX_LENGTH = 64
#: find_counterexample's default work budget, in cycles examined
CYCLE_BUDGET = 200_000


@dataclass(frozen=True)
class GrowthSearch:
    """Result of :func:`find_growing_product` (floating point: a proposal, not a proof).

    Attributes
    ----------
    words : tuple of tuple of int
        Products whose spectral radius reached ``target`` (letter indices, first applied
        first), shortest first and then by decreasing radius (at most ``max_candidates``
        per length); empty if none.
    radii : tuple of float
        Their spectral radii.
    best_word : tuple of int
        The product with the largest normalised growth ``rho^(1/length)`` seen.
    best_growth : float
        That growth: a lower bound of the joint spectral radius (up to rounding).
    growth_upper : float or None
        Gripenberg's upper bound of the joint spectral radius of the letters, valid when the
        search was exhaustive (no level truncated); None otherwise.
    products : int
        Products examined.
    levels : int
        Lengths searched.
    exhaustive : bool
        No level was truncated to ``max_level`` (or to the memory cap), ``accept`` did not
        stop the search and the work budget did not end it before ``max_length``.
    stopped : bool
        The ``accept`` callback stopped the search.
    seconds : float
    covered : int
        Every cycle of up to this many letters was examined (no level truncated up to it).
    budget_hit : bool
        ``max_products`` ended the search before ``max_length``.
    time_limited : bool
        ``deadline`` ended the search before ``max_length``.
    """

    words: tuple[tuple[int, ...], ...]
    radii: tuple[float, ...]
    best_word: tuple[int, ...]
    best_growth: float
    growth_upper: float | None
    products: int
    levels: int
    exhaustive: bool
    stopped: bool
    seconds: float
    covered: int = 0
    budget_hit: bool = False
    time_limited: bool = False


def _spectral_radii(T: np.ndarray) -> np.ndarray:
    return np.max(np.abs(np.linalg.eigvals(T)), axis=1)


def _norms(T: np.ndarray) -> np.ndarray:
    return np.linalg.norm(T, ord=2, axis=(1, 2))


def find_growing_product(
    matrices: Sequence[np.ndarray],
    *,
    max_length: int = 8,
    target: float = 1.0,
    norm_P: np.ndarray | None = None,
    max_level: int = 20000,
    max_candidates: int = 10,
    accept: Callable[[list[tuple[int, ...]], list[float]], bool] | None = None,
    max_products: int | None = None,
    deadline: float | None = None,
) -> GrowthSearch:
    """Search products of ``matrices`` for one with spectral radius ``>= target``.

    Parameters
    ----------
    matrices : sequence of numpy.ndarray
        The letters, square and of one size.
    max_length : int
        Longest product searched (>= 1).
    target : float
        Spectral radius sought (> 0).
    norm_P : numpy.ndarray, optional
        Symmetric positive definite ``P``: prune in the norm ``||x||_P = sqrt(x^T P x)``
        (a near-extremal norm, e.g. the best common quadratic Lyapunov function, prunes far
        more than the Euclidean one). Default: Euclidean.
    max_level : int
        Products kept per level; beyond it the most growing ones are kept and the search is
        no longer exhaustive. It is also capped so that one level's extension stays within
        about 400 MB (``max_level * N * k^2`` floats).
    max_candidates : int
        Products reaching ``target`` reported per level.
    accept : callable, optional
        Called with each level's reaching products (best first) and their radii; returning
        True stops the search (e.g. after one was checked rigorously).
    max_products : int, optional
        Work budget: the search does not start a level whose products would take the total
        examined beyond it (the search is then not exhaustive; ``covered`` says how far it
        got). Default: no budget.
    deadline : float, optional
        A ``time.perf_counter()`` value: no level is started after it (the search is then
        not exhaustive, and ``time_limited``). Default None: the clock decides nothing.

    Returns
    -------
    GrowthSearch

    Raises
    ------
    ArgumentError
        No matrices, shapes that differ or are not square, non-finite entries,
        ``max_length < 1`` or ``target <= 0``.

    Examples
    --------
    The classic pair with joint spectral radius the golden ratio (attained by their
    product):

    >>> A = np.array([[1.0, 1.0], [0.0, 1.0]]); B = A.T
    >>> r = find_growing_product([0.62 * A, 0.62 * B], max_length=4)
    >>> r.words[0], round(r.radii[0], 6)            # 0.62^2 * phi^2 = 1.00637...
    ((0, 1), 1.006372)
    >>> r = find_growing_product([0.6 * A, 0.6 * B], max_length=12)
    >>> r.words, r.exhaustive, r.growth_upper <= 1.0
    ((), True, True)

    Notes
    -----
    Level ``j`` holds the products ``Pi = A_{i_j} ... A_{i_1}`` whose every prefix satisfies
    ``||A_{i_l} ... A_{i_1}||^(1/l) > g (1 - 1e-9)`` with ``g = target`` for ``target <= 1``
    and ``g = target^(1/max_length)`` above 1. If a cycle has ``rho >= target``, it grows
    at least ``g`` per letter, so some rotation of it has every prefix of its periodic
    extension above that level (otherwise cutting the infinite product greedily into pruned
    pieces would make it decay), so it is found at its own length. If a level empties, every
    infinite product decays at least like ``g^t``: the joint spectral radius is
    ``<= g <= target`` (Gripenberg, 1996). Cost per level: ``O(B N k^3)`` for ``B`` kept
    products and ``N`` letters (batched numpy eigenvalues and norms).
    """
    if not matrices:
        raise ArgumentError("no matrices to search")
    mats = [np.asarray(M, dtype=float) for M in matrices]
    k = mats[0].shape[0] if mats[0].ndim == 2 else -1
    for i, M in enumerate(mats):
        if M.ndim != 2 or M.shape != (k, k):
            raise ArgumentError(f"matrix {i}: shape {M.shape}, expected ({k}, {k})")
        if not np.all(np.isfinite(M)):
            raise ArgumentError(f"matrix {i}: has non-finite entries")
    if int(max_length) < 1:
        raise ArgumentError(f"max_length must be >= 1, got {max_length}")
    if not (target > 0 and math.isfinite(target)):
        raise ArgumentError(f"target must be a positive number, got {target}")
    if int(max_level) < 1 or int(max_candidates) < 1:
        raise ArgumentError(f"max_level and max_candidates must be >= 1, got {max_level} and "
                            f"{max_candidates}")
    with threadpool_limits(limits=1, user_api="blas"):     # the same floats on any machine
        return _grow(mats, int(max_length), target, norm_P, int(max_level),
                     int(max_candidates), accept, max_products, deadline)


def _grow(mats: list[np.ndarray], max_length: int, target: float, norm_P: np.ndarray | None,
          max_level: int, max_candidates: int,
          accept: Callable[[list[tuple[int, ...]], list[float]], bool] | None,
          max_products: int | None, deadline: float | None) -> GrowthSearch:
    k = mats[0].shape[0]
    t0 = time.perf_counter()
    letters = np.stack(mats)
    if norm_P is not None:
        R = np.linalg.cholesky(0.5 * (norm_P + norm_P.T)).T       # P = R^T R
        letters = np.einsum("ij,njk,kl->nil", R, letters, np.linalg.inv(R))
    N = len(mats)
    level_cap = min(int(max_level), max(1, int(_LEVEL_BYTES // (8 * N * max(k, 1) ** 2))))
    # per-letter pruning level: a cycle of length l <= max_length with rho >= target grows
    # at least target^(1/l) >= min(target, target^(1/max_length)) per letter
    keep = min(target, target ** (1.0 / int(max_length))) * _KEEP

    words = np.arange(N, dtype=np.int64)[:, None]
    prods = letters.copy()
    mu = _norms(prods)
    products = 0
    exhaustive = True
    stopped = False
    best_growth, best_word = -1.0, (0,)
    found: list[tuple[float, tuple[int, ...]]] = []
    length = 0
    covered = 0
    budget_hit = time_limited = False
    level_start = time.perf_counter()
    for length in range(1, int(max_length) + 1):
        if length > 1 and max_products is not None and products + len(prods) * N > max_products:
            budget_hit = True
            length -= 1
            break
        if length > 1 and deadline is not None:
            # (an explicit time limit only) the next level costs about N times the last
            # one: do not start what the limit cannot finish
            now = time.perf_counter()
            if now + (now - level_start) * min(N, 4) > deadline:
                exhaustive = False
                time_limited = True
                length -= 1
                break
            level_start = now
        if length > 1:
            # extend every survivor by every letter: new product = letter @ old
            prods = np.einsum("aij,bjk->baik", letters, prods).reshape(-1, k, k)
            words = np.concatenate([np.repeat(words, N, axis=0),
                                    np.tile(np.arange(N), len(words))[:, None]], axis=1)
            mu = np.minimum(np.repeat(mu, N), _norms(prods) ** (1.0 / length))
        products += len(prods)
        # products that overflowed are sent to the rigorous check and not extended
        finite = np.all(np.isfinite(prods), axis=(1, 2))
        rho = np.full(len(prods), np.inf)
        if k and finite.any():
            rho[finite] = _spectral_radii(prods[finite])
        elif not k:
            rho[:] = 0.0
        growth = rho ** (1.0 / length)
        j = int(np.argmax(growth))
        if growth[j] > best_growth:
            best_growth, best_word = float(growth[j]), tuple(int(v) for v in words[j])
        hits = np.flatnonzero(rho >= target * (1 - 1e-12))
        if len(hits):
            order = hits[np.argsort(-rho[hits], kind="stable")][:max_candidates]
            level_words = [tuple(int(v) for v in words[i]) for i in order]
            level_radii = [float(rho[i]) for i in order]
            found.extend(zip(level_radii, level_words, strict=True))
            if accept is not None and accept(level_words, level_radii):
                stopped = True
                break
        if exhaustive:
            covered = length
        alive = (mu > keep) & finite
        prods, words, mu = prods[alive], words[alive], mu[alive]
        if len(prods) > level_cap:
            top = np.argsort(-mu, kind="stable")[:level_cap]
            prods, words, mu = prods[top], words[top], mu[top]
            exhaustive = False
        if len(prods) == 0:
            if exhaustive:
                covered = int(max_length)  # no survivor: no longer cycle reaches the target
            break
        if deadline is not None and time.perf_counter() > deadline and length < int(max_length):
            exhaustive = False  # the time limit ran out
            time_limited = True
            break
    exhaustive = exhaustive and not stopped and not budget_hit
    upper: float | None = None
    if exhaustive:
        upper = max(keep, float(np.max(mu)) if len(mu) else 0.0, best_growth)
    found.sort(key=lambda rw: (len(rw[1]), -rw[0]))
    return GrowthSearch(
        words=tuple(w for _, w in found), radii=tuple(r for r, _ in found),
        best_word=best_word, best_growth=best_growth, growth_upper=upper, products=products,
        levels=length, exhaustive=exhaustive, stopped=stopped,
        seconds=time.perf_counter() - t0, covered=covered, budget_hit=budget_hit,
        time_limited=time_limited)


@ambient_time_limit
def find_counterexample(
    gs: GraphSet,
    h: object,
    *,
    max_length: int | None = None,
    taus: Sequence[object] | None = None,
    modes: str = "CT+DT",
    norm: Any = "auto",
    max_level: int = 20000,
    max_checks: int = 20,
    max_products: int | None = None,
    deadline: float | None = None,
    sector: object = None,
    time_limit: float | None = None,
    dwell: object = None,
    agent: object = None,
    delay: object = None,
) -> FalsifyResult:
    """Search for a switching cycle that does not converge at ``h``, and check it.

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
        Sampling period (> 0), read exactly (``"0.4056"``, ``Fraction``, float by repr).
    max_length : int, optional
        Longest cycle searched (number of steps). Default :data:`MAX_LENGTH` (64): the search
        deepens until the work budget ``max_products`` ends it.
    taus : sequence of rational-like, optional
        Durations of the CT flows ``expm(-Lbar_s tau)`` used as steps. Default
        :func:`default_taus` (``h/2`` and ``2h``); ``()`` searches DT steps only.
    modes : {"CT+DT", "DT", "CT"}
        Which kinds of steps to use.
    norm : "auto", "sdp", "identity" or array
        Pruning norm (see :func:`find_growing_product`): ``"sdp"`` solves one SDP for the
        CQLF that is violated least at ``h``; ``"auto"`` (default) does that for
        ``n <= 31`` agents and uses the Euclidean norm above; a ``(n-1) x (n-1)`` positive
        definite matrix (orthonormal basis, e.g. ``certificate.P_orthonormal()``) is used as
        given.
    max_level : int
        Products kept per length (beyond it the search is not exhaustive).
    max_checks : int
        Rigorous checks allowed in total (each candidate is one).
    max_products : int, optional
        Work budget in cycles examined (all lengths together); no new length is started
        beyond it. Default :func:`lmicons.counterexamples.smp.product_budget` of ``n - 1``:
        ``clamp(2e8 // ((n-1)^3 + 1000), 200, 200000)`` (at most :data:`CYCLE_BUDGET`;
        188,000 at n = 5, 25,000 at n = 20, 205 at n = 100: about a second each).
        ``searched_length`` in the result says how deep the search got.
    sector : Sector, pair or "G1,G2", optional
        Search for the nonlinear protocol with every coupling in the sector: the linear
        coupling ``gamma2 z`` is in the class, so its cycles are searched
        (:func:`lmicons.search.protocol.at_gain_falsify`; ``taus`` are then the
        nonlinear protocol's durations).
    dwell : Dwell, int or mapping, optional
        Search dwell-respecting cycles instead (an int is the DT dwell ``K``):
        :func:`lmicons.counterexamples.dwell.find_counterexample_dwell` (``max_length`` counts
        runs).
    deadline : float, optional
        A ``time.perf_counter()`` value after which no further cycle length is searched
        (the search is then reported as not exhaustive, and ``time_limited``).
    time_limit : float, optional
        Seconds: the same as ``deadline = now + time_limit``. Default None: only the work
        budgets end the search, and the answer is the same on any machine and under any
        load.
    agent : Agent, str or mapping, optional
        The agents' dynamics (:class:`lmicons.Agent`, a preset such as
        ``"double-integrator:kp=1,kv=2"``, or the file layout): the question is answered for
        the reduced family of those agents (:func:`lmicons.model.network.with_model`).
        Default: the graph set's own agent, the single integrator when it has none.
        Sampled-data (``"zoh"``) agents: DT steps only (their model has no CT mode).
    delay : Delay, str or mapping, optional
        A DT delay (``"d=2"``): cycles of the lifted DT maps (DT steps only).

    Returns
    -------
    FalsifyResult
        ``verdict`` DISPROVED with ``cycle`` and ``counterexample`` (re-checkable) when a
        cycle was proved not to converge; INCONCLUSIVE otherwise, with the best cycle seen,
        the search's statistics and, if floating point saw growth that could not be proved,
        ``candidate``.

    Raises
    ------
    ArgumentError
        Bad ``h``, ``taus``, ``modes``, ``norm`` or ``max_length``.

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("path-3")                  # h_nec = 2/3
    >>> r = lmicons.find_counterexample(gs, "0.7")
    >>> r.verdict.name, r.cycle, r.check.method
    ('DISPROVED', (('DT', 'P3'),), 'arb root enclosure')
    >>> lmicons.find_counterexample(gs, "0.6", norm="identity").verdict.name
    'INCONCLUSIVE'

    Notes
    -----
    Every DT map and every CT flow for ``tau`` in ``taus`` is a letter (``m (1 + |taus|)``
    letters); the search is :func:`find_growing_product` with target 1. Its floating-point
    candidates (best first, shortest first) go to
    :func:`lmicons.counterexamples.cycles.check_cycle`; the first that passes is the counterexample.
    A cycle is a proof for its own ``h`` only: consensus may hold at smaller ``h``.
    """
    gs = with_model(gs, agent, h=to_level(h, "h"), sector=sector, dwell=dwell, delay=delay)
    mixed = mixed_delay_problem(gs)
    if mixed:
        raise ArgumentError(mixed)
    if gs.pointwise:
        modes = "DT"                     # sampled data, DT delays: no CT mode
    if dwell is not None:
        from .dwell import find_counterexample_dwell  # noqa: PLC0415 - no cycle

        return find_counterexample_dwell(gs, h, dwell, max_length=max_length or 16,
                                         max_products=max_products, norm=norm, taus=taus,
                                         max_checks=max_checks)
    if sector is not None:
        # the coupling f(z) = gamma2 z is in the class: the linear search at gamma2 h (CT
        # durations gamma2 tau), its cycle translated back
        sec = as_sector(sector)
        hq, g = to_level(h, "h"), sec.gamma2
        lin_taus = None if taus is None else [g * to_level(t, f"taus[{i}]")
                                              for i, t in enumerate(taus)]
        return at_gain_falsify(find_counterexample(
            gs, g * hq, max_length=max_length, taus=lin_taus, modes=modes, norm=norm,
            max_level=max_level, max_checks=max_checks, max_products=max_products,
            time_limit=time_limit), sec, hq)
    t0 = time.perf_counter()
    if time_limit is not None:
        if isinstance(time_limit, bool) or not isinstance(time_limit, (int, float)) or not (
                time_limit > 0):
            raise ArgumentError(f"time_limit must be a positive number of seconds or None, "
                                f"got {time_limit!r}")
        deadline = t0 + float(time_limit) if deadline is None else min(
            deadline, t0 + float(time_limit))
    hq = to_level(h, "h")
    if max_length is None:
        max_length = MAX_LENGTH
    if max_products is None:
        max_products = product_budget(gs.dim)
    if int(max_length) < 1:
        raise ArgumentError(f"max_length must be >= 1, got {max_length}")
    if isinstance(max_products, bool) or int(max_products) < 1:
        raise ArgumentError(f"max_products must be >= 1, got {max_products}")
    if int(max_level) < 1 or int(max_checks) < 1:
        raise ArgumentError(f"max_level and max_checks must be >= 1, got {max_level} and "
                            f"{max_checks}")
    modes_n = _modes(modes)
    tq = default_taus(hq) if taus is None else tuple(
        to_level(t, f"taus[{i}]") for i, t in enumerate(taus))
    if modes_n == "CT" and not tq:
        raise ArgumentError("modes='CT' needs at least one tau")
    if gs.dim > BALL_ENCLOSURE_MAX_DIM:
        # no cycle could be checked rigorously at this size: no search (its products alone
        # cost O(k^3) each)
        return FalsifyResult(
            Verdict.INCONCLUSIVE, f"no switching-cycle search at dimension {gs.dim}: no "
            f"rigorous check of a cycle is made above {BALL_ENCLOSURE_MAX_DIM} (the size gate "
            "of the eigenvalue enclosures)", graph_set=gs.name, h=float(hq), h_exact=hq,
            max_length=int(max_length), taus=tq, modes=modes_n, norm="none (no search)",
            products=0, checks=0, searched_length=0, budget_hit=False, exhaustive=False,
            growth_lower=0.0, growth_upper=None, best_cycle=(),
            seconds=time.perf_counter() - t0, time_limited=False)
    with stage(f"switching-cycle search at h = {float(hq):.6g}"):
        return _search(gs, hq, tq, modes_n, max_length=max_length, max_products=max_products,
                       max_level=max_level, max_checks=max_checks, norm=norm,
                       deadline=deadline, t0=t0)


def _search(gs: GraphSet, hq: Fraction, tq: tuple, modes_n: str, *, max_length: int,
            max_products: int, max_level: int, max_checks: int, norm: Any,
            deadline: float | None, t0: float) -> FalsifyResult:
    """The body of :func:`find_counterexample` (arguments checked)."""
    steps, mats = _letters(gs, hq, tq, modes_n)
    # letters that overflow floating point (huge h or tau) cannot enter the float search:
    # a DT one is checked on its own right away, a CT one (numerically the projection onto
    # consensus) is left out
    checks: list[Any] = []
    dropped = [i for i, M in enumerate(mats) if not np.all(np.isfinite(M))]
    early: list[tuple[tuple, Any]] = []
    for i in dropped:
        if steps[i][0] == "DT":
            c = check_cycle(gs, hq, [steps[i]])
            checks.append(c)
            if c.valid:
                early.append(((steps[i],), c))
                break
    steps = [st for i, st in enumerate(steps) if i not in dropped]
    mats = [M for i, M in enumerate(mats) if i not in dropped]
    P, norm_name = (_norm_matrix(gs, hq, norm) if mats and not early
                    else (None, "none (no search)"))

    proved: list[tuple[tuple, Any]] = []
    unproved: list[tuple[tuple, Any]] = []

    seen: set[tuple[int, ...]] = set()
    budget_out = [False]

    def accept(words: list[tuple[int, ...]], radii: list[float]) -> bool:
        for w in words:
            key = _primitive_rotation(w)
            if key in seen:      # a rotation or power of a cycle already checked
                continue
            seen.add(key)
            if len(checks) >= max_checks:
                budget_out[0] = True
                return True
            cyc = tuple(steps[i] for i in w)
            c = check_cycle(gs, hq, cyc)
            checks.append(c)
            if c.valid:
                proved.append((cyc, c))
                return True
            unproved.append((cyc, c))
        return False

    proved.extend(early)
    search = None
    if mats and not early:
        search = find_growing_product(mats, max_length=max_length, norm_P=P,
                                      max_level=max_level, accept=accept,
                                      max_products=int(max_products), deadline=deadline)
    seconds = time.perf_counter() - t0
    common: dict[str, Any] = dict(
        graph_set=gs.name, model=gs.model, h=float(hq), h_exact=hq,
        max_length=int(max_length), taus=tq,
        modes=modes_n, norm=norm_name,
        products=0 if search is None else search.products,
        checks=len(checks),
        searched_length=0 if search is None else search.covered,
        budget_hit=bool(search is not None and search.budget_hit),
        exhaustive=bool(search is not None and search.exhaustive and not budget_out[0]),
        growth_lower=0.0 if search is None else search.best_growth,
        growth_upper=None if search is None else search.growth_upper,
        best_cycle=() if search is None else tuple(steps[i] for i in search.best_word),
        seconds=seconds, time_limited=bool(search is not None and search.time_limited))
    cut = (" (the time limit cut the search: the result depends on the machine)"
           if common["time_limited"] else "")
    if proved:
        cyc, c = proved[0]
        cex = Counterexample(gs, hq, cyc, c)
        return FalsifyResult(Verdict.DISPROVED,
                             f"the cycle {cycle_str(cyc)} repeated forever does not converge: "
                             f"{c.reason}{cut}", cycle=cyc, check=c, counterexample=cex,
                             **common)
    if unproved:
        cyc, c = unproved[0]
        reason = (f"floating point sees growth along {cycle_str(cyc)} "
                  f"(rho ~ {c.rho:.10g}) but the rigorous check failed: {c.reason}; "
                  f"reported as a candidate, not a disproof")
        if budget_out[0]:
            reason += (f" (the budget of {max_checks} rigorous checks ran out; the search "
                       f"stopped there)")
        return FalsifyResult(Verdict.INCONCLUSIVE, reason + cut, candidate=cyc, check=c,
                             **common)
    if search is None:
        return FalsifyResult(Verdict.INCONCLUSIVE, "no step could be searched: every letter "
                             "overflows floating point at this h and tau", **common)
    if search.exhaustive and search.growth_upper is not None and search.growth_upper < 1:
        reason = (f"no cycle of up to {max_length} steps diverges; no product of these "
                  f"{len(steps)} steps survived the pruning, so every switching among exactly "
                  f"these steps converges (Gripenberg's bound, in floating point: joint "
                  f"spectral radius <= {search.growth_upper:.10g} < 1); other CT durations "
                  f"are not covered")
    else:
        if search.time_limited:
            why = " (the time limit stopped the search there: the result depends on the machine)"
        elif search.budget_hit:
            why = (f" (the work budget of {int(max_products)} cycles examined stopped the "
                   f"search there)")
        elif not search.exhaustive:
            why = " (not exhaustive: levels truncated or the check budget ran out)"
        else:
            why = ""
        reason = (f"no cycle of up to {search.covered} steps found that diverges{why}; best "
                  f"growth per step {search.best_growth:.10g}")
    return FalsifyResult(Verdict.INCONCLUSIVE, reason, **common)
