"""Exception and warning types of lmicons.

Every error lmicons raises on bad input is a :class:`LmiconsError`, which subclasses
:class:`ValueError`, so ``except ValueError`` keeps working in user code. The subclasses say
which kind of input was wrong, in the manner of python-control's ``ControlArgument`` and
``ControlDimension``; the message names the graph and the entry.
"""

from __future__ import annotations

__all__ = [
    "LmiconsError",
    "GraphSetError",
    "DimensionError",
    "ArgumentError",
    "CertificateError",
    "LmiconsWarning",
]


class LmiconsError(ValueError):
    """Base class of every lmicons error (a :class:`ValueError`)."""


class GraphSetError(LmiconsError):
    """A graph set is malformed: bad weights, unknown nodes, empty set, bad file."""


class DimensionError(GraphSetError):
    """Matrices of a graph set have the wrong shape or disagree in size."""


class ArgumentError(LmiconsError):
    """A numeric argument (h, a rate, a tolerance) is out of range or not a number."""


class CertificateError(LmiconsError):
    """A certificate file cannot be read: not JSON, missing keys, malformed numbers."""


class LmiconsWarning(UserWarning):
    """Input that lmicons accepts but changes, e.g. a diagonal entry that cancels in L."""
