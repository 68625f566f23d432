"""Exact arithmetic: rationals from user input, positive definiteness, Schur stability."""

from __future__ import annotations

import math
from decimal import Decimal
from fractions import Fraction

import flint
import numpy as np
import pytest
from conftest import fraction_det, is_pd_sylvester, mat_mul, transpose
from hypothesis import assume, given
from hypothesis import strategies as st

from lmicons import ArgumentError
from lmicons.proofs.exact import (
    charpoly,
    dyadic_symmetric_matrix,
    float_above,
    float_below,
    fmpq_matrix,
    h_nec_enclosure,
    is_positive_definite,
    is_schur_stable,
    root_enclosures,
    round_down,
    round_up,
    to_fraction,
)


# ---------------------------------------------------------------------------- to_fraction
@pytest.mark.parametrize(("value", "expected"), [
    (0.4056, Fraction(4056, 10000)),
    (0.1, Fraction(1, 10)),
    (1e-3, Fraction(1, 1000)),
    (2.0, Fraction(2)),
    (3, Fraction(3)),
    (np.int64(7), Fraction(7)),
    (np.float64(0.25), Fraction(1, 4)),
    ("0.4056", Fraction(507, 1250)),
    ("  0.4056 ", Fraction(507, 1250)),
    ("1013/2500", Fraction(1013, 2500)),
    ("-3/4", Fraction(-3, 4)),
    ("2e-3", Fraction(1, 500)),
    ("1E2", Fraction(100)),
    (Fraction(1, 3), Fraction(1, 3)),
    (Decimal("0.125"), Fraction(1, 8)),
    (flint.fmpq(2, 9), Fraction(2, 9)),
])
def test_to_fraction_reads_the_number_meant(value, expected):
    """Floats are read as the decimal they print as; strings, Fractions and Decimals
    exactly."""
    out = to_fraction(value)
    assert isinstance(out, Fraction)
    assert out == expected


def test_to_fraction_keeps_a_fraction_of_a_binary_double():
    """Passing Fraction(0.1) means the binary double exactly (not 1/10)."""
    assert to_fraction(Fraction(0.1)) == Fraction(0.1) != Fraction(1, 10)


@pytest.mark.parametrize("value", [
    float("nan"), float("inf"), -math.inf, "nan", "inf", "-Infinity", "abc", "", "1/0",
    "1/2/3", True, False, None, [1], complex(1, 0), Decimal("NaN"),
])
def test_to_fraction_rejects_non_numbers(value):
    """NaN, infinities, bools, non-numeric text and other types raise ArgumentError that
    names the argument."""
    with pytest.raises(ArgumentError, match="sampling"):
        to_fraction(value, "sampling period")


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e12, max_value=1e12))
def test_to_fraction_of_float_round_trips(x):
    """The rational read from a float converts back to the same float."""
    assert float(to_fraction(x)) == x


# ---------------------------------------------------------------------------- rounding
finite_nonzero = st.floats(min_value=1e-200, max_value=1e200, allow_nan=False,
                           allow_infinity=False) | st.floats(min_value=-1e200,
                                                             max_value=-1e-200)


@given(finite_nonzero, st.integers(1, 17))
def test_round_down_and_up_bracket_x(x, digits):
    """round_down(x) <= x <= round_up(x) exactly, both are terminating decimals, and the
    gap is small (within one digit of the requested precision; the exact digit count is
    tested separately below)."""
    q = Fraction(x)
    lo, hi = round_down(x, digits), round_up(x, digits)
    assert lo <= q <= hi
    assert hi - lo <= abs(q) * Fraction(10) ** (2 - digits)
    for r in (lo, hi):
        if r != 0:
            den = r.denominator
            while den % 2 == 0:
                den //= 2
            while den % 5 == 0:
                den //= 5
            assert den == 1  # a terminating decimal


