"""Reading and writing lmicons' JSON files: one layout for every kind of file.

* :func:`dumps` - JSON text with matrix rows on one line, strict (no NaN / Infinity);
* :func:`read_json` - a UTF-8 JSON file with every decimal read exactly (``0.1`` is 1/10);
* :func:`exact_rational` - an exact rational string from a file (``"1013/2500"``), with an
  error that names the file and the entry;
* :func:`now` and :data:`VERSION` - provenance.

Every certificate kind (:mod:`lmicons.proofs.quadratic`, :mod:`lmicons.proofs.counterexample`, ...)
and the schedules use these, so that a file of any kind reads and fails the same way.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

from ..errors import CertificateError

__all__ = ["VERSION", "JSONFile", "dumps", "exact_rational", "json_float", "now", "read_json",
           "rational_matrix", "matrix_strings"]

VERSION = "0.1.0"


def dumps(obj: Any, indent: int = 1) -> str:
    """JSON text with every list of scalars (a matrix row) on one line, for human readers.

    Parameters
    ----------
    obj : object
        JSON-ready data: dicts (keys written with ``str``), lists, tuples and scalars that
        :func:`json.dumps` accepts, e.g. the ``to_dict()`` of a result.
    indent : int
        Spaces per nesting level.

    Returns
    -------
    str
        The JSON text, ending with a newline. Non-finite floats are written as ``null``
        (strict JSON has no NaN or Infinity).

    Examples
    --------
    >>> print(dumps({"P": [["1", "0"], ["0", "1"]]}), end="")
    {
     "P": [
      ["1", "0"],
      ["0", "1"]
     ]
    }
    """
    def enc(o: Any, level: int) -> str:
        pad, inner = " " * (indent * level), " " * (indent * (level + 1))
        if isinstance(o, dict):
            if not o:
                return "{}"
            items = [f"{inner}{json.dumps(str(k))}: {enc(v, level + 1)}" for k, v in o.items()]
            return "{\n" + ",\n".join(items) + "\n" + pad + "}"
        if isinstance(o, (list, tuple)):
            if all(not isinstance(v, (dict, list, tuple)) for v in o):
                return "[" + ", ".join(enc(v, level + 1) for v in o) + "]"
            return "[\n" + ",\n".join(inner + enc(v, level + 1) for v in o) + "\n" + pad + "]"
        if isinstance(o, float) and not math.isfinite(o):
            return "null"  # strict JSON has no NaN / Infinity
        return json.dumps(o)
    return enc(obj, 0) + "\n"



def read_json(path: str | Path) -> Any:
    """Read a UTF-8 JSON file with decimals kept exact (as :class:`decimal.Decimal`).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    object
        The parsed JSON; floats in the file are ``Decimal`` so that ``0.1`` stays 1/10.

    Raises
    ------
    CertificateError
        Not UTF-8 or not JSON (the message names the file).
    OSError
        The file cannot be read.

    Examples
    --------
    >>> import tempfile, os
    >>> f = os.path.join(tempfile.mkdtemp(), "x.json")
    >>> _ = open(f, "w").write('{"h": 0.1}')
    >>> read_json(f)
    {'h': Decimal('0.1')}
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
        return json.loads(text, parse_float=Decimal)
    except UnicodeDecodeError as exc:
        raise CertificateError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
    except json.JSONDecodeError as exc:
        raise CertificateError(f"{path}: not valid JSON: {exc}") from None


def exact_rational(value: Any, what: str, source: str) -> Fraction:
    """An exact rational from a file entry: a string such as ``"1013/2500"`` or an integer.

    Parameters
    ----------
    value : object
        The entry as parsed.
    what : str
        Its name in the message (``"P[1][2]"``, ``"h"``).
    source : str
        The file (or object) it came from.

    Returns
    -------
    Fraction

    Raises
    ------
    CertificateError
        Not a string or integer, or not a rational.

    Examples
    --------
    >>> exact_rational("1013/2500", "h", "c.json")
    Fraction(1013, 2500)
    >>> exact_rational(0.5, "h", "c.json")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.CertificateError: c.json: h must be an exact rational string ..., got 0.5
    """
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise CertificateError(f"{source}: {what} must be an exact rational string such as "
                               f"\"1013/2500\", got {value!r}")
    try:
        return Fraction(str(value).strip())
    except (ValueError, ZeroDivisionError):
        raise CertificateError(f"{source}: {what} = {value!r} is not a rational") from None


def json_float(x: float | None) -> float | None:
    """A float for JSON: non-finite values become None (``null``)."""
    if x is None:
        return None
    return x if math.isfinite(x) else None



def now() -> str:
    """The current UTC time, ISO 8601, to the second (provenance)."""
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()



def matrix_strings(X) -> list[list[str]]:
    """A rational matrix as exact strings, row by row (the file layout).

    Examples
    --------
    >>> matrix_strings([[Fraction(1, 3), Fraction(2)]])
    [['1/3', '2']]
    """
    from .exact import fraction_str  # noqa: PLC0415 - exact imports errors only; no cycle

    return [[fraction_str(v) for v in row] for row in X]


def rational_matrix(X: Any, rows: int, cols: int, what: str, source: str
                    ) -> tuple[tuple[Fraction, ...], ...]:
    """Read a ``rows x cols`` matrix of exact rational strings from a file entry.

    Raises
    ------
    CertificateError
        Not a list of lists of that shape, or an entry that is not an exact rational (the
        message names the file and the entry).

    Examples
    --------
    >>> rational_matrix([["1/2", "0"], ["0", "1"]], 2, 2, "P", "c.json")[0]
    (Fraction(1, 2), Fraction(0, 1))
    >>> rational_matrix([["1"]], 2, 2, "P", "c.json")
    Traceback (most recent call last):
    ...
    lmicons.errors.CertificateError: c.json: P must be a 2 x 2 list of lists
    """
    if not isinstance(X, list) or len(X) != rows or any(
            not isinstance(r, list) or len(r) != cols for r in X):
        raise CertificateError(f"{source}: {what} must be a {rows} x {cols} list of lists")
    return tuple(tuple(exact_rational(v, f"{what}[{i + 1}][{j + 1}]", source)
                       for j, v in enumerate(row)) for i, row in enumerate(X))


class ConsensusOnly:
    """A mixin of the proof kinds that claim consensus and no rate: ``rho_c = 0`` and
    ``kappa = 1``, so that every kind answers ``rho_c`` and ``kappa``."""

    @property
    def rho_c(self) -> Fraction:
        """0: this kind claims no CT rate."""
        return Fraction(0)

    @property
    def kappa(self) -> Fraction:
        """1: this kind claims consensus, no DT factor."""
        return Fraction(1)

    @property
    def alpha(self) -> float:
        """0.0: no combined rate."""
        return 0.0


class JSONFile:
    """Mixin of every proof-file kind: ``save(path)`` writes ``self.to_dict()`` in lmicons'
    JSON layout (:func:`dumps`); :func:`lmicons.check` re-proves the file.

    Examples
    --------
    >>> import lmicons, tempfile, os
    >>> cert = lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6").certificate
    >>> p = cert.save(os.path.join(tempfile.mkdtemp(), "c.json"))
    >>> lmicons.check(lmicons.load_certificate(p)).valid
    True
    """

    def to_dict(self) -> dict[str, Any]:  # pragma: no cover - every kind defines it
        raise NotImplementedError

    def save(self, path: str | Path) -> Path:
        """Write the file as JSON. Returns the path."""
        path = Path(path)
        path.write_text(dumps(self.to_dict()), encoding="utf-8")
        return path
