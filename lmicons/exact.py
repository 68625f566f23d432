"""Exact arithmetic: rationals from user input, exact positive-definiteness, exact stability.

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
from collections.abc import Sequence
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from fractions import Fraction
from numbers import Rational

import flint
import numpy as np
import scipy.linalg as sla

from .errors import ArgumentError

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
    "root_enclosures",
    "PDCheck",
    "arb_lower",
    "arb_upper",
    "h_nec_enclosure",
    "h_nec_of_roots",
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


def fmpq_matrix(rows: Sequence[Sequence[Fraction | int]]) -> flint.fmpq_mat:
    """An exact ``fmpq_mat`` from nested sequences of rationals.

    Parameters
    ----------
    rows : sequence of sequences of Fraction or int
        Row by row; every row as long as the first. Entries are converted with
        :class:`fractions.Fraction` (a float is taken as the exact binary value).

    Returns
    -------
    flint.fmpq_mat
        ``len(rows) x len(rows[0])`` (0 x 0 for no rows).

    Examples
    --------
    >>> fmpq_matrix([[Fraction(1, 2), 0], [0, 1]]).tolist()
    [[1/2, 0], [0, 1]]
    """
    rows = [list(r) for r in rows]
    nr = len(rows)
    nc = len(rows[0]) if nr else 0
    flat = []
    for r in rows:
        for v in r:
            f = Fraction(v)
            flat.append(flint.fmpq(f.numerator, f.denominator))
    return flint.fmpq_mat(nr, nc, flat)


def identity(k: int) -> flint.fmpq_mat:
    """The k x k identity as an ``fmpq_mat``.

    Parameters
    ----------
    k : int
        Size.

    Returns
    -------
    flint.fmpq_mat

    Examples
    --------
    >>> identity(2).tolist()
    [[1, 0], [0, 1]]
    """
    return flint.fmpq_mat(k, k, [1 if i == j else 0 for i in range(k) for j in range(k)])


def dyadic_symmetric_matrix(P: np.ndarray, bits: int = 52) -> list[list[Fraction]]:
    """Round a float symmetric matrix to an exactly symmetric rational one.

    Every entry becomes ``k / 2**e`` with one common exponent ``e`` chosen so that the
    largest entry keeps ``bits`` significant bits; the upper triangle is mirrored, so the
    result is symmetric exactly.

    Parameters
    ----------
    P : numpy.ndarray
        Finite square float matrix; its symmetric part ``(P + P^T) / 2`` is rounded.
    bits : int
        Significant bits kept for the largest entry (default 52).

    Returns
    -------
    list of list of Fraction
        Exactly symmetric, every entry a multiple of ``2**-e``; all zeros when ``P`` is.

    Raises
    ------
    ArgumentError
        If ``P`` is not a finite square matrix.

    Examples
    --------
    >>> dyadic_symmetric_matrix(np.array([[1.0, 0.25], [0.25, 0.5]]), bits=8)
    [[Fraction(1, 1), Fraction(1, 4)], [Fraction(1, 4), Fraction(1, 2)]]
    """
    P = np.asarray(P, dtype=float)
    if P.ndim != 2 or P.shape[0] != P.shape[1] or not np.all(np.isfinite(P)):
        raise ArgumentError("P must be a finite square matrix")
    n = P.shape[0]
    big = float(np.max(np.abs(P))) if n else 0.0
    if big == 0.0:
        return [[Fraction(0)] * n for _ in range(n)]
    e = bits - 1 - math.frexp(big)[1]
    denom = Fraction(2) ** e
    out = [[Fraction(0)] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            v = 0.5 * (P[i, j] + P[j, i])
            q = Fraction(round(math.ldexp(v, e))) / denom
            out[i][j] = q
            out[j][i] = q
    return out


@dataclass(frozen=True)
class PDCheck:
    """Outcome of an exact positive-definiteness test.

    Attributes
    ----------
    positive_definite : bool
        The exact answer.
    method : str
        ``"congruence+gershgorin"`` (a rational congruence made the matrix strictly
        diagonally dominant) or ``"leading-minors"`` (fraction-free LU, every leading
        principal minor checked); ``"not-square"`` or ``"not-symmetric"`` (answer False)
        and ``"empty"`` (a 0 x 0 matrix, answer True) when no test was needed.

    Examples
    --------
    >>> r = is_positive_definite(fmpq_matrix([[2, -1], [-1, 2]]))
    >>> r.positive_definite, r.method
    (True, 'congruence+gershgorin')
    >>> bool(is_positive_definite(fmpq_matrix([[1, 2], [0, 1]])))    # truthy iff > 0
    False
    """

    positive_definite: bool
    method: str

    def __bool__(self) -> bool:
        return self.positive_definite


def _as_float(X: flint.fmpq_mat) -> np.ndarray:
    n, m = X.nrows(), X.ncols()
    return np.array([float(v) for v in X.entries()], dtype=float).reshape(n, m)


def _integer_congruence(Xf: np.ndarray, bits: int = 40) -> tuple[flint.fmpz_mat, list[int]] | None:
    """An integer upper-triangular ``U`` with ``U^T X U ~ D^2`` from a floating Cholesky
    factor of ``Xf``; columns scaled to ``bits`` bits (``D = diag(2^e_j)``). None when the
    float factorisation fails (``Xf`` numerically not positive definite)."""
    n = Xf.shape[0]
    scale = float(np.max(np.abs(Xf)))
    if not np.isfinite(scale) or scale == 0.0:
        return None
    try:
        C = np.linalg.cholesky(Xf / scale)
    except np.linalg.LinAlgError:
        return None
    W = sla.solve_triangular(C, np.eye(n), lower=True).T  # upper triangular, W^T X W ~ I
    if not np.all(np.isfinite(W)):
        return None
    colmax = np.max(np.abs(W), axis=0)
    if np.any(colmax == 0):
        return None
    exps = [bits - math.frexp(float(c))[1] for c in colmax]
    Wi = np.triu(np.rint(np.ldexp(W, np.array(exps)[None, :])))
    if np.any(np.diag(Wi) == 0):
        return None
    U = flint.fmpz_mat(n, n, [int(v) for v in Wi.ravel()])
    return U, exps


def _dominant(Y: flint.fmpz_mat, exps: Sequence[int]) -> bool:
    """Exact test: ``D^{-1} Y D^{-1}`` (``D = diag(2^e_i)``) is strictly diagonally dominant
    with a positive diagonal, i.e. ``Y_ii 2^-e_i > sum_{j != i} |Y_ij| 2^-e_j``."""
    n = Y.nrows()
    emax = max(exps)
    shifts = [emax - e for e in exps]
    rows = Y.tolist()
    for i in range(n):
        row = rows[i]
        diag = int(row[i]) << shifts[i]
        if diag <= 0:
            return False
        off = 0
        for j in range(n):
            if j != i:
                v = int(row[j])
                if v:
                    off += abs(v) << shifts[j]
        if diag <= off:
            return False
    return True


def _scaled_float(Y: flint.fmpz_mat, exps: Sequence[int]) -> np.ndarray:
    """``D^{-1} Y D^{-1}`` in floating point (entries rounded from the exact integers)."""
    n = Y.nrows()
    e = np.array(exps, dtype=float)
    vals = np.array([float(v) if abs(int(v)).bit_length() < 1000 else math.inf
                     for v in Y.entries()], dtype=float).reshape(n, n)
    with np.errstate(over="ignore", invalid="ignore"):
        return vals * np.exp2(-e)[:, None] * np.exp2(-e)[None, :]


def _congruence_dominance(num: flint.fmpz_mat, Xf: np.ndarray, bits: int = 40) -> bool:
    """Try to prove ``num > 0`` by an exact congruence ``U^T num U`` that is strictly
    diagonally dominant with a positive diagonal (Gershgorin), ``U`` upper triangular with
    a nonzero diagonal (so nonsingular). If the first congruence is not dominant enough
    (an ill-conditioned ``num``: the float factor is inaccurate), it is refined once: a
    second integer congruence from the float Cholesky factor of the exact (scaled)
    ``U^T num U``, which is well conditioned. Returns False when the attempt does not
    succeed; that says nothing about ``num``."""
    first = _integer_congruence(Xf, bits)
    if first is None:
        return False
    U, exps = first
    Y = U.transpose() * num * U
    if _dominant(Y, exps):
        return True
    Yf = _scaled_float(Y, exps)              # D^-1 Y D^-1, D = diag(2^e): near I
    if not np.all(np.isfinite(Yf)):
        return False
    try:
        C2 = np.linalg.cholesky(0.5 * (Yf + Yf.T))
    except np.linalg.LinAlgError:
        return False
    W2 = sla.solve_triangular(C2, np.eye(Yf.shape[0]), lower=True).T  # W2^T Yf W2 ~ I
    if not np.all(np.isfinite(W2)):
        return False
    # V = D^-1 W2 D_F as integers: V_ij = round(W2_ij 2^(F_j - e_i)); with
    # F_j = 40 + max(e) - log2(colmax W2_j) the rounding is ~2^-40 relative in every column
    e = np.array(exps)
    colmax = np.max(np.abs(W2), axis=0)
    if np.any(colmax == 0):
        return False
    F = [40 + int(e.max()) - math.frexp(float(c))[1] for c in colmax]
    n = Yf.shape[0]
    cols = []
    for j in range(n):
        cols.append([int(round(math.ldexp(float(W2[i, j]), F[j] - int(e[i])))) if i <= j else 0
                     for i in range(n)])
        if cols[j][j] == 0:
            return False
    V = flint.fmpz_mat(n, n, [cols[j][i] for i in range(n) for j in range(n)])
    # (U V)^T num (U V) = V^T Y V ~ D_F^2: U V is upper triangular with nonzero diagonal
    return _dominant(V.transpose() * Y * V, F)


def _negative_direction(num: flint.fmpz_mat, Xf: np.ndarray) -> bool:
    """Try to prove ``num`` is *not* positive definite: a nonpositive diagonal entry, or an
    integer vector ``v`` (the rounded float eigenvector of the smallest eigenvalue) with
    ``v^T num v <= 0`` exactly. False says nothing."""
    n = Xf.shape[0]
    if any(num[i, i] <= 0 for i in range(n)):
        return True
    if not np.all(np.isfinite(Xf)):
        return False
    try:
        w, V = np.linalg.eigh(0.5 * (Xf + Xf.T))
    except np.linalg.LinAlgError:
        return False
    if w[0] > 1e-8 * max(abs(float(w[-1])), 1e-300):
        return False  # clearly positive in floating point: no witness to look for
    v = V[:, 0]
    e = 30 - math.frexp(float(np.max(np.abs(v))))[1]
    iv = [int(x) for x in np.rint(np.ldexp(v, e))]
    if not any(iv):
        return False
    col = flint.fmpz_mat(n, 1, iv)
    q = (col.transpose() * num * col)[0, 0]
    return q <= 0


def _leading_minors_positive(num: flint.fmpz_mat) -> bool:
    n = num.nrows()
    perm, _, _, U = num.fflu()
    for i in range(n):
        for j in range(n):
            if perm[i, j] != (1 if i == j else 0):
                return False  # a zero leading minor forced a row swap
    # Without row swaps the pivots of fraction-free LU are the leading principal minors.
    return all(U[i, i] > 0 for i in range(n))


def is_positive_definite(X: flint.fmpq_mat) -> PDCheck:
    """Decide exactly whether a rational symmetric matrix is positive definite.

    Parameters
    ----------
    X : flint.fmpq_mat
        Square rational matrix.

    Returns
    -------
    PDCheck
        Truthy iff ``X`` is symmetric and positive definite.

    Examples
    --------
    >>> is_positive_definite(fmpq_matrix([[2, -1], [-1, 2]])).positive_definite
    True
    >>> r = is_positive_definite(fmpq_matrix([[1, 1], [1, 1]]))
    >>> r.positive_definite, r.method
    (False, 'negative-direction')

    Notes
    -----
    Fast exact proofs first, in integer arithmetic (FLINT): from a floating Cholesky
    factor ``C`` of ``X`` an integer upper-triangular ``U ~ C^{-T}`` is formed and
    ``U^T X U`` computed exactly; if it is strictly diagonally dominant with positive
    diagonal, ``X > 0`` by Gershgorin and congruence. If not (``X`` ill-conditioned), the
    congruence is refined once from the exact ``U^T X U`` (method
    ``"congruence+gershgorin"`` either way). If the float Cholesky fails, an integer
    vector ``v`` with ``v^T X v <= 0`` is sought (``"negative-direction"``: not PD,
    proved). Only when neither succeeds does fraction-free LU (Bareiss) decide:
    ``X > 0`` iff every leading principal minor is positive (Sylvester,
    ``"leading-minors"``). All decisions are exact; floating point only chooses ``U`` and
    ``v``. Cost: O(n^3) big-integer operations; about 0.05 s at n = 100 and 0.4 s at
    n = 300 for the fast paths, while the LU fallback takes seconds to minutes at n >= 200.
    """
    n = X.nrows()
    if X.ncols() != n:
        return PDCheck(False, "not-square")
    if X.transpose() != X:
        return PDCheck(False, "not-symmetric")
    if n == 0:
        return PDCheck(True, "empty")
    num, den = X.numer_denom()
    if den < 0:  # pragma: no cover - FLINT keeps denominators positive
        num = -num
    Xf = _as_float(X)
    finite = bool(np.all(np.isfinite(Xf)))
    if finite and _congruence_dominance(num, Xf):
        return PDCheck(True, "congruence+gershgorin")
    if _negative_direction(num, Xf):
        return PDCheck(False, "negative-direction")
    return PDCheck(_leading_minors_positive(num), "leading-minors")


def charpoly(X: flint.fmpq_mat) -> flint.fmpq_poly:
    """Exact characteristic polynomial ``det(z I - X)`` of a rational matrix.

    Parameters
    ----------
    X : flint.fmpq_mat
        Square rational matrix.

    Returns
    -------
    flint.fmpq_poly
        Monic, of degree ``X.nrows()``.

    Examples
    --------
    >>> charpoly(fmpq_matrix([[2, 1], [0, 3]]))
    x^2 + (-5)*x + 6
    """
    return X.charpoly()


def _primitive(coeffs: list[Fraction]) -> list[Fraction]:
    """Scale a rational coefficient list to coprime integers (same roots)."""
    den = 1
    for c in coeffs:
        den = den * c.denominator // math.gcd(den, c.denominator)
    ints = [int(c * den) for c in coeffs]
    g = 0
    for v in ints:
        g = math.gcd(g, v)
    if g == 0:
        return [Fraction(0)] * len(coeffs)
    return [Fraction(v // g) for v in ints]


def _coeffs(p: flint.fmpq_poly | Sequence[Fraction]) -> list[Fraction]:
    if isinstance(p, (flint.fmpq_poly, flint.fmpz_poly)):
        return [Fraction(int(c.p), int(c.q)) if isinstance(c, flint.fmpq) else Fraction(int(c))
                for c in p.coeffs()]
    return [Fraction(c) for c in p]


def is_schur_stable(p: flint.fmpq_poly | Sequence[Fraction]) -> bool:
    """Decide exactly whether every root of a real rational polynomial has modulus < 1.

    Parameters
    ----------
    p : flint.fmpq_poly or sequence of rationals
        Coefficients from the constant term up (``a_0, a_1, ..., a_d``), ``a_d != 0``.

    Returns
    -------
    bool
        True iff all roots lie in the open unit disk. Roots on the unit circle count as
        not stable.

    Examples
    --------
    >>> is_schur_stable([Fraction(1, 4), 0, 1])      # z^2 + 1/4: roots +-i/2
    True
    >>> is_schur_stable([1, 2, 1])                   # (z + 1)^2
    False

    Notes
    -----
    Schur-Cohn recursion: with ``p*`` the reversed polynomial, ``p`` is Schur stable iff
    ``|a_0| < |a_d|`` and ``(a_d p - a_0 p*) / z`` is Schur stable. Each step divides out
    the content, so the integers stay of the size of the Schur-Cohn determinants.
    O(d^2) big-integer operations.
    """
    c = _coeffs(p)
    while c and c[-1] == 0:
        c.pop()
    if not c:
        raise ArgumentError("the zero polynomial has no roots to test")
    ints = [int(v) for v in _primitive(c)]    # Python integers: no Fraction overhead
    while len(ints) > 1:
        a0, ad = ints[0], ints[-1]
        if abs(a0) >= abs(ad):
            return False
        d = len(ints) - 1
        # (ad p - a0 p*) / z: its constant term is zero
        t = [ad * ints[i] - a0 * ints[d - i] for i in range(1, d + 1)]
        g = 0
        for v in t:
            g = math.gcd(g, v)
        ints = [v // g for v in t] if g > 1 else t
    return True


def root_enclosures(p: flint.fmpq_poly | Sequence[Fraction]) -> list[flint.acb]:
    """Rigorous complex balls, one per root (with multiplicity), of a rational polynomial.

    Parameters
    ----------
    p : flint.fmpq_poly or sequence of rationals
        Coefficients from the constant term up (``a_0, a_1, ..., a_d``), as in
        :func:`is_schur_stable`.

    Returns
    -------
    list of flint.acb
        ``d`` balls, a root of multiplicity ``k`` repeated ``k`` times; empty for a
        constant (or zero) polynomial.

    Examples
    --------
    >>> balls = root_enclosures([2, -3, 1])   # (z - 1)(z - 2)
    >>> sorted(round(float(b.real.mid()), 6) for b in balls)
    [1.0, 2.0]

    Notes
    -----
    FLINT's ``fmpz_poly.complex_roots`` isolates the roots with arb ball arithmetic; every
    ball is guaranteed to contain a root. Comparisons of arb balls are True only when they
    hold for every point of the balls, so tests built on them are rigorous.
    """
    c = _primitive(_coeffs(p))
    while c and c[-1] == 0:
        c.pop()
    if len(c) <= 1:
        return []
    poly = flint.fmpz_poly([int(v) for v in c])
    out: list[flint.acb] = []
    for root, mult in poly.complex_roots():
        out.extend([root] * int(mult))
    return out


def arb_lower(x: flint.arb) -> Fraction:
    """Exact lower end ``mid - rad`` of an arb ball.

    Parameters
    ----------
    x : flint.arb
        A finite real ball.

    Returns
    -------
    Fraction
        A dyadic rational; every point of the ball is ``>=`` it.

    Examples
    --------
    >>> arb_lower(flint.arb(1)) == 1
    True
    >>> r = flint.arb(2).sqrt()
    >>> arb_lower(r) ** 2 <= 2
    True
    """
    m, e = x.mid().man_exp()
    r, re = x.rad().man_exp()
    return Fraction(int(m)) * Fraction(2) ** int(e) - Fraction(int(r)) * Fraction(2) ** int(re)


def arb_upper(x: flint.arb) -> Fraction:
    """Exact upper end ``mid + rad`` of an arb ball.

    Parameters
    ----------
    x : flint.arb
        A finite real ball.

    Returns
    -------
    Fraction
        A dyadic rational; every point of the ball is ``<=`` it.

    Examples
    --------
    >>> arb_upper(flint.arb(1)) == 1
    True
    >>> r = flint.arb(2).sqrt()
    >>> arb_upper(r) ** 2 >= 2
    True
    """
    return -arb_lower(-x)


def h_nec_enclosure(L: flint.fmpq_mat) -> tuple[Fraction, Fraction] | None:
    """Rigorous enclosure of ``min_i 2 Re(lambda_i) / |lambda_i|^2`` over the eigenvalues of
    a rational matrix (the reduced Laplacian of one graph).

    Parameters
    ----------
    L : flint.fmpq_mat
        Square rational matrix, e.g. ``Lrat_s`` of :func:`lmicons.subspace.rational_reduced`.

    Returns
    -------
    (Fraction, Fraction) or None
        ``(lo, hi)`` containing the exact value; None when some eigenvalue may be 0 or have
        a non-positive real part (the mode does not converge at any ``h``).

    Examples
    --------
    >>> lo, hi = h_nec_enclosure(fmpq_matrix([[1, 0, 0], [-1, 1, 0], [0, -1, 1]]))  # Jordan
    >>> float(lo) <= 2 <= float(hi), float(hi - lo) < 1e-12
    (True, True)

    Notes
    -----
    Exact characteristic polynomial, then FLINT's certified root isolation (multiple roots,
    as in Jordan blocks, are found exactly by square-free factorisation, where floating-point
    eigenvalues are off by about eps^(1/k)). About 0.7 s at n = 100.
    """
    return h_nec_of_roots(root_enclosures(charpoly(L)))


def h_nec_of_roots(roots: Sequence[flint.acb]) -> tuple[Fraction, Fraction] | None:
    """Rigorous enclosure of ``min 2 Re(z) / |z|^2`` over enclosed roots (see
    :func:`h_nec_enclosure`); None if some root may have ``Re(z) <= 0``.

    Parameters
    ----------
    roots : sequence of flint.acb
        Balls that each contain a root, e.g. from :func:`root_enclosures`.

    Returns
    -------
    (Fraction, Fraction) or None
        ``(lo, hi)`` containing the exact minimum; None when some ball is not strictly in
        the right half-plane, or when ``roots`` is empty.

    Examples
    --------
    >>> lo, hi = h_nec_of_roots(root_enclosures([-3, 1]))    # z = 3: 2/3
    >>> float(lo) <= 2 / 3 <= float(hi)
    True
    """
    lo: Fraction | None = None
    hi: Fraction | None = None
    for z in roots:
        if not z.real > 0:
            return None
        q = 2 * z.real / (z.real * z.real + z.imag * z.imag)
        ql, qh = arb_lower(q), arb_upper(q)
        lo = ql if lo is None else min(lo, ql)
        hi = qh if hi is None else min(hi, qh)
    if lo is None or hi is None:
        return None
    return lo, hi
