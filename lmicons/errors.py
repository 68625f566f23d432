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
    "AgentError",
    "CertificateError",
    "StudyError",
    "SweepError",
    "LmiconsWarning",
]


class LmiconsError(ValueError):
    """Base class of every lmicons error (a :class:`ValueError`).

    Examples
    --------
    >>> issubclass(GraphSetError, LmiconsError), issubclass(LmiconsError, ValueError)
    (True, True)
    """


class GraphSetError(LmiconsError):
    """A graph set is malformed: bad weights, unknown nodes, empty set, bad file.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> GraphSet.from_adjacency([[[0, 2], [1, 0]]], directed=False)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.GraphSetError: graph 'G1' is declared undirected but entry (2, 1) = 1 ...
    """


class DimensionError(GraphSetError):
    """Matrices of a graph set have the wrong shape or disagree in size.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> GraphSet.from_adjacency([[[0]]])
    Traceback (most recent call last):
    ...
    lmicons.errors.DimensionError: the graph set has 1 agent(s): consensus needs at least 2
    """


class ArgumentError(LmiconsError):
    """A numeric argument (h, a rate, a tolerance) is out of range or not a number.

    Examples
    --------
    >>> import lmicons
    >>> lmicons.certify(lmicons.GraphSet.example("path-3"), "-1")
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: h must be > 0, got '-1'
    """


class AgentError(LmiconsError):
    """An agent model ``(A, B, K)`` is malformed: wrong shapes, entries that are not finite
    numbers, an unknown discretization.

    Examples
    --------
    >>> from lmicons import Agent
    >>> Agent([[0, 1], [0, 0]], [[0], [1]], [[1]])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.AgentError: agent: K must be q x p = 1 x 2 (B has 1 column(s), ...), got 1 x 1
    """


class CertificateError(LmiconsError):
    """A certificate file cannot be read: not JSON, missing keys, malformed numbers.

    Examples
    --------
    >>> from lmicons import Certificate
    >>> Certificate.from_dict({})
    Traceback (most recent call last):
    ...
    lmicons.errors.CertificateError: certificate: missing key(s) h, rho_c, kappa, P, graph_set
    """


class StudyError(LmiconsError):
    """A study file is malformed: unknown keys, bad values, unknown options, missing files.

    The message is one line naming the file, the key and the value.

    Examples
    --------
    >>> from lmicons import Study
    >>> Study.from_dict({"task": "max-hh", "graphs": {}}, source="s.yaml")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.StudyError: s.yaml: task: 'max-hh' is not one of max-h, certify, rate, ...
    """


class SweepError(LmiconsError):
    """A sweep cannot run: its output directory is in use or unreadable, or the Dask
    scheduler cannot be reached.

    Examples
    --------
    >>> issubclass(SweepError, LmiconsError)
    True
    """


class LmiconsWarning(UserWarning):
    """Input that lmicons accepts but changes, e.g. a diagonal entry that cancels in L.

    Examples
    --------
    >>> import warnings
    >>> from lmicons import GraphSet
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     gs = GraphSet.from_adjacency([[[1, 1], [1, 0]]])
    >>> [w.category.__name__ for w in caught], gs.adjacency[0][0][0]
    (['LmiconsWarning'], Fraction(0, 1))
    """
