"""Ctrl-C on the command line: the command stops within a second, exit code 130.

:func:`lmicons.cli.commands.main` catches ``KeyboardInterrupt`` (a one-line message, no
traceback). Python raises it only between bytecodes, so a long C call would delay it:
:func:`interrupt_watchdog` covers the calls that release the interpreter (numpy's LAPACK),
and :func:`lmicons.solvers.work.long_c_call` the python-flint calls that do not (the signal's
default action ends the process there; a shell reports 130 too). The size gates of
:mod:`lmicons.proofs.exact_roots` and :mod:`lmicons.model.subspace` keep those calls short.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Callable
from typing import TextIO

__all__ = ["INTERRUPT_GRACE", "INTERRUPTED", "interrupt_watchdog"]

#: the exit code of a command stopped by Ctrl-C (SIGINT), as shells report it (128 + 2)
INTERRUPTED = 130

#: seconds the main thread gets to stop on Ctrl-C before the process is ended from outside
#: it (a long numpy/LAPACK call runs on without the interpreter; flint calls are kept short
#: by the size gates of lmicons.proofs.exact_roots)
INTERRUPT_GRACE = 0.5


def interrupt_watchdog(err: TextIO) -> Callable[[], None] | None:
    """On the command line: make Ctrl-C end the command within a second, exit code 130.

    Python raises KeyboardInterrupt only between bytecodes, so a long C call (an
    eigendecomposition of a large matrix) would delay it. The signal's wake-up byte reaches a
    watcher thread at once; if the main thread has not stopped :data:`INTERRUPT_GRACE`
    seconds later, the watcher writes the message and ends the process with 130. Returns the
    function that removes the watcher (None where no watcher can be installed: not the main
    thread, no SIGINT)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    try:
        r, w = os.pipe()
        os.set_blocking(w, False)
        old = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
    except (ValueError, OSError, AttributeError):   # pragma: no cover - exotic platforms
        return None
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            try:
                data = os.read(r, 64)
            except OSError:
                return
            if done.is_set() or not data:
                return
            if signal.SIGINT in data and not done.wait(INTERRUPT_GRACE):
                try:
                    err.write("lmicons: interrupted\n")
                    err.flush()
                finally:
                    os._exit(INTERRUPTED)

    t = threading.Thread(target=watch, daemon=True, name="lmicons-interrupt")
    t.start()

    def remove() -> None:
        done.set()
        signal.set_wakeup_fd(old)
        with contextlib.suppress(OSError):
            os.write(w, b"\0")        # wake the watcher so it ends
        t.join(timeout=1.0)
        os.close(w)
        os.close(r)

    return remove

