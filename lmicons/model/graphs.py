"""Graph sets: validation, loading (JSON/YAML, numpy, networkx) and Laplacians.

Convention (used everywhere in lmicons): ``a_ij`` is the weight with which agent ``i``
listens to agent ``j``, i.e. the edge ``j -> i``; information flows along the arrows. The
Laplacian is ``L = diag(A 1) - A`` so ``L 1 = 0``. In networkx terms an edge ``(u, v,
weight=w)`` of a ``DiGraph`` means ``v`` listens to ``u`` (``a_vu = w``); an undirected
``Graph`` gives a symmetric ``A``.

Weights are kept exactly (as :class:`fractions.Fraction`): a weight written ``0.1`` in a
file is exactly 1/10; a float in a numpy array is the binary double it holds. The exact
weights are what certificates prove things about.
"""

from __future__ import annotations

import contextlib
import dataclasses
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property
from pathlib import Path
from typing import Any

import networkx as nx  # noqa: F401 - from_networkx takes networkx graphs
import numpy as np

from ..errors import DimensionError, GraphSetError, LmiconsWarning
from .agent import Agent
from .delay import Delay
from .graphformats import GRAPH_SUFFIXES, read_graph_source
from .graphinput import (
    _items,
    _rows,
    _weight,
    example_names,
    example_path,
    graph_set_fields,
    naming,
    read_graph_file,
)
from .modelviews import ModelViews
from .spanning import ZERO, SpanningTreeReport, spanning_tree_report

__all__ = ["GraphSet", "SpanningTreeReport", "example_names", "example_path"]


