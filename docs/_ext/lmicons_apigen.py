"""Write the API reference index (docs/api/index.rst) from ``lmicons.__all__``.

Called by docs/conf.py at every build, before autosummary generates the stub pages, so
every public name gets a page of its own (docstring, signature, example) without an edit
here. Names are grouped by the module that defines them: :data:`SECTIONS` gives known
modules a heading and an order; a name from any other module (a capability added later)
lands in a section titled by its module's docstring, after the known ones. To give a new
module a named place, add one line to :data:`SECTIONS`.
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

import lmicons

#: Section heading -> the modules whose public names it lists, in page order.
SECTIONS: dict[str, tuple[str, ...]] = {
    "Graph sets": ("lmicons.model.graphs", "lmicons.model.graphinput"),
    "The questions": ("lmicons.search.certify", "lmicons.search.maxh",
                      "lmicons.counterexamples.falsify"),
    "Results": ("lmicons.results", "lmicons.verdicts", "lmicons.searchresults"),
    "Proof files and exact checks": (
        "lmicons.proofs.registry", "lmicons.proofs.quadratic", "lmicons.proofs.polynomial",
        "lmicons.proofs.counterexample", "lmicons.proofs.verify", "lmicons.counterexamples.cycles",
    ),
    "The nonlinear protocol": ("lmicons.model.sector", "lmicons.proofs.sector"),
    "Communication delays": ("lmicons.model.delay", "lmicons.search.delay", "lmicons.delayresults",
                             "lmicons.proofs.delay", "lmicons.proofs.delay_root"),
    "Simulation and figures": ("lmicons.simulation.simulate", "lmicons.simulation.trajectory",
                               "lmicons.simulation.schedule",
                               "lmicons.simulation.plot"),
    "The paper's bounds": ("lmicons.model.bounds",),
    "Run a study on Dask": ("lmicons.studies.sweep", "lmicons.studies.table"),
    "Errors and warnings": ("lmicons.errors",),
}

INTRO = """\
API reference
=============

Every public name of ``lmicons`` (``lmicons.__all__``), one page each, rendered from its
docstring: parameters, returns, raises, notes and a runnable example (the examples are
doctests: ``python -m pytest -q`` runs every one of them). Import everything from the
package itself, ``import lmicons``; the module a name is defined in is an implementation
detail. This page is generated at build time from ``lmicons.__all__``.

.. currentmodule:: lmicons
"""


def _module_title(modname: str) -> str:
    """A heading for a module not in :data:`SECTIONS`: its docstring's first sentence."""
    try:
        module = importlib.import_module(modname)
    except ImportError:  # pragma: no cover - the name was imported from it, so it exists
        return modname
    doc = inspect.getdoc(module) or ""
    first = doc.strip().split("\n\n")[0].replace("\n", " ").strip()
    first = first.split(". ")[0].rstrip(".:")
    return f"{first} (``{modname}``)" if first else f"``{modname}``"


def api_sections() -> list[tuple[str, list[str]]]:
    """``(heading, names)`` for every name in ``lmicons.__all__``, each name exactly once."""
    by_module: dict[str, list[str]] = {}
    for name in lmicons.__all__:
        obj = getattr(lmicons, name)
        modname = getattr(obj, "__module__", None) or "lmicons"
        by_module.setdefault(modname, []).append(name)
    sections: list[tuple[str, list[str]]] = []
    for heading, modules in SECTIONS.items():
        names = [n for mod in modules for n in by_module.pop(mod, [])]
        if names:
            sections.append((heading, names))
    for modname in sorted(by_module):
        sections.append((_module_title(modname), by_module[modname]))
    return sections


def render() -> str:
    """The text of docs/api/index.rst."""
    parts = [INTRO]
    for heading, names in api_sections():
        classes = [n for n in names if inspect.isclass(getattr(lmicons, n))]
        others = [n for n in names if n not in classes]
        body = "\n".join(f"   {n}" for n in sorted(others, key=str.lower)
                         + sorted(classes, key=str.lower))
        parts.append(f"{heading}\n{'-' * len(heading)}\n\n.. autosummary::\n"
                     f"   :toctree: generated\n   :nosignatures:\n\n{body}\n")
    return "\n".join(parts)


def write_api_index(path: Path) -> None:
    """Write :func:`render` to ``path`` (only when it changed, so rebuilds stay incremental)."""
    text = render()
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")