@pytest.mark.parametrize(("x", "digits", "lo", "hi"), [
    (0.8111702917, 4, Fraction(8111, 10000), Fraction(8112, 10000)),
    (1 / 3, 3, Fraction(333, 1000), Fraction(334, 1000)),
    (-1 / 3, 3, Fraction(-334, 1000), Fraction(-333, 1000)),
    (123456.789, 2, Fraction(120000), Fraction(130000)),
])
def test_round_down_and_up_give_the_nearest_short_decimals(x, digits, lo, hi):
    """The roundings are the nearest decimals with `digits` significant digits."""
    assert round_down(x, digits) == lo
    assert round_up(x, digits) == hi


@pytest.mark.parametrize("digits", [1, 12])
def test_round_down_keeps_the_requested_digits_below_a_power_of_ten(digits):
    """Fraction(1e-6) is just below 10^-6, so the largest `digits`-digit decimal below it is
    0.99..9e-6 with `digits` nines."""
    x = 1e-6
    assert Fraction(x) < Fraction(1, 10**6)
    expected = (Fraction(10) ** digits - 1) / Fraction(10) ** (digits + 6)
    assert round_down(x, digits) == expected


@pytest.mark.parametrize("x", [0.5, 0.25, 3.0, -0.125, 1000.0])
def test_rounding_is_exact_on_short_decimals(x):
    """A float that already is a short decimal is returned unchanged by both roundings."""
    assert round_down(x, 6) == Fraction(x) == round_up(x, 6)


def test_round_zero_and_nan():
    """0 rounds to 0; NaN raises ArgumentError."""
    assert round_down(0.0) == 0 == round_up(0.0)
    with pytest.raises(ArgumentError):
        round_down(float("nan"))


@given(st.fractions(min_value=-10**6, max_value=10**6, max_denominator=10**9))
def test_float_below_and_above_bracket_a_rational(q):
    """float_below(q) <= q <= float_above(q), and they are the nearest floats."""
    lo, hi = float_below(q), float_above(q)
    assert Fraction(lo) <= q <= Fraction(hi)
    assert Fraction(math.nextafter(lo, math.inf)) > q or Fraction(lo) == q
    assert Fraction(math.nextafter(hi, -math.inf)) < q or Fraction(hi) == q


# ---------------------------------------------------------------------------- PD
small_int = st.integers(-4, 4)


@st.composite
def int_matrices(draw, rows: int, cols: int):
    return [[Fraction(draw(small_int)) for _ in range(cols)] for _ in range(rows)]


@st.composite
def symmetric_test_matrices(draw):
    """Random rational symmetric matrices of every kind: random symmetric (mostly
    indefinite), Gram matrices B B^T (PSD, singular when B is thin), and the nearly
    singular B B^T + tiny I (PD) and B B^T - tiny I (indefinite when B B^T is singular)."""
    n = draw(st.integers(1, 6))
    kind = draw(st.sampled_from(["symmetric", "gram", "gram+tiny", "gram-tiny", "scaled"]))
    if kind == "symmetric":
        M = draw(int_matrices(n, n))
        return [[M[i][j] if i <= j else M[j][i] for j in range(n)] for i in range(n)]
    r = draw(st.integers(1, n + 1))
    B = draw(int_matrices(n, r))
    G = mat_mul(B, transpose(B))
    if kind == "gram":
        return G
    if kind == "scaled":
        d = Fraction(1, draw(st.integers(1, 10**6)))
        return [[d * v for v in row] for row in G]
    tiny = Fraction(1, 10 ** draw(st.integers(3, 40)))
    sign = 1 if kind == "gram+tiny" else -1
    return [[G[i][j] + (sign * tiny if i == j else 0) for j in range(n)] for i in range(n)]


@given(symmetric_test_matrices())
def test_is_positive_definite_agrees_with_sylvester_oracle(M):
    """is_positive_definite equals brute-force Sylvester leading minors (Fractions) on
    random symmetric, singular, indefinite and nearly singular rational matrices."""
    assert bool(is_positive_definite(fmpq_matrix(M))) == is_pd_sylvester(M)


