"""Graph sets in other tools' formats: CSV edge lists, GraphML, MATLAB ``.mat`` matrices.

:meth:`lmicons.GraphSet.load` reads a file by its suffix: ``.json`` / ``.yaml`` / ``.yml`` (the
lmicons format, :mod:`lmicons.model.graphinput`) and the three formats here, which
:func:`read_graph_source` turns into the arguments of
:meth:`lmicons.GraphSet.from_adjacency` (the checks of weights and sizes are that function's,
and ``GraphSet.load`` puts the file's name in front of every message). The convention is the
one of all of lmicons: **an edge ``u -> v`` means ``v`` listens to ``u``** (adjacency entry
``a_vu``).

* **CSV edge list** (``*.csv``): a header with ``source`` and ``target`` and optionally
  ``weight`` (default 1; exact: ``0.1`` is 1/10, ``1/3`` is accepted) and ``graph`` (the
  graph's name; without it the file is one graph ``G1``). One edge per line; blank lines and
  lines starting with ``#`` are skipped. The agents are every label met, in the order first
  met; the graphs in the order first met. An undirected graph lists both directions (a set
  whose every matrix is symmetric is read as undirected).
* **GraphML** (``*.graphml``, read by networkx): one file is one graph set, each ``<graph>``
  element one graph (named by its ``id``, default ``G1, G2, ...``); ``edgedefault`` says
  directed or undirected; edge weights are the ``weight`` attribute (default 1). Every graph
  declares the same agents; their order is the first graph's.
* **MATLAB** (``*.mat``, read by scipy.io.loadmat; not v7.3/HDF5): either one 3-D array
  ``n x n x m`` (graph ``s`` is ``A(:, :, s)``, named ``G1 .. Gm``, or by a cell array of
  strings ``names``), or one or more 2-D ``n x n`` arrays, one graph each, named by their
  variable names in the file's order; entry ``(i, j)`` is the weight with which agent ``i``
  listens to agent ``j``, as everywhere. Sparse and logical arrays are accepted, 1 x 1
  variables (such as a saved ``h``) ignored.

Floating-point weights (MATLAB doubles, GraphML ``double`` attributes) are read as the
shortest decimal that rounds to them (``0.1`` is 1/10, as in a JSON file), not as their binary
value. Every error is one line naming the file and the line, graph or variable.
"""

from __future__ import annotations

import csv
import math
import warnings
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import GraphSetError, LmiconsWarning
from .graphinput import _weight

__all__ = ["GRAPH_SUFFIXES", "read_graph_source", "read_edge_list", "read_graphml", "read_mat"]

#: The suffixes read here (lower case); ``.json``, ``.yaml``, ``.yml`` are read by graphinput
GRAPH_SUFFIXES = (".csv", ".graphml", ".mat")

_CSV_COLUMNS = ("source", "target", "weight", "graph")


def _decimal(x: Any) -> Any:
    """A float as the shortest decimal that rounds to it (NaN and inf pass through, to be
    rejected by the weight check with the entry named); other values unchanged."""
    if isinstance(x, (float, np.floating)):
        f = float(x)
        if not math.isfinite(f):
            return f
        return int(f) if f.is_integer() and abs(f) < 2 ** 53 else Decimal(repr(f))
    if isinstance(x, (np.integer, np.bool_)):
        return int(x)
    return x


def read_graph_source(path: str | Path) -> dict[str, Any]:
    """The arguments of :meth:`lmicons.GraphSet.from_adjacency` for a CSV, GraphML or MATLAB
    file, chosen by its suffix (internal: :meth:`lmicons.GraphSet.load` calls it).

    Parameters
    ----------
    path : str or Path
        ``*.csv``, ``*.graphml`` or ``*.mat`` (:data:`GRAPH_SUFFIXES`).

    Returns
    -------
    dict
        ``arrays``, ``names``, ``nodes``, ``directed`` (None: inferred), ``name`` (the file's
        stem) and ``description``.

    Raises
    ------
    GraphSetError
        The file is not of its suffix's format, or its content is not a graph set; the
        message names the file and the entry.
    OSError
        The file cannot be read.

    Examples
    --------
    >>> import os, tempfile
    >>> f = os.path.join(tempfile.mkdtemp(), "pair.csv")
    >>> _ = open(f, "w").write("source,target,weight\\na,b,0.5\\nb,a,1/2\\n")
    >>> d = read_graph_source(f)
    >>> d["names"], d["nodes"], d["arrays"][0]          # b listens to a: row b, column a
    (['G1'], ['a', 'b'], [[0, Fraction(1, 2)], [Fraction(1, 2), 0]])
    """
    path = Path(path)
    suffix = path.suffix.lower()
    readers = {".csv": read_edge_list, ".graphml": read_graphml, ".mat": read_mat}
    if suffix not in readers:
        raise GraphSetError(f"{path}: unknown graph-set format {suffix!r} (read: .json, .yaml, "
                            f".yml, {', '.join(GRAPH_SUFFIXES)})")
    return readers[suffix](path)


