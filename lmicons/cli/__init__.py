"""The ``lmicons`` command: a thin layer over the public API (``commands.main`` is the
entry point, also ``python -m lmicons``); exit codes 0 certified, 1 disproved, 3
inconclusive, 2 usage or input error.
"""

from .commands import main

__all__ = ["main"]