@dataclass(frozen=True)
class GraphSet(ModelViews):
    """A finite family of weighted digraphs on the same agents (the switching topologies).

    Build one with :meth:`from_adjacency`, :meth:`from_networkx`, :meth:`load` (JSON/YAML in
    the format of docs/DESIGN.md section 8) or :meth:`example`. The constructor validates its
    arguments and raises :class:`~lmicons.errors.GraphSetError` naming the graph and entry.

    Parameters
    ----------
    adjacency : tuple of tuple of tuple of Fraction
        Exact adjacency matrices; ``adjacency[s][i][j]`` is the weight with which agent
        ``i`` listens to agent ``j`` in graph ``s``. Diagonals must be zero.
    graph_names : tuple of str
    nodes : tuple of str
    name : str
    directed : bool
        False when the set was given as undirected graphs (then every matrix is symmetric).
    description : str
    agent : Agent, optional
        The agents' dynamics (:class:`lmicons.Agent`; None, the default, is the single
        integrator of the paper). With an agent the set is the network as verified: its
        reduced family (:func:`lmicons.model.subspace.rational_reduced`) is the agent's. Use
        :meth:`with_agent`.

    Examples
    --------
    >>> gs = GraphSet.from_adjacency([[[0, 1], [1, 0]]], names=["K2"])
    >>> gs.n, gs.m, gs.undirected
    (2, 1, True)
    >>> gs.laplacians[0].tolist()
    [[1.0, -1.0], [-1.0, 1.0]]
    """

    adjacency: tuple[tuple[tuple[Fraction, ...], ...], ...]
    graph_names: tuple[str, ...]
    nodes: tuple[str, ...]
    name: str = "graph-set"
    directed: bool = True
    description: str = field(default="", compare=False)
    agent: Agent | None = None
    delay: Delay | None = None
    bound_h: Fraction | None = None
    _cache: dict[str, Any] = field(default_factory=dict, init=False, repr=False,
                                   compare=False, hash=False)

    def __post_init__(self) -> None:
        if len(self.adjacency) == 0:
            raise GraphSetError("the graph set is empty: give at least one graph")
        if len(self.graph_names) != len(self.adjacency):
            raise GraphSetError(
                f"{len(self.graph_names)} names for {len(self.adjacency)} graphs")
        if len(set(self.graph_names)) != len(self.graph_names):
            dup = sorted({g for g in self.graph_names if self.graph_names.count(g) > 1})
            raise GraphSetError(f"graph names must be unique; repeated: {', '.join(dup)}")
        if len(set(self.nodes)) != len(self.nodes):
            dup = sorted({v for v in self.nodes if self.nodes.count(v) > 1})
            raise GraphSetError(f"agent labels must be unique; repeated: {', '.join(dup)}")
        n = len(self.nodes)
        for gname, A in zip(self.graph_names, self.adjacency, strict=True):
            if len(A) != n or any(len(row) != n for row in A):
                raise DimensionError(f"graph {gname!r}: adjacency must be {n} x {n}")
            for i in range(n):
                if A[i][i] != 0:
                    raise GraphSetError(f"graph {gname!r}: diagonal entry ({i + 1}, {i + 1}) "
                                        "must be 0 (use from_adjacency, which drops it)")
                # the shared zero (from_adjacency's) needs no check: skipped by identity
                for j in [j for j, w in enumerate(A[i]) if w is not ZERO]:
                    w = A[i][j]
                    if not isinstance(w, Fraction):
                        raise GraphSetError(f"graph {gname!r}: entry ({i + 1}, {j + 1}) "
                                            "must be a Fraction")
                    if w < 0:
                        raise GraphSetError(f"graph {gname!r}: entry ({i + 1}, {j + 1}) is "
                                            f"{float(w):g}: weights must be >= 0")
            if not self.directed and not _symmetric(A):
                i, j = next((i, j) for i in range(n) for j in range(i) if A[i][j] != A[j][i])
                raise GraphSetError(
                    f"graph {gname!r} is declared undirected but entry ({i + 1}, {j + 1}) = "
                    f"{float(A[i][j]):g} differs from entry ({j + 1}, {i + 1}) = "
                    f"{float(A[j][i]):g}")
        if n < 2:
            raise DimensionError(f"the graph set has {n} agent(s): consensus needs at least 2")
        if self.agent is not None:
            if not isinstance(self.agent, Agent):
                raise GraphSetError(f"agent must be an lmicons.Agent, got "
                                    f"{type(self.agent).__name__}")
            if self.agent.is_single_integrator:
                object.__setattr__(self, "agent", None)   # the paper's model, bit for bit
        self._check_model()

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_adjacency(
        cls,
        arrays: Sequence[Any] | Mapping[str, Any],
        names: Sequence[str] | None = None,
        directed: bool | None = None,
        *,
        nodes: Sequence[str] | None = None,
        name: str = "graph-set",
        description: str = "",
    ) -> GraphSet:
        """Graph set from adjacency matrices (numpy arrays or nested lists).

        Parameters
        ----------
        arrays : sequence of array-like, or mapping name -> array-like
            ``arrays[s][i][j]`` is the weight with which agent ``i`` listens to agent
            ``j`` (edge ``j -> i``). Entries may be ints, floats, Fractions or numeric
            strings such as ``"1/3"``.
        names : sequence of str, optional
            Graph names (default ``G1, G2, ...``, or the mapping's keys).
        directed : bool, optional
            ``False`` requires symmetric matrices; ``None`` (default) infers it: the set is
            undirected when every matrix is symmetric.
        nodes : sequence of str, optional
            Agent labels (default ``1..n``).
        name, description : str
            Label and provenance of the set.

        Returns
        -------
        GraphSet

        Raises
        ------
        GraphSetError
            Empty set, negative / NaN / infinite weights, asymmetric matrix declared
            undirected, repeated names.
        DimensionError
            Non-square matrices, sizes that differ across the set, fewer than 2 agents.

        Warns
        -----
        LmiconsWarning
            For nonzero diagonal entries: they cancel in ``L`` and are dropped.

        Examples
        --------
        >>> import numpy as np
        >>> ring = np.roll(np.eye(4), -1, axis=1)        # agent i listens to agent i+1
        >>> gs = GraphSet.from_adjacency([ring], names=["ring"])
        >>> gs.undirected, gs.spanning_trees()[0].has_spanning_tree
        (False, True)
        >>> GraphSet.from_adjacency([[[0, -1], [1, 0]]])  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        lmicons.errors.GraphSetError: graph 'G1': entry (1, 2) (agent '1' listening ... >= 0
        """
        arrays, names = _items(arrays, names)
        if names is None:
            names = [f"G{s + 1}" for s in range(len(arrays))]
        names = [str(x) for x in names]
        if len(names) != len(arrays):
            raise GraphSetError(f"{len(names)} names given for {len(arrays)} graphs")
        mats: list[list[list[Any]]] = []
        for gname, arr in zip(names, arrays, strict=True):
            rows = _rows(arr, gname)
            mats.append(rows)
        n0 = len(mats[0])
        for gname, rows in zip(names, mats, strict=True):
            if len(rows) != n0:
                raise DimensionError(
                    f"graph {gname!r} has {len(rows)} agents, but graph {names[0]!r} has {n0}")
        if nodes is None:
            nodes = [str(i + 1) for i in range(n0)]
        nodes = [str(v) for v in nodes]
        if len(nodes) != n0:
            raise DimensionError(f"{len(nodes)} agent labels given for {n0} agents")
        exact = []
        for gname, rows in zip(names, mats, strict=True):
            A = []
            for i, row in enumerate(rows):
                out = []
                for j, v in enumerate(row):
                    if v is ZERO or (v.__class__ in _PLAIN and v == 0) or (
                            v.__class__ is str and v in _ZERO_TEXT):
                        out.append(ZERO)      # the common case of a sparse graph: no checks
                        continue
                    where = (f"graph {gname!r}: entry ({i + 1}, {j + 1}) "
                             f"(agent {nodes[i]!r} listening to agent {nodes[j]!r})")
                    w = _weight(v, where)
                    if w == 0:
                        w = ZERO
                    elif i == j:
                        warnings.warn(
                            f"graph {gname!r}: diagonal entry ({i + 1}, {i + 1}) = {float(w):g} "
                            "ignored (self-loops cancel in the Laplacian)",
                            LmiconsWarning, stacklevel=2)
                        w = Fraction(0)
                    out.append(w)
                A.append(tuple(out))
            exact.append(tuple(A))
        symmetric = all(_symmetric(A) for A in exact)
        if directed is None:
            directed = not symmetric
        return cls(tuple(exact), tuple(names), tuple(nodes), name=name, directed=bool(directed),
                   description=description)

    @classmethod
    def from_networkx(
        cls,
        graphs: Sequence[nx.Graph] | Mapping[str, nx.Graph],
        names: Sequence[str] | None = None,
        *,
        nodes: Sequence[Any] | None = None,
        weight: str = "weight",
        name: str = "graph-set",
        description: str = "",
    ) -> GraphSet:
        """Graph set from networkx graphs on the same agents.

        Parameters
        ----------
        graphs : sequence of networkx graphs, or mapping name -> graph
            In a ``DiGraph`` an edge ``u -> v`` means ``v`` listens to ``u``; a ``Graph``
            gives symmetric weights. Multigraphs add parallel edges.
        names : sequence of str, optional
            Graph names (default ``G1, G2, ...``, or the graphs' ``name`` attributes, or
            the mapping's keys).
        nodes : sequence, optional
            Agent order. Default: the first graph's node order; every graph must then have
            the same node set. Given explicitly, graphs may omit isolated agents.
        weight : str
            Edge attribute holding the weight (missing means 1).

        Returns
        -------
        GraphSet

        Raises
        ------
        GraphSetError
            Different node sets, negative or non-finite weights, mixed Graph/DiGraph.

        Examples
        --------
        >>> import networkx as nx  # noqa: F401 - from_networkx takes networkx graphs
        >>> gs = GraphSet.from_networkx([nx.path_graph(3), nx.cycle_graph(3)])
        >>> gs.graph_names, gs.nodes, gs.undirected
        (('G1', 'G2'), ('0', '1', '2'), True)
        >>> star = nx.DiGraph([(0, 1), (0, 2)])            # agent 0 talks to 1 and 2
        >>> GraphSet.from_networkx([star]).adjacency_arrays[0].tolist()
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
        """
        graphs, names = _items(graphs, names)
        if names is None:
            names = [str(g.name) if getattr(g, "name", "") else f"G{s + 1}"
                     for s, g in enumerate(graphs)]
            if len(set(names)) != len(names):
                names = [f"G{s + 1}" for s in range(len(graphs))]
        kinds = {g.is_directed() for g in graphs}
        if len(kinds) > 1:
            raise GraphSetError("mix of directed and undirected networkx graphs; convert them "
                                "to one kind (G.to_directed() keeps both directions)")
        directed = kinds.pop()
        if nodes is None:
            order = list(graphs[0].nodes)
            for gname, g in zip(names, graphs, strict=True):
                if set(g.nodes) != set(order):
                    missing = [v for v in order if v not in g]
                    extra = [v for v in g.nodes if v not in set(order)]
                    raise GraphSetError(
                        f"graph {gname!r} has a different agent set (missing {missing}, "
                        f"extra {extra}); pass nodes=... to fix the agent list")
        else:
            order = list(nodes)
            known = set(order)
            for gname, g in zip(names, graphs, strict=True):
                extra = [v for v in g.nodes if v not in known]
                if extra:
                    raise GraphSetError(f"graph {gname!r} has agents {extra} not in nodes")
        index = {v: k for k, v in enumerate(order)}
        n = len(order)
        mats = []
        for gname, g in zip(names, graphs, strict=True):
            A = [[Fraction(0)] * n for _ in range(n)]
            for u, v, w in g.edges(data=weight, default=1):
                where = f"graph {gname!r}: edge ({u!r}, {v!r}) weight"
                wf = _weight(w, where)
                if u == v:
                    if wf != 0:
                        warnings.warn(f"graph {gname!r}: self-loop at {u!r} ignored (self-loops "
                                      "cancel in the Laplacian)", LmiconsWarning, stacklevel=2)
                    continue
                i, j = index[v], index[u]  # v listens to u
                A[i][j] += wf
                if not directed:
                    A[j][i] += wf
            mats.append(tuple(tuple(r) for r in A))
        return cls(tuple(mats), tuple(str(x) for x in names), tuple(str(v) for v in order),
                   name=name, directed=directed, description=description)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "graph set") -> GraphSet:
        """Graph set from the file format of docs/DESIGN.md section 8 (already parsed).

        Parameters
        ----------
        data : mapping
            ``{"name", "directed", "nodes", "graphs": {name: {"edges": [[u, v, w], ...]}
            | {"adjacency": [[...], ...]}}, "description"}``. ``nodes`` may be omitted when
            every graph gives an adjacency matrix.
        source : str
            Where the data came from, for error messages.

        Returns
        -------
        GraphSet

        Raises
        ------
        GraphSetError
            Missing keys, unknown agents in an edge list, repeated edges, bad weights.

        Examples
        --------
        >>> gs = GraphSet.from_dict({"directed": True, "nodes": ["a", "b", "c"],
        ...     "graphs": {"G": {"edges": [["a", "b"], ["b", "c", "1/2"]]}}})
        >>> gs.adjacency[0][2][1]      # c listens to b with weight 1/2
        Fraction(1, 2)
        """
        # every error names the source (a file): the graph and entry follow
        with naming(source) if source != "graph set" else contextlib.nullcontext():
            arrays, names, directed, nodes, name, description = graph_set_fields(data, source)
            gs = cls.from_adjacency(arrays, names=names, directed=directed, nodes=nodes,
                                    name=name, description=description)
        if isinstance(data, Mapping):
            gs = gs.with_model_data(data, source)
        return gs

    @classmethod
    def load(cls, path: str | Path) -> GraphSet:
        """Read a graph set from a file, by its suffix: JSON or YAML (docs/DESIGN.md section
        8), a CSV edge list, GraphML or a MATLAB ``.mat`` file
        (:mod:`lmicons.model.graphformats`).

        Numbers in the file are read exactly: ``0.1`` is 1/10; strings like ``"1/3"`` are
        accepted as weights. Every error names the file (and the graph and entry).

        Parameters
        ----------
        path : str or Path
            ``*.json``, ``*.yaml`` or ``*.yml``; ``*.csv`` (``source,target[,weight]
            [,graph]``: an edge ``u -> v`` means ``v`` listens to ``u``), ``*.graphml`` (each
            ``<graph>`` one graph), ``*.mat`` (an ``n x n x m`` array or ``n x n`` arrays).

        Returns
        -------
        GraphSet

        Raises
        ------
        GraphSetError
            The file is not valid JSON/YAML or not a graph set.
        OSError
            The file cannot be opened.

        Examples
        --------
        >>> gs = GraphSet.load(example_path("paper-example-2"))
        >>> gs.graph_names
        ('a', 'b', 'c')
        """
        path = Path(path)
        if path.suffix.lower() in GRAPH_SUFFIXES:
            with naming(str(path)):
                return cls.from_adjacency(**read_graph_source(path))
        data = read_graph_file(path)
        gs = cls.from_dict(data, source=str(path))
        if "name" not in (data or {}):
            gs = dataclasses.replace(gs, name=path.stem)
        return gs

    @classmethod
    def example(cls, name: str) -> GraphSet:
        """A built-in example graph set, by file stem (see :func:`example_names`).

        Parameters
        ----------
        name : str
            File stem of the example, e.g. ``"paper-example-1"``.

        Returns
        -------
        GraphSet

        Raises
        ------
        GraphSetError
            If there is no such example.

        Examples
        --------
        >>> GraphSet.example("path-3").graph_names
        ('P3',)
        """
        return cls.load(example_path(name))

    # ------------------------------------------------------------------ views
    @property
    def n(self) -> int:
        """Number of agents."""
        return len(self.nodes)

    @property
    def m(self) -> int:
        """Number of graphs."""
        return len(self.adjacency)

    @cached_property
    def undirected(self) -> bool:
        """True when every adjacency matrix is symmetric (the paper's Theorems 1 and 3)."""
        return all(_symmetric(A) for A in self.adjacency)

    @cached_property
    def edge_lists(self) -> tuple[tuple[tuple[int, int, Fraction], ...], ...]:
        """Per graph, its nonzero weights ``(i, j, a_ij)`` row by row (agent ``i`` listens to
        agent ``j``): what sparse computations (the stochastic bound, reduced matrices, the
        float arrays) iterate over instead of all ``n^2`` entries.

        Examples
        --------
        >>> GraphSet.example("path-3").edge_lists[0][:2]
        ((0, 1, Fraction(1, 1)), (1, 0, Fraction(1, 1)))
        """
        return tuple(tuple((i, j, w) for i, row in enumerate(A)
                           for j, w in enumerate(row) if w is not ZERO and w != 0)
                     for A in self.adjacency)

    @cached_property
    def adjacency_arrays(self) -> tuple[np.ndarray, ...]:
        """Float adjacency matrices (read-only numpy arrays)."""
        out = []
        for edges in self.edge_lists:
            a = np.zeros((self.n, self.n))
            for i, j, w in edges:
                a[i, j] = float(w)
            a.setflags(write=False)
            out.append(a)
        return tuple(out)

    @cached_property
    def laplacians(self) -> tuple[np.ndarray, ...]:
        """Float Laplacians ``L_s = diag(A_s 1) - A_s``."""
        out = []
        for a in self.adjacency_arrays:
            L = np.diag(a.sum(axis=1)) - a
            L.setflags(write=False)
            out.append(L)
        return tuple(out)

    @cached_property
    def exact_laplacians(self) -> tuple[tuple[tuple[Fraction, ...], ...], ...]:
        """Exact Laplacians as nested tuples of Fractions."""
        out = []
        n = self.n
        for edges in self.edge_lists:
            rows = [[ZERO] * n for _ in range(n)]
            deg = [ZERO] * n
            for i, j, w in edges:
                rows[i][j] = -w
                deg[i] += w
            for i in range(n):
                rows[i][i] = deg[i]
            out.append(tuple(tuple(r) for r in rows))
        return tuple(out)

    @cached_property
    def out_degrees(self) -> tuple[np.ndarray, ...]:
        """In-weight ``d_ii = sum_j a_ij`` of every agent, per graph (the paper's degree)."""
        return tuple(a.sum(axis=1) for a in self.adjacency_arrays)

    def spanning_trees(self) -> tuple[SpanningTreeReport, ...]:
        """Per graph: does it have a directed spanning tree (some root reaches every agent)?

        Returns
        -------
        tuple of SpanningTreeReport

        Examples
        --------
        >>> gs = GraphSet.from_adjacency([[[0, 0, 0], [1, 0, 0], [0, 0, 0]]])
        >>> print(gs.spanning_trees()[0])
        G1: no directed spanning tree (groups that hear no one else: {1}; {3})

        Notes
        -----
        The condensation of the information-flow digraph (edge ``j -> i`` when
        ``a_ij > 0``) has a spanning tree iff it has exactly one source component; those
        agents are the roots. O(n^2) per graph with networkx.
        """
        return tuple(self._spanning_tree(s) for s in range(self.m))

    @cached_property
    def has_spanning_trees(self) -> bool:
        """True when every graph of the set has a directed spanning tree."""
        return all(r.has_spanning_tree for r in self.spanning_trees())

    def _spanning_tree(self, s: int) -> SpanningTreeReport:
        return spanning_tree_report(self.adjacency[s], self.graph_names[s], self.nodes)

    def to_dict(self) -> dict[str, Any]:
        """The file format of docs/DESIGN.md section 8, with exact weights as strings.

        Examples
        --------
        >>> d = GraphSet.from_adjacency([[[0, "1/3"], ["1/3", 0]]], name="k2").to_dict()
        >>> d["graphs"]["G1"]["adjacency"]
        [['0', '1/3'], ['1/3', '0']]
        """
        def s(w: Fraction) -> str:
            return str(w.numerator) if w.denominator == 1 else f"{w.numerator}/{w.denominator}"

        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        out["directed"] = self.directed
        out["nodes"] = list(self.nodes)
        out["graphs"] = {g: {"adjacency": [[s(w) for w in row] for row in A]}
                         for g, A in zip(self.graph_names, self.adjacency, strict=True)}
        out.update(self.model_dict())
        return out

    def __str__(self) -> str:
        kind = "undirected" if self.undirected else "directed"
        out = (f"GraphSet {self.name!r}: {self.m} {kind} graph(s) "
               f"({', '.join(self.graph_names)}) on {self.n} agents")
        return out if self.model == "single integrator" else out + f" ({self.model})"



#: the plain number types whose zero from_adjacency turns into :data:`ZERO` without checks
_PLAIN = (int, float, Fraction, np.float64, np.int64)
#: zeros as files write them (to_dict writes "0")
_ZERO_TEXT = frozenset({"0", "0.0", "0/1"})


def _symmetric(A: tuple[tuple[Fraction, ...], ...]) -> bool:
    """Whether ``A[i][j] == A[j][i]`` everywhere (shared zeros compare by identity)."""
    n = len(A)
    for i in range(n):
        row = A[i]
        for j in range(i):
            a, b = row[j], A[j][i]
            if a is not b and a != b:
                return False
    return True