# ---------------------------------------------------------------------------- CSV
def _csv_weight(text: str, where: str) -> Any:
    t = text.strip()
    if not t:
        raise GraphSetError(f"{where}: empty weight (leave the column out for weight 1)")
    try:
        w = Fraction(t) if "/" in t else Fraction(Decimal(t))
    except (ValueError, ArithmeticError):
        raise GraphSetError(f"{where}: weight {text!r} is not a number") from None
    return w


def read_edge_list(path: str | Path) -> dict[str, Any]:
    """A CSV edge list (``source,target[,weight][,graph]``) as graph-set fields (internal).

    See the module docstring for the convention; the arrays hold exact weights.

    Examples
    --------
    >>> import os, tempfile
    >>> f = os.path.join(tempfile.mkdtemp(), "two.csv")
    >>> _ = open(f, "w").write("graph,source,target\\nG,1,2\\nG,2,3\\nH,3,1\\n")
    >>> d = read_edge_list(f)
    >>> d["names"], d["nodes"], d["arrays"][1][0]        # in H agent 1 listens to agent 3
    (['G', 'H'], ['1', '2', '3'], [0, 0, 1])
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise GraphSetError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
    lines = [(k + 1, line) for k, line in enumerate(text.splitlines())
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise GraphSetError(f"{path}: empty edge list (expected a header source,target"
                            "[,weight][,graph] and one edge per line)")
    rows = list(csv.reader([line for _, line in lines]))
    header = [c.strip().lower() for c in rows[0]]
    unknown = [c for c in header if c not in _CSV_COLUMNS]
    if unknown or "source" not in header or "target" not in header or \
            len(set(header)) != len(header):
        what = (f"unknown column(s) {', '.join(repr(c) for c in unknown)}" if unknown else
                "repeated columns" if len(set(header)) != len(header) else
                "no 'source' and 'target' columns")
        raise GraphSetError(f"{path}: line {lines[0][0]}: header {','.join(rows[0])!r}: {what} "
                            "(columns: source, target, and optionally weight, graph)")
    col = {c: header.index(c) for c in header}
    nodes: dict[str, int] = {}
    graphs: dict[str, dict[tuple[str, str], tuple[Any, int]]] = {}
    for (lineno, _), row in zip(lines[1:], rows[1:], strict=True):
        where = f"{path}: line {lineno}"
        if len(row) != len(header):
            raise GraphSetError(f"{where}: {len(row)} fields, the header has {len(header)}")
        u, v = row[col["source"]].strip(), row[col["target"]].strip()
        if not u or not v:
            raise GraphSetError(f"{where}: empty {'source' if not u else 'target'}")
        g = row[col["graph"]].strip() if "graph" in col else "G1"
        if not g:
            raise GraphSetError(f"{where}: empty graph name")
        w = _csv_weight(row[col["weight"]], where) if "weight" in col else 1
        if w < 0:
            raise GraphSetError(f"{where}: weight {row[col['weight']].strip()} is negative: "
                                "weights must be >= 0")
        edges = graphs.setdefault(g, {})
        if (u, v) in edges:
            raise GraphSetError(f"{where}: edge {u} -> {v} of graph {g!r} is listed twice "
                                f"(first on line {edges[(u, v)][1]})")
        for label in (u, v):
            nodes.setdefault(label, len(nodes))
        if u == v:
            warnings.warn(f"{where}: self-loop {u} -> {u} ignored (self-loops cancel in the "
                          "Laplacian)", LmiconsWarning, stacklevel=3)
            w = 0
        edges[(u, v)] = (w, lineno)
    if not graphs:
        raise GraphSetError(f"{path}: no edges (only a header)")
    n = len(nodes)
    arrays = []
    for edges in graphs.values():
        A: list[list[Any]] = [[0] * n for _ in range(n)]
        for (u, v), (w, _) in edges.items():
            if u != v:
                A[nodes[v]][nodes[u]] = w          # v listens to u
        arrays.append(A)
    return {"arrays": arrays, "names": list(graphs), "nodes": list(nodes), "directed": None,
            "name": path.stem, "description": f"read from {path.name} (CSV edge list)"}


# ---------------------------------------------------------------------------- GraphML
def read_graphml(path: str | Path, *, weight: str = "weight") -> dict[str, Any]:
    """A GraphML file (every ``<graph>`` element one graph) as graph-set fields (internal).

    Examples
    --------
    >>> import os, tempfile
    >>> import networkx as nx
    >>> f = os.path.join(tempfile.mkdtemp(), "star.graphml")
    >>> nx.write_graphml(nx.DiGraph([("hub", "a", {"weight": 0.1}), ("hub", "b")]), f)
    >>> d = read_graphml(f)
    >>> d["nodes"], d["arrays"][0][1]              # a listens to the hub with weight 1/10
    (['hub', 'a', 'b'], [Fraction(1, 10), 0, 0])
    """
    import networkx as nx  # noqa: PLC0415
    from networkx.readwrite.graphml import GraphMLReader  # noqa: PLC0415

    path = Path(path)
    reader = GraphMLReader(node_type=str)
    try:
        graphs = list(reader(path=str(path)))
    except (nx.NetworkXError, ValueError, KeyError, SyntaxError) as exc:  # ParseError: SyntaxError
        raise GraphSetError(f"{path}: not a GraphML file networkx reads: "
                            f"{' '.join(str(exc).split())}") from None
    if not graphs:
        raise GraphSetError(f"{path}: no <graph> element")
    ns = f"{{{reader.NS_GRAPHML}}}graph"
    ids = [g.get("id") or "" for g in reader.xml.findall(ns)]
    names = ids if all(ids) and len(set(ids)) == len(ids) else \
        [f"G{s + 1}" for s in range(len(graphs))]
    kinds = {g.is_directed() for g in graphs}
    if len(kinds) > 1:
        raise GraphSetError(f"{path}: some graphs are directed, some undirected "
                            "(edgedefault); give them one kind")
    directed = kinds.pop()
    order = [str(v) for v in graphs[0].nodes]
    index = {v: k for k, v in enumerate(order)}
    n = len(order)
    arrays = []
    for gname, g in zip(names, graphs, strict=True):
        labels = [str(v) for v in g.nodes]
        if set(labels) != set(order):
            missing = [v for v in order if v not in set(labels)]
            extra = [v for v in labels if v not in index]
            raise GraphSetError(f"{path}: graph {gname!r} has other agents than graph "
                                f"{names[0]!r} (missing {missing}, extra {extra}): every "
                                "graph declares the same nodes")
        A: list[list[Any]] = [[0] * n for _ in range(n)]
        for u, v, w in g.edges(data=weight, default=1):
            if isinstance(w, str):
                w = w.strip()
            w = _decimal(w)
            u, v = str(u), str(v)
            if u == v:
                warnings.warn(f"{path}: graph {gname!r}: self-loop at {u!r} ignored "
                              "(self-loops cancel in the Laplacian)", LmiconsWarning,
                              stacklevel=3)
                continue
            i, j = index[v], index[u]              # v listens to u
            A[i][j] = _add(A[i][j], w, f"{path}: graph {gname!r}: edge {u} -> {v}")
            if not directed:
                A[j][i] = A[i][j]
        arrays.append(A)
    return {"arrays": arrays, "names": names, "nodes": order, "directed": directed,
            "name": path.stem, "description": f"read from {path.name} (GraphML)"}


def _add(a: Any, w: Any, where: str) -> Any:
    """``a + w`` for parallel edges of a multigraph (exact), the weight checked first."""
    wf = _weight(w, f"{where} weight")
    return wf if a == 0 else _weight(a, where) + wf


# ---------------------------------------------------------------------------- MATLAB
def _names_variable(value: Any, m: int, path: Path) -> list[str] | None:
    arr = np.asarray(value, dtype=object).ravel()
    names = []
    for x in arr:
        while isinstance(x, np.ndarray) and x.size == 1 and x.dtype == object:
            x = x.ravel()[0]
        if isinstance(x, np.ndarray):
            x = "".join(str(c) for c in x.ravel())
        names.append(str(x).strip())
    if len(names) != m:
        raise GraphSetError(f"{path}: variable 'names' has {len(names)} entries for the {m} "
                            "graphs of the 3-D array")
    return names


def _matrix(value: Any, where: str) -> np.ndarray:
    if hasattr(value, "toarray"):              # a MATLAB sparse matrix
        value = value.toarray()
    arr = np.asarray(value)
    if arr.dtype == bool:
        arr = arr.astype(int)
    if arr.dtype.kind == "c":
        raise GraphSetError(f"{where} is complex: weights must be real")
    if arr.dtype.kind not in "iuf":
        raise GraphSetError(f"{where} is not a numeric array (MATLAB class "
                            f"{arr.dtype.kind!r})")
    return arr


def read_mat(path: str | Path) -> dict[str, Any]:
    """A MATLAB ``.mat`` file of adjacency matrices as graph-set fields (internal).

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np, scipy.io
    >>> f = os.path.join(tempfile.mkdtemp(), "pair.mat")
    >>> A = np.zeros((3, 3, 2)); A[1, 0, 0] = A[2, 1, 0] = 1; A[2, 0, 1] = A[1, 2, 1] = 0.5
    >>> scipy.io.savemat(f, {"A": A})
    >>> d = read_mat(f)
    >>> d["names"], d["arrays"][1][2]              # graph 2: agent 3 listens to agent 1
    (['G1', 'G2'], [Decimal('0.5'), 0, 0])
    """
    import scipy.io  # noqa: PLC0415

    path = Path(path)
    try:
        data = scipy.io.loadmat(str(path))
    except NotImplementedError:                # v7.3: HDF5
        raise GraphSetError(f"{path}: a MATLAB v7.3 (HDF5) file; save it with "
                            "save(..., '-v7') to read it here") from None
    except (ValueError, TypeError, OSError) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise GraphSetError(f"{path}: not a MATLAB .mat file scipy reads: "
                            f"{' '.join(str(exc).split())}") from None
    variables = {k: v for k, v in data.items() if not k.startswith("__")}
    cubes, squares = [], []
    for k, v in variables.items():
        if k == "names":
            continue
        shape = getattr(v, "shape", ())
        if len(shape) == 3:
            cubes.append(k)
        elif len(shape) == 2 and shape != (1, 1):
            squares.append(k)
    if len(cubes) > 1 or (cubes and squares):
        raise GraphSetError(f"{path}: give either one 3-D array n x n x m or 2-D n x n arrays; "
                            f"found 3-D {cubes} and 2-D {squares}")
    if cubes:
        key = cubes[0]
        cube = _matrix(variables[key], f"{path}: variable {key!r}")
        m = cube.shape[2]
        names = (_names_variable(variables["names"], m, path) if "names" in variables
                 else [f"G{s + 1}" for s in range(m)])
        mats = [(names[s], cube[:, :, s], f"{path}: variable {key!r}, graph {s + 1}")
                for s in range(m)]
    elif squares:
        mats = [(k, _matrix(variables[k], f"{path}: variable {k!r}"),
                 f"{path}: variable {k!r}") for k in squares]
    else:
        raise GraphSetError(f"{path}: no adjacency matrix (expected a 3-D array n x n x m or "
                            "2-D n x n arrays)")
    arrays = []
    for _, A, where in mats:
        if A.shape[0] != A.shape[1]:
            raise GraphSetError(f"{where} is {A.shape[0]} x {A.shape[1]}: an adjacency matrix "
                                "is square")
        arrays.append([[_decimal(x) for x in row] for row in A.tolist()])
    return {"arrays": arrays, "names": [name for name, _, _ in mats], "nodes": None,
            "directed": None, "name": path.stem,
            "description": f"read from {path.name} (MATLAB)"}
