"""Reading graph sets: weights, matrices and edge lists, JSON and YAML files, the examples.

The input side of :class:`lmicons.GraphSet`: every weight becomes an exact
:class:`fractions.Fraction` (``0.1`` in a file is 1/10, ``"1/3"`` is accepted), a file's
numbers are parsed exactly (JSON with :class:`decimal.Decimal`, YAML with an exact float
constructor), and the form of a graph-set file (docs/DESIGN.md section 8) is checked with
messages that name the graph, the edge and the agent. The built-in examples
(:func:`example_names`, :func:`example_path`) ship in ``lmicons/examples``. The model itself
(the checks that need the whole set, the Laplacians, spanning trees) is :mod:`lmicons.model.graphs`,
which imports this module.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from decimal import Decimal
from fractions import Fraction
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import DimensionError, GraphSetError, LmiconsWarning

__all__ = ["example_names", "example_path", "graph_set_fields", "naming", "read_graph_file"]


def _weight(value: Any, where: str) -> Fraction:
    """Exact non-negative finite weight from a number or a numeric string."""
    if isinstance(value, bool) or value is None:
        raise GraphSetError(f"{where} is {value!r}: weights must be numbers")
    if isinstance(value, Fraction):
        w = value
    elif isinstance(value, (int, np.integer)):
        w = Fraction(int(value))
    elif isinstance(value, Decimal):
        if not value.is_finite():
            raise GraphSetError(f"{where} is {value}: weights must be finite")
        w = Fraction(value)
    elif isinstance(value, (float, np.floating)):
        x = float(value)
        if not math.isfinite(x):
            raise GraphSetError(f"{where} is {x}: weights must be finite")
        w = Fraction(x)
    elif isinstance(value, str):
        text = value.strip()
        try:
            w = Fraction(text) if "/" in text else Fraction(Decimal(text))
        except (ValueError, ArithmeticError):
            raise GraphSetError(f"{where} is {value!r}: not a number") from None
    else:
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise GraphSetError(f"{where} is {value!r}: not a number") from None
        if not math.isfinite(x):
            raise GraphSetError(f"{where} is {x}: weights must be finite")
        w = Fraction(x)
    if w < 0:
        raise GraphSetError(f"{where} is {_show(w)}: weights must be >= 0")
    try:
        f = float(w)
    except OverflowError:
        f = math.inf
    if not math.isfinite(f) or f > 1e150:
        raise GraphSetError(f"{where} is {_show(w)}: too large for floating point (> 1e150)")
    if w != 0 and f < 1e-150:
        raise GraphSetError(f"{where} is {_show(w)}: too small for floating point (< 1e-150)")
    return w


def _show(w: Fraction) -> str:
    try:
        return f"{float(w):g}"
    except OverflowError:
        return f"~10^{len(str(abs(w.numerator))) - len(str(w.denominator))}"


def _items(items: Any, names: Sequence[str] | None) -> tuple[list[Any], list[str] | None]:
    """The graphs of a sequence or mapping (whose keys name them), never empty."""
    if isinstance(items, Mapping):
        if names is None:
            names = [str(k) for k in items]
        items = list(items.values())
    else:
        items = list(items)
    if len(items) == 0:
        raise GraphSetError("the graph set is empty: give at least one graph")
    return items, None if names is None else [str(x) for x in names]


def _rows(arr: Any, gname: str) -> list[list[Any]]:
    """Nested lists from an array-like, checking it is a square 2-D table."""
    if isinstance(arr, np.ndarray):
        if arr.ndim != 2:
            raise DimensionError(f"graph {gname!r}: adjacency must be 2-D, got {arr.ndim}-D")
        rows = arr.tolist()
    elif isinstance(arr, Sequence) and not isinstance(arr, (str, bytes)):
        rows = []
        for r in arr:
            if isinstance(r, np.ndarray):
                rows.append(r.tolist())
            elif isinstance(r, Sequence) and not isinstance(r, (str, bytes)):
                rows.append(list(r))
            else:
                raise DimensionError(f"graph {gname!r}: adjacency must be a 2-D table of "
                                     "numbers")
    else:
        raise DimensionError(f"graph {gname!r}: adjacency must be a 2-D table of numbers, got "
                             f"{type(arr).__name__}")
    n = len(rows)
    for i, r in enumerate(rows):
        if len(r) != n:
            raise DimensionError(f"graph {gname!r}: adjacency is not square (row {i + 1} has "
                                 f"{len(r)} entries, there are {n} rows)")
    return rows


def _edges_to_rows(edges: Any, nodes: list[str], gname: str, directed: bool) -> list[list[Any]]:
    if not isinstance(edges, list):
        raise GraphSetError(f"graph {gname!r}: 'edges' must be a list of [u, v] or [u, v, w]")
    index = {v: k for k, v in enumerate(nodes)}
    n = len(nodes)
    rows: list[list[Any]] = [[0] * n for _ in range(n)]
    seen: set[tuple[int, int]] = set()
    for e in edges:
        if not isinstance(e, list) or len(e) not in (2, 3):
            raise GraphSetError(f"graph {gname!r}: edge {e!r} must be [u, v] or [u, v, w]")
        u, v = str(e[0]), str(e[1])
        for label in (u, v):
            if label not in index:
                raise GraphSetError(f"graph {gname!r}: edge {e!r} names unknown agent "
                                    f"{label!r} (agents: {', '.join(nodes)})")
        w = e[2] if len(e) == 3 else 1
        _weight(w, f"graph {gname!r}: edge {e!r} weight")
        i, j = index[v], index[u]  # v listens to u
        key = (i, j) if directed else (min(i, j), max(i, j))
        if key in seen:
            raise GraphSetError(f"graph {gname!r}: edge {e!r} is listed twice")
        seen.add(key)
        if i == j:
            rows[i][i] = w  # from_adjacency warns and drops it
            continue
        rows[i][j] = w
        if not directed:
            rows[j][i] = w
    return rows


@contextmanager
def naming(source: str) -> Iterator[None]:
    """Put ``source`` (a file's name) in front of every :class:`GraphSetError` raised and
    every :class:`LmiconsWarning` warned inside the block, unless it is there already.

    Examples
    --------
    >>> with naming("g.json"):
    ...     raise GraphSetError("graph 'G1': entry (1, 2) is nan: weights must be finite")
    Traceback (most recent call last):
    ...
    lmicons.errors.GraphSetError: g.json: graph 'G1': entry (1, 2) is nan: weights must be finite
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        except GraphSetError as exc:
            text = str(exc)
            if text.startswith(f"{source}:"):
                raise
            raise type(exc)(f"{source}: {text}") from None
        finally:
            pending = list(caught)
    for w in pending:                          # outside the recording block: warned for real
        text = str(w.message)
        if issubclass(w.category, LmiconsWarning) and not text.startswith(f"{source}:"):
            warnings.warn(f"{source}: {text}", w.category, stacklevel=3)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


class _ExactLoader(yaml.SafeLoader):
    """Safe YAML loader that reads floats as exact decimals."""


def _exact_float(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
    text = loader.construct_scalar(node)
    t = str(text).replace("_", "").lower()
    if t in (".nan", ".inf", "+.inf", "-.inf"):
        return float(t.replace(".", ""))  # rejected later with a clear message
    return Decimal(t)


_ExactLoader.add_constructor("tag:yaml.org,2002:float", _exact_float)


def example_names() -> list[str]:
    """Names of the built-in example graph sets.

    Examples
    --------
    >>> "paper-example-1" in example_names()
    True
    """
    root = resources.files("lmicons") / "examples"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".json"))


