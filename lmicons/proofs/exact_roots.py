"""Exact and rigorous roots: characteristic polynomials, Schur stability, arb enclosures.

:func:`is_schur_stable` decides exactly whether every root of a rational polynomial lies in the
open unit disk (Schur-Cohn); :func:`root_enclosures` gives rigorous complex balls around the
roots (arb), :func:`arb_lower` / :func:`arb_upper` exact rational bounds of a ball, and
:func:`h_nec_enclosure` the enclosure of the necessary bound ``h_nec`` of one graph. The numbers
and rounding are :mod:`lmicons.proofs.exact` (which re-exports these names).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

import flint

from ..errors import ArgumentError
from ..solvers.work import long_c_call

__all__ = ["charpoly", "is_schur_stable", "is_hurwitz_stable", "root_enclosures", "arb_lower",
           "arb_upper", "h_nec_enclosure", "h_nec_of_roots", "SCHUR_COHN_MAX_DIM",
           "ROOT_ISOLATION_MAX_DIM"]

# Size gates (counts, not seconds: the same input gets the same treatment everywhere). Times
# measured on the shared 2-core machine, loaded, for the reduced Laplacian of a directed ring
# with chords (benchmarks/bench_large_input.py):

#: Largest matrix for the exact Schur-Cohn test of a characteristic polynomial. Its
#: big-integer recursion grows fast with the size and the digits of h: with a 10-digit h,
#: 0.11 s at k = 20, 1.2 s at k = 30, 6 s at k = 40, 22 s at k = 50 (3/10: 0.4 s at k = 50).
#: Beyond it the decisions use rigorous eigenvalue enclosures (arb balls) instead.
SCHUR_COHN_MAX_DIM = 20
#: Largest matrix for the exact characteristic polynomial and FLINT's certified root
#: isolation (one C call): 0.09 s at k = 59, 0.3 s at k = 99, 2.0 s at k = 119, 13 s at
#: k = 199, 3.5 s at k = 149.
ROOT_ISOLATION_MAX_DIM = 100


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
    >>> from lmicons.proofs.exact_linalg import fmpq_matrix
    >>> charpoly(fmpq_matrix([[2, 1], [0, 3]]))
    x^2 + (-5)*x + 6
    """
    with long_c_call():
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


def is_hurwitz_stable(p: flint.fmpq_poly | Sequence[Fraction]) -> bool:
    """Decide exactly whether every root of a real rational polynomial has ``Re < 0``.

    Parameters
    ----------
    p : flint.fmpq_poly or sequence of rationals
        Coefficients from the constant term up, leading coefficient nonzero.

    Returns
    -------
    bool
        True iff all roots lie in the open left half-plane (roots on the imaginary axis
        count as not stable).

    Examples
    --------
    >>> is_hurwitz_stable([2, 3, 1])                 # (s + 1)(s + 2)
    True
    >>> is_hurwitz_stable([1, 0, 1])                 # s^2 + 1: roots +-i
    False
    >>> is_hurwitz_stable([-1, 0, 1])                # (s - 1)(s + 1)
    False

    Notes
    -----
    The Cayley transform ``s = (z - 1)/(z + 1)`` maps the open left half-plane onto the open
    unit disk: with ``q(z) = sum_k a_k (z - 1)^k (z + 1)^(d - k)``, ``p`` is Hurwitz iff
    ``p(1) != 0`` (a root at ``s = 1`` is lost at ``z = infinity``) and ``q`` is Schur stable
    (:func:`is_schur_stable`). Exact; O(d^2) big-integer operations.
    """
    c = _coeffs(p)
    while c and c[-1] == 0:
        c.pop()
    if not c:
        raise ArgumentError("the zero polynomial has no roots to test")
    d = len(c) - 1
    if d == 0:
        return True
    if sum(c) == 0:
        return False
    zm = flint.fmpq_poly([-1, 1])
    zp = flint.fmpq_poly([1, 1])
    q = flint.fmpq_poly([0])
    for k, a in enumerate(c):
        if a:
            q += flint.fmpq(a.numerator, a.denominator) * zm ** k * zp ** (d - k)
    return is_schur_stable(q)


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
    with long_c_call():
        roots = poly.complex_roots()
    for root, mult in roots:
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
        Square rational matrix, e.g. ``Lrat_s`` of :func:`lmicons.model.subspace.rational_reduced`.

    Returns
    -------
    (Fraction, Fraction) or None
        ``(lo, hi)`` containing the exact value; None when some eigenvalue may be 0 or have
        a non-positive real part (the mode does not converge at any ``h``).

    Examples
    --------
    >>> from lmicons.proofs.exact_linalg import fmpq_matrix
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
