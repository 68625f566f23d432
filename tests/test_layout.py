"""The package layout: every subpackage is installed, and the import graph has no circles.

An import circle counts every ``import`` / ``from ... import`` of an lmicons module anywhere in
a module: at module level, inside a function (a local import that only dodges a circle is
still a circle) and under ``if TYPE_CHECKING:``. The implicit import of a parent package's
``__init__`` (which re-exports the public names) is not counted.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "lmicons"

#: modules may grow to about 600 lines; this is the hard limit of the test
MAX_LINES = 650


def _name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_name(p): p for p in sorted(PACKAGE.rglob("*.py")) if "__pycache__" not in p.parts}


def import_graph() -> dict[str, set[str]]:
    """``{module: {lmicons modules it imports}}`` from the source (no import is executed)."""
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for mod, path in modules.items():
        here = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here[: len(here) - node.level + 1]
                    base_name = ".".join(base + ([node.module] if node.module else []))
                else:
                    base_name = node.module or ""
                for a in node.names:
                    sub = f"{base_name}.{a.name}"
                    targets.append(sub if sub in modules else base_name)
            for t in targets:
                parts = t.split(".")
                while parts and ".".join(parts) not in modules:
                    parts.pop()
                if parts and ".".join(parts) != mod:
                    graph[mod].add(".".join(parts))
    return graph


def tangles(graph: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components of more than one module (each module of one lies on
    a circle through it)."""
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(comp)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_circles():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert tangles(g) == [{"a", "b", "c"}]
    assert tangles({"a": {"b"}, "b": set()}) == []


def test_the_import_graph_sees_local_and_relative_imports():
    graph = import_graph()
    assert len(graph) > 40
    # the package's __init__ imports every public module, by relative imports
    assert len(graph["lmicons"]) > 20
    for deps in graph.values():
        assert deps <= set(graph)


def test_no_import_circles():
    bad = [sorted(c) for c in tangles(import_graph())]
    assert not bad, f"import circles: {bad}"


def test_modules_stay_short():
    long = {m: n for m, p in _modules().items()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def test_every_subpackage_is_installed():
    tomllib = pytest.importorskip("tomllib")
    setuptools = pytest.importorskip("setuptools")
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    st = conf["tool"]["setuptools"]
    folders = {_name(p.parent / "__init__.py") for p in PACKAGE.rglob("*.py")
               if "__pycache__" not in p.parts}
    for f in folders:
        assert (ROOT / f.replace(".", "/") / "__init__.py").exists(), f"{f}: no __init__.py"
    if "packages" in st and isinstance(st["packages"], list):
        listed = set(st["packages"])
    else:
        find = st["packages"]["find"]
        listed = set(setuptools.find_packages(where=str(ROOT / find.get("where", ["."])[0]),
                                              include=find.get("include", ["*"]),
                                              exclude=find.get("exclude", ())))
    assert folders <= listed, f"not installed: {sorted(folders - listed)}"
    assert all(p.startswith("lmicons") for p in listed)
    # the built-in examples stay package data of the top-level package
    assert "examples/*.json" in st["package-data"]["lmicons"]
    assert any((PACKAGE / "examples").glob("*.json"))


def test_the_linear_sector_table_agrees_with_the_registry():
    from lmicons.proofs.linear_sector import _LINEAR_FORMATS, LINEAR_KINDS
    from lmicons.proofs.registry import KINDS

    assert set(_LINEAR_FORMATS.values()) == set(LINEAR_KINDS)
    for fmt, kind in _LINEAR_FORMATS.items():
        assert KINDS[fmt] is kind
