"""Longer cycles from a repeated block: ``Q^j X`` for every ``j`` up to a length.

A cycle search over words up to a fixed length finds the spectrum-maximizing product (s.m.p.)
only when it is that short. A common shape of the s.m.p. is a block ``Q`` repeated ``k``
times and a short "kick" ``X`` (``Pi = Q^k X``): ``Q`` alone grows slightly less than the
s.m.p. and ``X`` alone contracts, but ``X`` maps ``Q``'s leading direction onto itself with
a gain, so ``rho(Q^k X)^(1/(k |Q| + |X|))`` rises with ``k``, then falls back to
``rho(Q)^(1/|Q|)`` - its maximum can lie far beyond the searched length (a 47-step
``(G1 G2 G2)^15 G1 G2`` on a 5-agent double-integrator pair, where the search stopped at
32 steps). :func:`block_decompositions` finds ``Q`` and ``X`` in a cycle the search found,
:func:`power_variants` ranks every ``Q^j X`` up to a length by its growth per step - one
matrix product and one eigenvalue problem per ``j``.

Floating point only: a word found here is a proposal, to be checked exactly
(:func:`lmicons.counterexamples.cycles.check_cycle`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import ArgumentError

__all__ = ["block_decompositions", "power_variants", "POWER_MAX_LENGTH", "POWER_MAX_PERIOD",
           "POWER_BLOCKS"]

#: longest word :func:`power_variants` builds by default
POWER_MAX_LENGTH = 128
#: longest repeated block :func:`block_decompositions` looks for by default
POWER_MAX_PERIOD = 8
#: blocks :func:`block_decompositions` returns by default
POWER_BLOCKS = 3


def block_decompositions(word: Sequence[int], *, max_period: int = POWER_MAX_PERIOD,
                         count: int = POWER_BLOCKS) -> list[tuple[tuple[int, ...], int,
                                                                  tuple[int, ...]]]:
    """Cyclic decompositions ``word ~ Q^k X`` with a block ``Q`` repeated ``k >= 2`` times.

    Over the rotations of ``word`` and the blocks ``Q`` of at most ``max_period`` letters
    that start them, the longest run of repeats of each block; the ``count`` blocks whose
    repeats cover most letters (``k |Q|``; ties to the shorter block, then the earlier
    rotation), one decomposition per block up to rotation, with a non-empty rest ``X`` that
    is not itself a power of ``Q``.

    Parameters
    ----------
    word : sequence of int
        A cycle, letter indices in the order applied (any rotation is the same cycle).
    max_period, count : int

    Returns
    -------
    list of (tuple, int, tuple)
        ``(Q, k, X)``, best first; empty when no block repeats (the block of a pure power
        ``Q^k`` gives none: its powers are the word itself).

    Examples
    --------
    >>> for d in block_decompositions([0, 1, 0, 1, 1, 0, 1, 1, 0, 1, 1]):
    ...     print(d)
    ((1, 0, 1, 1, 0), 2, (1,))
    ((1, 0, 1), 3, (1, 0))
    ((0, 1), 2, (1, 0, 1, 1, 0, 1, 1))
    >>> block_decompositions([1, 0, 1, 0, 1, 0])            # (1 0)^3: a pure power
    []
    """
    w = tuple(int(a) for a in word)
    L = len(w)
    if max_period < 1 or count < 1:
        raise ArgumentError(f"max_period and count must be >= 1, got {max_period}, {count}")
    runs: dict[tuple[int, ...], tuple[int, int, int, int]] = {}   # canonical Q -> key
    for r in range(L):
        for q in range(1, min(max_period, L // 2) + 1):
            block = tuple(w[(r + j) % L] for j in range(q))
            k = 1
            while (k + 1) * q <= L and all(w[(r + k * q + j) % L] == block[j]
                                           for j in range(q)):
                k += 1
            rest = L - k * q
            if k < 2 or rest == 0 or (rest % q == 0 and all(
                    w[(r + k * q + j) % L] == block[j % q] for j in range(rest))):
                continue
            if any(block == block[:d] * (q // d) for d in range(1, q) if q % d == 0):
                continue                        # a power of a shorter block: counted there
            canon = min(block[i:] + block[:i] for i in range(q))
            key = (-k * q, q, r, k)
            if canon not in runs or key < runs[canon]:
                runs[canon] = key
    out = []
    for _, q, r, k in sorted(runs.values())[:count]:
        Q = tuple(w[(r + j) % L] for j in range(q))
        X = tuple(w[(r + k * q + j) % L] for j in range(L - k * q))
        out.append((Q, k, X))
    return out


def power_variants(letters: Sequence[np.ndarray], word: Sequence[int], *,
                   max_length: int = POWER_MAX_LENGTH, max_period: int = POWER_MAX_PERIOD,
                   count: int = POWER_BLOCKS) -> list[tuple[float, tuple[int, ...]]]:
    """Every ``Q^j X`` of :func:`block_decompositions` up to ``max_length`` letters, fastest
    first.

    Parameters
    ----------
    letters : sequence of numpy.ndarray
        The square maps the word's indices name.
    word : sequence of int
        A cycle (first letter applied first).
    max_length, max_period, count : int
        The longest word built; the decompositions' longest block and their number.

    Returns
    -------
    list of (float, tuple of int)
        ``(rho(Q^j X)^(1/length), Q^j X)`` for ``j = 1, 2, ...`` (non-finite growths
        dropped), sorted by growth, largest first; empty when ``word`` has no repeated block.

    Examples
    --------
    ``Q`` keeps the first axis and shrinks the second, ``X`` alone contracts
    (``rho(X) = 0.87``) but stretches the first axis: ``Q^3 X`` grows fastest per step, ahead
    of ``Q^2 X`` (the cycle given) and ``Q^4 X``:

    >>> Q = np.diag([1.0, 0.7]); X = np.array([[1.2, 0.2], [-1.1, 0.2]])
    >>> top = power_variants([Q, X], [0, 0, 1], max_length=40)
    >>> [(round(g, 4), w) for g, w in top[:3]]
    [(1.0308, (0, 0, 0, 1)), (1.0296, (0, 0, 1)), (1.0287, (0, 0, 0, 0, 1))]
    """
    mats = [np.asarray(a, dtype=float) for a in letters]
    N = mats[0].shape[0]

    def product(w: Sequence[int]) -> np.ndarray:
        T = np.eye(N)
        for i in w:
            T = mats[i] @ T
        return T

    seen: set[tuple[int, ...]] = set()
    out: list[tuple[float, tuple[int, ...]]] = []
    for Q, _, X in block_decompositions(word, max_period=max_period, count=count):
        TQ = product(Q)
        P, log_scale = product(X), 0.0          # X after Q^j is P * exp(log_scale)
        j = 0
        with np.errstate(all="ignore"):
            while len(X) + (j + 1) * len(Q) <= max_length:
                j += 1
                P = P @ TQ                       # a rotation of Q^j X: the same spectrum
                scale = float(np.max(np.abs(P)))
                if not (math.isfinite(scale) and scale > 0):
                    break
                P, log_scale = P / scale, log_scale + math.log(scale)
                w = Q * j + X
                if w in seen:
                    continue
                seen.add(w)
                rad = float(np.max(np.abs(np.linalg.eigvals(P))))
                if math.isfinite(rad) and rad > 0:
                    out.append((math.exp((math.log(rad) + log_scale) / len(w)), w))
    out.sort(key=lambda t: (-t[0], len(t[1])))
    return out
