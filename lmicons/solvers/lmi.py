"""The common-quadratic-Lyapunov LMIs (cvxpy model) and the one seam to the SDP solver.

The LMIs of docs/DESIGN.md section 3, in the orthonormal basis, for every graph ``s``:

* CT block ``Lbar_s^T P + P Lbar_s - 2 rho P > 0``;
* DT block ``(kappa P - A_s^T P A_s) / h = c P + Lbar_s^T P + P Lbar_s - h Lbar_s^T P Lbar_s > 0``
  with ``A_s = I - h Lbar_s`` and ``c = (kappa - 1) / h`` (the same inequality divided by
  ``h > 0``; this form is affine in the parameters ``h`` and ``c`` and stays well scaled
  for small ``h``).

They are written once, in :func:`ct_block` and :func:`dt_block`, as matrix expressions that
work both on cvxpy variables (to declare the model) and on numpy arrays (to evaluate margins
and the normalizers of the searches).

:class:`CQLFProblem` declares, once per graph set and block layout, the well-centred problem

    maximise t  subject to  block_i(P) >= t N_i  (every block),
                            P >= t N_P,  trace(P) = n - 1,

with cvxpy Parameters for ``h``, ``rho``, ``c`` and the normalizers ``N_i`` (DPP, so
re-solving skips compilation). Plain margins use ``N = I``; the searches' scaled Dinkelbach
steps use the derivative of each block with respect to the searched level at the previous
iterate. A candidate with ``t > 0`` is only a proposal: :mod:`lmicons.proofs.verify` decides.

:func:`solve_sdp` is the only function that talks to the solver (Clarabel).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np

from .work import CLARABEL_THREADS

__all__ = ["CQLFProblem", "SolveOutcome", "block_margins", "ct_block", "dt_block",
           "lyapunov_terms", "solve_sdp",
           "solver_settings"]


# ---------------------------------------------------------------------------- the LMIs
def lyapunov_terms(Lb: Any, P: Any) -> tuple[Any, Any]:
    """The two terms every LMI here is built from: ``F = Lbar^T P + P Lbar`` and
    ``G = Lbar^T P Lbar``.

    CT block ``F - 2 rho P``; DT block ``c P + F - h G``; the level ``h`` a ``P`` certifies is
    ``lambda_min(F, G)``. With ``Lbar^T`` in place of ``Lbar`` the same terms are the adjoint
    maps ``Lbar Z + Z Lbar^T`` and ``Lbar Z Lbar^T`` used by dual certificates.

    Parameters
    ----------
    Lb : numpy.ndarray or cvxpy expression
        Reduced generator ``Lbar`` of one graph.
    P : numpy.ndarray or cvxpy expression

    Returns
    -------
    (F, G)

    Examples
    --------
    >>> F, G = lyapunov_terms(np.array([[3.0]]), np.array([[1.0]]))
    >>> F.tolist(), G.tolist()
    ([[6.0]], [[9.0]])
    """
    return Lb.T @ P + P @ Lb, Lb.T @ P @ Lb


def ct_block(Lb: Any, P: Any, rho: Any) -> Any:
    """CT Lyapunov block ``Lbar^T P + P Lbar - 2 rho P`` (``> 0``: ``dV/dt <= -2 rho V``).

    Works for numpy arrays and cvxpy expressions alike.

    Parameters
    ----------
    Lb : numpy.ndarray or cvxpy expression
        Reduced generator ``Lbar`` of one graph.
    P : numpy.ndarray or cvxpy expression
        Lyapunov matrix (same size as ``Lb``).
    rho : float or cvxpy parameter
        CT rate.

    Returns
    -------
    numpy.ndarray or cvxpy expression
        The block, of the type of the inputs; it is not symmetrized.

    Examples
    --------
    >>> ct_block(np.array([[2.0]]), np.array([[1.0]]), 0.5).tolist()
    [[3.0]]
    """
    return lyapunov_terms(Lb, P)[0] - 2 * rho * P


def dt_block(Lb: Any, P: Any, h: Any, c: Any) -> Any:
    """DT Lyapunov block divided by ``h``: ``c P + Lbar^T P + P Lbar - h Lbar^T P Lbar``.

    Equals ``(kappa P - A^T P A) / h`` with ``A = I - h Lbar`` and ``c = (kappa - 1) / h``
    (``> 0``: ``V(k+1) <= kappa V(k)``).

    Parameters
    ----------
    Lb : numpy.ndarray or cvxpy expression
        Reduced generator ``Lbar`` of one graph.
    P : numpy.ndarray or cvxpy expression
        Lyapunov matrix (same size as ``Lb``).
    h : float or cvxpy parameter
        Sampling period.
    c : float or cvxpy parameter
        ``(kappa - 1) / h``.

    Returns
    -------
    numpy.ndarray or cvxpy expression
        The block, of the type of the inputs; it is not symmetrized.

    Examples
    --------
    >>> Lb, P, h, kappa = np.array([[3.0]]), np.array([[1.0]]), 0.6, 0.7
    >>> A = 1 - h * 3.0
    >>> bool(np.isclose(dt_block(Lb, P, h, (kappa - 1) / h)[0, 0], (kappa - A * A) / h))
    True
    """
    F, G = lyapunov_terms(Lb, P)
    return c * P + F - h * G


def _d_ct(Lb: np.ndarray, P: np.ndarray, wrt: str) -> np.ndarray | None:
    """Partial derivative of :func:`ct_block` with respect to a parameter."""
    return -2.0 * P if wrt == "rho" else None


def _d_dt(Lb: np.ndarray, P: np.ndarray, wrt: str) -> np.ndarray | None:
    """Partial derivative of :func:`dt_block` with respect to a parameter."""
    if wrt == "h":
        return -lyapunov_terms(Lb, P)[1]
    if wrt == "c":
        return P
    return None


def _sym(X: Any) -> Any:
    return 0.5 * (X + X.T)


def block_margins(lbars: Sequence[np.ndarray], names: Sequence[str], P: np.ndarray, *,
                  h: float, rho: float = 0.0, kappa: float = 1.0) -> dict[str, float]:
    """Smallest eigenvalue of every LMI of docs/DESIGN.md section 3 at a numeric ``P``.

    Keys ``"P"``, ``"CT <graph>"`` (``Lbar^T P + P Lbar - 2 rho P``) and ``"DT <graph>"``
    (``kappa P - A^T P A``); ``P`` is normalized to ``trace P = n - 1`` first. Floating
    point: for reporting and screening only.

    Parameters
    ----------
    lbars : sequence of numpy.ndarray
        Reduced generators ``Lbar_s`` (orthonormal basis).
    names : sequence of str
        Graph names, one per generator (used in the keys).
    P : numpy.ndarray
        Candidate in the orthonormal basis; its symmetric part is used.
    h : float
        Sampling period, ``h != 0``.
    rho : float
        CT rate (default 0).
    kappa : float
        DT factor (default 1).

    Returns
    -------
    dict of str to float
        ``"P"``, then ``"CT <graph>"`` for every graph, then ``"DT <graph>"`` for every
        graph; positive values mean the block is (numerically) positive definite.

    Examples
    --------
    >>> m = block_margins([np.diag([1.0, 3.0])], ["P3"], np.eye(2), h=0.6, kappa=0.7)
    >>> {k: round(v, 12) for k, v in m.items()}
    {'P': 1.0, 'CT P3': 2.0, 'DT P3': 0.06}
    """
    P = _sym(np.asarray(P, dtype=float))
    P = P * (P.shape[0] / np.trace(P))
    out = {"P": float(np.linalg.eigvalsh(P)[0])}
    for name, L in zip(names, lbars, strict=True):
        out[f"CT {name}"] = float(np.linalg.eigvalsh(_sym(ct_block(L, P, rho)))[0])
    for name, L in zip(names, lbars, strict=True):
        blk = h * _sym(dt_block(L, P, h, (kappa - 1.0) / h))
        out[f"DT {name}"] = float(np.linalg.eigvalsh(blk)[0])
    return out


# ---------------------------------------------------------------------------- solver seam
_FAER: bool | None = None


def _faer_available() -> bool:
    """Whether the installed Clarabel accepts ``direct_solve_method='faer'`` (probed once)."""
    global _FAER
    if _FAER is None:
        x = cp.Variable()
        probe = cp.Problem(cp.Minimize(x), [x >= 1])
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                probe.solve(solver=cp.CLARABEL, direct_solve_method="faer")
            _FAER = probe.status == cp.OPTIMAL
        except Exception:  # noqa: BLE001 - any failure means: do not use faer
            _FAER = False
    return _FAER


def solver_settings(k: int | None = None, coarse: bool = False) -> list[dict[str, Any]]:
    """The Clarabel settings lmicons tries, in order, for an LMI of size ``k``.

    The faer backend (when the installed Clarabel has it) with a static regularisation of
    ``1e-6`` for ``k >= 20`` (measured here: it turns most near-boundary ``AlmostSolved``
    answers at n = 30 into ``Solved`` at no cost) and Clarabel's default ``1e-8`` below
    (better for small, ill-conditioned problems). If the first answer is not ``optimal``,
    the other regularisation is tried once.

    Parameters
    ----------
    k : int, optional
        Size of the LMI blocks; None is treated like a large problem (``k >= 20``).
    coarse : bool
        Loosen the stopping tolerances to ``1e-5`` (for early search steps, whose answers
        are only proposals; about 25% fewer interior-point iterations).

    Returns
    -------
    list of dict
        Two keyword sets for ``cvxpy.Problem.solve(solver=cp.CLARABEL, **settings)``, each
        with ``"direct_solve_method"`` (``"faer"`` or ``"qdldl"``),
        ``"static_regularization_constant"`` and ``"max_threads"``
        (:data:`lmicons.solvers.work.CLARABEL_THREADS`, so that the answer does not depend on the
        machine's core count); the preferred one first.

    Examples
    --------
    >>> [s["static_regularization_constant"] for s in solver_settings(29)]
    [1e-06, 1e-08]
    """
    backend = "faer" if _faer_available() else "qdldl"
    regs = [1e-6, 1e-8] if k is None or k >= 20 else [1e-8, 1e-6]
    # a fixed thread count: the factorisation's rounding depends on it (lmicons.solvers.work)
    out: list[dict[str, Any]] = [{"direct_solve_method": backend,
                                  "static_regularization_constant": r,
                                  "max_threads": CLARABEL_THREADS} for r in regs]
    if coarse:  # early search steps: a proposal is all that is needed (about 25% fewer iterations)
        for o in out:
            o.update(tol_gap_abs=1e-5, tol_gap_rel=1e-5, tol_feas=1e-5, tol_ktratio=1e-5)
    return out


def solve_sdp(problem: cp.Problem, k: int | None = None, max_calls: int = 2,
              coarse: bool = False) -> tuple[str, int]:
    """Solve a cvxpy problem with Clarabel; return ``(status, solver calls)``.

    Solver errors are caught and returned as ``"solver_error"``: a failed solve is an answer
    ("no information"), not an exception. A non-optimal answer is retried once with the
    alternative settings of :func:`solver_settings` (when ``max_calls >= 2``).

    Parameters
    ----------
    problem : cvxpy.Problem
        Solved in place: its variables hold the solution afterwards.
    k : int, optional
        Size of the LMI blocks, to choose the settings (see :func:`solver_settings`).
    max_calls : int
        Solver calls allowed (at least 1 is made, at most 2).
    coarse : bool
        Use the loose tolerances of :func:`solver_settings`.

    Returns
    -------
    (str, int)
        cvxpy's status string (``"optimal"``, ``"infeasible"``, ..., or
        ``"solver_error"``) and the number of solver calls made.

    Examples
    --------
    >>> x = cp.Variable()
    >>> solve_sdp(cp.Problem(cp.Minimize(x), [x >= 2]))
    ('optimal', 1)
    """
    status, calls = "solver_error", 0
    for opts in solver_settings(k, coarse)[:max(1, max_calls)]:
        calls += 1
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # inaccurate statuses are reported, not warned
                problem.solve(solver=cp.CLARABEL, **opts)
            status = str(problem.status)
        except Exception:  # noqa: BLE001 - any solver failure is "no answer", never a crash
            status = "solver_error"
        if status == cp.OPTIMAL:
            break
    return status, calls


# ---------------------------------------------------------------------------- the model
@dataclass(frozen=True)
class SolveOutcome:
    """One SDP solve.

    Attributes
    ----------
    status : str
        cvxpy's status (``"optimal"``, ``"optimal_inaccurate"``, ``"infeasible"``, ...,
        ``"solver_error"``). Only ``"optimal"`` counts as an answer.
    margin : float or None
        The optimal ``t`` (its sign is what matters: ``t > 0`` means every block is
        positive definite at the returned ``P``).
    P : numpy.ndarray or None
        The candidate in the orthonormal basis, symmetric, ``trace P = n - 1``.
    seconds : float
    calls : int
        Solver calls made (a non-optimal first answer is retried once).
    dt_duals : tuple of numpy.ndarray or None
        The dual matrices ``Z_s`` of the DT blocks (orthonormal basis), when the solver
        returned them: the raw material of an infeasibility certificate (see
        :func:`lmicons.proofs.verify.verify_no_cqlf`).

    Examples
    --------
    >>> out = SolveOutcome("optimal", 0.5, np.eye(2), seconds=0.01)
    >>> out.accurate, out.calls
    (True, 1)
    >>> SolveOutcome("optimal_inaccurate", 0.5, np.eye(2), seconds=0.01, calls=2).accurate
    False
    """

    status: str
    margin: float | None
    P: np.ndarray | None = field(repr=False)
    seconds: float
    calls: int = 1
    dt_duals: tuple[np.ndarray, ...] | None = field(default=None, repr=False)

    @property
    def accurate(self) -> bool:
        """True when the solver reports full accuracy (``status == "optimal"``)."""
        return self.status == "optimal" and self.margin is not None and self.P is not None


class CQLFProblem:
    """The CQLF margin problem for a graph set, declared once and re-solved.

    Parameters
    ----------
    lbars : sequence of numpy arrays
        Reduced generators ``Lbar_s`` (orthonormal basis).
    ct : bool
        Include the CT blocks.
    dt : bool
        Include the DT blocks.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.model.subspace import orthonormal_reduced
    >>> prob = CQLFProblem(orthonormal_reduced(GraphSet.example("path-3")), ct=False, dt=True)
    >>> out = prob.solve(h=0.6)
    >>> out.status, out.margin > 0
    ('optimal', True)

    Notes
    -----
    The generators are scaled by ``sigma = max_s ||Lbar_s||_2`` inside the model (``h`` by
    ``sigma``, rates by ``1/sigma``); without it Clarabel fails numerically from about
    n = 30. Per solve the cost is dominated by Clarabel's KKT factorisation with dense PSD
    blocks: about 2 s at n = 30, m = 3 on 2 cores.
    """

    def __init__(self, lbars: Sequence[np.ndarray], *, ct: bool, dt: bool) -> None:
        if not (ct or dt):
            raise ValueError("a CQLF problem needs CT or DT blocks")
        lbars = [np.asarray(L, dtype=float) for L in lbars]
        self.k = lbars[0].shape[0]
        self.sigma = max(float(np.linalg.norm(L, 2)) for L in lbars) or 1.0
        self.lbars = [L / self.sigma for L in lbars]  # scaled generators
        self.ct, self.dt = ct, dt
        k = self.k
        self._P = cp.Variable((k, k), symmetric=True)
        self._t = cp.Variable()
        self._h = cp.Parameter(nonneg=True, value=0.0)
        self._rho = cp.Parameter(value=0.0)
        self._c = cp.Parameter(value=0.0)
        self._NP = cp.Parameter((k, k), symmetric=True, value=np.zeros((k, k)))
        def normalizers(on: bool) -> list[cp.Parameter]:
            return [cp.Parameter((k, k), symmetric=True, value=np.eye(k))
                    for _ in lbars] if on else []

        self._Nct, self._Ndt = normalizers(ct), normalizers(dt)
        cons = [cp.trace(self._P) == k, self._P >> self._t * self._NP]
        for L, N in zip(self.lbars, self._Nct, strict=False):
            cons.append(_sym(ct_block(L, self._P, self._rho)) >> self._t * N)
        self._dt_constraints = [_sym(dt_block(L, self._P, self._h, self._c)) >> self._t * N
                                for L, N in zip(self.lbars, self._Ndt, strict=False)]
        cons += self._dt_constraints
        self.problem = cp.Problem(cp.Maximize(self._t), cons)
        self.solves = 0

    # -- parameter handling (unscaled values in, scaled values into the model)
    def _set_levels(self, h: float | None, rho: float, kappa: float) -> dict[str, float]:
        if self.dt and (h is None or h <= 0):
            raise ValueError("DT blocks need h > 0")
        hs = 0.0 if h is None else h * self.sigma
        cs = 0.0 if h is None else (kappa - 1.0) / h / self.sigma
        rs = rho / self.sigma
        self._h.value, self._c.value, self._rho.value = hs, cs, rs
        return {"h": hs, "c": cs, "rho": rs}

    def blocks(self, P: np.ndarray, *, h: float | None = None, rho: float = 0.0,
               kappa: float = 1.0) -> list[np.ndarray]:
        """The LMI blocks of the model evaluated at a numeric ``P`` (scaled units).

        Order: CT blocks (if any), then DT blocks (if any), one per graph.
        """
        p = self._set_levels(h, rho, kappa)
        out = []
        if self.ct:
            out += [_sym(ct_block(L, P, p["rho"])) for L in self.lbars]
        if self.dt:
            out += [_sym(dt_block(L, P, p["h"], p["c"])) for L in self.lbars]
        return out

    def solve(self, *, h: float | None = None, rho: float = 0.0, kappa: float = 1.0,
              center: np.ndarray | None = None,
              d_level: dict[str, float] | None = None, max_calls: int = 2,
              coarse: bool = False, p_margin: bool = True) -> SolveOutcome:
        """Solve the margin problem at the given levels.

        Parameters
        ----------
        h, rho, kappa : float
            The certificate's levels (``h`` needed with DT blocks).
        center : numpy.ndarray, optional
            Previous iterate ``P_k``. Without it every normalizer is ``I`` (plain margin,
            also ``P >= t I``). With it, the scaled Dinkelbach normalizers are used: a block
            that depends on the searched level gets ``-d block / d level`` at ``P_k``, a
            block that does not gets its own value at ``P_k``; and ``P >= 0``.
        d_level : dict, optional
            Derivatives of the unscaled parameters ``h``, ``rho``, ``c`` with respect to
            the searched level (needed with ``center``).
        max_calls : int
            Solver calls allowed (a non-optimal first answer is retried if 2).
        coarse : bool
            Loose solver tolerances (a proposal for an early search step).
        p_margin : bool
            Without ``center``: require ``P >= t I`` (default, a well-centred ``P`` for
            certificates) or only ``P >= 0`` (then an optimal ``t < 0`` comes with dual
            ``Z_s`` whose ``C(h) <= (t / (n-1)) I`` is negative definite: the right problem
            for an infeasibility certificate).

        Returns
        -------
        SolveOutcome
        """
        k = self.k
        p = self._set_levels(h, rho, kappa)
        if center is None:
            self._NP.value = np.eye(k) if p_margin else np.zeros((k, k))
            for N in self._Nct + self._Ndt:
                N.value = np.eye(k)
        else:
            Pk = _sym(np.asarray(center, dtype=float))
            Pk = Pk * (k / np.trace(Pk))
            d = d_level or {}
            # scaled derivatives: h_s = sigma h, rho_s = rho / sigma, c_s = c / sigma
            ds = {"h": d.get("h", 0.0) * self.sigma, "rho": d.get("rho", 0.0) / self.sigma,
                  "c": d.get("c", 0.0) / self.sigma}
            norms = []
            for L in self.lbars if self.ct else []:
                D = ds["rho"] * _d_ct(L, Pk, "rho")
                norms.append(-D if ds["rho"] != 0 else _sym(ct_block(L, Pk, p["rho"])))
            for L in self.lbars if self.dt else []:
                D = ds["h"] * _d_dt(L, Pk, "h") + ds["c"] * _d_dt(L, Pk, "c")
                moving = ds["h"] != 0 or ds["c"] != 0
                norms.append(-D if moving else _sym(dt_block(L, Pk, p["h"], p["c"])))
            scale = max(float(np.linalg.norm(N, 2)) for N in norms) or 1.0
            for par, N in zip(self._Nct + self._Ndt, norms, strict=True):
                par.value = _sym(N) / scale
            self._NP.value = np.zeros((k, k))
        t0 = time.perf_counter()
        status, calls = solve_sdp(self.problem, k, max_calls, coarse)
        seconds = time.perf_counter() - t0
        self.solves += calls
        P = self._P.value
        t = self._t.value
        if P is None or t is None or not np.all(np.isfinite(P)):
            return SolveOutcome(status, None, None, seconds, calls)
        P = _sym(np.asarray(P, dtype=float))
        duals = None
        if self.dt:
            zs = [c.dual_value for c in self._dt_constraints]
            if all(z is not None and np.all(np.isfinite(z)) for z in zs):
                duals = tuple(_sym(np.asarray(z, dtype=float)) for z in zs)
        return SolveOutcome(status, float(t), P, seconds, calls, duals)