def test_is_positive_definite_on_the_edge_of_singularity():
    """B B^T +- 1e-30 I for a singular B: + is PD, - is not; both decided exactly."""
    B = [[1, 2], [2, 4], [1, 2]]  # rank 1
    G = mat_mul(as_int(B), transpose(as_int(B)))
    tiny = Fraction(1, 10**30)
    plus = [[G[i][j] + (tiny if i == j else 0) for j in range(3)] for i in range(3)]
    minus = [[G[i][j] - (tiny if i == j else 0) for j in range(3)] for i in range(3)]
    assert is_pd_sylvester(plus) and not is_pd_sylvester(minus)
    r_plus = is_positive_definite(fmpq_matrix(plus))
    assert r_plus.positive_definite and bool(r_plus)
    assert not is_positive_definite(fmpq_matrix(minus)).positive_definite
    assert not is_positive_definite(fmpq_matrix(G)).positive_definite


def as_int(M):
    return [[Fraction(v) for v in row] for row in M]


def test_is_positive_definite_uses_both_exact_paths():
    """A well-conditioned matrix is proved by congruence + Gershgorin; one whose float
    Cholesky fails (near-singular) falls back to leading minors; both answers are right."""
    well = [[2, -1, 0], [-1, 2, -1], [0, -1, 2]]
    r = is_positive_definite(fmpq_matrix(well))
    assert r.positive_definite and r.method == "congruence+gershgorin"
    G = mat_mul(as_int([[1, 1], [1, 1], [1, 1]]), transpose(as_int([[1, 1], [1, 1], [1, 1]])))
    near = [[G[i][j] + (Fraction(1, 10**40) if i == j else 0) for j in range(3)]
            for i in range(3)]
    r = is_positive_definite(fmpq_matrix(near))
    assert r.positive_definite and r.method == "leading-minors"
    assert is_pd_sylvester(near)


def test_is_positive_definite_rejects_nonsymmetric_and_nonsquare():
    """A non-symmetric matrix with PD symmetric part is reported not PD (not symmetric)."""
    r = is_positive_definite(fmpq_matrix([[2, 1], [0, 2]]))
    assert not r.positive_definite and r.method == "not-symmetric"
    assert not is_positive_definite(fmpq_matrix([[1, 0, 0], [0, 1, 0]])).positive_definite


# ---------------------------------------------------------------------------- Schur-Cohn
def poly_from_roots(real_roots, complex_pairs) -> list[Fraction]:
    """Coefficients (constant first) of prod (z - r) prod (z^2 - 2 a z + a^2 + b^2)."""
    c = [Fraction(1)]

    def times(c, f):  # multiply by polynomial f (constant first)
        out = [Fraction(0)] * (len(c) + len(f) - 1)
        for i, a in enumerate(c):
            for j, b in enumerate(f):
                out[i + j] += a * b
        return out

    for r in real_roots:
        c = times(c, [-r, Fraction(1)])
    for a, b in complex_pairs:
        c = times(c, [a * a + b * b, -2 * a, Fraction(1)])
    return c


inside = st.fractions(min_value=Fraction(-9, 10), max_value=Fraction(9, 10),
                      max_denominator=50)
outside = st.one_of(st.fractions(min_value=Fraction(11, 10), max_value=Fraction(5),
                                 max_denominator=50),
                    st.fractions(min_value=Fraction(-5), max_value=Fraction(-11, 10),
                                 max_denominator=50))


@st.composite
def polynomials_with_known_roots(draw):
    """Polynomials whose roots are rational or rational complex pairs with moduli clearly
    inside (<= 0.9) or outside (>= 1.1) the unit circle; returns (coeffs, stable?)."""
    reals = draw(st.lists(st.one_of(inside, outside), max_size=4))
    pairs = []
    for _ in range(draw(st.integers(0, 2))):
        a, b = draw(inside), draw(inside)
        assume(b != 0)
        if draw(st.booleans()):  # push the pair outside
            a, b = a * 3, b * 3
        assume(abs(a * a + b * b - 1) > Fraction(1, 20))
        pairs.append((a, b))
    assume(reals or pairs)
    stable = all(abs(r) < 1 for r in reals) and all(a * a + b * b < 1 for a, b in pairs)
    scale = Fraction(draw(st.integers(1, 9)), draw(st.integers(1, 9)))
    coeffs = [scale * v for v in poly_from_roots(reals, pairs)]
    return coeffs, stable


