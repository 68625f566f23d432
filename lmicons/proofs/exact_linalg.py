"""Exact linear algebra: rational matrices and an exact test of positive definiteness.

Matrices are python-flint ``fmpq_mat`` / ``fmpz_mat``. :func:`is_positive_definite` decides
``X > 0`` for a rational symmetric matrix exactly (a floating-point congruence certifies most
matrices cheaply; exact leading minors decide the rest); :func:`dyadic_symmetric_matrix` rounds a
solver's float matrix to a symmetric dyadic rational one. Nothing here calls a solver. The numbers
and rounding are :mod:`lmicons.proofs.exact` (which re-exports these names).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import flint
import numpy as np
import scipy.linalg as sla

from ..errors import ArgumentError

__all__ = ['ball_positive_definite', 'fmpq_matrix', 'identity', 'dyadic_symmetric_matrix',
           'is_positive_definite', 'PDCheck']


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


def _mid_rad(x: flint.arb) -> tuple[Fraction, Fraction]:
    m, e = x.mid().man_exp()
    r, re = x.rad().man_exp()
    return (Fraction(int(m)) * Fraction(2) ** int(e), Fraction(int(r)) * Fraction(2) ** int(re))


def _sqrt_up(s: Fraction) -> Fraction:
    """A rational ``>= sqrt(s)`` (``s >= 0``), exact: ``sqrt(p/q) = sqrt(p q)/q <=
    (isqrt(p q) + 1)/q``, with ``q`` first scaled up so that the bound is tight."""
    if s <= 0:
        return Fraction(0)
    p, q = s.numerator, s.denominator
    scale = max(0, 64 - (p.bit_length() - q.bit_length()) // 2)   # ~64 correct bits
    q2 = q << scale
    return Fraction(math.isqrt(p * q * (1 << (2 * scale))) + 1, q2)


def ball_positive_definite(X: flint.arb_mat) -> tuple[bool, str]:
    """Prove that every symmetric matrix in a ball matrix is positive definite.

    ``C = (mid X + mid X^T)/2`` (exact dyadic rationals); a symmetric ``Y`` in the ball has
    ``|Y_ij - C_ij| <= (rad_ij + rad_ji)/2``, so ``||Y - C||_2 <= ||Y - C||_F <= rho``
    with ``rho`` a rational upper bound of the Frobenius norm of those radii; ``C - rho I``
    positive definite (exactly) then gives ``lambda_min(Y) > 0``.

    Parameters
    ----------
    X : flint.arb_mat
        Square; it must hold the true matrix, which must be symmetric (e.g. ``P - E^T Q E``).

    Returns
    -------
    (bool, str)
        Proved or not, and the method or why not.

    Examples
    --------
    >>> X = flint.arb_mat([[2, flint.arb(1) / 3], [flint.arb(1) / 3, 1]])
    >>> ball_positive_definite(X)[0], ball_positive_definite(-X)[0]
    (True, False)
    """
    k = X.nrows()
    if X.ncols() != k:
        return False, "not square"
    mids: list[list[Fraction]] = [[Fraction(0)] * k for _ in range(k)]
    rads: list[list[Fraction]] = [[Fraction(0)] * k for _ in range(k)]
    for i in range(k):
        for j in range(k):
            x = X[i, j]
            if not x.is_finite():
                return False, "a ball entry is not finite"
            mids[i][j], rads[i][j] = _mid_rad(x)
    C = [[(mids[i][j] + mids[j][i]) / 2 for j in range(k)] for i in range(k)]
    s = sum(((rads[i][j] + rads[j][i]) / 2) ** 2 for i in range(k) for j in range(k))
    rho = _sqrt_up(s)
    Y = fmpq_matrix([[C[i][j] - (rho if i == j else 0) for j in range(k)] for i in range(k)])
    r = is_positive_definite(Y)
    if r.positive_definite:
        return True, f"ball: centre - {float(rho):.1e} I > 0 ({r.method})"
    return False, f"ball: centre - {float(rho):.1e} I is not positive definite ({r.method})"
