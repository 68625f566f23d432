"""The exact positive-definiteness test at scale: fast integer paths against Sylvester."""

from __future__ import annotations

from fractions import Fraction

import flint
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lmicons.proofs.exact_linalg import (
    _congruence_dominance,
    _dominant,
    _integer_congruence,
    _leading_minors_positive,
    fmpq_matrix,
    is_positive_definite,
)


def sylvester(X: list[list[Fraction]]) -> bool:
    """Independent oracle: Gaussian elimination over Fractions, every pivot > 0."""
    A = [row[:] for row in X]
    n = len(A)
    for k in range(n):
        if A[k][k] <= 0:
            return False
        for i in range(k + 1, n):
            f = A[i][k] / A[k][k]
            for j in range(k, n):
                A[i][j] -= f * A[k][j]
    return True


@st.composite
def symmetric_near_singular(draw):
    n = draw(st.integers(1, 7))
    r = draw(st.integers(1, n))
    B = [[draw(st.integers(-4, 4)) for _ in range(r)] for _ in range(n)]
    shift = draw(st.sampled_from([Fraction(-1), Fraction(-1, 10**12), Fraction(0),
                                  Fraction(1, 10**30), Fraction(1, 10**12), Fraction(1, 3)]))
    X = [[sum(Fraction(B[i][k] * B[j][k]) for k in range(r)) + (shift if i == j else 0)
          for j in range(n)] for i in range(n)]
    return X


@settings(max_examples=300, deadline=None, derandomize=True)
@given(symmetric_near_singular())
def test_pd_test_agrees_with_sylvester(X):
    """Rank-deficient Gram matrices shifted by -1 ... 1/3 (many singular or within 1e-30
    of singular): the fast test never says PD for a non-PD matrix, and agrees exactly."""
    r = is_positive_definite(fmpq_matrix(X))
    assert r.positive_definite == sylvester(X), (r, X)
    num, _ = fmpq_matrix(X).numer_denom()
    assert _leading_minors_positive(num) == sylvester(X)


def hilbert(n: int) -> list[list[Fraction]]:
    return [[Fraction(1, i + j + 1) for j in range(n)] for i in range(n)]


def test_refined_congruence_proves_ill_conditioned_matrices():
    """Hilbert matrices (cond 1e13 at n = 10): a coarse (8-bit) congruence is not
    dominant, its refinement is; shifted just below singular they are rejected."""
    H = hilbert(10)
    Hm = fmpq_matrix(H)
    num, _ = Hm.numer_denom()
    Xf = np.array([[float(v) for v in row] for row in H])
    U, exps = _integer_congruence(Xf, bits=8)
    assert not _dominant(U.transpose() * num * U, exps)      # the first stage fails
    assert _congruence_dominance(num, Xf, bits=8)             # the refinement succeeds
    assert _congruence_dominance(num, Xf)
    r = is_positive_definite(Hm)
    assert r.positive_definite and r.method == "congruence+gershgorin"
    lam = float(np.linalg.eigvalsh(Xf)[0])           # ~1.1e-13
    below = [[H[i][j] - (Fraction(lam * 1.5) if i == j else 0) for j in range(10)]
             for i in range(10)]
    assert not sylvester(below)
    assert not is_positive_definite(fmpq_matrix(below)).positive_definite


def test_fast_path_at_size():
    """n = 80 random rational PD matrix and the same minus its smallest eigenvalue (+-):
    decided by the fast paths, not by LU, and right (LU agrees)."""
    rng = np.random.default_rng(3)
    B = rng.integers(-5, 6, size=(80, 80))
    G = flint.fmpz_mat(80, 80, [int(v) for v in (B @ B.T).ravel()])
    X = flint.fmpq_mat(G) / 7
    r = is_positive_definite(X)
    assert r.positive_definite and r.method == "congruence+gershgorin"
    lam = float(np.linalg.eigvalsh((B @ B.T) / 7.0)[0])
    q = Fraction(lam) * 2
    shifted = X - flint.fmpq_mat(80, 80, [flint.fmpq(q.numerator, q.denominator) if i == j
                                          else 0 for i in range(80) for j in range(80)])
    r2 = is_positive_definite(shifted)
    assert not r2.positive_definite and r2.method == "negative-direction"
    assert not _leading_minors_positive(shifted.numer_denom()[0])


def test_similarity_enclosures_contain_the_exact_roots():
    """From n = 61 on eigenvalues are enclosed by a ball similarity + isolated Gershgorin
    discs: each box holds exactly one root of the exact characteristic polynomial (FLINT's
    certified isolation, the independent oracle), and the boxes are disjoint."""
    from lmicons import GraphSet
    from lmicons.model.subspace import _similarity_enclosures, rational_reduced
    from lmicons.proofs.exact import charpoly, root_enclosures

    rng = np.random.default_rng(7)
    n = 64
    A = (rng.random((n, n)) < 0.1).astype(int)
    np.fill_diagonal(A, 0)
    for i in range(n):
        A[i, (i - 1) % n] = 1
    L = rational_reduced(GraphSet.from_adjacency([A]))[0]
    boxes = _similarity_enclosures(L)
    assert boxes is not None and len(boxes) == n - 1
    roots = root_enclosures(charpoly(L))
    for r in roots:
        assert sum(1 for b in boxes if b.overlaps(r)) == 1
    for i, a in enumerate(boxes):
        assert not any(a.overlaps(b) for b in boxes[i + 1:])
        assert float(a.rad()) < 1e-6


def test_similarity_enclosures_never_separate_roots_closer_than_floats_can_see():
    """Eigenvalues 10^-20 apart (an exact upper-triangular matrix, so the roots are its
    diagonal): the float screen cannot tell the discs apart, so no enclosures are returned
    (the caller falls back to exact root isolation); with the same roots 1/10 apart every box
    holds exactly its own root."""
    from lmicons.model.subspace import _similarity_enclosures

    k = 62
    for gap, separated in ((Fraction(1, 10**20), False), (Fraction(1, 10), True)):
        diag = [Fraction(1), 1 + gap] + [Fraction(2 + i, 1) for i in range(k - 2)]
        entries = [diag[i] if i == j else (Fraction(1, 7) if j == i + 1 else Fraction(0))
                   for i in range(k) for j in range(k)]
        M = flint.fmpq_mat(k, k, [flint.fmpq(e.numerator, e.denominator) for e in entries])
        boxes = _similarity_enclosures(M)
        if not separated:
            assert boxes is None
            continue
        assert boxes is not None and len(boxes) == k
        with flint.ctx.workprec(256):    # the exact root as a (much) tighter ball
            for i, b in enumerate(boxes):
                root = flint.acb(flint.fmpq(diag[i].numerator, diag[i].denominator))
                assert b.contains(root)
        for i, a in enumerate(boxes):
            assert not any(a.overlaps(b) for b in boxes[i + 1:])