@given(polynomials_with_known_roots())
def test_is_schur_stable_matches_known_roots_and_numpy(case):
    """is_schur_stable is True exactly when every root is inside the unit disk, and agrees
    with numpy.roots (roots are far from the circle here)."""
    coeffs, stable = case
    assert is_schur_stable(coeffs) == stable
    roots = np.roots([float(c) for c in reversed(coeffs)])
    assert (bool(np.all(np.abs(roots) < 1))) == stable


@given(st.lists(st.integers(-6, 6), min_size=2, max_size=7))
def test_is_schur_stable_agrees_with_numpy_on_random_integer_polynomials(ints):
    """On random integer polynomials whose roots are not near the unit circle,
    is_schur_stable agrees with numpy.roots."""
    while ints and ints[-1] == 0:
        ints = ints[:-1]
    assume(len(ints) >= 2)
    roots = np.roots([float(c) for c in reversed(ints)])
    assume(np.all(np.abs(np.abs(roots) - 1) > 1e-6))
    assert is_schur_stable([Fraction(c) for c in ints]) == bool(np.all(np.abs(roots) < 1))


@pytest.mark.parametrize(("coeffs", "stable"), [
    ([1, 1], False),                                          # z + 1: root -1
    ([-1, 1], False),                                         # z - 1: root 1
    ([1, 0, 1], False),                                       # z^2 + 1: roots +-i
    ([1, 1, 1], False),                                       # cube roots of unity
    ([Fraction(1, 2), Fraction(-3, 2), 1], False),            # (z - 1)(z - 1/2)
    ([1, Fraction(-6, 5), 1], False),                         # roots 3/5 +- 4/5 i, |z| = 1
    ([Fraction(999, 1000) ** 2, Fraction(-6, 5) * Fraction(999, 1000), 1], True),
    ([Fraction(1001, 1000) ** 2, Fraction(-6, 5) * Fraction(1001, 1000), 1], False),
    ([Fraction(-1, 4), 0, 1], True),                          # (z - 1/2)(z + 1/2)
    ([1, 2, 1], False),                                       # (z + 1)^2
    ([Fraction(1, 4), 0, 1], True),                           # roots +-i/2
    ([1, 2], True),                                           # 2z + 1: root -1/2
    ([2, 1], False),                                          # z + 2
    ([Fraction(1, 2), 1, 0], True),                           # trailing zero: z + 1/2
    ([5], True),                                              # constant: no roots
    ([0, 1], True),                                           # z: root 0
    ([-1, 0, 0, 0, 1], False),                                # z^4 - 1
])
def test_is_schur_stable_is_exact_on_the_unit_circle(coeffs, stable):
    """Roots exactly on the unit circle count as not stable; tiny moves in or out are
    decided correctly."""
    assert is_schur_stable([Fraction(c) for c in coeffs]) is stable


def test_is_schur_stable_accepts_flint_polynomials_and_rejects_zero():
    """fmpq_poly input works; the zero polynomial raises ArgumentError."""
    assert is_schur_stable(flint.fmpq_poly([1, 0, 4])) is True      # 4z^2 + 1
    assert is_schur_stable(flint.fmpq_poly([1, 0, 1])) is False
    with pytest.raises(ArgumentError):
        is_schur_stable([0, 0])


# ---------------------------------------------------------------------------- polynomials
@given(int_matrices(4, 4))
def test_charpoly_matches_exact_determinant(M):
    """charpoly(M)(z) equals det(z I - M) computed with Fractions at a few rational z."""
    p = charpoly(fmpq_matrix(M))
    coeffs = [Fraction(int(c.p), int(c.q)) for c in p.coeffs()]
    for z in (Fraction(0), Fraction(1), Fraction(-2, 3), Fraction(7, 5)):
        zI_M = [[(z if i == j else 0) - M[i][j] for j in range(4)] for i in range(4)]
        value = sum(c * z ** k for k, c in enumerate(coeffs))
        assert value == fraction_det(zI_M)


