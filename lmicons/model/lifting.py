"""DT communication delays, lifted: the family of the history ``(x(k), ..., x(k - d))``.

A DT mode with a delay of ``d >= 1`` steps (:class:`lmicons.Delay`) acts on the lifted state
``X(k) = (x(k), x(k-1), ..., x(k-d))`` by a block companion matrix, and every DT map of the
switched system is one of finitely many such matrices again, so every certificate kind and
counterexample of lmicons applies to the lifted family. The reductions (proofs/README.md,
"DT delays"):

* ``"relative"``, ``x(k+1) = x(k) + h (I (x) A) x(k) - h (L_s (x) BK) x(k-d)`` (single
  integrators: ``A = 0``, ``BK = 1``): every block of ``1 (x) c_j`` is carried to a block of
  ``1 (x) c`` (``L 1 = 0``), so the quotient is taken per block, ``y(k-j) = (E (x) I_p) x(k-j)``:
  ``y(k+1) = (I + h I (x) A) y(k) - h (Lrat_s (x) BK) y(k-d)``, dimension ``(n-1) p (d+1)``;
* ``"neighbours"``, ``x(k+1) = (I - h D_s) x(k) + h A_s x(k-d)`` (single integrators): the
  blocks are not separately invariant (``E D`` does not reduce), but every row of the lifted
  map sums to 1, so ``span{1}`` of the whole lifted state is invariant, and the quotient is
  ``z_i = X_i - X_last``: dimension ``n (d+1) - 1``.

The lifted maps are affine in ``h`` but not of the form ``I - h F``: the family is pointwise,
written at its bound ``h`` as ``I - h G(h)`` with ``G(h) = (I - M(h)) / h``.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..errors import ArgumentError

__all__ = ["lifted_exact", "lifted_float", "lifting_problem"]


def lifting_problem(gs: Any) -> str | None:
    """Why the DT delay of ``gs`` cannot be lifted into a family, or None."""
    d = gs.delay
    if gs.agent is not None and gs.agent.discretization == "zoh":
        return "a DT delay with sampled-data (zoh) agents is not covered (use 'euler')"
    if d.structure == "neighbours" and gs.agent is not None:
        return ("the 'neighbours' delay structure with agents with dynamics is not covered: its "
                "agreement subspace is not invariant unless A = 0 (use 'relative')")
    return None


def _agent_blocks(gs: Any) -> tuple[list[list[Fraction]], list[list[Fraction]]]:
    """``(A, BK)`` of the agents (``(0, 1)`` for the single integrator), exact."""
    if gs.agent is None:
        return [[Fraction(0)]], [[Fraction(1)]]
    return [list(r) for r in gs.agent.A], [list(r) for r in gs.agent.BK]


def lifted_exact(gs: Any, laplacians_rational: tuple[flint.fmpq_mat, ...],
                 h: Fraction) -> tuple[flint.fmpq_mat, ...]:
    """The exact lifted generators ``G_s(h) = (I - M_s(h)) / h``, one per graph.

    Parameters
    ----------
    gs : GraphSet
        With a DT delay (``gs.lag >= 1``).
    laplacians_rational : tuple of flint.fmpq_mat
        The single integrator's ``Lrat_s`` (relative structure).
    h : Fraction
        The bound sampling period.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> gs = GraphSet.example("path-3").with_delay("d=1").at("1/2")
    >>> from lmicons.model.subspace import rational_reduced
    >>> rational_reduced(gs)[0].nrows()                    # (n - 1)(d + 1)
    4
    """
    why = lifting_problem(gs)
    if why:
        raise ArgumentError(why)
    d, hq = gs.lag, flint.fmpq(h.numerator, h.denominator)
    if gs.delay.structure == "neighbours":
        return tuple(_neighbours_exact(A, d, hq) for A in gs.adjacency)
    Aq, BK = _agent_blocks(gs)
    p = len(Aq)
    out = []
    for Lr in laplacians_rational:
        k = Lr.nrows()
        N0 = k * p
        N = N0 * (d + 1)
        G = flint.fmpq_mat(N, N)
        for i in range(k):                    # top-left: -(I (x) A); top-right: Lrat (x) BK
            for a in range(p):
                for b in range(p):
                    if Aq[a][b]:
                        G[i * p + a, i * p + b] = -flint.fmpq(Aq[a][b].numerator,
                                                              Aq[a][b].denominator)
                    for j in range(k):
                        v = Lr[i, j] * flint.fmpq(BK[a][b].numerator, BK[a][b].denominator)
                        if v != 0:
                            G[i * p + a, d * N0 + j * p + b] = v
        inv_h = 1 / hq
        for blk in range(1, d + 1):           # the shift rows: (I - S) / h
            for r in range(N0):
                G[blk * N0 + r, blk * N0 + r] = inv_h
                G[blk * N0 + r, (blk - 1) * N0 + r] = -inv_h
        out.append(G)
    return tuple(out)


def _neighbours_full(A: Any, d: int, h: Any, one: Any, zero: Any) -> list[list[Any]]:
    """The lifted map ``M(h)`` of the neighbours structure on the whole history (any number
    type: exact or float)."""
    n = len(A)
    N = n * (d + 1)
    M = [[zero] * N for _ in range(N)]
    for i in range(n):
        deg = sum((A[i][j] for j in range(n)), zero)
        M[i][i] = one - h * deg
        for j in range(n):
            if A[i][j]:
                M[i][d * n + j] = h * A[i][j]
    for blk in range(1, d + 1):
        for r in range(n):
            M[blk * n + r][(blk - 1) * n + r] = one
    return M


def _neighbours_exact(A: Any, d: int, hq: flint.fmpq) -> flint.fmpq_mat:
    n = len(A)
    Aq = [[flint.fmpq(w.numerator, w.denominator) for w in row] for row in A]
    M = _neighbours_full(Aq, d, hq, flint.fmpq(1), flint.fmpq(0))
    N = n * (d + 1)
    G = flint.fmpq_mat(N - 1, N - 1)           # z_i = X_i - X_last: E M R, then (I - .)/h
    last = M[N - 1]
    for i in range(N - 1):
        for j in range(N - 1):
            v = M[i][j] - last[j]
            g = (flint.fmpq(1) if i == j else flint.fmpq(0)) - v
            if g != 0:
                G[i, j] = g / hq
    return G


def lifted_float(gs: Any, lbars: tuple[np.ndarray, ...], h: float,
                 helmert: Any = None) -> tuple[np.ndarray, ...]:
    """The lifted generators in floating point, orthonormal basis (per block ``Q (x) I_p``
    for the relative structure; the Helmert basis of the whole history for neighbours, from
    ``helmert(N)``: :func:`lmicons.model.subspace.helmert_basis`, which calls this).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.subspace import orthonormal_reduced
    >>> gs = GraphSet.example("path-3").with_delay("d=2").at("1/5")   # h* = 0.2060
    >>> G = orthonormal_reduced(gs)[0]
    >>> bool(max(np.abs(np.linalg.eigvals(np.eye(6) - 0.2 * G))) < 1)
    True
    """
    why = lifting_problem(gs)
    if why:
        raise ArgumentError(why)
    d = gs.lag
    if gs.delay.structure == "neighbours":
        n = gs.n
        Q = helmert(n * (d + 1))
        out = []
        for A in gs.adjacency_arrays:
            M = np.array(_neighbours_full(A.tolist(), d, h, 1.0, 0.0))
            out.append((np.eye(Q.shape[0]) - Q @ M @ Q.T) / h)
        return tuple(out)
    Aq, BK = _agent_blocks(gs)
    Af = np.array([[float(v) for v in r] for r in Aq])
    BKf = np.array([[float(v) for v in r] for r in BK])
    out = []
    for Lb in lbars:
        k = Lb.shape[0]
        N0 = k * len(Af)
        G = np.zeros((N0 * (d + 1), N0 * (d + 1)))
        G[:N0, :N0] = -np.kron(np.eye(k), Af)
        G[:N0, d * N0:] = np.kron(Lb, BKf)
        for blk in range(1, d + 1):
            G[blk * N0:(blk + 1) * N0, blk * N0:(blk + 1) * N0] = np.eye(N0) / h
            G[blk * N0:(blk + 1) * N0, (blk - 1) * N0:blk * N0] = -np.eye(N0) / h
        out.append(G)
    return tuple(out)
