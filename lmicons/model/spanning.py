"""Directed spanning trees: which agents can steer a graph to consensus.

A graph has a *directed spanning tree* when some root reaches every agent along arrows (edge
``j -> i`` when ``a_ij > 0``); for undirected graphs this is connectivity. It is what makes the
single integrator's CT mode converge (paper, and docs/DESIGN.md section 1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import networkx as nx

__all__ = ["SpanningTreeReport", "spanning_tree_report", "ZERO"]

#: The zero weight every :class:`lmicons.GraphSet` built by ``from_adjacency`` shares: sparse
#: loops skip it by identity (``w is ZERO``), without a Fraction comparison per entry.
ZERO = Fraction(0)


@dataclass(frozen=True)
class SpanningTreeReport:
    """Whether one graph has a directed spanning tree, with the evidence.

    Attributes
    ----------
    graph : str
        The graph's name.
    has_spanning_tree : bool
    roots : tuple of str
        Agents that reach every agent along arrows (empty when there is no spanning tree).
    closed_groups : tuple of tuple of str
        When there is no spanning tree: two or more groups of agents that hear nobody
        outside their group; their disagreement never decays (a zero eigenvalue of ``L``
        besides the one of ``1``).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> r = GraphSet.example("path-3").spanning_trees()[0]
    >>> r.has_spanning_tree, r.roots
    (True, ('1', '2', '3'))
    >>> r = GraphSet.from_adjacency([[[0, 0, 0], [1, 0, 0], [0, 0, 0]]]).spanning_trees()[0]
    >>> r.has_spanning_tree, r.closed_groups
    (False, (('1',), ('3',)))
    """

    graph: str
    has_spanning_tree: bool
    roots: tuple[str, ...] = ()
    closed_groups: tuple[tuple[str, ...], ...] = ()

    def __str__(self) -> str:
        if self.has_spanning_tree:
            return f"{self.graph}: has a directed spanning tree (roots: {', '.join(self.roots)})"
        groups = "; ".join("{" + ", ".join(g) + "}" for g in self.closed_groups)
        return f"{self.graph}: no directed spanning tree (groups that hear no one else: {groups})"


def spanning_tree_report(A: Sequence[Sequence[Fraction]], graph: str,
                         nodes: Sequence[str]) -> SpanningTreeReport:
    """Whether one adjacency matrix has a directed spanning tree, with the evidence.

    Parameters
    ----------
    A : matrix of Fraction
        ``A[i][j]``: the weight with which agent ``i`` listens to agent ``j``.
    graph : str
        The graph's name.
    nodes : sequence of str
        The agents' labels.

    Returns
    -------
    SpanningTreeReport

    Examples
    --------
    >>> spanning_tree_report([[0, 0], [1, 0]], "G", ["a", "b"]).roots
    ('a',)

    Notes
    -----
    The condensation of the information-flow digraph has a spanning tree iff it has exactly
    one source component; those agents are the roots. O(n^2) with networkx.
    """
    n = len(nodes)
    g = nx.DiGraph()
    g.add_nodes_from(range(n))
    g.add_edges_from((j, i) for i, row in enumerate(A) for j, w in enumerate(row)
                     if w is not ZERO and i != j and w > 0)
    cond = nx.condensation(g)
    sources = [c for c in cond.nodes if cond.in_degree(c) == 0]
    groups = [tuple(nodes[v] for v in sorted(cond.nodes[c]["members"])) for c in sources]
    groups.sort(key=lambda grp: list(nodes).index(grp[0]))
    if len(sources) == 1:
        return SpanningTreeReport(graph, True, roots=groups[0])
    return SpanningTreeReport(graph, False, closed_groups=tuple(groups))
