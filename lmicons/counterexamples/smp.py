"""The spectrum-maximizing cycle: the switching cycle that grows fastest per step at ``h``.

The true limit of ``h`` is where the joint spectral radius (JSR) of the DT maps
``A_s = I - h Lbar_s`` crosses 1, and for most small families the JSR is attained by one
cycle ``Pi`` (a *spectrum-maximizing product*, s.m.p.): ``JSR = rho(Pi)^(1/length)``. This
module searches for it, the JSR literature's lower-bound method.

* :func:`max_growth_product` - Gripenberg's branch and bound over a finite set of matrices:
  products are grown letter by letter, the best normalised spectral radius
  ``rho(Pi)^(1/length)`` seen is the lower bound, and a product is dropped as soon as one of
  its prefixes has ``||prefix||^(1/l)`` below that bound (no cycle through it can beat it).
  Each cycle's spectral radius is computed once per rotation class (and not for powers).
* :func:`lmicons.counterexamples.bestcycle.best_cycle` - the same over the DT maps (and optionally
  the CT flows) of a graph set, with cycles named by their steps.
* :func:`product_budget` - the default work budget (products examined), scaled with the size
  of the set: the same input gives the same answer on any machine and under any load.

Floating point only: a cycle found here is a proposal, to be checked by
:func:`lmicons.counterexamples.cycles.check_cycle` (as :func:`lmicons.smallest_falsified_h` does).

References
----------
G. Gripenberg, "Computing the joint spectral radius", Linear Algebra Appl. 234 (1996)
43-60. T. Mejstrik, "Algorithm 1011: Improved invariant polytope algorithm and applications",
ACM Trans. Math. Softw. 46(3) (2020). R. Jungers, "The Joint Spectral Radius: Theory and
Applications", Springer (2009).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from ..errors import ArgumentError

__all__ = ["GrowthBound", "max_growth_product", "product_budget", "SMP_MAX_LENGTH"]

#: longest cycle :func:`best_cycle` searches by default
SMP_MAX_LENGTH = 16
# a product is kept while every prefix grows at least the best growth times this (floating
# point ties, rotations and powers of the best cycle are not pruned by rounding)
_TINY = 1e-9
# memory for one chunk of extended products (bytes)
_CHUNK_BYTES = 6.4e7
# memory for the survivors of one length (bytes); longer levels are truncated to it
_LEVEL_BYTES = 4e8
# work-budget rule (see product_budget): products examined per search
_WORK = 2 * 10**8
_MIN_PRODUCTS = 200
_MAX_PRODUCTS = 200_000


def product_budget(k: int) -> int:
    """Default work budget of one cycle search: products examined, for ``k x k`` letters.

    ``clamp(2e8 // (k^3 + 1000), 200, 200000)``: a product costs about ``k^3`` flops (a
    matrix product, a norm, an eigenvalue problem) plus a fixed overhead, so a search costs
    about the same at every size (measured: 0.3-1 s per search at n = 5, 20 and 100 on
    one core); it counts work, never seconds.

    Parameters
    ----------
    k : int
        Size of the letters (``n - 1`` for a graph set on ``n`` agents).

    Returns
    -------
    int

    Examples
    --------
    >>> product_budget(4), product_budget(19), product_budget(99)
    (187969, 25448, 205)
    """
    k = max(int(k), 0)
    return max(_MIN_PRODUCTS, min(_MAX_PRODUCTS, _WORK // (k ** 3 + 1000)))


@dataclass(frozen=True)
class GrowthBound:
    """Result of :func:`max_growth_product` (floating point: a proposal, not a proof).

    Attributes
    ----------
    words : tuple of tuple of int
        The best cycles found (letter indices, first applied first), one per rotation class
        at its lexicographically smallest rotation, primitive (no powers), best first: at
        most ``max_candidates``, each with growth at least ``lower`` (when given) times
        ``1 - 1e-9``.
    growths : tuple of float
        Their growth per letter ``rho(Pi)^(1/length)``.
    best_word : tuple of int
        ``words[0]`` (``()`` when none).
    best_growth : float
        Its growth: a lower bound of the joint spectral radius (0.0 when none).
    lower : float or None
        The bound passed in: only cycles at least that good were sought.
    beats_lower : bool
        ``best_growth > lower (1 + 1e-9)`` (True when no ``lower`` was given and a cycle
        was found).
    growth_upper : float or None
        Gripenberg's upper bound of the joint spectral radius of the letters, when the search
        was exhaustive; None otherwise.
    covered : int
        Every cycle of up to this many letters was examined: a cycle of length ``<= covered``
        better than ``best_growth`` (times ``1 + 1e-9``) does not exist, in floating point.
    exhaustive : bool
        ``covered == max_length`` (or no product survived the pruning, then ``covered`` is
        ``max_length`` too).
    products : int
        Products examined (the work budget counts these).
    radii : int
        Spectral radii computed (one per rotation class).
    levels : int
        Longest product formed.
    budget_hit : bool
        ``max_products`` ended the search.
    truncated : bool
        A length had more survivors than ``max_level``; the most growing were kept (a beam
        search from there on).
    time_limited : bool
        The explicit ``time_limit`` ended the search (the result then depends on the machine).
    seconds : float
    """

    words: tuple[tuple[int, ...], ...]
    growths: tuple[float, ...]
    best_word: tuple[int, ...]
    best_growth: float
    lower: float | None
    beats_lower: bool
    growth_upper: float | None
    covered: int
    exhaustive: bool
    products: int
    radii: int
    levels: int
    budget_hit: bool
    truncated: bool
    time_limited: bool
    seconds: float


def _canonical(word: tuple[int, ...]) -> tuple[int, ...]:
    """Primitive root (``u^k -> u``) at its lexicographically smallest rotation.

    Examples
    --------
    >>> _canonical((1, 0, 1, 0)), _canonical((2, 0, 1))
    ((0, 1), (0, 1, 2))
    """
    n = len(word)
    for p in range(1, n + 1):
        if n % p == 0 and word == word[:p] * (n // p):
            word = word[:p]
            break
    return min(word[i:] + word[:i] for i in range(len(word)))


def _class_codes(words: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray] | None:
    """For words of one length ``t`` over ``N`` letters: the code of each word's smallest
    rotation (equal codes = same cycle up to rotation) and whether it is primitive; None when
    ``N^t`` does not fit in 62 bits (no deduplication then)."""
    B, t = words.shape
    if N < 2 or t * math.log2(N) > 62:
        return None
    top = np.int64(N) ** (t - 1)
    pw = np.int64(N) ** np.arange(t - 1, -1, -1, dtype=np.int64)
    code0 = words.astype(np.int64) @ pw
    code, best = code0.copy(), code0.copy()
    primitive = np.ones(B, dtype=bool)
    for r in range(t - 1):      # rotate left by one more letter: the leading one goes last
        lead = words[:, r].astype(np.int64)
        code = (code - lead * top) * N + lead
        primitive &= code != code0       # a power equals one of its nontrivial rotations
        np.minimum(best, code, out=best)
    return best, primitive


def max_growth_product(
    matrices: Sequence[np.ndarray],
    *,
    max_length: int = SMP_MAX_LENGTH,
    max_products: int | None = None,
    norm_P: np.ndarray | None = None,
    lower: float | None = None,
    max_level: int = 20000,
    max_candidates: int = 10,
    time_limit: float | None = None,
) -> GrowthBound:
    """The cycle of ``matrices`` with the largest growth ``rho(Pi)^(1/length)``
    (Gripenberg's branch and bound, with a work budget).

    Parameters
    ----------
    matrices : sequence of numpy.ndarray
        The letters, square, of one size, finite.
    max_length : int
        Longest cycle searched (>= 1).
    max_products : int, optional
        Work budget: products examined, all lengths together. Default
        :func:`product_budget` of the letters' size. The search stops exactly there (the
        order of work is fixed, so the answer does not depend on the machine).
    norm_P : numpy.ndarray, optional
        Symmetric positive definite ``P``: prune in ``||x||_P = sqrt(x^T P x)`` (a
        near-extremal norm, e.g. the best common quadratic Lyapunov function, prunes far more
        than the Euclidean default).
    lower : float, optional
        A growth already known (e.g. of a cycle in hand): products are pruned against it from
        the start, and only cycles at least this good are reported.
    max_level : int
        Survivors kept per length; beyond it the most growing ones are kept (the search is
        then a beam search from that length on, and not exhaustive).
    max_candidates : int
        Best cycles (rotation classes) reported.
    time_limit : float, optional
        Seconds; the search stops at the first chunk of work after it (``time_limited`` in
        the result). Default None: no clock is read for any decision.

    Returns
    -------
    GrowthBound

    Raises
    ------
    ArgumentError
        No matrices, shapes that differ or are not square, non-finite entries, or a bad
        ``max_length``, ``max_products``, ``lower``, ``max_level``, ``max_candidates`` or
        ``time_limit``.

    Examples
    --------
    The classic pair with joint spectral radius the golden ratio, attained by their product:

    >>> A = np.array([[1.0, 1.0], [0.0, 1.0]]); B = A.T
    >>> r = max_growth_product([A, B], max_length=8)
    >>> r.best_word, round(r.best_growth, 12), r.exhaustive
    ((0, 1), 1.61803398875, True)
    >>> r.growth_upper >= r.best_growth
    True

    Notes
    -----
    Products ``Pi = A_{i_t} ... A_{i_1}`` are formed length by length (left-multiplying one
    letter), in a fixed order and in chunks; after each chunk the best growth ``g`` seen
    (or ``lower``) sets the pruning level ``c = g (1 - 1e-9)``, and a product is extended
    only while every prefix has ``||A_{i_l} ... A_{i_1}||^(1/l) > c``. Completeness: if a
    cycle has growth ``> c``, some rotation of it has every prefix above ``c`` (otherwise
    cutting its periodic extension greedily into pruned pieces would make it grow at most
    like ``c^t``), so it is examined at its own length. Its spectral radius is computed once
    per rotation class (codes of the smallest rotation, for ``N^t < 2^62``), and not for
    powers ``u^k`` (the growth of ``u``). The bound: when every length up to ``max_length``
    was completed, every infinite product can be cut into pruned pieces and survivors of the
    last length, so the JSR is at most ``max(c, max over survivors of min over prefixes
    ||.||^(1/l))`` (Gripenberg, 1996). Cost: ``O(k^3)`` per product (batched numpy), at most
    ``max_products`` products; memory ``O(max_level N k^2)``.
    """
    mats = _validated(matrices)
    if isinstance(max_length, bool) or int(max_length) < 1:
        raise ArgumentError(f"max_length must be >= 1, got {max_length}")
    k = mats[0].shape[0]
    budget = product_budget(k) if max_products is None else max_products
    if isinstance(budget, bool) or int(budget) < 1:
        raise ArgumentError(f"max_products must be >= 1, got {max_products}")
    if lower is not None and not (math.isfinite(lower) and lower >= 0):
        raise ArgumentError(f"lower must be a finite number >= 0, got {lower}")
    if int(max_level) < 1 or int(max_candidates) < 1:
        raise ArgumentError(f"max_level and max_candidates must be >= 1, got {max_level} and "
                            f"{max_candidates}")
    if time_limit is not None and not (isinstance(time_limit, (int, float))
                                       and not isinstance(time_limit, bool) and time_limit > 0):
        raise ArgumentError(f"time_limit must be a positive number of seconds or None, "
                            f"got {time_limit!r}")
    t0 = time.perf_counter()
    deadline = None if time_limit is None else t0 + float(time_limit)
    budget, max_length = int(budget), int(max_length)
    letters = np.stack(mats)
    if norm_P is not None:
        P = np.asarray(norm_P, dtype=float)
        if P.shape != (k, k):
            raise ArgumentError(f"norm_P must be {k} x {k}, got shape {P.shape}")
        try:
            R = np.linalg.cholesky(0.5 * (P + P.T)).T            # P = R^T R
        except np.linalg.LinAlgError:
            raise ArgumentError("norm_P must be symmetric positive definite") from None
        letters = np.einsum("ij,njk,kl->nil", R, letters, np.linalg.inv(R))
    with threadpool_limits(limits=1, user_api="blas"):
        return _search(letters, max_length, budget, lower, int(max_level), int(max_candidates),
                       deadline, t0)


def _search(letters: np.ndarray, max_length: int, budget: int, lower: float | None,
            max_level: int, max_candidates: int, deadline: float | None,
            t0: float) -> GrowthBound:
    N, k = letters.shape[0], letters.shape[1]
    floor = 0.0 if lower is None else float(lower)
    st = _State(N, floor, max_candidates)
    level_cap = min(max_level, max(1, int(_LEVEL_BYTES // (8 * max(k, 1) ** 2))))
    chunk = max(1, int(_CHUNK_BYTES // (8 * N * max(k, 1) ** 2)))

    # length 1: every letter
    prods, words = letters.copy(), np.arange(N, dtype=np.int8 if N < 128 else np.int64)[:, None]
    mu = _norms(prods)
    st.products = N
    st.evaluate(prods, words, mu, 1)
    keep = mu > st.cut()
    prods, words, mu = prods[keep], words[keep], mu[keep]
    covered, length, truncated = 1, 1, False
    budget_hit = time_limited = overflow = False
    while len(prods) and length < max_length:
        t = length + 1
        nxt_p, nxt_w, nxt_m = [], [], []
        start = 0
        cut_short = trimmed = False
        while start < len(prods):
            if deadline is not None and time.perf_counter() > deadline:
                time_limited = cut_short = True
                break
            room = (budget - st.products) // N
            if room < 1:
                budget_hit = cut_short = True
                break
            stop = start + min(chunk, room)
            c = st.cut()
            alive = mu[start:stop] > c           # the best may have risen since
            P_ = prods[start:stop][alive]
            W_ = words[start:stop][alive]
            M_ = mu[start:stop][alive]
            start = stop
            if not len(P_):
                continue
            with np.errstate(all="ignore"):       # overflow: an infinite candidate
                new = np.matmul(letters[None, :, :, :], P_[:, None, :, :]).reshape(-1, k, k)
            st.products += len(new)
            W = np.concatenate([np.repeat(W_, N, axis=0),
                                np.tile(np.arange(N, dtype=W_.dtype), len(W_))[:, None]], axis=1)
            with np.errstate(all="ignore"):
                own = _norms(new) ** (1.0 / t)
            Mn = np.minimum(np.repeat(M_, N), own)
            st.evaluate(new, W, Mn, t)
            finite = np.isfinite(own)        # overflowed products: candidates, not extended
            overflow = overflow or not finite.all()
            go = (Mn > st.cut()) & finite
            nxt_p.append(new[go])
            nxt_w.append(W[go])
            nxt_m.append(Mn[go])
            if sum(len(x) for x in nxt_m) > 2 * level_cap:     # bounded memory
                nxt_p, nxt_w, nxt_m = _top([np.concatenate(nxt_p)], [np.concatenate(nxt_w)],
                                           [np.concatenate(nxt_m)], level_cap)
                trimmed = True
        length = t
        prods = np.concatenate(nxt_p) if nxt_p else prods[:0]
        words = np.concatenate(nxt_w) if nxt_w else np.zeros((0, t), dtype=words.dtype)
        mu = np.concatenate(nxt_m) if nxt_m else mu[:0]
        keep = mu > st.cut()
        prods, words, mu = prods[keep], words[keep], mu[keep]
        if cut_short:
            break
        if not truncated:
            covered = t         # every product of length t was formed and examined
        if trimmed or len(prods) > level_cap:
            top = np.argsort(-mu, kind="stable")[:level_cap]
            prods, words, mu = prods[top], words[top], mu[top]
            truncated = True
    exhaustive = not (budget_hit or time_limited or truncated or overflow) and (
        covered == max_length or len(prods) == 0)
    if exhaustive:
        covered = max_length
    upper = None
    if exhaustive:
        upper = max(st.cut(), st.best, float(np.max(mu)) if len(mu) else 0.0)
    found = st.ranked()
    best_g = found[0][0] if found else 0.0
    return GrowthBound(
        words=tuple(w for _, w in found), growths=tuple(g for g, _ in found),
        best_word=found[0][1] if found else (), best_growth=best_g, lower=lower,
        beats_lower=bool(found) and (lower is None or best_g > float(lower) * (1 + _TINY)),
        growth_upper=upper, covered=covered, exhaustive=exhaustive, products=st.products,
        radii=st.radii, levels=length, budget_hit=budget_hit, truncated=truncated,
        time_limited=time_limited, seconds=time.perf_counter() - t0)


def _top(P: list[np.ndarray], W: list[np.ndarray], M: list[np.ndarray],
         cap: int) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """The ``cap`` survivors with the largest ``mu`` (stable order)."""
    top = np.argsort(-M[0], kind="stable")[:cap]
    return [P[0][top]], [W[0][top]], [M[0][top]]


def _validated(matrices: Sequence[np.ndarray]) -> list[np.ndarray]:
    if matrices is None or len(matrices) == 0:
        raise ArgumentError("no matrices to search")
    mats = [np.asarray(M, dtype=float) for M in matrices]
    k = mats[0].shape[0] if mats[0].ndim == 2 else -1
    for i, M in enumerate(mats):
        if M.ndim != 2 or M.shape != (k, k):
            raise ArgumentError(f"matrix {i}: shape {M.shape}, expected ({k}, {k})")
        if not np.all(np.isfinite(M)):
            raise ArgumentError(f"matrix {i}: has non-finite entries")
    return mats


def _norms(T: np.ndarray) -> np.ndarray:
    if T.shape[-1] == 0:
        return np.zeros(len(T))
    with np.errstate(all="ignore"):
        bad = ~np.all(np.isfinite(T), axis=(1, 2))
        if bad.any():
            out = np.full(len(T), np.inf)
            if (~bad).any():
                out[~bad] = np.linalg.norm(T[~bad], ord=2, axis=(1, 2))
            return out
        return np.linalg.norm(T, ord=2, axis=(1, 2))


class _State:
    """The search's running best: growth floor, top rotation classes, counters."""

    def __init__(self, N: int, floor: float, max_candidates: int) -> None:
        self.N = N
        self.floor = floor
        self.best = 0.0
        self.top: dict[tuple[int, ...], float] = {}
        self.max_candidates = max_candidates
        self.products = 0
        self.radii = 0

    def cut(self) -> float:
        return max(self.best, self.floor) * (1 - _TINY)

    def evaluate(self, prods: np.ndarray, words: np.ndarray, mu: np.ndarray, t: int) -> None:
        """Spectral radii of the products still alive (``mu`` above the cut), once per
        rotation class; the best ones enter the candidate list."""
        idx = np.flatnonzero(mu > self.cut())
        if not len(idx):
            return
        codes = _class_codes(words[idx], self.N) if t > 1 else None
        if codes is not None:
            best, primitive = codes
            idx, best = idx[primitive], best[primitive]
            _, first = np.unique(best, return_index=True)
            idx = idx[np.sort(first)]
        sub = prods[idx]
        finite = np.all(np.isfinite(sub), axis=(1, 2))
        rho = np.full(len(idx), np.inf)
        if sub.shape[-1] == 0:
            rho[:] = 0.0
        elif finite.any():
            rho[finite] = np.max(np.abs(np.linalg.eigvals(sub[finite])), axis=1)
        self.radii += len(idx)
        with np.errstate(over="ignore"):
            growth = rho ** (1.0 / t)
        floor = self.floor * (1 - _TINY)
        for j in np.argsort(-growth, kind="stable")[:self.max_candidates]:
            g = float(growth[j])
            if g < floor:
                break
            if len(self.top) >= self.max_candidates and g <= min(self.top.values()):
                break
            key = _canonical(tuple(int(v) for v in words[idx[j]]))
            if self.top.get(key, -1.0) < g:
                self.top[key] = g
            if len(self.top) > self.max_candidates:
                del self.top[min(self.top, key=lambda w: (self.top[w], w))]
        fin = growth[np.isfinite(growth)]
        if len(fin):
            self.best = max(self.best, float(np.max(fin)))

    def ranked(self) -> list[tuple[float, tuple[int, ...]]]:
        return sorted(((g, w) for w, g in self.top.items()), key=lambda gw: (-gw[0], gw[1]))
