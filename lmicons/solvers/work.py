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

import functools
import math
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

from threadpoolctl import threadpool_limits

from ..errors import ArgumentError

__all__ = ["BLAS_THREADS", "CLARABEL_THREADS", "Deadline", "pinned"]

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

    def note(self) -> str:
        """The sentence a result cut by this limit adds to its reason ('' if not cut)."""
        if not self.hit or self.seconds is None:
            return ""
        return (f"; the time limit of {self.seconds:g} s cut the search (time_limited: the "
                "result depends on the machine's speed and load; without time_limit every "
                "budget counts work and the result is reproducible)")
