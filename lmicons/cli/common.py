"""What every ``lmicons`` command shares: exit codes, argument types, graph sets, output.

:mod:`lmicons.cli.commands` (the parser and most commands) and :mod:`lmicons.cli.dwell` (the
dwell-time commands) both build on these helpers; this module imports neither.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, TextIO

from ..errors import LmiconsError
from ..model.agent import Agent, as_agent
from ..model.graphinput import read_graph_file
from ..model.graphs import GraphSet, example_names, example_path
from ..model.sector import Sector
from ..proofs.jsonio import dumps
from ..results import SearchStep, Verdict
from ..stages import Stage, stage
from ..stages import current as current_stage
from .interrupt import INTERRUPTED

__all__ = ["EXIT", "USAGE_ERROR", "INTERRUPTED", "step_line"]

EXIT = {Verdict.CERTIFIED: 0, Verdict.DISPROVED: 1, Verdict.INCONCLUSIVE: 3}
USAGE_ERROR = 2


def _positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {value}")
    return value


def _positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def _degree(text: str) -> int | str:
    """argparse type: ``auto`` or an even integer >= 2."""
    t = text.strip().lower()
    if t == "auto":
        return "auto"
    try:
        value = int(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'auto' or an even integer >= 2, got "
                                         f"{text!r}") from None
    if value < 2 or value % 2:
        raise argparse.ArgumentTypeError(f"expected 'auto' or an even integer >= 2, got {value}")
    return value


def _graphs(spec: str | GraphSet) -> GraphSet:
    if isinstance(spec, GraphSet):          # already read (and given its agents: main)
        return spec
    p = Path(spec)
    if p.exists():
        with stage(f"reading {spec}"):
            return GraphSet.load(p)
    if spec in example_names():
        return GraphSet.load(example_path(spec))
    raise LmiconsError(f"{spec!r} is neither a file nor a built-in example "
                       f"(examples: {', '.join(example_names())})")


def _agent(spec: str) -> Agent:
    """``--agent``: a preset (``double-integrator:kp=1,kv=2[,zoh]``, ``single-integrator``)
    or a JSON/YAML file with ``A``, ``B``, ``K`` and optionally ``discretization``, ``name``."""
    p = Path(spec)
    if p.suffix.lower() in (".json", ".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise LmiconsError(f"--agent {spec}: no such file")
        data = read_graph_file(p)
        ag = as_agent(data, source=str(p))
        assert ag is not None
        return ag if ag.name else replace(ag, name=p.stem)
    ag = as_agent(spec, source="--agent")
    assert ag is not None
    return ag


def delay_option(sp: argparse.ArgumentParser) -> None:
    """Add ``--delay d=STEPS[,structure=S]`` to a subcommand (:func:`main` attaches it to
    GRAPHS): a DT delay, DT-only switching of the lifted history."""
    sp.add_argument("--delay", dest="model_delay", metavar="d=D[,structure=S]", default=None,
                    help="a DT communication delay of D steps (relative: x(k+1) = x(k) - h L "
                         "x(k-D); structure=neighbours: only the neighbours' states late): "
                         "DT-only switching of the lifted history, each claim at its own h")


def agent_option(sp: argparse.ArgumentParser) -> None:
    """Add ``--agent`` to a subcommand (:func:`main` attaches it to GRAPHS)."""
    sp.add_argument("--agent", metavar="AGENT", default=None,
                    help="agents with dynamics: double-integrator:kp=1,kv=2 (add ',zoh' for "
                         "sampled data), or a JSON/YAML file with A, B, K [, discretization] "
                         "(default: single integrators, the paper's model)")


def _interval(default: float) -> float:
    """Seconds between progress lines: ``LMICONS_PROGRESS_INTERVAL`` if set, else the
    default (0: a line for every search step, as it happens)."""
    text = os.environ.get("LMICONS_PROGRESS_INTERVAL", "")
    try:
        value = float(text)
    except ValueError:
        return default
    return value if value >= 0 and math.isfinite(value) else default


def step_line(step: SearchStep) -> str:
    """A search step as the progress line shows it.

    Examples
    --------
    >>> import lmicons
    >>> step = lmicons.max_certified_h(lmicons.GraphSet.example("path-3")).trace[0]
    >>> step_line(step)[:38]
    '[h] step 1 candidate at 0.6666666667: '
    """
    what = step.note.split("]")[0].lstrip("[") if step.note.startswith("[") else ""
    at = "" if step.level is None else f" at {step.level:.10g}"
    return (f"[{what or 'search'}] step {step.index} {step.kind}{at}: {step.status}; "
            f"bracket {step.bracket_text()}")


class _Progress:
    """Progress on stderr while a command runs (``--quiet`` turns it off).

    A ticker thread writes the elapsed time, the current stage (:mod:`lmicons.stages`) and
    the latest search step at most once every ``interval`` seconds (default 5 s, 1 s in a
    terminal, where the line is overwritten in place); the first line comes after
    ``interval`` seconds, so a command that finishes sooner prints nothing. Interval 0
    (``LMICONS_PROGRESS_INTERVAL=0``): one line per search step, as it happens, and no
    thread. Use it as a context manager; it is also the ``progress`` callback of the
    searches."""

    def __init__(self, stream: TextIO, enabled: bool, command: str = "",
                 interval: float | None = None) -> None:
        self.stream, self.enabled, self.command = stream, enabled, command
        self.tty = enabled and hasattr(stream, "isatty") and stream.isatty()
        self.interval = interval if interval is not None else _interval(
            1.0 if self.tty else 5.0)
        self.dirty = False
        self.step: SearchStep | None = None
        self.t0 = time.perf_counter()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    def __enter__(self) -> _Progress:
        self._stop = threading.Event()
        if self.enabled and self.interval > 0:
            self._thread = threading.Thread(target=self._tick, daemon=True,
                                            name="lmicons-progress")
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.done()

    def __call__(self, step: SearchStep) -> None:
        self.step = step
        if self.enabled and self.interval == 0:
            self._write(step_line(step))

    def line(self) -> str:
        """The progress line now: elapsed time, stage, latest search step."""
        parts = [f"lmicons {self.command}".rstrip() + f" {time.perf_counter() - self.t0:.0f} s"]
        now = current_stage()
        if now:
            parts.append(now)
        if self.step is not None:
            parts.append(step_line(self.step))
        return ": ".join(parts[:2]) + ("; " + "; ".join(parts[2:]) if parts[2:] else "")

    def _tick(self) -> None:
        while not self._stop.wait(self.interval):
            self._write(self.line())

    def _write(self, text: str) -> None:
        with self._lock:
            if self._stop.is_set() and self._thread is not None:
                return
            try:
                if self.tty:
                    width = shutil.get_terminal_size((100, 20)).columns - 1
                    self.stream.write("\r\033[K" + text[:width])
                    self.dirty = True
                else:
                    self.stream.write(text + "\n")
                self.stream.flush()
            except (OSError, ValueError):   # the stream went away: no more progress
                self._stop.set()

    def done(self) -> None:
        """Stop the ticker and clear the terminal line."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        with self._lock:
            if self.tty and self.dirty:
                self.stream.write("\r\033[K")
                self.stream.flush()
                self.dirty = False


def _trace_stages(args: argparse.Namespace, log: list[Stage], out: TextIO) -> None:
    """``--trace``: the stages a command went through, with their wall-clock times."""
    if getattr(args, "trace", False) and not getattr(args, "json", False) and log:
        out.write("\n  stages (wall clock):\n")
        for st in log:
            out.write(f"    {st}\n")


def _emit(args: argparse.Namespace, obj: Any, out: TextIO) -> None:
    if args.json:
        out.write(dumps(obj.to_dict()))
    else:
        out.write(str(obj) + "\n")


def _save(args: argparse.Namespace, cert: Any, err: TextIO, *, dest: str = "save",
          what: str = "certificate") -> None:
    target = getattr(args, dest, None)
    if target:
        if cert is None:
            err.write(f"lmicons: no {what} to save\n")
        else:
            path = cert.save(target)
            err.write(f"lmicons: {what} written to {path}\n")


def _sector(args: argparse.Namespace) -> Sector | None:
    """The ``--sector G1,G2`` option (None when absent); a bad value is an input error."""
    text = getattr(args, "sector", None)
    return None if text is None else Sector.parse(text)
