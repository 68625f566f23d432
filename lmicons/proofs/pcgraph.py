"""Labelled graphs of path-complete certificates: De Bruijn graphs and path-completeness.

A :class:`LabelledGraph` has nodes (labelled by tuples of strings: for a De Bruijn graph the
word of the last ``k`` modes applied) and edges ``(u, v, s)`` labelled by a mode ``s``. It is
*path-complete* when every finite word over the modes labels a path
(:func:`path_completeness` decides it exactly, trusting nothing in the graph);
:func:`de_bruijn` builds the De Bruijn graph of order ``k`` (path-complete by construction)
and :func:`de_bruijn_error` checks that a graph is the De Bruijn graph it claims to be.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import CertificateError

__all__ = ["MAX_SUBSETS", "LabelledGraph", "de_bruijn", "de_bruijn_error", "path_completeness"]

Edge = tuple[int, int, str]

#: Subsets of nodes the exact path-completeness test may visit before giving up.
MAX_SUBSETS = 100_000


@dataclass(frozen=True)
class LabelledGraph:
    """A directed graph with edges labelled by modes (graph names of a graph set).

    Attributes
    ----------
    nodes : tuple of tuple of str
        One label per node: for a De Bruijn graph the node's word (the last ``k`` modes
        applied), otherwise any tuple of strings.
    edges : tuple of (int, int, str)
        ``(u, v, s)``: from node ``u`` to node ``v``, labelled by mode ``s`` (node indices
        into ``nodes``). It stands for ``V_v(A_s y) < kappa V_u(y)``.
    order : int or None
        The De Bruijn order ``k`` when the graph is declared to be one (the check then
        requires exactly the De Bruijn nodes and edges).

    Examples
    --------
    >>> g = de_bruijn(["G1", "G2"], 1)
    >>> g.nodes, g.edges
    ((('G1',), ('G2',)), ((0, 0, 'G1'), (0, 1, 'G2'), (1, 0, 'G1'), (1, 1, 'G2')))
    >>> g.node_name(1)
    'G2'
    """

    nodes: tuple[tuple[str, ...], ...]
    edges: tuple[Edge, ...]
    order: int | None = None

    def node_name(self, u: int) -> str:
        """A readable name of node ``u`` (its word joined by commas; ``"()"`` if empty)."""
        if not (isinstance(u, int) and 0 <= u < len(self.nodes)):
            return f"#{u}"
        return ",".join(self.nodes[u]) or "()"

    def edge_name(self, e: Edge) -> str:
        u, v, s = e
        return f"{self.node_name(u)} -> {self.node_name(v)} [{s}]"

    def to_dict(self) -> dict[str, Any]:
        return {"order": self.order, "nodes": [list(w) for w in self.nodes],
                "edges": [[u, v, s] for u, v, s in self.edges]}

    @classmethod
    def from_dict(cls, data: Any, source: str = "certificate") -> LabelledGraph:
        if not isinstance(data, dict) or not {"nodes", "edges"} <= set(data):
            raise CertificateError(f"{source}: graph must be an object with nodes and edges")
        nodes, edges, order = data["nodes"], data["edges"], data.get("order")
        if not isinstance(nodes, list) or any(
                not isinstance(w, list) or any(not isinstance(x, str) for x in w) for w in nodes):
            raise CertificateError(f"{source}: graph.nodes must be a list of lists of strings")
        if not isinstance(edges, list) or any(
                not isinstance(e, list) or len(e) != 3 or any(
                    isinstance(x, bool) or not isinstance(x, int) for x in e[:2])
                or not isinstance(e[2], str) for e in edges):
            raise CertificateError(f"{source}: graph.edges must be a list of [u, v, label] "
                                   "(u, v node indices, label a graph name)")
        if order is not None and (isinstance(order, bool) or not isinstance(order, int)):
            raise CertificateError(f"{source}: graph.order must be an integer or null")
        return cls(tuple(tuple(w) for w in nodes), tuple((e[0], e[1], e[2]) for e in edges),
                   order)


def de_bruijn(mode_names: Sequence[str], k: int) -> LabelledGraph:
    """The De Bruijn graph of order ``k`` over the modes: path-complete by construction.

    Nodes: the ``m^k`` words ``(w_1, ..., w_k)`` (lexicographic in the order of
    ``mode_names``); from each node ``u`` and each mode ``s`` one edge to
    ``v = (w_2, ..., w_k, s)`` labelled ``s`` (``m^(k+1)`` edges). A node is the record of the
    last ``k`` modes applied. Order 0 is one node with a self-loop per mode: a common
    quadratic Lyapunov function.

    Parameters
    ----------
    mode_names : sequence of str
        The modes (the graph names of a graph set), distinct.
    k : int
        The order, ``>= 0``.

    Returns
    -------
    LabelledGraph
        With ``order = k``.

    Raises
    ------
    ValueError
        ``k < 0`` or repeated names.

    Examples
    --------
    >>> g = de_bruijn(["a", "b"], 2)
    >>> len(g.nodes), len(g.edges), g.nodes[1], g.edge_name(g.edges[3])
    (4, 8, ('a', 'b'), 'a,b -> b,b [b]')
    >>> de_bruijn(["a", "b"], 0).edges
    ((0, 0, 'a'), (0, 0, 'b'))
    """
    names = list(mode_names)
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        raise ValueError(f"the De Bruijn order must be an integer >= 0, got {k!r}")
    if len(set(names)) != len(names) or not names:
        raise ValueError("the modes must be distinct and at least one")
    words = list(itertools.product(names, repeat=k))
    index = {w: i for i, w in enumerate(words)}
    edges = tuple((i, index[(w + (s,))[1:]], s) for i, w in enumerate(words) for s in names)
    return LabelledGraph(tuple(words), edges, k)


def path_completeness(graph: LabelledGraph, mode_names: Sequence[str],
                      max_subsets: int = MAX_SUBSETS) -> tuple[bool, str]:
    """Decide whether every finite word over the modes labels a path of the graph.

    Parameters
    ----------
    graph : LabelledGraph
        Its node indices and labels are not trusted: they are checked here.
    mode_names : sequence of str
        The modes of the graph set.
    max_subsets : int
        Budget of the exact test (see Notes).

    Returns
    -------
    (bool, str)
        Whether it is path-complete, and why (the word with no path when it is not).

    Examples
    --------
    >>> g = de_bruijn(["a", "b"], 1)
    >>> path_completeness(g, ["a", "b"])
    (True, 'every node has an outgoing edge for every mode')
    >>> cut = LabelledGraph(g.nodes, g.edges[1:], None)          # drop a -> a [a]
    >>> path_completeness(cut, ["a", "b"])
    (False, "not path-complete: the word 'a a' labels no path")

    Notes
    -----
    First the sufficient test: every node has an outgoing edge for every mode (then any word
    is followed from any node). If that fails, the exact test: the subset construction from
    the set of all nodes (the graph as an automaton whose every state is initial and
    accepting); the graph is path-complete iff the empty set is not reachable, and a
    shortest word reaching it labels no path. Breadth-first, at most ``max_subsets`` subsets
    (more: "undecided", reported as not proved).
    """
    names = list(mode_names)
    known = set(names)
    V = len(graph.nodes)
    if V == 0:
        return False, "the graph has no nodes"
    for e in graph.edges:
        u, v, s = e
        if not all(isinstance(x, int) and not isinstance(x, bool) and 0 <= x < V
                   for x in (u, v)):
            return False, f"edge {list(e)}: node index out of range (0..{V - 1})"
        if s not in known:
            return False, f"edge {list(e)}: label {s!r} is not a graph of the set"
    out: dict[str, list[set[int]]] = {s: [set() for _ in range(V)] for s in names}
    for u, v, s in graph.edges:
        out[s][u].add(v)
    if all(out[s][u] for s in names for u in range(V)):
        return True, "every node has an outgoing edge for every mode"
    start = frozenset(range(V))
    seen = {start: ()}
    queue = [start]
    while queue:
        nxt: list[frozenset[int]] = []
        for S in queue:
            for s in names:
                T = frozenset(v for u in S for v in out[s][u])
                if T in seen:
                    continue
                word = seen[S] + (s,)
                if not T:
                    return False, f"not path-complete: the word {' '.join(word)!r} labels no path"
                if len(seen) >= max_subsets:
                    return False, (f"path-completeness undecided after {max_subsets} subsets "
                                   "of nodes (not proved)")
                seen[T] = word
                nxt.append(T)
        queue = nxt
    return True, "path-complete (subset construction: every word labels a path)"


def de_bruijn_error(graph: LabelledGraph, mode_names: Sequence[str]) -> str | None:
    """Why the graph is not the De Bruijn graph of its declared order, or None.

    The nodes must be exactly the words of length ``order`` (any order) and the edges exactly
    the De Bruijn edges between them, each once.

    Examples
    --------
    >>> g = de_bruijn(["a", "b"], 2)
    >>> de_bruijn_error(g, ["a", "b"]) is None
    True
    >>> de_bruijn_error(LabelledGraph(g.nodes, g.edges[:-1], 2), ["a", "b"])
    'the edges are not those of the De Bruijn graph of order 2 (7 edges, expected 8)'
    """
    k = graph.order
    if k is None:
        return None
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        return f"declared De Bruijn order {k!r} is not an integer >= 0"
    m, V = len(list(mode_names)), len(graph.nodes)
    count = 1                     # m^k, computed only while it can still equal V: a file
    for _ in range(k if m > 1 else 0):   # declaring order 40 must not build 2^40 words
        count *= m
        if count > V:
            break
    if count != V:
        return (f"the graph has {V} nodes, not the m^k words of length {k} over the {m} "
                f"modes (declared De Bruijn order {k})")
    want = de_bruijn(mode_names, k)
    if len(graph.nodes) != len(want.nodes) or set(graph.nodes) != set(want.nodes):
        return (f"the nodes are not the {len(want.nodes)} words of length {k} over the "
                f"{len(list(mode_names))} modes (declared De Bruijn order {k})")
    where = {w: i for i, w in enumerate(graph.nodes)}
    expect = sorted((where[want.nodes[u]], where[want.nodes[v]], s) for u, v, s in want.edges)
    if sorted(graph.edges) != expect:
        return (f"the edges are not those of the De Bruijn graph of order {k} "
                f"({len(graph.edges)} edges, expected {len(expect)})")
    return None
