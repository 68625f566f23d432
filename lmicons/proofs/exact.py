"""Exact arithmetic: rationals from user input and rounding (matrices and roots re-exported).

This module holds the arithmetic that proofs rest on; nothing in it calls a solver.
Matrices are python-flint ``fmpq_mat`` / ``fmpz_mat``; numbers are :class:`fractions.Fraction`
at the API boundary.

* :func:`to_fraction` turns user input (``0.4056``, ``"0.4056"``, ``"1013/2500"``, a
  ``Fraction``) into the exact rational the user meant.
* :func:`is_positive_definite` decides ``X > 0`` for a rational symmetric matrix exactly.
* :func:`is_schur_stable` decides exactly whether every root of a rational polynomial lies in
  the open unit disk (Schur-Cohn).
* :func:`root_enclosures` gives rigorous complex balls around the roots (arb).
"""

from __future__ import annotations

import decimal
import math
from decimal import Decimal, InvalidOperation
from fractions import Fraction
from numbers import Rational

import flint
import numpy as np

from ..errors import ArgumentError

# the exact linear algebra and the root enclosures live in their own modules; the names stay
# importable from here (lmicons.proofs.exact is the one place a proof module imports arithmetic
# from)
from .exact_linalg import (
    PDCheck,
    dyadic_symmetric_matrix,
    fmpq_matrix,
    identity,
    is_positive_definite,
)
from .exact_roots import (
    ROOT_ISOLATION_MAX_DIM,
    SCHUR_COHN_MAX_DIM,
    arb_lower,
    arb_upper,
    charpoly,
    h_nec_enclosure,
    h_nec_of_roots,
    is_hurwitz_stable,
    is_schur_stable,
    root_enclosures,
)

__all__ = [
    "to_fraction",
    "to_level",
    "fraction_str",
    "round_down",
    "round_up",
    "float_above",
    "float_below",
    "fmpq_matrix",
    "identity",
    "dyadic_symmetric_matrix",
    "is_positive_definite",
    "charpoly",
    "is_schur_stable",
    "is_hurwitz_stable",
    "root_enclosures",
    "PDCheck",
    "arb_lower",
    "arb_upper",
    "h_nec_enclosure",
    "h_nec_of_roots",
    "SCHUR_COHN_MAX_DIM",
    "ROOT_ISOLATION_MAX_DIM",
]


