"""The delay certificate's LMIs as a cvxpy model, declared once (issue 26).

:class:`DelayLKProblem` poses the conditions of :mod:`lmicons.proofs.delay_lk` for one graph set,
structure and Bessel-Legendre order ``N``, in well-conditioned coordinates: every ``y`` block in
the orthonormal basis (``y_orth = M y_rat``, :func:`lmicons.model.subspace.basis_change`), the
agents' vectors as they are, and time scaled by ``sigma`` (the largest norm of the modes'
``u``-maps), so that ``tau`` enters as ``sigma tau``. The exact maps are converted once (a
congruence; nothing is derived twice), and the well-centred problem

    maximise t  subject to  -Phi_s(tau) >= t I,  -Phi_s(tau_from) >= t I   (every graph s),
                            P + D(Q)/tau >= t I,  Q >= t I,  R >= t I,
                            trace(P + D(Q)/tau) + trace Q + trace R = 1

has cvxpy Parameters for ``tau``, ``tau^2``, ``1/tau`` and those of ``tau_from`` (DPP: each
multiplies a term affine in ``P, Q, R``), solved through :func:`lmicons.solvers.lmi.solve_sdp`.
A solution is a proposal: :meth:`DelayLKProblem.rational` maps it back to the exact
coordinates (unscaled) for the rounding and the exact check.

Time scaling: with ``s = sigma t`` the scaled functional at ``(P', Q', R')`` is the original one
at ``P = S^T P' S`` (``S = diag(I, sigma I, ...)``: the moments carry one time unit),
``Q = sigma Q'``, ``R = sigma R'``, and ``Phi = sigma Phi'`` (the normalized moments ``w_j`` do
not change).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from ..model.graphs import GraphSet
from ..model.subspace import basis_change
from ..proofs.delay_lk import LKMaps, lk_blocks, lk_maps
from .lmi import solve_sdp

__all__ = ["DelayLKProblem", "DelayOutcome"]


def _f(X) -> np.ndarray:
    return np.array([[float(v) for v in row] for row in X.tolist()], dtype=float).reshape(
        X.nrows(), X.ncols())


def _block_diag(mats: list[np.ndarray]) -> np.ndarray:
    size = sum(M.shape[0] for M in mats)
    out = np.zeros((size, size))
    off = 0
    for M in mats:
        s = M.shape[0]
        out[off:off + s, off:off + s] = M
        off += s
    return out


def _sym(X):
    return 0.5 * (X + X.T)


@dataclass(frozen=True)
class DelayOutcome:
    """One solve: cvxpy's status, the margin ``t`` and the candidate (scaled coordinates).

    Only ``status == "optimal"`` with ``t <= 0`` is read as "no certificate at this
    ``tau``" (a solver claim); any candidate with ``t > 0`` is a proposal for the exact
    check, whatever the status.
    """

    status: str
    margin: float | None
    P: np.ndarray | None = field(repr=False)
    Q: np.ndarray | None = field(repr=False)
    R: np.ndarray | None = field(repr=False)
    seconds: float = 0.0
    calls: int = 1

    @property
    def candidate(self) -> bool:
        return self.margin is not None and self.margin > 0 and self.P is not None


class DelayLKProblem:
    """The margin problem of one delay certificate family, declared once and re-solved.

    The conditions at ``tau_from`` are set by :meth:`solve` and imposed only while
    ``interval`` is True (the relative structure: its certificates claim intervals).

    Parameters
    ----------
    gs : GraphSet
        Single integrators.
    structure : {"relative", "neighbours"}
    order : int
        Bessel-Legendre order ``N``.
    interval : bool, optional
        Also impose the conditions at ``tau_from`` (default ``0``): a certificate then claims
        the whole interval ``[tau_from, tau]``. Default: True for the relative structure,
        False for the neighbours structure (whose certificates claim one ``tau``).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> prob = DelayLKProblem(GraphSet.example("path-3"), "relative", 1)
    >>> out = prob.solve(0.4)                  # the exact limit is pi/6 = 0.5236
    >>> out.status, out.margin > 0, prob.own_level(out, 0.4) > 0.4
    ('optimal', True, True)
    """

    def __init__(self, gs: GraphSet, structure: str, order: int, *,
                 interval: bool | None = None) -> None:
        if interval is None:
            interval = structure == "relative"
        if interval and structure != "relative":
            raise ValueError("only relative certificates claim intervals of tau")
        self.gs, self.structure, self.order, self.interval = gs, structure, order, interval
        maps: LKMaps = lk_maps(gs, structure, order)
        self.maps = maps
        n, k = gs.n, gs.n - 1
        M = basis_change(n)
        Minv = np.linalg.inv(M)
        Lout = {"y": M, "x": np.eye(n)}
        Lin = {"y": Minv, "x": np.eye(n)}
        self.M = M
        self.Lz = Lout[maps.z_kind]
        self.T_eta = _block_diag([Lout[b[2]] for b in maps.eta])
        Tz_inv = _block_diag([Lin[b[2]] for b in maps.zeta])
        b = lk_blocks(maps)
        Lz = self.Lz
        Tl = self.T_eta
        Y0 = M @ _f(maps.Ey * maps.Z0) @ Tz_inv
        Y1 = M @ _f(maps.Ey * maps.Z1) @ Tz_inv
        Psi_f = [Lz @ _f(X) @ Tz_inv for X in b.Psi]
        H0f = Tl @ _f(b.H0) @ Tz_inv
        H1f = Tl @ _f(b.H1) @ Tz_inv
        Uf = [Lz @ _f(U) @ Tz_inv for U in maps.U]
        G0f = [Tl @ _f(X) @ Tz_inv for X in b.G0]
        G1f = [Tl @ _f(X) @ Tz_inv for X in b.G1]
        Tl_inv = np.linalg.inv(Tl)
        # the positivity's maps on eta (J0, J1 to y: M ... T_eta^-1; B_j to u-space)
        self._J0 = M @ _f(b.J0) @ Tl_inv
        self._J1 = M @ _f(b.J1) @ Tl_inv
        self._B = [Lz @ _f(X) @ Tl_inv for X in b.B]
        sigma = max(float(np.linalg.norm(U, 2)) for U in Uf) or 1.0
        self.sigma = sigma
        # scaled time: every u-map divided by sigma (the u-row of G0, all of G1)
        G0f = [np.vstack([g[:k] / sigma, g[k:]]) for g in G0f]
        G1f = [g / sigma for g in G1f]
        Uf = [U / sigma for U in Uf]
        self._num = {"Y0": Y0, "Y1": Y1, "Psi": Psi_f, "H0": H0f, "H1": H1f, "U": Uf,
                     "G0": G0f, "G1": G1f}
        e, d, r = maps.dim_eta, maps.dim_zeta, maps.r
        self._Ey = M @ _f(maps.Ey) @ np.linalg.inv(Lz)
        self._P = cp.Variable((e, e), symmetric=True)
        self._Q = cp.Variable((k, k), symmetric=True)
        self._R = cp.Variable((r, r), symmetric=True)
        self._t = cp.Variable()
        self._tau = cp.Parameter(nonneg=True, value=0.0)
        self._tau2 = cp.Parameter(nonneg=True, value=0.0)
        self._itau = cp.Parameter(nonneg=True, value=0.0)
        self._tf = cp.Parameter(nonneg=True, value=0.0)
        self._tf2 = cp.Parameter(nonneg=True, value=0.0)
        P, Q, R, t = self._P, self._Q, self._R, self._t
        Dm1, D0, D1 = self._d_terms(Q)
        Ppos = P + self._itau * Dm1 + D0 + self._tau * D1
        cons = [_sym(Ppos) >> t * np.eye(e), Q >> t * np.eye(k), R >> t * np.eye(r)]
        base = Y0.T @ Q @ Y0 - Y1.T @ Q @ Y1
        for kk, Pk in enumerate(Psi_f):
            base = base - (2 * kk + 1) * (Pk.T @ R @ Pk)
        for U, G0, G1 in zip(Uf, G0f, G1f, strict=True):
            X0 = H0f.T @ P @ G0
            F0 = base + X0 + X0.T
            X1 = H1f.T @ P @ G0 + H0f.T @ P @ G1
            F1 = X1 + X1.T
            F2 = U.T @ R @ U
            if np.any(G1):
                X2 = H1f.T @ P @ G1
                F2 = F2 + X2 + X2.T
            cons.append(-_sym(F0 + self._tau * F1 + self._tau2 * F2) >> t * np.eye(d))
            if interval:
                cons.append(-_sym(F0 + self._tf * F1 + self._tf2 * F2) >> t * np.eye(d))
        cons.append(cp.trace(Ppos) + cp.trace(Q) + cp.trace(R) == 1)
        self.problem = cp.Problem(cp.Maximize(t), cons)
        self.size = d
        self.solves = 0

    def _d_terms(self, Q):
        """``D(Q, tau) = (1/tau) Dm1 + D0 + tau D1`` (module docstring of
        :mod:`lmicons.proofs.delay_lk`), for a cvxpy or a numpy ``Q``."""
        J0, J1 = self._J0, self._J1
        EQE = self._Ey.T @ Q @ self._Ey
        Dm1 = J0.T @ Q @ J0
        for j, Bj in enumerate(self._B, start=1):
            Dm1 = Dm1 + (2 * j + 1) * (Bj.T @ EQE @ Bj)
        X = J1.T @ Q @ J0
        return Dm1, X + X.T, J1.T @ Q @ J1

    # ------------------------------------------------------------------ solving
    def solve(self, tau: float, *, tau_from: float = 0.0, max_calls: int = 2) -> DelayOutcome:
        """Solve the margin problem at ``tau > 0`` (unscaled time units)."""
        ts, fs = tau * self.sigma, tau_from * self.sigma
        self._tau.value, self._tau2.value, self._itau.value = ts, ts * ts, 1.0 / ts
        self._tf.value, self._tf2.value = fs, fs * fs
        t0 = time.perf_counter()
        status, calls = solve_sdp(self.problem, self.size, max_calls)
        seconds = time.perf_counter() - t0
        self.solves += calls
        vals = [self._P.value, self._Q.value, self._R.value]
        t = self._t.value
        if t is None or any(v is None or not np.all(np.isfinite(v)) for v in vals):
            return DelayOutcome(status, None, None, None, None, seconds, calls)
        P, Q, R = (_sym(np.asarray(v, dtype=float)) for v in vals)
        return DelayOutcome(status, float(t), P, Q, R, seconds, calls)

    def margins(self, out: DelayOutcome, tau: float, tau_from: float = 0.0) -> float:
        """The smallest eigenvalue over every condition at ``tau`` (float; scaled units,
        relative to the candidate's size): positive means every condition holds
        numerically."""
        P, Q, R = out.P, out.Q, out.R
        scale = max(float(np.linalg.norm(P, 2)), float(np.linalg.norm(Q, 2)),
                    float(np.linalg.norm(R, 2)), 1e-300)
        ts, fs = tau * self.sigma, tau_from * self.sigma
        Dm1, D0, D1 = self._d_terms(Q)
        vals = [np.linalg.eigvalsh(Q)[0], np.linalg.eigvalsh(R)[0],
                np.linalg.eigvalsh(_sym(P + Dm1 / ts + D0 + ts * D1))[0]]
        num = self._num
        base = num["Y0"].T @ Q @ num["Y0"] - num["Y1"].T @ Q @ num["Y1"]
        for kk, Pk in enumerate(num["Psi"]):
            base = base - (2 * kk + 1) * (Pk.T @ R @ Pk)
        levels = [ts] + ([fs] if self.interval else [])
        for U, G0, G1 in zip(num["U"], num["G0"], num["G1"], strict=True):
            for lv in levels:
                X = num["H0"].T @ P @ (G0 + lv * G1) + lv * (num["H1"].T @ P @ (G0 + lv * G1))
                F = base + X + X.T + lv * lv * (U.T @ R @ U)
                vals.append(np.linalg.eigvalsh(-_sym(F))[0])
        return float(min(vals)) / scale

    def own_level(self, out: DelayOutcome, tau: float, *, cap: float | None = None,
                  tau_from: float = 0.0, floor: float = 1e-9) -> float | None:
        """The largest ``tau' >= tau`` (up to ``cap``) at which the candidate still satisfies
        every condition with margin ``> floor`` (float bisection, on the connected piece
        from ``tau``; for the relative structure the conditions are convex in ``tau'`` and
        the positivity only weakens as it grows), or None if it fails at ``tau`` itself."""
        if not out.candidate or self.margins(out, tau, tau_from) <= floor:
            return None
        hi = cap if cap is not None else 4 * tau
        if self.margins(out, hi, tau_from) > floor:
            return hi
        lo = tau
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if self.margins(out, mid, tau_from) > floor:
                lo = mid
            else:
                hi = mid
            if hi - lo <= 1e-12 * hi:
                break
        return lo

    def rational(self, out: DelayOutcome) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(P, Q, R)`` in the exact coordinates of :func:`lmicons.proofs.delay_lk.lk_maps`,
        unscaled (floating point, to be rounded)."""
        s = self.sigma
        S = _block_diag([np.eye(b[1]) * (1.0 if i == 0 else s)
                         for i, b in enumerate(self.maps.eta)])
        P = S.T @ out.P @ S
        P = self.T_eta.T @ P @ self.T_eta
        Q = self.M.T @ (s * out.Q) @ self.M
        R = self.Lz.T @ (s * out.R) @ self.Lz
        return _sym(P), _sym(Q), _sym(R)
