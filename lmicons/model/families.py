"""Random graph-set families, reproducible from (family, parameters, seed) alone.

:func:`random_graph_set` draws the graph sets of a study (``lmicons sweep``): the same
arguments give the same set on every machine and every Python / numpy version, because the
random numbers come from SHA-256 in counter mode (specified below), not from a library
generator whose stream may change between releases.

Families
--------
``random-directed``
    Each of the ``m`` graphs: every ordered pair ``i != j`` has the edge ``j -> i`` (agent
    ``i`` listens to ``j``) with probability ``p``, its weight drawn from ``weights``.
``random-undirected``
    Each graph: every pair ``i < j`` is an undirected edge with probability ``p``.
``relabelled-copies``
    One ``random-directed`` graph and ``m - 1`` copies of it under random relabellings of
    the agents (same spectrum, different switching: where CQLFs get conservative).

A graph without a directed spanning tree (for undirected graphs: not connected) is redrawn
from the continuing stream, so every set can reach consensus for small ``h``.

Stream
------
Graph ``G_s`` (``s = 1..m``) is drawn from its own stream number ``s``; for
``relabelled-copies`` stream 0 draws the base graph ``G_1`` and stream ``s`` (``s = 1..m-1``)
the permutation ``pi`` of the copy ``G_{s+1}[i][j] = G_1[pi(i)][pi(j)]``. A stream's
64-bit words ``w_0, w_1, ...`` are the big-endian 8-byte blocks of
``SHA-256(key || k)`` for ``k = 0, 1, ...`` (``k`` as 8 big-endian bytes), where ``key`` is
the UTF-8 of the JSON ``["lmicons-graph/1", family, n, p, weights, seed, s]`` (``p`` and
the weights as exact ``"p/q"`` strings, compact separators). A coin with probability ``p``
is ``w < p 2^64``; a choice among ``k`` values is ``w mod k`` after rejecting
``w >= 2^64 - (2^64 mod k)``; a permutation is Fisher-Yates (``for i = n-1 .. 1: swap(i,
choice(i + 1))``). The pairs are visited row by row (``i`` then ``j``); a weight is drawn
right after its coin comes up. The key does not contain ``m``: the first ``m`` graphs of a
set with ``m + 1`` graphs are the set with ``m`` graphs (common random numbers).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from fractions import Fraction

from ..errors import ArgumentError
from ..proofs.exact import fraction_str, to_fraction
from .graphs import GraphSet

__all__ = ["FAMILIES", "random_graph_set"]

#: The generated families (``graphs: {family: ...}`` in a study file).
FAMILIES = ("random-directed", "random-undirected", "relabelled-copies")

#: Draws of one graph before giving up (a ``p`` far too small for ``n``).
MAX_ATTEMPTS = 1000


class _Stream:
    """SHA-256 in counter mode: 64-bit words, coins, choices, permutations."""

    def __init__(self, key: bytes) -> None:
        self.key, self.counter, self.words = key, 0, []

    def word(self) -> int:
        if not self.words:
            d = hashlib.sha256(self.key + self.counter.to_bytes(8, "big")).digest()
            self.counter += 1
            self.words = [int.from_bytes(d[i:i + 8], "big") for i in (24, 16, 8, 0)]
        return self.words.pop()

    def coin(self, p: Fraction) -> bool:
        return self.word() * p.denominator < p.numerator << 64

    def below(self, k: int) -> int:
        limit = (1 << 64) - (1 << 64) % k
        while True:
            w = self.word()
            if w < limit:
                return w % k

    def permutation(self, n: int) -> list[int]:
        perm = list(range(n))
        for i in range(n - 1, 0, -1):
            j = self.below(i + 1)
            perm[i], perm[j] = perm[j], perm[i]
        return perm


def _draw(stream: _Stream, n: int, p: Fraction, weights: Sequence[Fraction],
          directed: bool) -> list[list[Fraction]]:
    A = [[Fraction(0)] * n for _ in range(n)]
    for i in range(n):
        for j in range(n) if directed else range(i + 1, n):
            if i != j and stream.coin(p):
                w = weights[stream.below(len(weights))]
                A[i][j] = w
                if not directed:
                    A[j][i] = w
    return A


def _connected(A: list[list[Fraction]], directed: bool) -> bool:
    """A directed spanning tree (undirected: connectivity), by graph search from a root."""
    n = len(A)
    # information flows j -> i when A[i][j] > 0: a root reaches everyone along arrows
    out = [[i for i in range(n) if A[i][j] > 0] for j in range(n)]
    roots = range(n) if directed else range(1)
    for r in roots:
        seen, todo = {r}, [r]
        while todo:
            for v in out[todo.pop()]:
                if v not in seen:
                    seen.add(v)
                    todo.append(v)
        if len(seen) == n:
            return True
    return False


def _stream(family: str, n: int, p: Fraction, weights: Sequence[Fraction], seed: int,
            s: int) -> _Stream:
    key = json.dumps(["lmicons-graph/1", family, n, fraction_str(p),
                      [fraction_str(w) for w in weights], seed, s], separators=(",", ":"))
    return _Stream(key.encode())


def _graph(family: str, n: int, p: Fraction, weights: Sequence[Fraction], seed: int,
           s: int) -> list[list[Fraction]]:
    stream = _stream(family, n, p, weights, seed, s)
    directed = family != "random-undirected"
    for _ in range(MAX_ATTEMPTS):
        A = _draw(stream, n, p, weights, directed)
        if _connected(A, directed):
            return A
    kind = "directed spanning tree" if directed else "connected graph"
    raise ArgumentError(f"{family}: no {kind} in {MAX_ATTEMPTS} draws with n = {n}, "
                        f"p = {fraction_str(p)} (seed {seed}); use a larger p")


def _int(value: object, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ArgumentError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def random_graph_set(
    family: str,
    n: int,
    m: int,
    *,
    p: object,
    weights: Sequence[object] = (1,),
    seed: int = 0,
) -> GraphSet:
    """A random graph set of a study family, the same for the same arguments everywhere.

    Parameters
    ----------
    family : {"random-directed", "random-undirected", "relabelled-copies"}
        See the module docstring.
    n : int
        Agents (>= 2).
    m : int
        Graphs (>= 1).
    p : rational-like
        Edge probability in ``(0, 1]``, read exactly (``0.3`` is 3/10; ``"1/3"``).
    weights : sequence of rational-like
        Edge weights are drawn uniformly from these values (exact, > 0; repeats weigh
        more).
    seed : int
        Non-negative.

    Returns
    -------
    GraphSet
        Named ``{family}-n{n}-m{m}-s{seed}``, graphs ``G1..Gm`` on agents ``1..n``; every
        graph has a directed spanning tree (is connected, for ``random-undirected``). The
        description records the arguments.

    Raises
    ------
    ArgumentError
        Unknown family, bad ``n``, ``m``, ``p``, ``weights`` or ``seed``, or no graph with
        a spanning tree in 1000 draws (``p`` too small for ``n``).

    Examples
    --------
    >>> gs = random_graph_set("random-directed", 4, 2, p=0.5, weights=[1, 2], seed=7)
    >>> gs.name, gs.m, gs.n, gs.has_spanning_trees
    ('random-directed-n4-m2-s7', 2, 4, True)
    >>> gs == random_graph_set("random-directed", 4, 2, p="1/2", weights=[1, 2], seed=7)
    True
    >>> gs.adjacency[0] == random_graph_set("random-directed", 4, 3, p=0.5,
    ...                                     weights=[1, 2], seed=7).adjacency[0]
    True
    >>> c = random_graph_set("relabelled-copies", 5, 3, p=0.3, seed=1)
    >>> len({tuple(sorted(d)) for d in c.out_degrees}), c.adjacency[1] != c.adjacency[0]
    (1, True)

    Notes
    -----
    Cost: ``O(n^2)`` SHA-256 words per draw of a graph; the expected number of draws is the
    inverse of the probability that a draw has a spanning tree.
    """
    if family not in FAMILIES:
        raise ArgumentError(f"family must be one of {', '.join(FAMILIES)}, got {family!r}")
    n = _int(n, "n", 2)
    m = _int(m, "m", 1)
    seed = _int(seed, "seed", 0)
    pq = to_fraction(p, "p")
    if not 0 < pq <= 1:
        raise ArgumentError(f"p must be in (0, 1], got {p!r}")
    if isinstance(weights, (str, bytes)) or not isinstance(weights, Sequence) or not weights:
        raise ArgumentError(f"weights must be a non-empty list of numbers, got {weights!r}")
    ws = [to_fraction(w, "weight") for w in weights]
    for w, raw in zip(ws, weights, strict=True):
        if w <= 0:
            raise ArgumentError(f"weights must be > 0, got {raw!r}")
    if family == "relabelled-copies":
        base = _graph(family, n, pq, ws, seed, 0)
        mats = [base]
        for s in range(1, m):
            perm = _stream(family, n, pq, ws, seed, s).permutation(n)  # k is base's perm[k]
            mats.append([[base[perm[i]][perm[j]] for j in range(n)] for i in range(n)])
    else:
        mats = [_graph(family, n, pq, ws, seed, s) for s in range(1, m + 1)]
    desc = (f"{family}: n = {n}, m = {m}, p = {fraction_str(pq)}, weights "
            f"{{{', '.join(fraction_str(w) for w in ws)}}}, seed {seed} "
            "(lmicons.random_graph_set)")
    return GraphSet.from_adjacency(mats, names=[f"G{s + 1}" for s in range(m)],
                                   directed=family != "random-undirected",
                                   name=f"{family}-n{n}-m{m}-s{seed}", description=desc)
