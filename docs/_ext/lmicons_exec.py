"""Executed pages: every number and transcript on a guide page is computed at build time.

Three pieces, for MyST (or reST) pages:

``lmicons-run`` (directive)
    Runs its Python code in a namespace shared by the whole page, shows the code and what it
    printed. Options: ``:hide-code:`` (run, show only the output), ``:hide-output:``,
    ``:output: markdown`` (parse what it printed as MyST, e.g. a table built from
    benchmarks/results/*.json).
``lmicons-cli`` (directive)
    Runs each line as an ``lmicons`` command (``lmicons.cli.commands.main``, in-process) and shows
    ``$ command`` and its output. A trailing ``| tail -N`` or ``| head -N`` is applied to the
    output. Exit codes 0, 1 and 3 (certified, disproved, inconclusive) are answers; any other
    fails the build unless listed in ``:exit-codes:``. ``:stderr:`` also shows stderr.
``eval`` (role)
    ``{eval}`\\`expression\\``` puts the value of a Python expression, evaluated in the page's
    namespace, into the text: ``{eval}`f"{res.h_lo:.5f}"```.

Code runs in a temporary working directory (one per build) that holds copies of proofs/ and
benchmarks/results/, so ``--save`` writes nowhere in the source tree and
``lmicons check proofs/...`` works. The page namespace starts with ``ROOT`` (the repository
root), ``lo(x, digits=6)`` and ``hi(x, digits=6)`` (a lower bound printed rounded down, an
upper bound rounded up, as lmicons prints them). An exception, or an unexpected exit code,
is an error: ``sphinx-build -W`` fails, so a stale page fails the build like a failing test.
"""

from __future__ import annotations

import contextlib
import io
import os
import shlex
import shutil
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective, SphinxRole

logger = logging.getLogger(__name__)

ROOT = Path(__file__).resolve().parents[2]
_NAMESPACES: dict[str, dict[str, Any]] = {}
_TIMES: dict[str, float] = {}
_STATE: dict[str, Path] = {}


def _namespace(docname: str) -> dict[str, Any]:
    ns = _NAMESPACES.get(docname)
    if ns is None:
        from lmicons.proofs.exact import decimal_str

        ns = _NAMESPACES[docname] = {
            "__name__": f"lmicons_docs.{docname}",
            "ROOT": ROOT,
            "lo": lambda x, digits=6: decimal_str(x, digits, up=False),
            "hi": lambda x, digits=6: decimal_str(x, digits, up=True),
        }
    return ns


@contextlib.contextmanager
def _in_workdir():
    """Run inside the build's scratch directory (created on first use)."""
    work = _STATE.get("workdir")
    if work is None:
        work = Path(tempfile.mkdtemp(prefix="lmicons-docs-"))
        shutil.copytree(ROOT / "proofs", work / "proofs")
        shutil.copytree(ROOT / "benchmarks" / "results", work / "benchmarks" / "results")
        _STATE["workdir"] = work
    old = os.getcwd()
    os.chdir(work)
    try:
        yield work
    finally:
        os.chdir(old)


def _literal(text: str, language: str, classes: list[str] | None = None) -> nodes.Node:
    block = nodes.literal_block(text, text, language=language)
    if not classes:
        return block
    box = nodes.container(classes=classes)
    box += block
    return box


class _Timed:
    def __init__(self, docname: str) -> None:
        self.docname = docname

    def __enter__(self) -> None:
        self.t0 = time.perf_counter()

    def __exit__(self, *exc: object) -> None:
        _TIMES[self.docname] = _TIMES.get(self.docname, 0.0) + time.perf_counter() - self.t0


class RunDirective(SphinxDirective):
    """Run Python code at build time; show the code and its output."""

    has_content = True
    option_spec = {
        "hide-code": directives.flag,
        "hide-output": directives.flag,
        "output": lambda arg: directives.choice(arg, ("text", "markdown")),
    }

    def run(self) -> list[nodes.Node]:
        code = "\n".join(self.content)
        ns = _namespace(self.env.docname)
        out = io.StringIO()
        try:
            with _Timed(self.env.docname), _in_workdir(), contextlib.redirect_stdout(out):
                exec(compile(code, f"<{self.env.docname}, line {self.lineno}>", "exec"), ns)
        except Exception:  # noqa: BLE001 - any failure of page code fails the build
            raise self.error(f"lmicons-run failed in {self.env.docname}:\n"
                             f"{traceback.format_exc()}") from None
        result: list[nodes.Node] = []
        if "hide-code" not in self.options:
            result.append(_literal(code, "python"))
        text = out.getvalue().rstrip("\n")
        if text and "hide-output" not in self.options:
            if self.options.get("output") == "markdown":
                box = nodes.container(classes=["lmicons-generated"])
                self.state.nested_parse(StringList(text.splitlines(), source=self.env.docname),
                                        self.content_offset, box)
                result.append(box)
            else:
                result.append(_literal(text, "text", ["lmicons-output"]))
        return result


