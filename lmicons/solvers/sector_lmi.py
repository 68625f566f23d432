"""The S-procedure LMI for sector-bounded couplings (cvxpy model) and the own levels of a
candidate.

In the orthonormal basis ``y = Q x`` with the edge form of :mod:`lmicons.model.sector`
(``Cq = C Q^T``, ``QH = Q H``, ``G(P) = QH^T P QH``), a common ``V = y^T P y`` and one
multiplier ``lambda_e >= 0`` per edge and mode, the sector constraint
``(w_e - gamma1 z_e)(gamma2 z_e - w_e) >= 0`` enters through

    S(Lambda) = [[-gamma1 gamma2 Cq^T Lambda Cq, (gamma1 + gamma2)/2 Cq^T Lambda],
                 [(gamma1 + gamma2)/2 Lambda Cq,  -Lambda                      ]]

and the conditions, as quadratic forms in ``(y, w)``, are (docs/DESIGN.md section 10)

* CT (``dV/dt + 2 rho V < 0``): ``N_ct = -([[2 rho P, P QH], [QH^T P, 0]] + S(Lambda)) > 0``;
* DT, divided by ``h`` (``(V(x+) - kappa V(x)) / h < 0``):
  ``N_dt = -([[c P, P QH], [QH^T P, h G(P)]] + S(M)) > 0`` with ``c = (1 - kappa) / h``; the
  multipliers of the undivided inequality are ``h M``.

:class:`SectorProblem` declares, once per graph set and layout, the well-centred problem

    maximise t  subject to  N_ct,s >= t I, N_dt,s >= t I (every graph s),
                            P >= t I, trace(P) = n - 1, Lambda_s >= 0, M_s >= 0,

with cvxpy Parameters for ``h``, ``rho``, ``c`` and the sector's ``gamma1 gamma2`` and
``(gamma1 + gamma2)/2`` (DPP: each multiplies a variable-affine term), solved through
:func:`lmicons.solvers.lmi.solve_sdp`. A candidate with ``t > 0`` is only a proposal:
:mod:`lmicons.proofs.sector` decides.

:func:`own_h` and :func:`own_rates` give the levels a candidate ``(P, multipliers)`` certifies
by itself (generalized eigenvalues): with ``M`` fixed, ``N_dt`` is ``A - h B`` with
``B = diag(0, G(P)) >= 0``, so the candidate works for every ``h`` below ``1/lambda_max(B, A)``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from ..model.sector import EdgeForm, Sector
from .lmi import solve_sdp

__all__ = ["SectorProblem", "SectorOutcome", "ct_matrix", "dt_matrix", "own_h", "own_rates"]


def _S(Cq: np.ndarray, lam: np.ndarray, a: float, b: float) -> np.ndarray:
    """``S(Lambda)`` in numpy (``a = gamma1 gamma2``, ``b = (gamma1 + gamma2)/2``)."""
    CL = Cq.T * lam                       # Cq^T Lambda
    return np.block([[-a * CL @ Cq, b * CL], [b * CL.T, -np.diag(lam)]])


def ct_matrix(Cq: np.ndarray, QH: np.ndarray, P: np.ndarray, lam: np.ndarray, sector: Sector,
              rho: float = 0.0) -> np.ndarray:
    """``N_ct = -([[2 rho P, P QH], [QH^T P, 0]] + S(Lambda))`` (must be ``> 0``), numpy.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.sector import edge_forms
    >>> Cq, QH = edge_forms(GraphSet.example("path-3"))[0].orthonormal()
    >>> N = ct_matrix(Cq, QH, np.eye(2), np.full(2, 4 / 3), Sector(0.5, 1))
    >>> bool(np.linalg.eigvalsh(N)[0] > 0)       # V = |y|^2, lambda_e = 2/(g1 + g2)
    True
    """
    E = len(lam)
    top = np.block([[2.0 * rho * P, P @ QH], [QH.T @ P, np.zeros((E, E))]])
    N = -(top + _S(Cq, lam, float(sector.product), float(sector.mean)))
    return 0.5 * (N + N.T)


def dt_matrix(Cq: np.ndarray, QH: np.ndarray, P: np.ndarray, mu: np.ndarray, sector: Sector,
              h: float, c: float = 0.0) -> np.ndarray:
    """``N_dt = -([[c P, P QH], [QH^T P, h G(P)]] + S(M))`` (must be ``> 0``), numpy."""
    top = np.block([[c * P, P @ QH], [QH.T @ P, h * (QH.T @ P @ QH)]])
    N = -(top + _S(Cq, mu, float(sector.product), float(sector.mean)))
    return 0.5 * (N + N.T)


def _sup_level(A: np.ndarray, B: np.ndarray) -> float:
    """``sup {theta >= 0 : A - theta B > 0}`` for symmetric ``A`` and ``B >= 0``:
    ``1 / lambda_max(B, A)`` (``inf`` when ``B`` adds nothing), ``-inf`` when ``A`` is not
    numerically positive definite."""
    try:
        R = np.linalg.cholesky(0.5 * (A + A.T))
    except np.linalg.LinAlgError:
        return -math.inf
    Ri = np.linalg.solve(R, np.eye(R.shape[0]))
    X = Ri @ (0.5 * (B + B.T)) @ Ri.T
    top = float(np.linalg.eigvalsh(0.5 * (X + X.T))[-1])
    if not math.isfinite(top):
        return -math.inf
    return math.inf if top <= 0 else 1.0 / top


def own_h(P: np.ndarray, mus: Sequence[np.ndarray], orth: Sequence[tuple[np.ndarray, np.ndarray]],
          sector: Sector) -> float:
    """The largest ``h`` the candidate ``(P, M_s)`` certifies (rate 0), with ``M_s`` the DT
    multipliers per unit ``h``: every ``h' < own_h`` works with multipliers ``h' M_s``.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.sector import edge_forms
    >>> orth = [ef.orthonormal() for ef in edge_forms(GraphSet.example("path-3"))]
    >>> h = own_h(np.eye(2), [np.full(2, 4 / 3)], orth, Sector(1, 1))
    >>> 0 < h < 2 / 3
    True
    """
    best = math.inf
    for (Cq, QH), mu in zip(orth, mus, strict=True):
        E = len(mu)
        A = dt_matrix(Cq, QH, P, mu, sector, h=0.0)
        B = np.zeros_like(A)
        B[-E:, -E:] = QH.T @ P @ QH
        best = min(best, _sup_level(A, B))
    return best


def own_rates(P: np.ndarray, lams: Sequence[np.ndarray] | None, mus: Sequence[np.ndarray] | None,
              orth: Sequence[tuple[np.ndarray, np.ndarray]], sector: Sector, h: float
              ) -> tuple[float, float]:
    """The rates ``(rho_c, kappa)`` a candidate certifies at ``h`` (suprema / infima):
    ``rho_c`` from the CT multipliers ``lams`` and ``kappa`` from the DT multipliers ``mus``
    (per unit ``h``); ``(-inf, inf)`` parts when the multipliers are missing or certify
    nothing."""
    rho, c = math.inf, math.inf
    k = P.shape[0]
    if lams is None:
        rho = -math.inf
    else:
        for (Cq, QH), lam in zip(orth, lams, strict=True):
            A = ct_matrix(Cq, QH, P, lam, sector)
            D = np.zeros_like(A)
            D[:k, :k] = 2.0 * P
            rho = min(rho, _sup_level(A, D))
    if mus is None:
        c = -math.inf
    else:
        for (Cq, QH), mu in zip(orth, mus, strict=True):
            A = dt_matrix(Cq, QH, P, mu, sector, h=h)
            D = np.zeros_like(A)
            D[:k, :k] = P
            c = min(c, _sup_level(A, D))
    kappa = math.inf if not c > -math.inf else max(0.0, 1.0 - h * c)
    return rho, kappa


@dataclass(frozen=True)
class SectorOutcome:
    """One solve of :class:`SectorProblem`.

    Attributes
    ----------
    status : str
        cvxpy's status; only ``"optimal"`` counts as an answer.
    margin : float or None
        The optimal ``t`` (``t > 0``: every block positive definite at the returned point).
    P : numpy.ndarray or None
        Orthonormal basis, symmetric, ``trace P = n - 1``.
    ct_multipliers, dt_multipliers : tuple of numpy.ndarray or None
        Per graph: ``Lambda_s`` (CT) and ``M_s`` (DT, per unit ``h``), clipped at 0;
        None for a layout without those blocks.
    seconds : float
    calls : int
    """

    status: str
    margin: float | None
    P: np.ndarray | None = field(repr=False)
    ct_multipliers: tuple[np.ndarray, ...] | None = field(repr=False)
    dt_multipliers: tuple[np.ndarray, ...] | None = field(repr=False)
    seconds: float
    calls: int = 1

    @property
    def accurate(self) -> bool:
        """True when the solver reports full accuracy."""
        return self.status == "optimal" and self.margin is not None and self.P is not None


class SectorProblem:
    """The S-procedure margin problem for a graph set and a sector, declared once.

    Parameters
    ----------
    forms : sequence of EdgeForm
        One per graph (:func:`lmicons.model.sector.edge_forms`).
    ct : bool
        Include the CT blocks (needed for a CT rate ``rho > 0``; at ``rho = 0`` the DT
        blocks imply them with multipliers ``M_s``).
    dt : bool
        Include the DT blocks.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.sector import edge_forms
    >>> prob = SectorProblem(edge_forms(GraphSet.example("paper-example-1")), ct=False, dt=True)
    >>> out = prob.solve(Sector(0.5, 1), h=0.7)
    >>> out.status, out.margin > 0
    ('optimal', True)

    Notes
    -----
    The generators are scaled by ``sigma = max_s ||QH_s||_2`` inside the model (``h`` by
    ``sigma``, ``rho`` and ``c`` by ``1/sigma``, multipliers by ``1/sigma``), as in
    :class:`lmicons.solvers.lmi.CQLFProblem`. Blocks have size ``n - 1 + E_s``.
    """

    def __init__(self, forms: Sequence[EdgeForm], *, ct: bool, dt: bool) -> None:
        if not (ct or dt):
            raise ValueError("a sector problem needs CT or DT blocks")
        self.orth = [ef.orthonormal() for ef in forms]
        n = forms[0].n
        k = n - 1
        self.k = k
        self.sigma = max((float(np.linalg.norm(QH, 2)) for _, QH in self.orth), default=1.0) or 1.0
        self.ct, self.dt = ct, dt
        self._P = cp.Variable((k, k), symmetric=True)
        self._t = cp.Variable()
        self._h = cp.Parameter(nonneg=True, value=0.0)
        self._rho = cp.Parameter(nonneg=True, value=0.0)
        self._c = cp.Parameter(nonneg=True, value=0.0)
        self._a = cp.Parameter(nonneg=True, value=1.0)   # gamma1 gamma2
        self._b = cp.Parameter(nonneg=True, value=1.0)   # (gamma1 + gamma2) / 2
        P = self._P
        cons = [cp.trace(P) == k, P >> self._t * np.eye(k)]
        self._lams: list[cp.Variable] = []
        self._mus: list[cp.Variable] = []
        for Cq, QH in self.orth:
            E = Cq.shape[0]
            QHs = QH / self.sigma
            PQH = P @ QHs

            def S(lam: cp.Variable, Cq: np.ndarray = Cq, E: int = E) -> cp.Expression:
                CL = Cq.T @ cp.diag(lam)
                return cp.bmat([[-self._a * (CL @ Cq), self._b * CL],
                                [self._b * CL.T, -cp.diag(lam)]])

            if ct:
                lam = cp.Variable(E, nonneg=True)
                self._lams.append(lam)
                top = cp.bmat([[2 * self._rho * P, PQH], [PQH.T, np.zeros((E, E))]])
                N = -(top + S(lam))
                cons.append(0.5 * (N + N.T) >> self._t * np.eye(k + E))
            if dt:
                mu = cp.Variable(E, nonneg=True)
                self._mus.append(mu)
                top = cp.bmat([[self._c * P, PQH], [PQH.T, self._h * (QHs.T @ P @ QHs)]])
                N = -(top + S(mu))
                cons.append(0.5 * (N + N.T) >> self._t * np.eye(k + E))
        self.problem = cp.Problem(cp.Maximize(self._t), cons)
        self.solves = 0

    def solve(self, sector: Sector, *, h: float | None = None, rho: float = 0.0,
              kappa: float = 1.0, max_calls: int = 2) -> SectorOutcome:
        """Solve the margin problem at the given levels.

        Parameters
        ----------
        sector : Sector
            ``gamma1 < gamma2`` (the linear case is routed to the linear code).
        h : float
            Sampling period (needed with DT blocks).
        rho, kappa : float
            CT rate and DT factor.
        max_calls : int
            Solver calls allowed.

        Returns
        -------
        SectorOutcome
            Multipliers in unscaled units (``M_s`` per unit ``h``).
        """
        if self.dt and (h is None or h <= 0):
            raise ValueError("DT blocks need h > 0")
        s = self.sigma
        self._h.value = 0.0 if h is None else h * s
        self._c.value = 0.0 if h is None else max(0.0, (1.0 - kappa) / h) / s
        self._rho.value = max(0.0, rho) / s
        self._a.value, self._b.value = float(sector.product), float(sector.mean)
        t0 = time.perf_counter()
        status, calls = solve_sdp(self.problem, self.k, max_calls)
        seconds = time.perf_counter() - t0
        self.solves += calls
        P, t = self._P.value, self._t.value
        if P is None or t is None or not np.all(np.isfinite(P)):
            return SectorOutcome(status, None, None, None, None, seconds, calls)

        def mult(vs: list[cp.Variable]) -> tuple[np.ndarray, ...] | None:
            if not vs:
                return None
            out = []
            for v in vs:
                x = v.value
                if x is None or not np.all(np.isfinite(x)):
                    return None
                out.append(np.clip(np.asarray(x, dtype=float), 0.0, None) * s)
            return tuple(out)

        P = 0.5 * (np.asarray(P, dtype=float) + np.asarray(P, dtype=float).T)
        return SectorOutcome(status, float(t), P, mult(self._lams), mult(self._mus), seconds,
                             calls)
