"""The polynomial Lyapunov conditions as an SDP (cvxpy model), solved through
:mod:`lmicons.solvers.lmi`.

For ``V(y) = m_d(y)^T P m_d(y)`` of degree ``2 d`` on the disagreement subspace (orthonormal
basis, scaled monomials ``S m_d`` so that ``|S m_d(y)| = |y|^d``), every graph ``s``:

* DT: ``q_s(y) = (kappa^d V(y) - V((I - h Lbar_s) y)) / h`` and
* CT (optional): ``q_s(y) = -dV/dt - 2 d rho V`` along ``y' = -Lbar_s y``

are positive: in the **SOS form** each ``q_s = m_d^T G_s m_d`` with its own Gram matrix
``G_s >= t I`` (the identity is a set of linear equations on the coefficients of degree
``2 d``); in the **plain form** ``G_s`` is the lifted matrix itself (``kappa^d P - A^[d]T P
A^[d]`` and ``D_d^T P + P D_d - 2 d rho P``), a smaller but weaker condition. With ``P >= t I``
and ``trace P = M`` the problem is

    maximise t  subject to  P >= t I,  G_s >= t I,  (SOS: coefficients(G_s) = coefficients(q_s)).

``h`` enters through the powers ``h^k`` (DPP parameters, the model is compiled once):
``V((I - h L) y)`` has coefficients ``sum_k h^k B_k^T c`` for the coefficients ``c`` of ``V``
(:func:`lmicons.proofs.lift.lift_in_h` at degree ``2 d``). A candidate with ``t > 0`` is a proposal;
:mod:`lmicons.search.polynomial` rounds it and :func:`lmicons.proofs.polynomial.verify_polynomial`
decides.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from ..proofs.lift import (
    coefficient_matrix,
    lift_derivation,
    lift_in_h,
    lifted_size,
    monomial_scales,
)
from .lmi import solve_sdp

__all__ = ["PolynomialProblem", "PolySolveOutcome", "FORMS"]

FORMS = ("sos", "plain")


@dataclass(frozen=True)
class PolySolveOutcome:
    """One solve of a :class:`PolynomialProblem`.

    Attributes
    ----------
    status : str
        cvxpy's status; only ``"optimal"`` counts as an answer.
    margin : float or None
        The optimal ``t``.
    P : numpy.ndarray or None
        Gram matrix of ``V`` (scaled monomials, orthonormal basis), ``trace P = M``.
    null : dict or None
        For each condition ``"DT <graph>"`` / ``"CT <graph>"``: ``G_s - Q_s(P)``, the part of
        the Gram matrix with ``m^T X m = 0`` (zero in the plain form). With it the Gram matrix
        of the same ``P`` at another level is ``Q_s(P; level) + X``.
    h, rho, kappa : float
        The levels of the solve.
    seconds : float
    calls : int
    """

    status: str
    margin: float | None
    P: np.ndarray | None = field(repr=False)
    null: dict[str, np.ndarray] | None = field(repr=False)
    h: float
    rho: float
    kappa: float
    seconds: float
    calls: int = 1

    @property
    def accurate(self) -> bool:
        return self.status == "optimal" and self.margin is not None and self.P is not None


class PolynomialProblem:
    """The degree-``2 d`` Lyapunov SDP of a graph set, declared once and re-solved.

    Parameters
    ----------
    lbars : sequence of numpy.ndarray
        Reduced generators ``Lbar_s`` (orthonormal basis).
    names : sequence of str
        Graph names.
    d : int
        Half the degree (``d >= 1``; ``d = 1`` is a CQLF).
    ct : bool
        Include the CT conditions (needed for a CT rate; implied for consensus alone, see
        docs/DESIGN.md section 10).
    form : {"sos", "plain"}

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.subspace import orthonormal_reduced
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> prob = PolynomialProblem(orthonormal_reduced(gs), gs.graph_names, 2, ct=False)
    >>> out = prob.solve(h=0.78)                         # above the quadratic limit 0.7507
    >>> out.status, out.margin > 0
    ('optimal', True)

    Notes
    -----
    Sizes: ``M = C(N + d - 1, d)`` (the Gram matrices) and ``K = C(N + 2d - 1, 2d)`` (the
    identities) for ``N = n - 1``: N = 4 gives M = 10, 20, 35 and K = 35, 84, 165 for
    degrees 4, 6, 8. The SOS form adds one ``M x M`` PSD block and ``K`` equations per
    condition. As in :class:`lmicons.solvers.lmi.CQLFProblem` the generators are scaled by
    ``sigma = max_s ||Lbar_s||`` inside the model.
    """

    def __init__(self, lbars: Sequence[np.ndarray], names: Sequence[str], d: int, *,
                 ct: bool, dt: bool = True, form: str = "sos") -> None:
        if form not in FORMS:
            raise ValueError(f"form must be one of {FORMS}, got {form!r}")
        if not (ct or dt):
            raise ValueError("a polynomial problem needs CT or DT conditions")
        lbars = [np.asarray(L, dtype=float) for L in lbars]
        self.names = list(names)
        self.N = N = lbars[0].shape[0]
        self.d, self.form, self.ct, self.dt = d, form, ct, dt
        self.M = M = lifted_size(N, d)
        self.K = lifted_size(N, 2 * d)
        self.sigma = max(float(np.linalg.norm(L, 2)) for L in lbars) or 1.0
        self.lbars = [L / self.sigma for L in lbars]
        S = monomial_scales(N, d)
        W = monomial_scales(N, 2 * d)
        self._S = S
        # scaled coefficients of m~^T G m~ (m~ = S m): W^-1 C (S (x) S) vec(G)
        C = coefficient_matrix(N, d)
        self._coef = sp.diags(1.0 / W) @ C @ sp.diags(np.outer(S, S).ravel())
        # lifted maps of every graph, in scaled monomials (degree d) and scaled coefficients
        # (degree 2d): DT B_k (degree d, plain form) and Bc_k (degree 2d, SOS identities)
        self._Bd, self._Bc, self._Dd, self._Dc = [], [], [], []
        for L in self.lbars:
            if form == "plain":
                self._Bd.append([S[:, None] * B / S[None, :] for B in lift_in_h(L, d)])
                self._Dd.append(S[:, None] * lift_derivation(L, d) / S[None, :])
            else:
                Bs = lift_in_h(L, 2 * d)
                self._Bc.append([(B.T * W[None, :]) / W[:, None] for B in Bs])
                D = lift_derivation(L, 2 * d)
                self._Dc.append((D.T * W[None, :]) / W[:, None])
        self._P = cp.Variable((M, M), symmetric=True)
        self._t = cp.Variable()
        # parameters (scaled units): a0 = (kappa^d - 1) / h, p_k = h^(k - 1), rho
        self._a0 = cp.Parameter(value=0.0)
        self._p = [cp.Parameter(nonneg=True, value=1.0) for _ in range(2 * d)]
        self._rho = cp.Parameter(value=0.0)
        P, t, eye = self._P, self._t, np.eye(M)
        cons = [cp.trace(P) == M, P >> t * eye]
        self._grams: dict[str, cp.Expression] = {}
        self._qs: dict[str, cp.Expression] = {}
        cP = self._coef @ cp.vec(P, order="C")
        for s, name in enumerate(self.names):
            for mode in (("DT",) if dt else ()) + (("CT",) if ct else ()):
                key = f"{mode} {name}"
                if form == "plain":
                    G = self._plain_expr(s, mode)
                    self._grams[key] = G
                    cons.append(0.5 * (G + G.T) >> t * eye)
                else:
                    G = cp.Variable((M, M), symmetric=True)
                    self._grams[key] = G
                    cons.append(G >> t * eye)
                    cons.append(self._coef @ cp.vec(G, order="C") == self._sos_rhs(s, mode, cP))
        self.problem = cp.Problem(cp.Maximize(t), cons)
        self.solves = 0

    # -- the conditions, written once
    def _plain_expr(self, s: int, mode: str) -> cp.Expression:
        P = self._P
        if mode == "CT":
            D = self._Dd[s]
            return D.T @ P + P @ D - 2 * self.d * self._rho * P
        B = self._Bd[s]
        d = self.d
        # (kappa^d P - A^T P A) / h = a0 P - sum_{j >= 1} h^(j-1) sum_{k+l=j} B_k^T P B_l
        expr = self._a0 * P
        for j in range(1, 2 * d + 1):
            terms = [B[k].T @ P @ B[j - k] for k in range(max(0, j - d), min(d, j) + 1)]
            expr = expr - self._p[j - 1] * sum(terms[1:], terms[0])
        return expr

    def _sos_rhs(self, s: int, mode: str, cP: cp.Expression) -> cp.Expression:
        if mode == "CT":
            return self._Dc[s] @ cP - 2 * self.d * self._rho * cP
        Bc = self._Bc[s]
        expr = self._a0 * cP
        for k in range(1, 2 * self.d + 1):
            expr = expr - self._p[k - 1] * (Bc[k] @ cP)
        return expr

    # -- numeric versions (for own levels and for the exact check)
    def condition_matrix(self, key: str, P: np.ndarray, *, h: float, rho: float = 0.0,
                         kappa: float = 1.0) -> np.ndarray:
        """The lifted matrix ``Q_s(P)`` of a condition at the given levels (scaled units and
        monomials; DT divided by ``h``): a Gram matrix of ``q_s`` in both forms.

        Parameters
        ----------
        key : str
            ``"DT <graph>"`` or ``"CT <graph>"``.
        P : numpy.ndarray
            Scaled Gram matrix of ``V``.
        h, rho, kappa : float
            Unscaled levels.

        Returns
        -------
        numpy.ndarray
            Symmetric ``M x M``.
        """
        mode, name = key.split(" ", 1)
        s = self.names.index(name)
        L = self.lbars[s]
        d, S = self.d, self._S
        if mode == "CT":
            D = S[:, None] * lift_derivation(L, d) / S[None, :]
            X = D.T @ P + P @ D - 2 * d * (rho / self.sigma) * P
        else:
            hs = h * self.sigma
            from ..proofs.lift import lift  # noqa: PLC0415 - small helper import

            A = S[:, None] * lift(np.eye(self.N) - hs * L, d) / S[None, :]
            X = ((kappa ** d) * P - A.T @ P @ A) / hs
        return 0.5 * (X + X.T)

    def _set(self, h: float | None, rho: float, kappa: float) -> None:
        if self.dt and (h is None or not h > 0):
            raise ValueError("DT conditions need h > 0")
        hs = (h or 1.0) * self.sigma
        self._a0.value = ((kappa ** self.d) - 1.0) / hs
        for k, p in enumerate(self._p):
            p.value = hs ** k
        self._rho.value = rho / self.sigma

    def solve(self, *, h: float | None = None, rho: float = 0.0, kappa: float = 1.0,
              max_calls: int = 2, coarse: bool = False) -> PolySolveOutcome:
        """Maximise the margin at the given levels (unscaled ``h``, ``rho``, ``kappa``).

        Returns
        -------
        PolySolveOutcome
            With ``P`` and the null parts of the Gram matrices when the solver returned them.
        """
        self._set(h, rho, kappa)
        t0 = time.perf_counter()
        status, calls = solve_sdp(self.problem, self.M, max_calls, coarse)
        seconds = time.perf_counter() - t0
        self.solves += calls
        P, t = self._P.value, self._t.value
        hf = float(h) if h is not None else math.nan
        if P is None or t is None or not np.all(np.isfinite(P)):
            return PolySolveOutcome(status, None, None, None, hf, rho, kappa, seconds, calls)
        P = 0.5 * (P + P.T)
        null: dict[str, np.ndarray] = {}
        for key, G in self._grams.items():
            if self.form == "plain":
                null[key] = np.zeros_like(P)
                continue
            Gv = G.value
            if Gv is None or not np.all(np.isfinite(Gv)):
                return PolySolveOutcome(status, None, None, None, hf, rho, kappa, seconds,
                                        calls)
            Q = self.condition_matrix(key, P, h=hf, rho=rho, kappa=kappa)
            null[key] = 0.5 * (Gv + Gv.T) - Q
        return PolySolveOutcome(status, float(t), P, null, hf, rho, kappa, seconds, calls)

    def grams(self, out: PolySolveOutcome, *, h: float, rho: float = 0.0, kappa: float = 1.0
              ) -> dict[str, np.ndarray]:
        """Gram matrices of the conditions for the solve's ``P`` at (possibly other) levels:
        ``Q_s(P; levels) + null_s`` (scaled; DT divided by ``h``)."""
        assert out.P is not None and out.null is not None
        return {k: self.condition_matrix(k, out.P, h=h, rho=rho, kappa=kappa) + X
                for k, X in out.null.items()}