class CliDirective(SphinxDirective):
    """Run ``lmicons`` commands at build time; show each command and its output."""

    has_content = True
    option_spec = {
        "stderr": directives.flag,
        "exit-codes": directives.unchanged,
    }

    def run(self) -> list[nodes.Node]:
        from lmicons.cli.commands import main

        allowed = {0, 1, 3}
        if "exit-codes" in self.options:
            allowed = {int(c) for c in self.options["exit-codes"].replace(",", " ").split()}
        shown: list[str] = []
        for line in self.content:
            if not line.strip():
                continue
            command, _, pipe = line.partition("|")
            argv = shlex.split(command)
            if not argv or argv[0] != "lmicons":
                raise self.error(f"lmicons-cli: not an lmicons command: {line!r}")
            out, err = io.StringIO(), io.StringIO()
            try:
                with _Timed(self.env.docname), _in_workdir():
                    code = main(argv[1:], stdout=out, stderr=err)
            except Exception:  # noqa: BLE001
                raise self.error(f"lmicons-cli: {line!r} raised:\n"
                                 f"{traceback.format_exc()}") from None
            if code not in allowed:
                raise self.error(f"lmicons-cli: {line!r} exited with {code} (allowed: "
                                 f"{sorted(allowed)}); stderr: {err.getvalue().strip()}")
            text = out.getvalue()
            if "stderr" in self.options:
                text += err.getvalue()
            lines = text.rstrip("\n").splitlines()
            if pipe.strip():
                tool, _, count = pipe.strip().partition(" -")
                if tool not in ("tail", "head") or not count.isdigit():
                    raise self.error(f"lmicons-cli: only '| tail -N' or '| head -N': {line!r}")
                k = int(count)
                lines = lines[-k:] if tool == "tail" else lines[:k]
            shown.append("$ " + line.strip())
            shown.extend(lines)
        return [_literal("\n".join(shown), "console", ["lmicons-output"])]


class EvalRole(SphinxRole):
    """Insert the value of a Python expression evaluated in the page's namespace."""

    def run(self) -> tuple[list[nodes.Node], list[nodes.system_message]]:
        ns = _namespace(self.env.docname)
        try:
            with _in_workdir():
                value = eval(self.text, ns)  # noqa: S307 - the docs' own expressions
        except Exception as exc:  # noqa: BLE001
            msg = self.inliner.reporter.error(
                f"eval role: {self.text!r} failed: {type(exc).__name__}: {exc}",
                line=self.lineno)
            return [self.inliner.problematic(self.rawtext, self.rawtext, msg)], [msg]
        return [nodes.Text(str(value))], []


def _reset_namespace(app: Sphinx, docname: str, source: list[str]) -> None:
    _NAMESPACES.pop(docname, None)


def _resolve_public_name(app: Sphinx, env: Any, node: nodes.Element,
                         contnode: nodes.Node) -> nodes.Node | None:
    """Link ``lmicons.module.Name`` (as docstrings write it) to the page of ``lmicons.Name``.

    The API reference documents every public name once, as ``lmicons.Name``; docstrings
    refer to names by their defining module
    (``:func:`~lmicons.simulation.simulate.simulate```). Names
    that are not public stay plain text.
    """
    import lmicons

    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    parts = target.split(".")
    if len(parts) < 2 or parts[0] != "lmicons":
        return None
    public = parts[-1] if parts[-1] in lmicons.__all__ else None
    if public is None and len(parts) >= 3 and parts[-2] in lmicons.__all__:
        public = ".".join(parts[-2:])  # a method or attribute: lmicons.x.Class.method
    if public is None:
        return None
    domain = env.get_domain("py")
    new = node.deepcopy()
    new["reftarget"] = f"lmicons.{public}"
    return domain.resolve_xref(env, node.get("refdoc", ""), app.builder, node.get("reftype"),
                               f"lmicons.{public}", new, contnode)


def _report(app: Sphinx, exc: Exception | None) -> None:
    work = _STATE.pop("workdir", None)
    if work is not None:
        shutil.rmtree(work, ignore_errors=True)
    if _TIMES:
        total = sum(_TIMES.values())
        slow = ", ".join(f"{d} {t:.1f}s" for d, t in sorted(_TIMES.items(),
                                                          key=lambda kv: -kv[1])[:6])
        logger.info(f"lmicons_exec: executed page code for {total:.1f} s ({slow})")


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_directive("lmicons-run", RunDirective)
    app.add_directive("lmicons-cli", CliDirective)
    app.add_role("eval", EvalRole())
    app.connect("source-read", _reset_namespace)
    app.connect("missing-reference", _resolve_public_name)
    app.connect("build-finished", _report)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
