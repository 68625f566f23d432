"""The stages of a long computation, for progress lines and the ``--trace`` of a command.

The public functions mark what they are doing with :func:`stage` (``with stage("CQLF
search"): ...``); that costs a list append and pop, and changes nothing they compute. The
command line reads :func:`current` from a ticker thread to print a progress line every few
seconds (:mod:`lmicons.cli.common`), and :func:`recording` collects the stages with their
wall-clock times for ``--trace``. Nothing here decides anything: a stage's time is reported,
never used (budgets count work; only an explicit ``time_limit`` reads the clock).

Examples
--------
>>> with recording() as log:
...     with stage("outer"):
...         with stage("inner"):
...             now = current()
>>> now
'outer > inner'
>>> [(s.depth, s.text) for s in log]
[(0, 'outer'), (1, 'inner')]
>>> current()
''
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

__all__ = ["Stage", "stage", "current", "recording"]

_stack: list[str] = []
_log: list[Stage] | None = None
_lock = threading.Lock()


@dataclass
class Stage:
    """One stage as :func:`recording` collects it.

    Attributes
    ----------
    depth : int
        Nesting depth (0: a top-level stage).
    text : str
    seconds : float or None
        Wall-clock time it took (None while it runs).
    """

    depth: int
    text: str
    seconds: float | None = None

    def __str__(self) -> str:
        t = "running" if self.seconds is None else f"{self.seconds:.2f} s"
        return f"{'  ' * self.depth}{self.text}: {t}"


@contextmanager
def stage(text: str) -> Iterator[None]:
    """Mark a stage of the computation (nested stages show as ``outer > inner``).

    Parameters
    ----------
    text : str
        What is being done, e.g. ``"DT-mode test, graph G2"``.

    Examples
    --------
    >>> with stage("exact check"):
    ...     current()
    'exact check'
    """
    with _lock:
        _stack.append(text)
        entry = None
        if _log is not None:
            entry = Stage(len(_stack) - 1, text)
            _log.append(entry)
    t0 = time.perf_counter()
    try:
        yield
    finally:
        with _lock:
            if _stack:
                _stack.pop()
            if entry is not None:
                entry.seconds = time.perf_counter() - t0


def current() -> str:
    """The stages running now, outermost first (``""`` when none).

    Examples
    --------
    >>> current()
    ''
    """
    with _lock:
        return " > ".join(_stack)


@contextmanager
def recording() -> Iterator[list[Stage]]:
    """Collect every stage entered inside the block, in the order they started.

    Yields
    ------
    list of Stage
        Filled while the block runs (each stage's ``seconds`` once it ends).

    Examples
    --------
    >>> with recording() as log:
    ...     with stage("a"):
    ...         pass
    >>> log[0].text, log[0].seconds >= 0
    ('a', True)
    """
    global _log
    with _lock:
        outer, _log = _log, []
        log = _log
    try:
        yield log
    finally:
        with _lock:
            _log = outer