def to_fraction(value: object, name: str = "value") -> Fraction:
    """Return the exact rational meant by ``value``.

    Parameters
    ----------
    value : float, int, str, Fraction, Decimal or numpy scalar
        A float is read as the decimal it prints as (``0.1`` means 1/10, not the binary
        double nearest to it); a string may be a decimal (``"0.4056"``, ``"1e-3"``) or a
        fraction (``"1013/2500"``).
    name : str
        What the value is, for error messages.

    Returns
    -------
    Fraction

    Raises
    ------
    ArgumentError
        If ``value`` is not a finite real number (NaN, infinity, bool, text that is not a
        number).

    Examples
    --------
    >>> to_fraction(0.4056)
    Fraction(507, 1250)
    >>> to_fraction("1013/2500")
    Fraction(1013, 2500)
    >>> to_fraction("2e-3")
    Fraction(1, 500)

    Notes
    -----
    Floats go through ``repr`` (the shortest decimal that round-trips), which is what a
    user typed in almost every case; pass a ``Fraction`` to mean a binary double exactly.
    """
    if isinstance(value, bool):
        raise ArgumentError(f"{name} must be a number, got {value!r}")
    if isinstance(value, Fraction):
        return value
    if isinstance(value, Rational):  # int, numpy ints via numbers.Rational? (ints only)
        return Fraction(int(value.numerator), int(value.denominator))
    if isinstance(value, np.integer):
        return Fraction(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if not math.isfinite(x):
            raise ArgumentError(f"{name} must be finite, got {x!r}")
        return Fraction(repr(x))
    if isinstance(value, Decimal):
        if not value.is_finite():
            raise ArgumentError(f"{name} must be finite, got {value!r}")
        return Fraction(value)
    if isinstance(value, flint.fmpq):
        return Fraction(int(value.p), int(value.q))
    if isinstance(value, flint.fmpz):
        return Fraction(int(value))
    if isinstance(value, str):
        text = value.strip()
        try:
            if "/" in text:
                return Fraction(text)
            d = Decimal(text)
        except (ValueError, ZeroDivisionError, InvalidOperation):
            raise ArgumentError(f"{name}: {value!r} is not a number") from None
        if not d.is_finite():
            raise ArgumentError(f"{name} must be finite, got {value!r}")
        return Fraction(d)
    raise ArgumentError(f"{name} must be a real number, got {type(value).__name__} {value!r}")


def to_level(value: object, name: str, *, positive: bool = True) -> Fraction:
    """A rational ``h`` or rate from user input that floating point can also represent.

    Like :func:`to_fraction`, and then requires ``value > 0`` (or ``>= 0`` with
    ``positive=False``) and a float conversion that neither overflows nor underflows to 0.

    Parameters
    ----------
    value : float, int, str, Fraction, Decimal or numpy scalar
        Read as by :func:`to_fraction`.
    name : str
        What the value is (``"h"``, ``"rho_c"``, ...), for error messages.
    positive : bool
        Require ``value > 0`` (default); with False, ``value >= 0`` is enough.

    Returns
    -------
    Fraction

    Raises
    ------
    ArgumentError
        If ``value`` is not a finite number, is out of range (``<= 0``, or ``< 0`` with
        ``positive=False``), or is too large or too small (nonzero but underflowing to 0)
        for a float.

    Examples
    --------
    >>> to_level("0.6", "h")
    Fraction(3, 5)
    >>> to_level("1e400", "h")
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: h = '1e400' is too large for floating point
    """
    q = to_fraction(value, name)
    if positive and q <= 0:
        raise ArgumentError(f"{name} must be > 0, got {value!r}")
    if not positive and q < 0:
        raise ArgumentError(f"{name} must be >= 0, got {value!r}")
    try:
        f = float(q)
    except OverflowError:
        f = math.inf
    if not math.isfinite(f):
        raise ArgumentError(f"{name} = {_brief(value, q)} is too large for floating point")
    if q != 0 and f == 0.0:
        raise ArgumentError(f"{name} = {_brief(value, q)} is too small for floating point")
    return q


def _brief(value: object, q: Fraction) -> str:
    """``repr(value)``, or its order of magnitude when that is too long to read."""
    text = repr(value)
    if len(text) <= 40 or q == 0:
        return text
    e = math.log10(abs(q.numerator)) - math.log10(q.denominator)
    return f"a number of about 10^{e:.0f}"


def decimal_str(x: object, digits: int = 10, *, up: bool) -> str:
    """Decimal text of ``x`` with ``digits`` significant digits, rounded up or down (so a
    printed upper bound is never below, and a lower bound never above, the exact value).

    Parameters
    ----------
    x : Fraction, int or float
        A float is taken at its exact binary value.
    digits : int
    up : bool
        Round towards +infinity (True) or -infinity (False).

    Returns
    -------
    str

    Examples
    --------
    >>> decimal_str(Fraction(2, 3), 4, up=True), decimal_str(Fraction(2, 3), 4, up=False)
    ('0.6667', '0.6666')
    >>> decimal_str(Fraction(1, 2), up=True)
    '0.5'
    """
    q = Fraction(x)
    ctx = decimal.Context(prec=digits,
                          rounding=decimal.ROUND_CEILING if up else decimal.ROUND_FLOOR)
    d = ctx.divide(decimal.Decimal(q.numerator), decimal.Decimal(q.denominator))
    return f"{d.normalize(ctx):g}" if d != 0 else "0"


def fraction_str(x: Fraction) -> str:
    """Write a rational as ``"p/q"`` (or ``"p"`` when it is an integer).

    Parameters
    ----------
    x : Fraction or int
        Any value :class:`fractions.Fraction` accepts.

    Returns
    -------
    str
        In lowest terms, the sign on the numerator (``"-1/3"``).

    Examples
    --------
    >>> fraction_str(Fraction(1013, 2500)), fraction_str(Fraction(3))
    ('1013/2500', '3')
    """
    x = Fraction(x)
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def _short_rational(x: float, digits: int, up: bool) -> Fraction:
    if not math.isfinite(x):
        raise ArgumentError(f"cannot round {x!r} to a rational")
    if x == 0:
        return Fraction(0)
    xq = abs(Fraction(x))
    e = digits - 1 - math.floor(math.log10(abs(x)))
    # log10 rounds: fix e exactly so that 10^(digits-1) <= |x| 10^e < 10^digits
    while xq * Fraction(10) ** e < 10 ** (digits - 1):
        e += 1
    while xq * Fraction(10) ** e >= 10 ** digits:
        e -= 1
    scale = Fraction(10) ** e
    v = Fraction(x) * scale
    q = math.ceil(v) if up else math.floor(v)
    return Fraction(q) / scale


def round_down(x: float, digits: int = 12) -> Fraction:
    """Largest decimal with ``digits`` significant digits that is <= ``x`` (exactly).

    Parameters
    ----------
    x : float
        A finite number; the comparison is with the exact value of the double.
    digits : int
        Significant decimal digits kept.

    Returns
    -------
    Fraction
        A decimal ``k / 10^e`` with at most ``digits`` significant digits (0 when ``x == 0``).

    Raises
    ------
    ArgumentError
        If ``x`` is NaN or infinite.

    Examples
    --------
    >>> round_down(0.8111702917, digits=4)
    Fraction(8111, 10000)
    """
    return _short_rational(x, digits, up=False)


def round_up(x: float, digits: int = 12) -> Fraction:
    """Smallest decimal with ``digits`` significant digits that is >= ``x`` (exactly).

    Parameters
    ----------
    x : float
        A finite number; the comparison is with the exact value of the double.
    digits : int
        Significant decimal digits kept.

    Returns
    -------
    Fraction
        A decimal ``k / 10^e`` with at most ``digits`` significant digits (0 when ``x == 0``).

    Raises
    ------
    ArgumentError
        If ``x`` is NaN or infinite.

    Examples
    --------
    >>> round_up(0.64000000001, digits=4)
    Fraction(6401, 10000)
    """
    return _short_rational(x, digits, up=True)


def float_below(x: Fraction) -> float:
    """The largest float <= ``x`` (exactly).

    Parameters
    ----------
    x : Fraction

    Returns
    -------
    float
        ``float(x)`` when that is exact or rounds down, else the next float below it.

    Examples
    --------
    >>> float_below(Fraction(1, 3)) <= Fraction(1, 3)
    True
    """
    f = float(x)
    return math.nextafter(f, -math.inf) if Fraction(f) > x else f


def float_above(x: Fraction) -> float:
    """The smallest float >= ``x`` (exactly).

    Parameters
    ----------
    x : Fraction

    Returns
    -------
    float
        ``-float_below(-x)``.

    Examples
    --------
    >>> float_above(Fraction(1, 3)) >= Fraction(1, 3)
    True
    """
    return -float_below(-Fraction(x))
