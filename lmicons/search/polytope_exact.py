"""The exact step of the invariant-polytope algorithm, real and complex: one rounding for both.

After the float growth (:mod:`lmicons.search.polytope_growth`) the polytope is a set of float
vertices and, for every vertex ``v_j`` and mode ``s``, a float representation of the image
``B_s v_j`` (a support and its coefficients). :func:`exact_step` turns it into exact data:

1. the vertices are rounded to dyadic rationals (real and imaginary parts, ``bits``
   significant bits relative to each vertex's largest entry): the certificate's vertices;
2. every image ``A_s v_j`` (``A_s = I - h F_s``, exact) is computed over ``Q`` (``Q[i]``);
3. its coefficients are re-solved exactly: on a basis ``B`` of ``N`` vertices that contains
   the float support (largest coefficients first, completed by pivoted Gram-Schmidt), the
   square system ``V_B x = A_s v_j - V_R c_R`` over ``Q`` (for ``Q[i]`` its real ``2N x 2N``
   form), where ``c_R`` are the float coefficients of the support outside ``B`` rounded to
   dyadics (none for a real LP solution, whose support has at most ``N`` vertices; a complex
   SOCP solution may use up to ``2 N``). The memberships that share a basis are solved
   together, one exact solve with many right-hand sides;
4. the bound of each row, ``sum_k u_k`` with rational ``u_k >= |c_k|``
   (:func:`lmicons.proofs.absco.modulus_upper`, the check's own bound), so that the
   certificate's ``lambda``, chosen above the largest, passes the check.

No LP or SOCP is solved again; nothing here is trusted (the certificate is checked).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import flint
import numpy as np

from ..model.graphs import GraphSet
from ..model.subspace import rational_reduced
from ..proofs.absco import modulus_upper
from ..proofs.exact import identity
from ..solvers.polytope_lp import Membership

__all__ = ["ExactPolytope", "exact_step", "round_vertices", "independent_basis"]

_ZERO = Fraction(0)


def _dyadic(x: float, k: int) -> Fraction:
    return Fraction(round(math.ldexp(x, k))) / (1 << k) if k >= 0 else \
        Fraction(round(math.ldexp(x, k))) * (1 << -k)


def round_vertices(V: np.ndarray, bits: int
                   ) -> tuple[list[list[Fraction]], list[list[Fraction]] | None]:
    """The columns of ``V`` rounded to dyadic rationals with ``bits`` significant bits
    (relative to each column's largest modulus): the real parts, and the imaginary parts
    (None for a real ``V``).

    Examples
    --------
    >>> re, im = round_vertices(np.array([[0.1 + 0.5j], [1.0 - 0.25j]]), 8)
    >>> [str(x) for x in re[0]], [str(x) for x in im[0]]
    (['13/128', '1'], ['1/2', '-1/4'])
    """
    cplx = np.iscomplexobj(V)
    re: list[list[Fraction]] = []
    im: list[list[Fraction]] | None = [] if cplx else None
    for j in range(V.shape[1]):
        v = V[:, j]
        e = math.frexp(float(np.max(np.abs(v))))[1]
        re.append([_dyadic(float(x), bits - e) for x in np.real(v)])
        if im is not None:
            im.append([_dyadic(float(x), bits - e) for x in np.imag(v)])
    return re, im


def independent_basis(Vf: np.ndarray, order: Sequence[int]) -> list[int]:
    """Up to ``N`` columns of ``Vf`` (real or complex): first those in ``order`` that add a
    direction, then the columns with the largest component outside the span (pivoted
    Gram-Schmidt, all columns measured at once: ``O(N M)`` per added column).

    Examples
    --------
    >>> independent_basis(np.array([[1.0, 2.0, 0.0], [0.0, 0.0, 1.0]]), [1, 0])
    [1, 2]
    """
    N, M = Vf.shape
    chosen: list[int] = []
    Q = np.zeros((N, 0), dtype=Vf.dtype)
    for j in order:
        x = Vf[:, j]
        r = x - Q @ (Q.conj().T @ x)
        if np.linalg.norm(r) > 1e-8 * np.linalg.norm(x):
            chosen.append(int(j))
            Q = np.hstack([Q, (r / np.linalg.norm(r))[:, None]])
        if len(chosen) == N:
            return chosen
    size = np.maximum(np.linalg.norm(Vf, axis=0), 1e-300)
    while len(chosen) < N:
        R = Vf - Q @ (Q.conj().T @ Vf)
        rel = np.linalg.norm(R, axis=0) / size
        rel[chosen] = -1.0
        j = int(np.argmax(rel))
        if rel[j] <= 0:
            break
        chosen.append(j)
        Q = np.hstack([Q, (R[:, j] / np.linalg.norm(R[:, j]))[:, None]])
    return chosen


@dataclass(frozen=True)
class ExactPolytope:
    """The exact data of a rounded polytope.

    Attributes
    ----------
    re, im : list of list of Fraction
        The vertices' real and imaginary parts (``im`` None for a real polytope).
    rows : dict
        Per graph, one sparse row per vertex: ``(k, re, im)`` triples.
    worst : Fraction
        The largest row bound ``sum_k u_k`` (``u_k >= |c_k|``, exact for real ``c_k``).
    fallback, completed : int
        Memberships solved on a fixed basis of vertices (their support was singular), and
        supports completed to a basis (fewer than ``N`` vertices).
    """

    re: list[list[Fraction]]
    im: list[list[Fraction]] | None
    rows: dict[str, list[list[tuple[int, Fraction, Fraction]]]]
    worst: Fraction
    fallback: int
    completed: int


def _q(x: Fraction) -> flint.fmpq:
    return flint.fmpq(x.numerator, x.denominator)


def _frac(v: flint.fmpq) -> Fraction:
    return Fraction(int(v.p), int(v.q))


class _Field:
    """Exact vectors of ``Q^N`` or ``Q[i]^N`` as stacked real columns (length ``N`` or
    ``2N``), and the square systems on a basis of vertices."""

    def __init__(self, re: list[list[Fraction]], im: list[list[Fraction]] | None, N: int):
        self.N, self.cplx = N, im is not None
        M = len(re)
        self.M = M
        self.Vr = flint.fmpq_mat(N, M, [_q(re[j][i]) for i in range(N) for j in range(M)])
        self.Vi = None if im is None else flint.fmpq_mat(
            N, M, [_q(im[j][i]) for i in range(N) for j in range(M)])

    def images(self, A: flint.fmpq_mat) -> flint.fmpq_mat:
        """``A V`` stacked: ``N x M`` (real) or ``2N x M`` (real parts over imaginary)."""
        Wr = A * self.Vr
        if self.Vi is None:
            return Wr
        Wi = A * self.Vi
        N, M = self.N, self.M
        return flint.fmpq_mat(2 * N, M, [Wr[i, j] for i in range(N) for j in range(M)]
                              + [Wi[i, j] for i in range(N) for j in range(M)])

    def column(self, k: int, c: tuple[Fraction, Fraction]) -> list[flint.fmpq]:
        """``c v_k`` stacked."""
        a, b = _q(c[0]), _q(c[1])
        vr = [self.Vr[i, k] for i in range(self.N)]
        if self.Vi is None:
            return [a * x for x in vr]
        vi = [self.Vi[i, k] for i in range(self.N)]
        return ([a * x - b * y for x, y in zip(vr, vi, strict=True)]
                + [a * y + b * x for x, y in zip(vr, vi, strict=True)])

    def solve(self, B: Sequence[int], rhs: flint.fmpq_mat) -> flint.fmpq_mat | None:
        """The coefficients on the basis ``B`` of the stacked right-hand sides: ``N x r``
        (real) or ``2N x r`` (real parts over imaginary); None when ``V_B`` is singular."""
        N, n = self.N, len(B)
        if self.Vi is None:
            S = flint.fmpq_mat(N, n, [self.Vr[i, j] for i in range(N) for j in B])
        else:
            S = flint.fmpq_mat(2 * N, 2 * n)
            for i in range(N):
                for t, j in enumerate(B):
                    x, y = self.Vr[i, j], self.Vi[i, j]
                    S[i, t] = S[N + i, n + t] = x
                    S[N + i, t] = y
                    S[i, n + t] = -y
        try:
            return S.solve(rhs)
        except ZeroDivisionError:
            return None


def _support(rep: Membership | None) -> tuple[list[int], dict[int, complex]]:
    """The float support of a representation, largest coefficients first, and its
    coefficients."""
    if rep is None or not rep.cols.size:
        return [], {}
    scale = max(float(np.max(np.abs(rep.coef))), 1e-300)
    keep = np.abs(rep.coef) > 1e-13 * scale
    cols, coef = rep.cols[keep], rep.coef[keep]
    order = np.argsort(-np.abs(coef), kind="stable")
    return ([int(cols[t]) for t in order],
            {int(cols[t]): complex(coef[t]) for t in range(cols.size)})


def exact_step(gs: GraphSet, h: Fraction, Vf: np.ndarray,
               reps: Sequence[dict[int, Membership]], bits: int) -> ExactPolytope | str:
    """Round the float polytope ``Vf`` (columns; real or complex) and re-solve every
    membership exactly (module docstring).

    Parameters
    ----------
    gs : GraphSet
    h : Fraction
    Vf : (N, M) array
        The float vertices.
    reps : sequence of dict
        Per graph, the float representation of the image of every vertex (``reps[s][j]``).
    bits : int
        Significant bits of the rounded vertices.

    Returns
    -------
    ExactPolytope or str
        The exact data, or why there is none (the rounded vertices do not span).
    """
    N, M = Vf.shape
    re, im = round_vertices(Vf, bits)
    field = _Field(re, im, N)
    Vr = np.array([[float(x) for x in v] for v in re]).T
    if im is not None:
        Vr = Vr + 1j * np.array([[float(x) for x in v] for v in im]).T
    rank = field.Vr.rank() if im is None else None
    if rank is not None and rank != N:
        return "the rounded vertices do not span R^N"
    fallback_basis = independent_basis(Vr, range(M))
    if len(fallback_basis) != N:
        return "the rounded vertices do not span"
    hq = flint.fmpq(h.numerator, h.denominator)
    rows: dict[str, list[list[tuple[int, Fraction, Fraction]]]] = {}
    worst = _ZERO
    n_fallback = n_completed = 0
    D = N if im is None else 2 * N
    for name, Fs, sreps in zip(gs.graph_names, rational_reduced(gs), reps, strict=True):
        W = field.images(identity(N) - Fs * hq)
        groups: dict[tuple[int, ...], list[tuple[int, list[flint.fmpq], dict]]] = {}
        for j in range(M):
            order, coef = _support(sreps.get(j))
            B = independent_basis(Vr, order) if order else fallback_basis
            if len(B) != N:
                B = fallback_basis
            n_completed += bool(order) and len(order) < N
            rest = {k: c for k, c in coef.items() if k not in B}
            rhs = [W[i, j] for i in range(D)]
            fixed = {}
            for k, c in rest.items():      # the support beyond the basis, kept as rounded
                scale = math.frexp(max(abs(c), 1e-300))[1]
                ck = (_dyadic(c.real, 60 - scale), _dyadic(c.imag, 60 - scale) if
                      im is not None else _ZERO)
                if ck == (_ZERO, _ZERO):
                    continue
                fixed[k] = ck
                rhs = [r - x for r, x in zip(rhs, field.column(k, ck), strict=True)]
            groups.setdefault(tuple(B), []).append((j, rhs, fixed))
        out: list[list[tuple[int, Fraction, Fraction]]] = [[] for _ in range(M)]
        for B, items in groups.items():
            R = flint.fmpq_mat(D, len(items), [items[t][1][i] for i in range(D)
                                               for t in range(len(items))])
            X = field.solve(B, R)
            basis = list(B)
            if X is None:               # singular support: the fixed basis, every item
                basis = fallback_basis
                n_fallback += len(items)
                X = field.solve(basis, R)
                if X is None:           # unreachable: the vertices span
                    return "no nonsingular basis of vertices"
            for t, (j, _, fixed) in enumerate(items):
                acc = dict(fixed)
                for s, k in enumerate(basis):
                    a = _frac(X[s, t])
                    b = _ZERO if im is None else _frac(X[N + s, t])
                    a0, b0 = acc.get(k, (_ZERO, _ZERO))
                    acc[k] = (a0 + a, b0 + b)
                out[j] = sorted((k, a, b) for k, (a, b) in acc.items() if a or b)
        for row in out:
            total = sum((modulus_upper(a, b) for _, a, b in row), _ZERO)
            worst = max(worst, total)
        rows[name] = out
    return ExactPolytope(re, im, rows, worst, n_fallback, n_completed)
