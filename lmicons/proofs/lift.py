"""Polynomial lifts: monomials of degree d and the linear maps a linear map induces on them.

A homogeneous form of degree 2d on the disagreement subspace is written
``V(y) = m_d(y)^T P m_d(y)`` with ``m_d(y)`` the vector of the ``M = C(N + d - 1, d)``
monomials ``y^alpha`` (``|alpha| = d``) of ``y`` in R^N. Linear maps lift to linear maps on
``m_d`` (docs/DESIGN.md section 10):

* a DT step ``y -> A y``: ``m_d(A y) = A^[d] m_d(y)`` (:func:`lift`; the symmetric power,
  polynomial of degree d in the entries of ``A``, so rational when ``A`` is);
* a CT flow ``y' = -L y``: ``d/dt m_d(y) = -D_d(L) m_d(y)`` (:func:`lift_derivation`), and
  ``expm(-L t)^[d] = expm(-D_d(L) t)``;
* ``(I - h L)^[d] = sum_k h^k B_k`` (:func:`lift_in_h`), so a DT condition is affine in the
  powers of ``h`` (the SDP declares it once with DPP parameters).

A form's coefficients are linear in its Gram matrix: ``coefficients(G)_gamma`` is the sum
of ``G[alpha, beta]`` over ``alpha + beta = gamma`` (:func:`gram_coefficients`). Two Gram
matrices give the same form iff their coefficients agree; :func:`project_gram` moves a
rounded Gram matrix onto that affine space exactly (Peyrl and Parrilo).

Every function works on floats (numpy) and, where a proof needs it, exactly (python-flint
``fmpq_mat``). The monomial order is that of :func:`monomials` and is stored in every
polynomial certificate.

References
----------
H. Peyrl and P. A. Parrilo, "Computing sum of squares decompositions with rational
coefficients", Theoretical Computer Science 409 (2008) 269-281.
P. A. Parrilo and A. Jadbabaie, "Approximation of the joint spectral radius using sum of
squares", Linear Algebra Appl. 428 (2008) 2385-2402.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from fractions import Fraction

import flint
import numpy as np
import scipy.sparse as sp

__all__ = [
    "Monomial",
    "monomials",
    "lifted_size",
    "monomial_scales",
    "lift",
    "lift_derivation",
    "lift_in_h",
    "coefficient_matrix",
    "gram_coefficients",
    "project_gram",
    "power_gram",
]

Monomial = tuple[int, ...]


@functools.lru_cache(maxsize=64)
def monomials(N: int, d: int) -> tuple[Monomial, ...]:
    """The monomials of degree ``d`` in ``N`` variables, as exponent tuples, in lmicons' order.

    The order is that of ``itertools.combinations_with_replacement(range(N), d)``: ``y_1^d``
    first, then ``y_1^(d-1) y_2``, ... (graded lexicographic, descending in ``y_1``).

    Parameters
    ----------
    N : int
        Number of variables (``n - 1`` for ``n`` agents), ``N >= 1``.
    d : int
        Degree, ``d >= 1``.

    Returns
    -------
    tuple of tuple of int
        ``C(N + d - 1, d)`` exponent tuples of length ``N``.

    Examples
    --------
    >>> monomials(2, 2)
    ((2, 0), (1, 1), (0, 2))
    >>> len(monomials(4, 3)), lifted_size(4, 3)
    (20, 20)
    """
    if N < 1 or d < 1:
        raise ValueError(f"monomials need N >= 1 and d >= 1, got N = {N}, d = {d}")
    out = []
    for combo in itertools.combinations_with_replacement(range(N), d):
        e = [0] * N
        for i in combo:
            e[i] += 1
        out.append(tuple(e))
    return tuple(out)


def lifted_size(N: int, d: int) -> int:
    """``C(N + d - 1, d)``: the number of monomials of degree ``d`` in ``N`` variables.

    Examples
    --------
    >>> [lifted_size(4, d) for d in (1, 2, 3, 4)]
    [4, 10, 20, 35]
    """
    return math.comb(N + d - 1, d)


@functools.lru_cache(maxsize=64)
def _index(N: int, d: int) -> dict[Monomial, int]:
    return {a: i for i, a in enumerate(monomials(N, d))}


@functools.lru_cache(maxsize=64)
def _parents(N: int, d: int) -> tuple[np.ndarray, np.ndarray]:
    """For every monomial alpha of degree d >= 2: the index of alpha - e_i in degree d - 1 and
    i, the last variable with a positive exponent (so alpha = parent + e_i)."""
    idx = _index(N, d - 1)
    par, last = [], []
    for a in monomials(N, d):
        i = max(j for j in range(N) if a[j] > 0)
        b = list(a)
        b[i] -= 1
        par.append(idx[tuple(b)])
        last.append(i)
    return np.array(par), np.array(last)


@functools.lru_cache(maxsize=64)
def _times(N: int, d: int) -> np.ndarray:
    """``_times(N, d)[beta, j]``: the index of ``beta + e_j`` (degree d) for beta of degree
    d - 1 (degree 0 is the single monomial 1)."""
    idx = _index(N, d)
    prev = monomials(N, d - 1) if d > 1 else ((0,) * N,)
    out = np.empty((len(prev), N), dtype=np.int64)
    for b, beta in enumerate(prev):
        for j in range(N):
            e = list(beta)
            e[j] += 1
            out[b, j] = idx[tuple(e)]
    return out


def monomial_scales(N: int, d: int) -> np.ndarray:
    """``sqrt(d! / alpha!)`` for every monomial: with these weights ``|S m_d(y)| = |y|^d``,
    and the lift of an orthogonal map is orthogonal (the well-conditioned basis for SDPs).

    Examples
    --------
    >>> monomial_scales(2, 2).round(6).tolist()                 # y1^2, sqrt(2) y1 y2, y2^2
    [1.0, 1.414214, 1.0]
    """
    f = math.factorial
    return np.array([math.sqrt(f(d) / math.prod(f(a) for a in al)) for al in monomials(N, d)])


def _as_fmpq(A: flint.fmpq_mat) -> list[list[flint.fmpq]]:
    return [[A[i, j] for j in range(A.ncols())] for i in range(A.nrows())]


def lift(A: np.ndarray | flint.fmpq_mat, d: int) -> np.ndarray | flint.fmpq_mat:
    """The lifted map ``A^[d]`` with ``m_d(A y) = A^[d] m_d(y)``.

    Parameters
    ----------
    A : numpy.ndarray or flint.fmpq_mat
        Square ``N x N`` matrix; a ``fmpq_mat`` gives an exact result.
    d : int
        Degree, ``d >= 1`` (``A^[1] = A``).

    Returns
    -------
    numpy.ndarray or flint.fmpq_mat
        ``M x M`` with ``M = C(N + d - 1, d)``, rows and columns in :func:`monomials` order.

    Examples
    --------
    >>> A = np.array([[1.0, 2.0], [0.0, 3.0]])      # y -> (y1 + 2 y2, 3 y2)
    >>> lift(A, 2).tolist()        # (y1 + 2 y2)^2, (y1 + 2 y2) 3 y2, 9 y2^2
    [[1.0, 4.0, 4.0], [0.0, 3.0, 6.0], [0.0, 0.0, 9.0]]
    >>> lift(flint.fmpq_mat([[1, 2], [0, 3]]), 2).tolist()[0]
    [1, 4, 4]

    Notes
    -----
    Recursively, ``alpha = alpha' + e_i`` gives ``m_alpha(A y) = m_alpha'(A y) (A y)_i``: row
    ``alpha`` of ``A^[d]`` is row ``alpha'`` of ``A^[d-1]`` times row ``i`` of ``A``, gathered
    by monomial. Cost ``O(M^2 N)`` per degree.
    """
    exact = isinstance(A, flint.fmpq_mat)
    N = A.nrows() if exact else np.asarray(A).shape[0]
    if d < 1:
        raise ValueError(f"d must be >= 1, got {d}")
    if exact:
        rows = _as_fmpq(A)
        cur = [list(r) for r in rows]
        for k in range(2, d + 1):
            par, last = _parents(N, k)
            times = _times(N, k)
            Mk = lifted_size(N, k)
            new = []
            for a in range(Mk):
                prow, arow = cur[par[a]], rows[last[a]]
                out = [flint.fmpq(0)] * Mk
                for b, pv in enumerate(prow):
                    if pv == 0:
                        continue
                    tb = times[b]
                    for j, av in enumerate(arow):
                        if av != 0:
                            out[tb[j]] += pv * av
                new.append(out)
            cur = new
        return flint.fmpq_mat(cur)
    A = np.asarray(A, dtype=float)
    cur = A.copy()
    for k in range(2, d + 1):
        par, last = _parents(N, k)
        Mk = lifted_size(N, k)
        vals = cur[par][:, :, None] * A[last][:, None, :]            # (Mk, M_{k-1}, N)
        U = _gather(N, k)
        cur = np.asarray(vals.reshape(Mk, -1) @ U)
    return cur


@functools.lru_cache(maxsize=64)
def _gather(N: int, d: int) -> sp.csr_matrix:
    """0/1 matrix summing the products ``(beta, j)`` into the monomial ``beta + e_j``."""
    times = _times(N, d)
    Mp = times.shape[0]
    return sp.csr_matrix((np.ones(Mp * N), (np.arange(Mp * N), times.reshape(-1))),
                         shape=(Mp * N, lifted_size(N, d)))


def lift_derivation(L: np.ndarray | flint.fmpq_mat, d: int) -> np.ndarray | flint.fmpq_mat:
    """The lifted generator ``D_d(L)``: along ``y' = -L y``, ``d/dt m_d(y) = -D_d(L) m_d(y)``.

    Parameters
    ----------
    L : numpy.ndarray or flint.fmpq_mat
        ``N x N``; a ``fmpq_mat`` gives an exact result.
    d : int
        Degree, ``d >= 1`` (``D_1(L) = L``).

    Returns
    -------
    numpy.ndarray or flint.fmpq_mat
        ``M x M``: ``D_d(L)[alpha, alpha - e_i + e_j] = sum alpha_i L_ij`` (a derivation:
        ``expm(-L t)^[d] = expm(-D_d(L) t)``).

    Examples
    --------
    >>> L = np.array([[1.0, -1.0], [0.0, 2.0]])
    >>> lift_derivation(L, 2).tolist()          # d/dt y1^2 = -2 y1 (y1 - y2), ...
    [[2.0, -2.0, 0.0], [0.0, 3.0, -1.0], [0.0, 0.0, 4.0]]
    >>> bool(np.allclose(lift(np.eye(2) - 1e-6 * L, 2), np.eye(3) - 1e-6 * lift_derivation(L, 2),
    ...                  atol=1e-11))
    True
    """
    exact = isinstance(L, flint.fmpq_mat)
    N = L.nrows() if exact else np.asarray(L).shape[0]
    mons = monomials(N, d)
    idx = _index(N, d)
    M = len(mons)
    Lv = _as_fmpq(L) if exact else np.asarray(L, dtype=float)
    out = [[flint.fmpq(0)] * M for _ in range(M)] if exact else np.zeros((M, M))
    for a, al in enumerate(mons):
        for i in range(N):
            if al[i] == 0:
                continue
            for j in range(N):
                v = Lv[i][j] if exact else Lv[i, j]
                if v == 0:
                    continue
                e = list(al)
                e[i] -= 1
                e[j] += 1
                b = idx[tuple(e)]
                if exact:
                    out[a][b] += al[i] * v
                else:
                    out[a, b] += al[i] * v
    return flint.fmpq_mat(out) if exact else out


def lift_in_h(L: np.ndarray, d: int) -> list[np.ndarray]:
    """The coefficients ``B_0, ..., B_d`` of ``(I - h L)^[d] = sum_k h^k B_k`` (floats).

    ``B_0 = I``, ``B_1 = -D_d(L)``, ``B_d = (-L)^[d]``: a DT condition on ``V`` is then
    affine in the powers of ``h``.

    Parameters
    ----------
    L : numpy.ndarray
        ``N x N``.
    d : int

    Returns
    -------
    list of numpy.ndarray
        ``d + 1`` matrices of size ``M x M``.

    Examples
    --------
    >>> L = np.array([[1.0, -1.0], [0.0, 2.0]]); h = 0.3
    >>> B = lift_in_h(L, 2)
    >>> bool(np.allclose(sum(h ** k * Bk for k, Bk in enumerate(B)), lift(np.eye(2) - h * L, 2)))
    True
    """
    L = np.asarray(L, dtype=float)
    N = L.shape[0]
    # coefficient k of row i of (I - h L): e_i for k = 0, -L_i for k = 1
    base = np.stack([np.eye(N), -L])                                  # (2, N, N)
    cur = base.copy()                                                 # (k <= 1, N, N)
    for deg in range(2, d + 1):
        par, last = _parents(N, deg)
        Md = lifted_size(N, deg)
        U = _gather(N, deg)
        new = np.zeros((deg + 1, Md, Md))
        for k in range(deg):          # coefficient of h^k in the parent rows
            for e in range(2):        # times h^e from (I - h L)_i
                vals = cur[k][par][:, :, None] * base[e][last][:, None, :]
                new[k + e] += np.asarray(vals.reshape(Md, -1) @ U)
        cur = new
    return [cur[k] for k in range(d + 1)]


@functools.lru_cache(maxsize=64)
def coefficient_matrix(N: int, d: int) -> sp.csr_matrix:
    """The 0/1 matrix ``C`` with ``C @ vec(G)`` the coefficients of ``m_d^T G m_d``.

    Rows follow ``monomials(N, 2 d)``; ``vec`` is row-major (numpy's ``ravel``).

    Examples
    --------
    >>> C = coefficient_matrix(2, 1)              # y^T G y = G11 y1^2 + 2 G12 y1 y2 + G22 y2^2
    >>> (C @ np.array([1.0, 5.0, 5.0, 2.0])).tolist()
    [1.0, 10.0, 2.0]
    """
    mons = monomials(N, d)
    idx2 = _index(N, 2 * d)
    M = len(mons)
    rows = [idx2[tuple(a + b for a, b in zip(al, be, strict=True))] for al in mons for be in mons]
    return sp.csr_matrix((np.ones(M * M), (rows, np.arange(M * M))),
                         shape=(lifted_size(N, 2 * d), M * M))


def gram_coefficients(G: flint.fmpq_mat, N: int, d: int) -> list[flint.fmpq]:
    """Exact coefficients of ``m_d(y)^T G m_d(y)`` (in ``monomials(N, 2 d)`` order).

    Examples
    --------
    >>> gram_coefficients(flint.fmpq_mat([[1, 5], [5, 2]]), 2, 1)
    [1, 10, 2]
    """
    mons = monomials(N, d)
    idx2 = _index(N, 2 * d)
    out = [flint.fmpq(0)] * lifted_size(N, 2 * d)
    for a, al in enumerate(mons):
        for b, be in enumerate(mons):
            v = G[a, b]
            if v != 0:
                out[idx2[tuple(x + y for x, y in zip(al, be, strict=True))]] += v
    return out


def project_gram(G: flint.fmpq_mat, target: Sequence[flint.fmpq], N: int, d: int
                 ) -> flint.fmpq_mat:
    """Move a rational symmetric ``G`` onto the Gram matrices of a given form, exactly.

    Every coefficient's residual ``r_gamma = target_gamma - coefficients(G)_gamma`` is spread
    evenly over the ``n_gamma`` entries ``(alpha, beta)`` with ``alpha + beta = gamma``: the
    orthogonal (Frobenius) projection onto the affine space of Gram matrices of the form, as
    in Peyrl and Parrilo. The result is symmetric and its form has exactly the target
    coefficients; it stays positive definite when ``G`` was, with a margin, and the residuals
    are small.

    Parameters
    ----------
    G : flint.fmpq_mat
        ``M x M`` symmetric.
    target : sequence of fmpq
        Coefficients of the form (``monomials(N, 2 d)`` order).
    N, d : int

    Returns
    -------
    flint.fmpq_mat

    Examples
    --------
    >>> P = project_gram(flint.fmpq_mat([[1, 0], [0, 1]]), [flint.fmpq(1), flint.fmpq(3),
    ...                  flint.fmpq(1)], 2, 1)
    >>> P.tolist(), gram_coefficients(P, 2, 1)
    ([[1, 3/2], [3/2, 1]], [1, 3, 1])
    """
    mons = monomials(N, d)
    idx2 = _index(N, 2 * d)
    M = len(mons)
    gamma = [[idx2[tuple(x + y for x, y in zip(al, be, strict=True))] for be in mons]
             for al in mons]
    count = [0] * lifted_size(N, 2 * d)
    for a in range(M):
        for b in range(M):
            count[gamma[a][b]] += 1
    have = gram_coefficients(G, N, d)
    shift = [(flint.fmpq(t) - h) / c if c else flint.fmpq(0)
             for t, h, c in zip(target, have, count, strict=True)]
    rows = [[G[a, b] + shift[gamma[a][b]] for b in range(M)] for a in range(M)]
    return flint.fmpq_mat(rows)


def power_gram(P: np.ndarray, N: int, d: int, k: int) -> np.ndarray:
    """A Gram matrix of ``V^k`` for ``V = m_d^T P m_d``, in the degree ``d k`` monomials.

    ``V^k = (m_d^{(x)k})^T P^{(x)k} m_d^{(x)k}`` and every entry of ``m_d^{(x)k}`` is a monomial
    of degree ``d k``: gathering gives ``E^T P^{(x)k} E`` (positive definite when ``P`` is).
    A degree-2d certificate thus starts the search at degree ``2 d k``.

    Examples
    --------
    >>> G = power_gram(np.eye(2), 2, 1, 2)                  # (y1^2 + y2^2)^2
    >>> C = coefficient_matrix(2, 2)
    >>> (C @ G.ravel()).tolist()                             # y1^4 + 2 y1^2 y2^2 + y2^4
    [1.0, 0.0, 2.0, 0.0, 1.0]
    """
    mons = monomials(N, d)
    idx = _index(N, d * k)
    Md = len(mons)
    cols = []
    for combo in itertools.product(range(Md), repeat=k):
        e = [sum(mons[c][i] for c in combo) for i in range(N)]
        cols.append(idx[tuple(e)])
    E = sp.csr_matrix((np.ones(len(cols)), (np.arange(len(cols)), cols)),
                      shape=(Md ** k, lifted_size(N, d * k)))
    Pk = P
    for _ in range(k - 1):
        Pk = np.kron(Pk, P)
    out = np.asarray((E.T @ (E.T @ Pk).T).T)
    return 0.5 * (out + out.T)


def fractions_of(X: flint.fmpq_mat) -> list[list[Fraction]]:
    """An ``fmpq_mat`` as nested lists of :class:`fractions.Fraction` (for files).

    Examples
    --------
    >>> fractions_of(flint.fmpq_mat([[1, 2], [3, 4]]) / 3)
    [[Fraction(1, 3), Fraction(2, 3)], [Fraction(1, 1), Fraction(4, 3)]]
    """
    return [[Fraction(int(X[i, j].p), int(X[i, j].q)) for j in range(X.ncols())]
            for i in range(X.nrows())]
