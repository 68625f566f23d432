"""Reproducible work: fixed thread counts, and wall-clock limits only when asked for.

Every default budget in lmicons counts work (solves, iterations, cycles examined), so the same
input gives the same answer on every machine and under any load. Two things besides the
budgets decide whether that holds, and this module holds both:

* **Thread counts.** Clarabel's factorisation and the BLAS behind numpy give results that
  depend on how many threads they split the work over (measured: a CQLF solve at n = 30 gives
  a margin that differs in the 14th digit between 1 and 2 Clarabel threads, so a search may
  take another path). :func:`pinned` runs a public function with :data:`BLAS_THREADS` BLAS
  threads, and :func:`lmicons.solvers.lmi.solver_settings` gives Clarabel :data:`CLARABEL_THREADS`;
  neither depends on the machine's core count.
* **Time limits.** A wall-clock limit is an explicit option (``time_limit=`` seconds, default
  None). :class:`Deadline` carries it down the call tree; a search that it cuts records that
  (``Deadline.hit``) and the result says so in its ``time_limited`` field and its reason.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import signal
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

from threadpoolctl import threadpool_limits

from ..errors import ArgumentError

__all__ = ["BLAS_THREADS", "CLARABEL_THREADS", "Deadline", "pinned", "past_deadline",
           "long_c_call", "fatal_interrupts", "ambient_time_limit", "time_left"]

#: BLAS threads during every public computation (numpy eigendecompositions, products)
BLAS_THREADS = 1
#: Clarabel's threads (its ``max_threads`` setting; 0 would mean "as many as the machine has")
CLARABEL_THREADS = 1

_F = TypeVar("_F", bound=Callable[..., Any])
_local = threading.local()


def pinned(func: _F) -> _F:
    """Run ``func`` with :data:`BLAS_THREADS` BLAS threads (re-entrant: nested calls of
    pinned functions pin once).

    Examples
    --------
    >>> from threadpoolctl import threadpool_info
    >>> @pinned
    ... def blas_threads():
    ...     return {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
    >>> blas_threads() <= {BLAS_THREADS}
    True
    """
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if getattr(_local, "depth", 0):
            return func(*args, **kwargs)
        _local.depth = 1
        try:
            with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
                return func(*args, **kwargs)
        finally:
            _local.depth = 0
    return wrapper  # type: ignore[return-value]


class Deadline:
    """A wall-clock limit asked for by the user (None: no limit), shared by the searches
    of one call.

    Parameters
    ----------
    seconds : float or None
        The limit; None (the default everywhere) never expires, so nothing reads the clock
        to decide anything.

    Raises
    ------
    ArgumentError
        ``seconds`` is not a positive number.

    Examples
    --------
    >>> d = Deadline(None)
    >>> d.expired(), d.hit, d.remaining()
    (False, False, None)
    >>> d = Deadline(1e-9); _ = sum(range(10000))
    >>> d.expired(), d.hit
    (True, True)
    """

    def __init__(self, seconds: float | None) -> None:
        if seconds is not None and (isinstance(seconds, bool)
                                    or not isinstance(seconds, (int, float))
                                    or not (seconds > 0 and math.isfinite(seconds))):
            raise ArgumentError(f"time_limit must be a positive number of seconds or None, "
                                f"got {seconds!r}")
        self.seconds = seconds
        self.at = None if seconds is None else time.perf_counter() + float(seconds)
        self.hit = False

    def expired(self) -> bool:
        """True once the limit has passed (and from then on: ``hit`` records that it cut
        something)."""
        if self.at is None:
            return False
        if not self.hit and time.perf_counter() > self.at:
            self.hit = True
        return self.hit

    def remaining(self) -> float | None:
        """Seconds left (None without a limit; at least a millisecond)."""
        if self.at is None:
            return None
        return max(1e-3, self.at - time.perf_counter())

    @contextlib.contextmanager
    def ambient(self) -> Iterator[Deadline]:
        """Make this the limit that :func:`past_deadline` reads inside the block (stages deep
        in the call tree, such as eigenvalue enclosures, skip optional work once it has
        passed). A limit of None changes nothing: no ambient limit, nothing reads the clock.

        Examples
        --------
        >>> with Deadline(1e-9).ambient() as d:
        ...     _ = sum(range(10000))
        ...     past_deadline(), d.hit
        (True, True)
        >>> past_deadline()
        False
        """
        outer = getattr(_local, "deadline", None)
        if self.at is not None:
            _local.deadline = self
        try:
            yield self
        finally:
            _local.deadline = outer

    def note(self) -> str:
        """The sentence a result cut by this limit adds to its reason ('' if not cut)."""
        if not self.hit or self.seconds is None:
            return ""
        return (f"; the time limit of {self.seconds:g} s cut the search (time_limited: the "
                "result depends on the machine's speed and load; without time_limit every "
                "budget counts work and the result is reproducible)")


def time_left() -> float | None:
    """Seconds left of the running public call's explicit time limit (None without one).

    Examples
    --------
    >>> time_left() is None
    True
    """
    d = getattr(_local, "deadline", None)
    return None if d is None else d.remaining()


def past_deadline() -> bool:
    """Whether the explicit time limit of the running public call (see
    :meth:`Deadline.ambient`) has passed; always False without one (the default: then the
    work done never depends on the clock). A True answer records the cut (``Deadline.hit``),
    so the result says ``time_limited``.

    Examples
    --------
    >>> past_deadline()
    False
    """
    d = getattr(_local, "deadline", None)
    return d is not None and d.expired()


_fatal = {"on": False}


def fatal_interrupts(on: bool = True) -> None:
    """Let Ctrl-C end the process at once during :func:`long_c_call` blocks (the command line
    turns this on; a library user's program keeps Python's KeyboardInterrupt everywhere).

    Examples
    --------
    >>> fatal_interrupts(False)
    """
    _fatal["on"] = bool(on)


@contextlib.contextmanager
def long_c_call() -> Iterator[None]:
    """Mark a C call that may run for seconds holding the interpreter (python-flint's matrix
    routines do not release the GIL, so Python cannot act on Ctrl-C until they return).

    With :func:`fatal_interrupts` on and in the main thread, SIGINT gets its default action
    inside the block: the process ends at once, and a shell reports exit status 130 (128 +
    SIGINT), as for any Unix tool stopped by Ctrl-C; Python's handler is restored after it.
    Otherwise nothing changes.

    Examples
    --------
    >>> with long_c_call():
    ...     pass
    """
    if not _fatal["on"] or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.getsignal(signal.SIGINT)
    try:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
    except (ValueError, OSError):       # pragma: no cover - no signals here
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def ambient_time_limit(func: _F) -> _F:
    """Make a public function's ``time_limit=`` reach every stage of its call tree.

    The function keeps its own :class:`Deadline` for its searches; this one, with the same
    limit, is made ambient (:meth:`Deadline.ambient`) so that stages deep in the call tree
    (eigenvalue enclosures, DT-mode tests) skip optional work once it has passed, and a
    result such a stage cut says so (``time_limited``, and the note in its ``reason``).
    Without a time limit nothing changes.

    Examples
    --------
    >>> @ambient_time_limit
    ... def f(*, time_limit=None):
    ...     return past_deadline()
    >>> f(), f(time_limit=1e-9)
    (False, True)
    """
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        limit = kwargs.get("time_limit")
        if not (isinstance(limit, (int, float)) and not isinstance(limit, bool)
                and 0 < limit < math.inf):
            return func(*args, **kwargs)     # None, or a value the function itself rejects
        d = Deadline(limit)
        with d.ambient():
            r = func(*args, **kwargs)
        if (d.hit and dataclasses.is_dataclass(r) and getattr(r, "time_limited", True) is False
                and isinstance(getattr(r, "reason", None), str)):
            r = dataclasses.replace(r, time_limited=True, reason=r.reason + d.note())
        return r
    return wrapper  # type: ignore[return-value]
