"""Commuting sets (one digraph included): an exact common quadratic Lyapunov function.

When the reduced generators ``Lrat_s`` commute pairwise (one graph; weighted copies of one
graph; any commuting family), so do the DT maps ``A_s = I - h Lrat_s``, and a CQLF exists at
every ``h < h_nec`` (every ``A_s`` is then Schur). The Narendra-Balakrishnan construction
gives one: ``P_0 = I``, and ``P_k`` solves the Stein equation
``A_k^T P_k A_k - P_k = -P_{k-1}``; then ``A_s^T P_m A_s - P_m < 0`` for every ``s`` (by
induction: ``A_s`` commutes with every ``A_k``). Here the equations are solved *exactly* over
the rationals (python-flint), so no rounding is needed: this is what reaches
``h_nec (1 - rtol)`` on Jordan blocks (a directed leader chain), where every floating-point
``P`` is too ill-conditioned to survive rounding.

References
----------
K. S. Narendra and J. Balakrishnan, "A common Lyapunov function for stable LTI systems with
commuting A-matrices", IEEE TAC 39 (1994) 2469-2471 (and its DT analogue).
"""

from __future__ import annotations

from fractions import Fraction

import flint

from ..model.graphs import GraphSet
from ..model.subspace import rational_reduced
from .exact import identity

__all__ = ["is_commuting", "stein_solve", "commuting_cqlf", "MAX_EXACT_SIZE"]

#: largest n - 1 for which the exact Stein equations (n(n-1)/2 unknowns) are solved
MAX_EXACT_SIZE = 20


def is_commuting(gs: GraphSet) -> bool:
    """Whether the reduced generators commute pairwise, exactly (always for one graph).

    Examples
    --------
    >>> is_commuting(GraphSet.example("paper-example-1"))
    True
    >>> is_commuting(GraphSet.example("directed-switching-pair"))
    False
    """
    if gs.enclosed:
        return False            # ball maps: no exact Stein chain
    if "commuting" not in gs._cache:
        Ls = rational_reduced(gs)
        gs._cache["commuting"] = all(Ls[i] * Ls[j] == Ls[j] * Ls[i]
                                     for i in range(len(Ls)) for j in range(i + 1, len(Ls)))
    return gs._cache["commuting"]


def stein_solve(A: flint.fmpq_mat, Q: flint.fmpq_mat) -> flint.fmpq_mat | None:
    """The exact symmetric solution ``P`` of ``A^T P A - P = -Q`` (None if singular).

    Parameters
    ----------
    A : flint.fmpq_mat
        ``N x N``; the equation has a unique solution when no two eigenvalues of ``A`` have
        product 1 (e.g. ``A`` Schur stable).
    Q : flint.fmpq_mat
        Symmetric ``N x N``.

    Returns
    -------
    flint.fmpq_mat or None

    Examples
    --------
    >>> A = flint.fmpq_mat([[flint.fmpq(1, 2), 1], [0, flint.fmpq(1, 2)]])    # a Jordan block
    >>> P = stein_solve(A, identity(2))
    >>> A.transpose() * P * A - P == -identity(2)
    True

    Notes
    -----
    A linear system in the ``N (N + 1) / 2`` entries of ``P``, solved by FLINT over the
    rationals: ``O(N^6)`` in the worst case, a fraction of a second for ``N <= 10``.
    """
    N = A.nrows()
    idx = [(i, j) for i in range(N) for j in range(i, N)]
    a = [[A[i, j] for j in range(N)] for i in range(N)]
    rows = []
    rhs = []
    for (p, q) in idx:   # equation for entry (p, q) of A^T P A - P
        row = []
        for (i, j) in idx:
            v = a[i][p] * a[j][q] + (a[j][p] * a[i][q] if i != j else 0)
            if (i, j) == (p, q):
                v -= 1
            row.append(v)
        rows.append(row)
        rhs.append([-Q[p, q]])
    M = flint.fmpq_mat(rows)
    try:
        x = M.solve(flint.fmpq_mat(rhs))
    except ZeroDivisionError:
        return None
    P = flint.fmpq_mat(N, N)
    for k, (i, j) in enumerate(idx):
        P[i, j] = x[k, 0]
        P[j, i] = x[k, 0]
    return P


def commuting_cqlf(gs: GraphSet, h: Fraction) -> list[list[Fraction]] | None:
    """An exact CQLF candidate ``P`` (basis ``y_i = x_i - x_n``) at ``h`` for a commuting set.

    Parameters
    ----------
    gs : GraphSet
    h : Fraction

    Returns
    -------
    list of list of Fraction or None
        None when the set does not commute, is larger than :data:`MAX_EXACT_SIZE` agents
        minus one, or a Stein equation is singular (``h`` at or beyond ``h_nec``). The caller
        proves it (:func:`lmicons.proofs.verify.verify_lmis`).

    Examples
    --------
    >>> from lmicons.proofs.verify import verify_lmis
    >>> gs = GraphSet.example("leader-chain-4")          # a Jordan block, h_nec = 2/3
    >>> P = commuting_cqlf(gs, Fraction(666666, 1000000))
    >>> verify_lmis(gs, Fraction(666666, 1000000), Fraction(0), Fraction(1), P).valid
    True
    """
    N = gs.dim
    if N > MAX_EXACT_SIZE or not is_commuting(gs):
        return None
    hq = flint.fmpq(Fraction(h).numerator, Fraction(h).denominator)
    eye = identity(N)
    P = eye
    for Lr in rational_reduced(gs):
        P = stein_solve(eye - hq * Lr, P)
        if P is None:
            return None
        # normalise (the scale is free) so the entries stay readable
        big = max(abs(P[i, j]) for i in range(N) for j in range(N))
        if big == 0:
            return None
        P = P / big
    return [[Fraction(int(P[i, j].p), int(P[i, j].q)) for j in range(N)] for i in range(N)]
