"""Start-up of the ``lmicons`` command: Ctrl-C during its imports ends it at once.

Imported first by the package. On the command line (``lmicons ...`` or ``python -m lmicons
...``) SIGINT gets its default action while the package imports numpy, scipy, cvxpy and the
rest (a second or two): Ctrl-C then ends the process with no traceback, and a shell reports
exit status 130. The command's ``main()`` takes the signal over before it does any work
(:func:`lmicons.cli.commands.main`). An import from a program or a notebook changes nothing.
"""

from __future__ import annotations

import contextlib
import signal
import sys

__all__ = ["COMMAND_LINE"]


def _command_line() -> bool:
    argv0 = (sys.argv or [""])[0].replace("\\", "/").rsplit("/", 1)[-1]
    if argv0 in ("lmicons", "lmicons.exe"):
        return True
    orig = list(getattr(sys, "orig_argv", ()))
    return "-m" in orig[:-1] and orig[orig.index("-m") + 1] == "lmicons"


#: Whether this process is the ``lmicons`` command
COMMAND_LINE = _command_line()

if COMMAND_LINE:
    with contextlib.suppress(ValueError, OSError):      # not the main thread: leave it
        signal.signal(signal.SIGINT, signal.SIG_DFL)