@given(st.lists(st.integers(-5, 5), min_size=2, max_size=6))
def test_root_enclosures_contain_numpy_roots(ints):
    """Every numpy root of a square-free-ish integer polynomial lies near a ball's centre,
    and there are as many balls as the degree."""
    while ints and ints[-1] == 0:
        ints = ints[:-1]
    assume(len(ints) >= 2)
    roots = np.roots([float(c) for c in reversed(ints)])
    # well-separated roots only (numpy is accurate there)
    assume(len(roots) < 2 or min(abs(a - b) for i, a in enumerate(roots)
                                 for b in roots[i + 1:]) > 1e-3)
    balls = root_enclosures([Fraction(c) for c in ints])
    assert len(balls) == len(ints) - 1
    mids = [complex(float(b.real.mid()), float(b.imag.mid())) for b in balls]
    for r in roots:
        assert min(abs(r - m) for m in mids) < 1e-6 * max(1.0, abs(r))


@pytest.mark.parametrize(("rows", "value"), [
    ([[1, 0, 0], [-1, 1, 0], [0, -1, 1]], Fraction(2)),              # Jordan block, eig 1
    ([[1, 0], [-1, 3]], Fraction(2, 3)),                             # path-3 reduced
    ([[2, 0], [0, 4]], Fraction(1, 2)),
])
def test_h_nec_enclosure_contains_the_exact_value(rows, value):
    """The rigorous enclosure of min 2 Re(l)/|l|^2 contains the exact value and is tight."""
    lo, hi = h_nec_enclosure(fmpq_matrix(rows))
    assert lo <= value <= hi
    assert hi - lo < Fraction(1, 10**9)


def test_h_nec_enclosure_of_complex_spectrum():
    """A rotation-like generator [[1, -1], [1, 1]] (eigenvalues 1 +- i): 2*1/2 = 1."""
    lo, hi = h_nec_enclosure(fmpq_matrix([[1, -1], [1, 1]]))
    assert lo <= 1 <= hi and hi - lo < Fraction(1, 10**9)


def test_h_nec_enclosure_none_for_zero_or_unstable_eigenvalue():
    """An eigenvalue 0 or with negative real part gives None (no h works)."""
    assert h_nec_enclosure(fmpq_matrix([[0, 0], [0, 1]])) is None
    assert h_nec_enclosure(fmpq_matrix([[-1, 0], [0, 1]])) is None


# ---------------------------------------------------------------------------- rounding P
@given(st.lists(st.floats(-10, 10, allow_nan=False), min_size=9, max_size=9))
def test_dyadic_symmetric_matrix_is_exactly_symmetric_and_close(vals):
    """The rounded matrix is exactly symmetric, dyadic, and within 2^-51 of max|P| of the
    symmetric part of P."""
    P = np.array(vals).reshape(3, 3)
    R = dyadic_symmetric_matrix(P, bits=52)
    S = 0.5 * (P + P.T)
    big = float(np.max(np.abs(P)))
    for i in range(3):
        for j in range(3):
            assert R[i][j] == R[j][i]
            den = R[i][j].denominator
            assert den & (den - 1) == 0  # a power of two
            assert abs(float(R[i][j]) - S[i, j]) <= 2.0 ** -50 * max(big, 1e-300)


def test_dyadic_symmetric_matrix_rejects_non_finite():
    """NaN entries raise ArgumentError."""
    with pytest.raises(ArgumentError):
        dyadic_symmetric_matrix(np.array([[1.0, np.nan], [np.nan, 1.0]]))


def test_fmpq_matrix_is_exact():
    """fmpq_matrix keeps rationals exactly."""
    M = fmpq_matrix([[Fraction(1, 3), 2], [0, Fraction(-7, 11)]])
    assert [[Fraction(int(v.p), int(v.q)) for v in row] for row in M.tolist()] == \
        [[Fraction(1, 3), 2], [0, Fraction(-7, 11)]]