def example_path(name: str) -> Path:
    """Path of a built-in example by name (file stem), e.g. ``"paper-example-1"``.

    Parameters
    ----------
    name : str
        File stem of the example, one of :func:`example_names`.

    Returns
    -------
    pathlib.Path
        The example's JSON file inside the installed package.

    Raises
    ------
    GraphSetError
        If there is no such example.

    Examples
    --------
    >>> example_path("path-3").name
    'path-3.json'
    """
    root = resources.files("lmicons") / "examples"
    p = root / f"{name}.json"
    if not p.is_file():
        raise GraphSetError(f"no built-in example {name!r}; examples: "
                            f"{', '.join(example_names())}")
    return Path(str(p))


def graph_set_fields(data: Any, source: str = "graph set"
                     ) -> tuple[list[Any], list[str], bool, list[str], str, str]:
    """The fields of a graph-set file (already parsed), checked for form (internal).

    Returns ``(arrays, names, directed, nodes, name, description)``: one adjacency matrix (a
    list of rows, weights not yet converted) per graph, in the order of the file, for
    :meth:`lmicons.GraphSet.from_adjacency`, which checks the weights and the sizes.

    Raises
    ------
    GraphSetError
        Missing keys, unknown agents in an edge list, repeated edges.
    """
    if not isinstance(data, Mapping):
        raise GraphSetError(f"{source}: expected an object with a 'graphs' key")
    graphs = data.get("graphs")
    if not isinstance(graphs, Mapping) or len(graphs) == 0:
        if isinstance(graphs, list) and graphs:
            graphs = {f"G{s + 1}": g for s, g in enumerate(graphs)}
        else:
            raise GraphSetError(f"{source}: 'graphs' must be a non-empty object "
                                "mapping graph names to {'edges': ...} or {'adjacency': ...}")
    directed = data.get("directed", True)
    if not isinstance(directed, bool):
        raise GraphSetError(f"{source}: 'directed' must be true or false")
    nodes = data.get("nodes")
    if nodes is not None:
        if not isinstance(nodes, list) or not nodes:
            raise GraphSetError(f"{source}: 'nodes' must be a non-empty list of labels")
        nodes = [str(v) for v in nodes]
    name = str(data.get("name", "graph-set"))
    description = str(data.get("description", ""))
    arrays: list[list[list[Any]]] = []
    names: list[str] = []
    for gname, spec in graphs.items():
        gname = str(gname)
        names.append(gname)
        if not isinstance(spec, Mapping):
            raise GraphSetError(f"{source}: graph {gname!r} must be an object with "
                                "'edges' or 'adjacency'")
        if "adjacency" in spec and "edges" in spec:
            raise GraphSetError(f"{source}: graph {gname!r} gives both 'edges' and "
                                "'adjacency'; give one")
        if "adjacency" in spec:
            arrays.append(spec["adjacency"])
        elif "edges" in spec:
            if nodes is None:
                raise GraphSetError(f"{source}: graph {gname!r} lists edges, so the set "
                                    "needs a 'nodes' list")
            arrays.append(_edges_to_rows(spec["edges"], nodes, gname, directed))
        else:
            raise GraphSetError(f"{source}: graph {gname!r} needs 'edges' or 'adjacency'")
    if nodes is None:
        first = arrays[0]
        n = len(first) if isinstance(first, list) else 0
        nodes = [str(i + 1) for i in range(n)]
    return arrays, names, directed, nodes, name, description


def read_graph_file(path: Path) -> Any:
    """The parsed content of a JSON or YAML graph-set file, numbers exact (internal).

    Raises
    ------
    GraphSetError
        Not UTF-8, or not valid JSON / YAML.
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GraphSetError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
    suffix = path.suffix.lower()
    try:
        if suffix in (".yaml", ".yml"):
            data = yaml.load(text, Loader=_ExactLoader)  # noqa: S506 - safe subclass
        else:
            data = json.loads(text, parse_float=Decimal)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        kind = "YAML" if suffix in (".yaml", ".yml") else "JSON"
        raise GraphSetError(f"{path}: not valid {kind}: {exc}") from None
    return data
