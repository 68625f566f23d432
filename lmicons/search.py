"""Searches: the largest certified ``h`` and the best certified decay rates at ``h``.

All searches share one engine over a *level* ``theta`` (``h``, ``rho_c``, ``-kappa`` or
``alpha``), following docs/DESIGN.md section 4:

1. **Cheap candidates first** (no SDP): ``P = I`` (optimal for undirected sets) and, for one
   digraph, ``P = (V V^*)^{-1}`` from the eigenvectors and the commuting construction (a CT
   then a DT Lyapunov equation, python-control). Each ``P`` certifies its *own* level,
   computed by generalized symmetric eigenproblems (e.g.
   ``h_P = min_s lambda_min(Lbar_s^T P + P Lbar_s, Lbar_s^T P Lbar_s)``). If that reaches the
   mode-wise limit (``h_nec``, ...) within ``rtol``, no SDP is solved.
2. **Probe at the limit**: one SDP at ``limit (1 - rtol/2)`` settles most random sets.
3. **Scaled Dinkelbach steps** at ``theta_k = theta(P_k)``: maximise ``t`` subject to
   ``block(P; theta_k) >= t (-d block / d theta)(P_k)``; then *jump* to the new ``P``'s own
   level. When the steps shrink geometrically an Aitken-extrapolated level is probed (a
   feasible answer jumps further; an infeasible one lowers the upper end).
4. **Bracket**: each Dinkelbach step is posed just above the current level, so the step
   that finds nothing better is the failed solve that gives ``hi`` (a solver claim). For
   ``h``, the upper end is then proved: dual variables of an infeasible solve give an exact
   certificate that no CQLF exists above ``h_hi_proved`` (:func:`prove_no_cqlf`).

Solver statuses other than ``optimal`` count as "no information at this step". Whatever the
solver says, nothing is *certified* until :func:`lmicons.verify.verify_lmis` proves the
rounded rational certificate exactly.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any

import control
import numpy as np
import scipy.linalg as sla

from .bounds import analytic_bounds
from .commuting import MAX_EXACT_SIZE, commuting_cqlf, is_commuting
from .cycles import cycle_str
from .disproof import dt_mode_disproof, h_nec_upper, spanning_tree_disproof
from .errors import ArgumentError
from .exact import (
    decimal_str,
    dyadic_symmetric_matrix,
    float_above,
    float_below,
    round_down,
    round_up,
    to_level,
)
from .falsify import smallest_falsified_h
from .firstorder import make_cqlf_problem
from .graphs import GraphSet
from .jsonio import now
from .lmi import CQLFProblem, SolveOutcome, lyapunov_terms
from .polylmi import FORMS
from .polysearch import climb_max_h, climb_rates, degree_plan, sector_degree
from .quadratic import Certificate
from .results import DecayRateResult, MaxHResult, SearchStep, Verdict
from .subspace import (
    helmert_basis,
    identity_rational,
    orth_to_rational,
    orthonormal_reduced,
    rational_to_orth,
)
from .verify import CheckResult, verify_lmis, verify_no_cqlf

__all__ = ["max_certified_h", "max_decay_rate", "own_h", "own_rates", "cheap_candidates",
           "Candidate", "dual_h_bound", "prove_no_cqlf"]

Progress = Callable[[SearchStep], None]

# A margin below this (after normalisation) is read as "infeasible at this level";
# between it and +_CONVERGED the solver's answer is treated as "at the boundary".
_INFEASIBLE = -1e-8
_CONVERGED = 1e-9
# Candidates with a worse condition number cannot keep their positive definiteness through
# the 52-bit rounding of the exact check; they are not pooled.
_MAX_COND = 1e12
# Dinkelbach chains start only from candidates conditioned better than this: a nearly
# singular P makes the normalisers G_s(P_k) degenerate and the steps meaningless.
_MAX_CHAIN_COND = 1e8


# ---------------------------------------------------------------------------- candidates
@dataclass(frozen=True)
class Candidate:
    """A proposed Lyapunov matrix.

    Attributes
    ----------
    label : str
        Where it came from (``"P = I"``, ``"SDP"``, ...).
    P : numpy.ndarray
        Orthonormal basis, symmetric, ``trace P = n - 1``.
    exact : tuple or None
        The same ``P`` in the rational basis when it is known exactly (``P = I`` is
        ``I - J/n``); otherwise it is rounded to 52 bits for the exact check.
    claim_h : Fraction or None
        An ``h`` at which the exact ``P`` was constructed to hold (the commuting
        construction): the search proves it there first, whatever floating point says of an
        ill-conditioned ``P``.

    Examples
    --------
    >>> c = cheap_candidates(GraphSet.example("path-3"))[0]
    >>> c.label, c.P.tolist()
    ('P = I', [[1.0, 0.0], [0.0, 1.0]])
    >>> c.rational()                       # exact, in the basis y_i = x_i - x_n
    [[Fraction(2, 3), Fraction(-1, 3)], [Fraction(-1, 3), Fraction(2, 3)]]
    """

    label: str
    P: np.ndarray
    exact: tuple[tuple[Fraction, ...], ...] | None = None
    claim_h: Fraction | None = None

    def rational(self) -> list[list[Fraction]]:
        """``P`` in the rational basis ``y_i = x_i - x_n``, exactly symmetric.

        Returns
        -------
        list of list of Fraction
            The exact form when known, else ``M^T P M`` rounded to 52 significant bits.

        Examples
        --------
        >>> [round(float(v), 12) for v in Candidate("P = I", np.eye(2)).rational()[0]]
        [0.666666666667, -0.333333333333]
        """
        if self.exact is not None:
            return [list(r) for r in self.exact]
        return dyadic_symmetric_matrix(orth_to_rational(self.P), bits=52)


def _normalized(P: np.ndarray) -> np.ndarray:
    P = 0.5 * (P + P.T)
    return P * (P.shape[0] / np.trace(P))


def cheap_candidates(gs: GraphSet, h: float | Sequence[float] | None = None
                     ) -> list[Candidate]:
    """Lyapunov candidates that need no SDP.

    Parameters
    ----------
    gs : GraphSet
    h : float or sequence of floats, optional
        Sampling period(s) for the commuting construction (one digraph only).

    Returns
    -------
    list of Candidate
        ``P = I``; for one digraph also the eigenvector construction (when ``Lbar`` is
        diagonalizable with a well-conditioned basis) and the commuting construction.

    Examples
    --------
    >>> for c in cheap_candidates(GraphSet.example("paper-example-1"), h=0.4):
    ...     print(c.label)
    P = I
    exact Stein chain (commuting set) at h = 0.4
    P = (V V*)^-1 (eigenvectors)
    commuting construction (lyap, dlyap)

    Notes
    -----
    Commuting construction: ``P1`` solves ``Lbar^T P1 + P1 Lbar = I`` and ``P`` solves
    ``A^T P A - P + P1 = 0`` with ``A = I - h Lbar``; since ``A`` commutes with ``Lbar``,
    ``P = sum_k (A^T)^k P1 A^k`` satisfies both LMIs (paper Theorem 2). O(n^3). For every
    commuting set (one graph, weighted copies of one graph, ...) up to
    :data:`lmicons.commuting.MAX_EXACT_SIZE` + 1 agents the Stein equations of the
    Narendra-Balakrishnan construction are also solved exactly
    (:func:`lmicons.commuting.commuting_cqlf`), which survives Jordan blocks.
    """
    n, k = gs.n, gs.n - 1
    ident = tuple(tuple(r) for r in identity_rational(n))
    out = [Candidate("P = I", np.eye(k), ident)]
    hs_all = [] if h is None else [h] if isinstance(h, (int, float, Fraction)) else list(h)
    if gs.has_spanning_trees and is_commuting(gs) and gs.n - 1 <= MAX_EXACT_SIZE:
        for hv in sorted(hs_all, reverse=True)[:2]:   # exact solves: the top levels only
            hq = hv if isinstance(hv, Fraction) else round_down(float(hv))
            if not hq > 0:
                continue
            P_ex = commuting_cqlf(gs, hq)
            if P_ex is None:
                continue
            Pf = rational_to_orth(np.array([[float(v) for v in r] for r in P_ex]))
            if not np.all(np.isfinite(Pf)) or not np.trace(Pf) > 0:
                continue
            out.append(Candidate(f"exact Stein chain (commuting set) at h = {float(hq):.10g}",
                                 _normalized(Pf), tuple(tuple(r) for r in P_ex), hq))
    if gs.m != 1 or not gs.has_spanning_trees:
        return out
    Lb = orthonormal_reduced(gs)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            _, V = np.linalg.eig(Lb)
            if np.linalg.cond(V) < 1e8:
                Vi = np.linalg.inv(V)
                P = (Vi.conj().T @ Vi).real
                if np.all(np.isfinite(P)):
                    out.append(Candidate("P = (V V*)^-1 (eigenvectors)", _normalized(P)))
        except np.linalg.LinAlgError:
            pass
        hs = [float(x) for x in hs_all]
        for hv in hs:
            if not hv > 0:
                continue
            try:
                P1 = control.lyap(-Lb.T, np.eye(k))
                A = np.eye(k) - hv * Lb
                P = control.dlyap(A.T, _normalized(P1))
                if np.all(np.isfinite(P)):
                    label = "commuting construction (lyap, dlyap)"
                    if len(hs) > 1:
                        label += f" at h = {hv:.6g}"
                    out.append(Candidate(label, _normalized(P)))
            except Exception:  # noqa: BLE001 - a failed Lyapunov solve just gives no candidate
                pass
    return out


# ---------------------------------------------------------------------------- own levels
def _pd(P: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(P)
        return True
    except np.linalg.LinAlgError:
        return False


def _gev_min(F: np.ndarray, G: np.ndarray) -> float:
    """lambda_min(F, G) for symmetric F and G > 0; -inf if G is not numerically > 0."""
    try:
        w = sla.eigh(0.5 * (F + F.T), 0.5 * (G + G.T), eigvals_only=True, subset_by_index=[0, 0])
    except (np.linalg.LinAlgError, ValueError):
        return -math.inf
    v = float(w[0])
    return v if math.isfinite(v) else -math.inf


def own_h(P: np.ndarray, lbars: list[np.ndarray]) -> float:
    """The largest ``h`` a given ``P`` certifies (rate 0): ``min_s lambda_min(F_s, G_s)``.

    ``F_s = Lbar_s^T P + P Lbar_s``, ``G_s = Lbar_s^T P Lbar_s``; ``P`` certifies every
    ``h < own_h``. Returns ``-inf`` (or a value <= 0) when ``P`` certifies nothing.

    Parameters
    ----------
    P : numpy.ndarray
        Symmetric candidate in the orthonormal basis.
    lbars : list of numpy.ndarray
        Reduced generators ``Lbar_s`` (orthonormal basis).

    Returns
    -------
    float
        The floating-point level; ``-inf`` when ``P`` is not numerically positive definite
        (Cholesky fails) or some ``G_s`` is not.

    Examples
    --------
    >>> lbars = list(orthonormal_reduced(GraphSet.example("path-3")))
    >>> round(own_h(np.eye(2), lbars), 12)       # 2 / lambda_max
    0.666666666667
    """
    if not _pd(P):
        return -math.inf
    return min(_gev_min(*lyapunov_terms(L, P)) for L in lbars)


def own_rates(P: np.ndarray, lbars: list[np.ndarray], h: float) -> tuple[float, float]:
    """The rates ``(rho_c, kappa)`` a given ``P`` certifies at ``h`` (as suprema/infima).

    ``rho_P = min_s lambda_min(F_s, 2P)`` and ``kappa_P = max_s lambda_max(A_s^T P A_s, P)``.

    Parameters
    ----------
    P : numpy.ndarray
        Symmetric candidate in the orthonormal basis.
    lbars : list of numpy.ndarray
        Reduced generators ``Lbar_s`` (orthonormal basis).
    h : float
        Sampling period.

    Returns
    -------
    (float, float)
        ``(rho_P, kappa_P)`` in floating point; ``(-inf, inf)`` when ``P`` is not
        numerically positive definite.

    Examples
    --------
    >>> lbars = list(orthonormal_reduced(GraphSet.example("path-3")))
    >>> [round(x, 12) for x in own_rates(np.eye(2), lbars, 0.6)]
    [1.0, 0.64]
    """
    if not _pd(P):
        return -math.inf, math.inf
    terms = [lyapunov_terms(L, P) for L in lbars]
    rho = min(_gev_min(F, 2 * P) for F, _ in terms)
    # A^T P A = P - h F + h^2 G with A = I - h Lbar
    kap = -min(_gev_min(-(P - h * F + h * h * G), P) for F, G in terms)
    return rho, kap


# ---------------------------------------------------------------------------- families
class _Family:
    """A one-parameter family of CQLF conditions: maximise the level theta."""

    name = ""
    limit_basis = "limit"

    def __init__(self, gs: GraphSet, lbars: list[np.ndarray],
                 make_problem: Callable[[], CQLFProblem], limit: float, base: float) -> None:
        self.gs, self.lbars = gs, lbars
        self._make = make_problem
        self._problem: CQLFProblem | None = None
        self.limit, self.base = limit, base

    @property
    def problem(self) -> CQLFProblem:
        if self._problem is None:
            self._problem = self._make()
        return self._problem

    def value(self, P: np.ndarray) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def levels(self, theta: float) -> dict[str, float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def dlevels(self, theta: float) -> dict[str, float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def exact_levels(self, theta: float, P: np.ndarray, slack: float
                     ) -> tuple[Fraction, Fraction, Fraction]:  # pragma: no cover - abstract
        """The rational ``(h, rho_c, kappa)`` to prove for a candidate at level theta,
        backed off by a fraction ``slack`` in the safe direction."""
        raise NotImplementedError

    def level_of(self, h: Fraction, rho: Fraction, kappa: Fraction) -> float:
        """The level a rational claim stands for (for the trace)."""
        return float(h)

    def show(self, theta: float) -> float:
        """How a level is displayed in the trace (the DT factor shows kappa, not theta)."""
        return theta

    def upper_bound(self, out: SolveOutcome, theta: float) -> float | None:
        """An upper bound on the level implied by one accurate solve at ``theta``, or None.

        The sign of the margin: clearly negative means no CQLF at ``theta`` (a solver
        claim, not a proof)."""
        return theta if out.margin is not None and out.margin < _INFEASIBLE else None

    def dual_bound(self, out: SolveOutcome) -> float | None:
        """A level above which the solve's dual variables rule out a CQLF, or None."""
        return None


class _HFamily(_Family):
    name = "h"
    limit_basis = "h_nec"

    def value(self, P: np.ndarray) -> float:
        return own_h(P, self.lbars)

    def levels(self, theta: float) -> dict[str, float]:
        return {"h": theta, "rho": 0.0, "kappa": 1.0}

    def dlevels(self, theta: float) -> dict[str, float]:
        return {"h": 1.0}

    def exact_levels(self, theta, P, slack):
        return round_down(theta * (1 - slack)), Fraction(0), Fraction(1)

    def dual_bound(self, out: SolveOutcome) -> float | None:
        """The dual bound of a solve: no CQLF at any ``h > h_D`` (see :func:`dual_h_bound`)."""
        return None if out.dt_duals is None else dual_h_bound(out.dt_duals, self.lbars)


def prove_no_cqlf(gs: GraphSet, h: float, duals: Sequence[np.ndarray], rtol: float
                  ) -> tuple[Fraction | None, CheckResult | None]:
    """Turn a dual bound into an exact proof that no CQLF exists at any ``h' >= H``.

    ``Z_s`` is moved to the rational basis (``M^{-1} Z M^{-T}``), factored as ``V V^T`` from
    its positive eigenpairs and rounded to rationals (so ``Z_s`` stays PSD exactly); ``H``
    is ``h`` rounded up, backed off by a fraction of ``rtol`` when needed.

    Parameters
    ----------
    gs : GraphSet
    h : float
        The dual bound (e.g. from :func:`dual_h_bound`).
    duals : sequence of numpy.ndarray
    rtol : float

    Returns
    -------
    (Fraction or None, CheckResult or None)
        The proved ``H`` (None if no attempt succeeded) and the last check.

    Examples
    --------
    >>> H, res = prove_no_cqlf(GraphSet.example("path-3"), 2.0787, [np.eye(2)], 1e-3)
    >>> float(H) >= 2.0787, res.valid
    (True, True)
    """
    k = gs.n - 1
    Minv = np.linalg.inv(helmert_basis(gs.n)[:, :k])
    factors = []
    for Z in duals:
        Zr = Minv @ (0.5 * (Z + Z.T)) @ Minv.T
        w, U = np.linalg.eigh(0.5 * (Zr + Zr.T))
        keep = w > 1e-12 * max(float(np.max(w)), 1e-300)
        V = U[:, keep] * np.sqrt(w[keep])
        big = float(np.max(np.abs(V))) if V.size else 1.0
        e = 50 - math.frexp(big)[1]
        factors.append([[Fraction(round(math.ldexp(float(v), e)), 2 ** e) if e >= 0 else
                         Fraction(round(math.ldexp(float(v), e)) * 2 ** (-e))
                         for v in row] for row in V])
    last = None
    for slack in (1e-9, rtol / 20, rtol / 5, rtol / 2):
        H = round_up(h * (1 + slack))
        last = verify_no_cqlf(gs, H, factors)
        if last.valid:
            return H, last
    return None, last


def dual_h_bound(duals: Sequence[np.ndarray], lbars: Sequence[np.ndarray]) -> float | None:
    """Upper bound on the largest CQLF ``h`` from dual matrices ``Z_s >= 0`` of the DT blocks.

    With ``A = sum_s (Lbar_s Z_s + Z_s Lbar_s^T)`` and ``B = sum_s Lbar_s Z_s Lbar_s^T > 0``,
    ``C(h) = A - h B`` is negative definite exactly for ``h > lambda_max(A, B)``, and then no
    ``P > 0`` satisfies every DT LMI (:func:`lmicons.verify.verify_no_cqlf` proves it
    exactly). Unlike the sign of a solver's margin, this bound does not depend on the solver
    being accurate: any PSD ``Z`` gives a valid bound.

    Parameters
    ----------
    duals : sequence of numpy.ndarray
        PSD matrices, one per graph (orthonormal basis).
    lbars : sequence of numpy.ndarray

    Returns
    -------
    float or None
        The bound, or None when ``B`` is not numerically positive definite.

    Examples
    --------
    >>> lbars = list(orthonormal_reduced(GraphSet.example("path-3")))   # eigenvalues 1, 3
    >>> dual_h_bound([np.diag([0.0, 1.0])], lbars) is None         # rank 1: B is singular
    True
    >>> round(dual_h_bound([np.eye(2)], lbars), 9)   # Z = I: max 2/lambda, weak but valid
    2.0
    """
    Zs = []
    for Z in duals:
        w, U = np.linalg.eigh(0.5 * (Z + Z.T))
        Zs.append((U * np.clip(w, 0.0, None)) @ U.T)  # the PSD part: still a valid multiplier
    adj = [lyapunov_terms(L.T, Z) for L, Z in zip(lbars, Zs, strict=True)]  # the adjoints
    A = sum(F for F, _ in adj)
    B = sum(G for _, G in adj)
    try:
        w = sla.eigh(0.5 * (A + A.T), 0.5 * (B + B.T), eigvals_only=True)
    except (np.linalg.LinAlgError, ValueError):
        return None
    v = float(w[-1])
    return v if math.isfinite(v) else None


class _RateFamily(_Family):
    def __init__(self, *args, h: Fraction, **kw) -> None:
        super().__init__(*args, **kw)
        self.h_exact = h
        self.h = float(h)

    def rates(self, P: np.ndarray) -> tuple[float, float]:
        return own_rates(P, self.lbars, self.h)


class _RhoFamily(_RateFamily):
    """Best CT rate with consensus (kappa = 1) at fixed h."""

    name = "rho_c"
    limit_basis = "mode-wise limit"

    def value(self, P):
        if not own_h(P, self.lbars) > self.h:
            return -math.inf
        return self.rates(P)[0]

    def levels(self, theta):
        return {"h": self.h, "rho": theta, "kappa": 1.0}

    def dlevels(self, theta):
        return {"rho": 1.0}

    def exact_levels(self, theta, P, slack):
        return self.h_exact, max(Fraction(0), round_down(theta * (1 - slack))), Fraction(1)

    def level_of(self, h, rho, kappa):
        return float(rho)


class _KappaFamily(_RateFamily):
    """Best (smallest) DT factor at fixed h, searched as the DT decay exponent
    ``theta = -ln(kappa) / 2`` so that ``rtol`` is relative to the contraction, not to
    ``kappa`` (which is close to 1 for small h)."""

    name = "kappa"
    limit_basis = "mode-wise limit"

    def value(self, P):
        rho, kap = self.rates(P)
        return _dt_exponent(kap)

    def levels(self, theta):
        return {"h": self.h, "rho": 0.0, "kappa": math.exp(-2 * theta)}

    def dlevels(self, theta):
        return {"c": -2.0 * math.exp(-2 * theta) / self.h}

    def exact_levels(self, theta, P, slack):
        return self.h_exact, Fraction(0), _kappa_up(math.exp(-2 * theta), slack)

    def level_of(self, h, rho, kappa):
        return _dt_exponent(float(kappa))

    def show(self, theta):
        return math.exp(-2 * theta) if math.isfinite(theta) else float("nan")


_MAX_EXPONENT = 50.0  # kappa = exp(-100): "zero" for a DT factor


def _dt_exponent(kappa: float) -> float:
    """``-ln(kappa)/2`` (capped), or -inf when kappa >= 1 (no DT contraction)."""
    if not kappa < 1:
        return -math.inf
    if kappa <= math.exp(-2 * _MAX_EXPONENT):
        return _MAX_EXPONENT
    return -0.5 * math.log(kappa)


def _kappa_up(kappa: float, slack: float) -> Fraction:
    """A rational DT factor above ``kappa`` by a fraction ``slack`` of its exponent:
    ``kappa^(1 - slack)``, rounded up to 15 digits and capped at 1."""
    k = max(kappa, math.exp(-2 * _MAX_EXPONENT)) ** (1 - slack)
    return min(Fraction(1), round_up(k, digits=15))


class _AlphaFamily(_RateFamily):
    """Best combined rate alpha = min(rho_c, -ln(kappa)/2) of one P at fixed h."""

    name = "alpha"
    limit_basis = "mode-wise limit"

    def value(self, P):
        rho, kap = self.rates(P)
        if not rho > 0:
            return -math.inf
        return min(rho, _dt_exponent(kap))

    def levels(self, theta):
        return {"h": self.h, "rho": theta, "kappa": math.exp(-2 * theta)}

    def dlevels(self, theta):
        return {"rho": 1.0, "c": -2.0 * math.exp(-2 * theta) / self.h}

    def exact_levels(self, theta, P, slack):
        rho, kap = self.rates(P)
        return (self.h_exact, max(Fraction(0), round_down(rho * (1 - slack))),
                _kappa_up(kap, slack))

    def level_of(self, h, rho, kappa):
        return min(float(rho), _dt_exponent(float(kappa)))


# ---------------------------------------------------------------------------- the engine
@dataclass
class _Pooled:
    theta: float
    cand: Candidate


class _Engine:
    """Runs one family's search and records its trace."""

    def __init__(self, fam: _Family, rtol: float, max_solves: int, steps: list[SearchStep],
                 progress: Progress | None) -> None:
        self.fam, self.rtol, self.max_solves = fam, rtol, max_solves
        self.steps, self.progress = steps, progress
        self.pool: list[_Pooled] = []
        self.hi = fam.limit
        self.hi_basis = fam.limit_basis
        self.duals: list[tuple[float, tuple[np.ndarray, ...]]] = []
        self.solves = 0
        self.stop_at: float | None = None   # stop once a candidate's own level exceeds it
        self.gs_for_claims = fam.gs

    # bookkeeping
    @property
    def best(self) -> _Pooled | None:
        return max(self.pool, key=lambda p: p.theta) if self.pool else None

    def _scale(self, x: float) -> float:
        return max(abs(x), 1e-12)

    def close(self) -> bool:
        b = self.best
        if b is not None and self.stop_at is not None and b.theta > self.stop_at:
            return True   # certify(): a candidate reaches the claim, no need to go further
        return b is not None and self.hi - b.theta <= 0.5 * self.rtol * self._scale(self.hi)

    def log(self, kind: str, level: float, status: str, margin: float | None,
            own: float | None, seconds: float, note: str = "") -> None:
        b = self.best
        show = self.fam.show
        step = SearchStep(len(self.steps) + 1, kind, show(level), status,
                          margin, None if own is None else show(own),
                          show(b.theta) if b else float("nan"), show(self.hi),
                          seconds, (f"[{self.fam.name}] " + note).strip())
        self.steps.append(step)
        if self.progress is not None:
            self.progress(step)

    def _admit(self, theta: float, cand: Candidate) -> str:
        """Put a candidate in the pool if it certifies something and can survive rounding."""
        if not (math.isfinite(theta) and theta > self.fam.base):
            return "certifies nothing here"
        cond = float(np.linalg.cond(cand.P))
        if cand.exact is None and not cond < _MAX_COND:
            return f"rejected: cond(P) = {cond:.1e} is too large for a 52-bit certificate"
        self.pool.append(_Pooled(theta, cand))
        if self.hi_basis == "solver" and theta >= self.hi:
            # a candidate beyond the solver's "no CQLF" claim refutes the claim
            self.hi, self.hi_basis = self.fam.limit, self.fam.limit_basis
        return ""

    def add(self, cand: Candidate, kind: str = "candidate", seconds: float = 0.0) -> float:
        theta = self.fam.value(cand.P)
        if cand.claim_h is not None and cand.exact is not None and self.fam.name == "h":
            # an exact construction: its level is what the exact check proves, not what
            # floating point makes of an ill-conditioned P
            res = verify_lmis(self.gs_for_claims, cand.claim_h, Fraction(0), Fraction(1),
                              [list(r) for r in cand.exact])
            if res.valid:
                theta = max(theta, float_below(cand.claim_h)) if math.isfinite(theta) \
                    else float_below(cand.claim_h)
        note = self._admit(theta, cand)
        shown = theta if math.isfinite(theta) else float("nan")
        self.log(kind, shown, "no-sdp", None, theta if math.isfinite(theta) else None, seconds,
                 (cand.label + ("; " + note if note else "")))
        return theta

    def solve(self, kind: str, theta: float, center: np.ndarray | None, coarse: bool = False,
              p_margin: bool = True
              ) -> tuple[bool, float | None, float | None, np.ndarray | None]:
        """One SDP at level theta (if the budget allows).

        Returns (accurate, margin, own level of the new P, the new P)."""
        left = self.max_solves - self.solves
        if left <= 0:
            return False, None, None, None
        out = self.fam.problem.solve(center=center, d_level=self.fam.dlevels(theta),
                                     max_calls=min(2, left), coarse=coarse,
                                     p_margin=p_margin, **self.fam.levels(theta))
        self.solves += out.calls
        own = None
        note = "no information at this step"
        if coarse:
            note = "coarse tolerance; " + note
        extra = getattr(self.fam.problem, "describe_last", None)
        if extra is not None:
            note = f"{note}; {extra()}"
        if out.accurate:
            assert out.P is not None and out.margin is not None
            own = self.fam.value(out.P)
            label = getattr(self.fam.problem, "label", "SDP (Clarabel, cvxpy)")
            note = self._admit(own, Candidate(label, out.P)) + (
                f"; {extra()}" if extra is not None else "")
            # a first-order solver's negative margin is no claim of infeasibility
            claims = getattr(self.fam.problem, "claims_infeasibility", True)
            bound = None if coarse or not claims else self.fam.upper_bound(out, theta)
            if bound is not None and bound < self.hi and (
                    self.best is None or bound > self.best.theta):
                self.hi, self.hi_basis = bound, "solver"
            if not coarse and out.margin < 0:
                dual = self.fam.dual_bound(out)
                if dual is not None and out.dt_duals is not None:
                    self.duals.append((dual, out.dt_duals))
        self.log(kind, theta, out.status, out.margin, own, out.seconds, note)
        if not out.accurate:
            return False, None, None, None
        return True, out.margin, own, out.P

    def budget(self) -> bool:
        return self.solves < self.max_solves

    def _starts(self, used: list[np.ndarray]) -> _Pooled | None:
        """The best pooled candidate, well conditioned, not yet used to start a chain."""
        fresh = [p for p in self.pool
                 if not any(p.cand.P is u for u in used)
                 and float(np.linalg.cond(p.cand.P)) < _MAX_CHAIN_COND]
        return max(fresh, key=lambda p: p.theta) if fresh else None

    def run(self) -> None:
        fam, rtol = self.fam, self.rtol
        if self.close() or not self.budget():
            return
        # 1. probe near the limit
        probe = fam.limit - 0.5 * rtol * self._scale(fam.limit)
        b = self.best
        self.solve("probe", probe, None if b is None else b.cand.P)
        # no well-conditioned P yet: plain margins (P >= t I keeps P well conditioned), at the
        # best level found so far, then lower and lower toward the base level
        theta = probe
        tries = 0
        while self._starts([]) is None and self.budget() and tries < 5:
            b = self.best
            first = tries == 0 and b is not None
            theta = b.theta if first else fam.base + (theta - fam.base) / 4
            self.solve("probe", theta, None)
            tries += 1
        # 2./3. Chains of Dinkelbach steps, each from a well-conditioned start: every step
        # jumps to the new P's own level; geometric progress triggers an extrapolated probe.
        # A chain that stalls below the best level gives way to the next start; one that
        # stalls at the top is followed by 4., a solve just above it (the bracket).
        used: list[np.ndarray] = []
        # an inexact (first-order) solver: follow the own levels while they improve by more
        # than min_step rtol per solve; its margins are no bracket
        inexact = not getattr(fam.problem, "claims_infeasibility", True)
        min_step = getattr(fam.problem, "min_step", 0.25)
        while not self.close() and self.budget():
            start = self._starts(used)
            if start is None:
                return
            used.append(start.cand.P)
            level, P = start.theta, start.cand.P
            hist, crawl = [level], 0
            coarse = len(used) == 1  # later chains start near the end: full accuracy
            while not self.close() and self.budget():
                # each step is posed just above the current level, so the step that finds
                # no improvement is also the solve that bounds the bracket from above
                target = level + 0.5 * rtol * self._scale(level)
                ok, margin, own, newP = self.solve("dinkelbach", target, P, coarse=coarse)
                if not ok:  # no answer: retry once with the plain normalisation
                    ok, margin, own, newP = self.solve("dinkelbach", target, None)
                step = (own - level) if ok and own is not None and math.isfinite(own) else 0.0
                if not (ok and margin is not None and (margin > _CONVERGED or inexact)
                        and step > min_step * rtol * self._scale(level)):
                    if coarse:
                        coarse = False  # a coarse answer decides nothing: redo it accurately
                        continue
                    if inexact:
                        break
                    if ok and margin is not None and margin > _INFEASIBLE and self.budget():
                        # "feasible" but no better P (solver accuracy at the boundary): ask
                        # once more with the plain normalisation, for the bracket
                        self.solve("bracket", target, None)
                    break
                # full accuracy once the steps become small
                coarse = coarse and step > 1e3 * rtol * self._scale(level)
                level, P = own, newP
                # steps far too small to reach the upper end (e.g. a Jordan block: the
                # supremum is not attained and P degenerates): stop after three of them
                crawl = crawl + 1 if step < 0.02 * (self.hi - level + step) else 0
                if crawl >= 3 and not inexact:  # (a first-order search is budgeted instead)
                    return
                hist.append(level)
                if len(hist) >= 3 and self.budget():
                    d1, d2 = hist[-2] - hist[-3], hist[-1] - hist[-2]
                    # (not once the steps are within ~100 rtol: Dinkelbach is superlinear there)
                    if d1 > 0 and 0 < d2 < d1 and d2 > 100 * rtol * self._scale(level):
                        r = d2 / d1
                        guess = min(hist[-1] + d2 * r / (1 - r),
                                    self.hi - 0.5 * rtol * self._scale(self.hi))
                        if guess > level + rtol * self._scale(level):
                            ok, _, own, newP = self.solve("extrapolate", guess, P,
                                                          coarse=coarse)
                            if ok and own is not None and own > level:
                                level, P = own, newP
                                hist.append(level)
            best = self.best
            # a chain that stalled clearly below the best level gives way to the next start
            # (a few rtol: the bracket solve's own P may sit a hair above the chain's end)
            if best is None or self.close() or level < best.theta - 4 * rtol * self._scale(
                    best.theta):
                continue  # this chain stalled below the best level: next start
            return  # the chain stalled at the top, after a solve just above it

    def certificate(self, gs: GraphSet, method_prefix: str = ""
                    ) -> tuple[Certificate | None, CheckResult | None]:
        """Round the best candidates to rationals and prove them exactly."""
        last: CheckResult | None = None
        for pooled in sorted(self.pool, key=lambda p: -p.theta)[:6]:
            P_rat = pooled.cand.rational()
            claim = pooled.cand.claim_h if self.fam.name == "h" else None
            for slack in ([None] if claim is not None else []) + [
                    self.rtol / 20, self.rtol / 5, self.rtol / 2]:
                try:
                    h, rho, kap = ((claim, Fraction(0), Fraction(1)) if slack is None else
                                   self.fam.exact_levels(pooled.theta, pooled.cand.P, slack))
                except (ArgumentError, ValueError, OverflowError):
                    break
                if h <= 0 or not (0 < kap <= 1):
                    break
                res = verify_lmis(gs, h, rho, kap, P_rat)
                last = res
                self.log("exact-check", self.fam.level_of(h, rho, kap),
                         "valid" if res.valid else "invalid", None, None, res.seconds,
                         res.reason if not res.valid else pooled.cand.label)
                if res.valid:
                    cert = Certificate(gs, h, rho, kap, tuple(tuple(r) for r in P_rat),
                                       method=method_prefix + pooled.cand.label, created=now())
                    return cert, res
        return None, last


def _check_budget(max_solves: int) -> None:
    if isinstance(max_solves, bool) or not isinstance(max_solves, int) or max_solves < 0:
        raise ArgumentError(f"max_solves must be a non-negative integer, got {max_solves!r}")


def _check_rtol(rtol: float) -> float:
    try:
        r = float(rtol)
    except (TypeError, ValueError):
        raise ArgumentError(f"rtol must be a number, got {rtol!r}") from None
    if not (math.isfinite(r) and 1e-12 <= r <= 0.5):
        raise ArgumentError(f"rtol must be in [1e-12, 0.5], got {rtol!r}")
    return r


# ---------------------------------------------------------------------------- public API
def _prove_upper(gs: GraphSet, eng: _Engine, rtol: float, h_lo: float
                 ) -> tuple[float | None, CheckResult | None]:
    """Smallest ``H`` with an exact proof that no CQLF exists for ``h >= H``."""
    if getattr(eng.fam._problem, "dual_search", None) is not None:
        return _prove_upper_first_order(gs, eng, rtol, h_lo)
    best: float | None = None
    last: CheckResult | None = None
    tried = 0
    for dual, duals in sorted(eng.duals, key=lambda d: d[0]):
        if dual <= h_lo or tried >= 3:
            continue
        tried += 1
        H, res = prove_no_cqlf(gs, dual, duals, rtol)
        last = res
        if H is not None:
            best = float_above(H)
            break
    # Duals are accurate enough a little away from the boundary (the certificate's margin
    # grows with the distance): probe 20 rtol above h_lo, then 400 rtol if that did not do.
    for step in (20 * rtol, 400 * rtol):
        if (best is not None and best <= h_lo * (1 + 5 * step)) or not eng.budget():
            break
        n0 = len(eng.duals)
        # DT blocks >= t I with P >= 0 uncoupled: an optimal t < 0 has duals with C(h) < 0
        eng.solve("upper-proof", h_lo * (1 + step), None, p_margin=False)
        for dual, duals in eng.duals[n0:]:
            if dual > h_lo:
                H, res = prove_no_cqlf(gs, dual, duals, rtol)
                last = res
                if H is not None and (best is None or float_above(H) < best):
                    best = float_above(H)
    return best, last


def _prove_upper_first_order(gs: GraphSet, eng: _Engine, rtol: float, h_lo: float
                             ) -> tuple[float | None, CheckResult | None]:
    """The dual side at scale: the first-order solver's own dual search (weights
    ``Z_s >= 0`` minimising ``h_D(Z)``, see :meth:`lmicons.firstorder.FirstOrderCQLF.dual_search`)
    aimed just inside the target bracket, then proved exactly by :func:`prove_no_cqlf`."""
    prob = eng.fam.problem
    last: CheckResult | None = None
    start = prob.last_duals
    found: list[tuple[float, tuple[np.ndarray, ...]]] = []
    # targets h_lo / (1 - f rtol), each dual search started from the primal smoothing
    # weights (measured: better starts than a previous target's weights): from the middle
    # of the list, tighter after a success, looser after a failure (a target far inside an
    # unreachable region only burns budget); the tightest weights found are proved
    fracs = (0.8, 2.0, 4.0, 8.0, 20.0, 50.0)
    wide = max(rtol, 2e-3)  # first-order accuracy: targets closer than 0.2% are not reached
    share = max(100, prob.budget_iters // 6)
    i, direction = 3, 0
    tried: set[int] = set()
    while 0 <= i < len(fracs) and i not in tried and prob.dual_iterations < prob.budget_iters:
        tried.add(i)
        target = h_lo / (1 - min(fracs[i] * wide, 0.9))
        if target >= eng.fam.limit:
            if direction > 0:
                break
            i, direction = i - 1, -1
            continue
        d = prob.dual_search(target, start=start, max_iters=share)
        ok = d.h_bound is not None and h_lo < d.h_bound < eng.fam.limit
        note = (f"first-order dual search at h = {target:.10g}: h_D = "
                f"{d.h_bound if d.h_bound is not None else float('nan'):.10g} "
                f"({d.iterations} iterations)")
        eng.log("dual", target, "proposal" if ok else "no-bound", None, None, d.seconds, note)
        if ok:
            assert d.h_bound is not None
            found.append((d.h_bound, d.duals))
        reached = ok and d.h_bound is not None and d.h_bound <= target * (1 + 1e-9)
        if reached:
            if direction > 0:
                break        # the first success going outwards: tighter ones failed
            i, direction = i - 1, -1
        else:
            if direction < 0:
                break        # the first failure going inwards
            i, direction = i + 1, 1
    best: float | None = None
    for bound, duals in sorted(found, key=lambda x: x[0])[:2]:
        H, res = prove_no_cqlf(gs, bound, duals, rtol)
        last = res
        eng.log("dual-check", float(H) if H is not None else bound,
                "valid" if H is not None else "invalid", None, None, res.seconds if res else 0.0,
                res.reason if res is not None else "")
        if H is not None:
            best = float_above(H)
            break
    return best, last


def max_certified_h(
    gs: GraphSet,
    *,
    rtol: float = 1e-6,
    max_solves: int = 40,
    progress: Progress | None = None,
    falsify: bool = True,
    falsify_options: Mapping[str, Any] | None = None,
    degree: int | str = "auto",
    degree_options: Mapping[str, Any] | None = None,
    sector: object = None,
    solver: str = "auto",
) -> MaxHResult:
    """The largest sampling period with an exact certificate, bracketed.

    First the common quadratic Lyapunov function (CQLF) search, then (directed switching
    sets, where the CQLF leaves a gap) the degree ladder: polynomial Lyapunov functions of
    degree 4, 6, 8 with SOS certificates, each rung starting from the one below.

    Parameters
    ----------
    gs : GraphSet
    rtol : float
        Target relative width of the bracket ``[h_lo, h_hi]``.
    max_solves : int
        Budget of SDP solves.
    progress : callable, optional
        Called with every :class:`SearchStep` (the CLI prints a progress line).
    falsify : bool
        Also bracket the true limit from above: ``h_fals``, the smallest ``h`` at which a
        checked counterexample (a switching cycle that does not converge) was found, by
        :func:`lmicons.falsify.smallest_falsified_h` between ``h_lo`` and ``h_nec``. When
        ``h_lo`` reaches ``h_nec`` this is one rigorous single-mode check (no search).
    falsify_options : mapping, optional
        Passed to :func:`lmicons.falsify.smallest_falsified_h` (``rtol`` default 1e-3,
        ``max_searches`` 12, and the search's ``max_length`` default 16, ``taus``, ...). The
        pruning norm defaults to the certificate's ``P``.
    degree : "auto" or even int
        Degree of the Lyapunov function. ``2``: the CQLF only. ``"auto"`` (default): climb to
        degrees 4, 6, 8 while the bracket ``[h_lo, h_fals]`` (or ``[h_lo, h_nec]``) is wider
        than ``degree_options["target"]`` (default 5e-3) and the lifted size
        ``M = C(n - 2 + d, d)`` stays within ``degree_options["max_lifted_size"]`` (default
        35: degree 8 up to 5 agents, 6 up to 6, 4 up to 8). An integer ``D``: every degree up to
        ``D``, whatever the size.
    degree_options : mapping, optional
        ``target``, ``max_lifted_size``, ``time_budget`` (seconds of the ``"auto"`` ladder,
        default 60), ``rtol`` (per degree, default 1e-4), ``max_solves`` (per degree, default
        12), ``form`` (``"sos"``, default, or ``"plain"``).
    sector : Sector, pair or "G1,G2", optional
        Bracket the limit for every odd coupling ``f`` in the sector (the paper's nonlinear
        protocol, :func:`lmicons.sector_search.max_certified_h_sector`): ``h_lo`` by an
        S-procedure certificate (undirected sets: the exact limit, no SDP), ``h_fals`` and
        ``h_nec`` for ``f = gamma2 z``, Corollary 1's bound as ``paper_bound``.
    solver : {"auto", "clarabel", "first-order"}
        The SDP seam: Clarabel (interior point) below ``n = FO_CROSSOVER`` agents, the
        first-order solver of :mod:`lmicons.firstorder` from there on (``"auto"``), or
        one of them forced.

    Returns
    -------
    MaxHResult
        ``h_lo`` with its exact certificate (which proves every ``h`` in ``(0, h_lo]``),
        ``h_hi`` and its basis, ``h_fals`` with its counterexample, ``h_nec``, the paper's
        bound, the degree ladder, the number of SDP solves and the trace.

    Raises
    ------
    ArgumentError
        Bad ``rtol``, ``max_solves``, ``degree`` or options.

    Examples
    --------
    >>> r = max_certified_h(GraphSet.example("paper-example-2"))
    >>> r.verdict.name, round(r.h_lo, 4), r.sdp_solves, r.h_hi_basis
    ('CERTIFIED', 0.4155, 0, 'h_nec')
    >>> r.certificate.check().valid
    True

    Notes
    -----
    Undirected sets and single digraphs are settled by closed-form candidates with no SDP
    (O(m n^3) plus the exact check). Directed switching sets need SDPs; each costs about
    2 s at n = 30, m = 3 (Clarabel, 2 cores). See the module docstring for the method.
    """
    if sector is not None:
        from .sector_search import max_certified_h_sector  # noqa: PLC0415 - no cycle

        sector_degree(degree)
        return max_certified_h_sector(gs, sector, rtol=rtol, max_solves=max_solves,
                                      progress=progress, falsify=falsify,
                                      falsify_options=falsify_options)
    t0 = time.perf_counter()
    rtol = _check_rtol(rtol)
    _check_budget(max_solves)
    if falsify_options is not None and not isinstance(falsify_options, Mapping):
        raise ArgumentError(f"falsify_options must be a mapping, got "
                            f"{type(falsify_options).__name__}")
    for key in ("max_length", "max_searches", "max_level", "max_checks"):
        v = (falsify_options or {}).get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            raise ArgumentError(f"falsify_options[{key!r}] must be an integer >= 1, got {v!r}")
    dopts = _degree_options(degree, degree_options)
    bud = (falsify_options or {}).get("budget")
    if bud is not None and (isinstance(bud, bool) or not isinstance(bud, (int, float))
                            or not bud > 0):
        raise ArgumentError(f"falsify_options['budget'] must be a positive number of seconds "
                            f"or None, got {bud!r}")
    b = analytic_bounds(gs)
    steps: list[SearchStep] = []

    def finish(r: MaxHResult) -> MaxHResult:
        if falsify:
            r = _with_falsification(gs, r, t0, dict(falsify_options or {}), nec_up, progress)
        if degree_plan(degree)[0] < 2 or max_solves == 0 or (
                r.certificate is not None and r.gap <= rtol and r.h_hi_basis == "h_nec"):
            return r        # the CQLF reaches h_nec: nothing above it to certify
        upper = r.h_fals if r.h_fals is not None else nec_up
        return climb_max_h(gs, r, degree=degree, upper=upper, nec_up=nec_up,
                           progress=progress, **dopts)

    nod = spanning_tree_disproof(gs)
    if nod is not None:
        return MaxHResult(Verdict.DISPROVED, 0.0, 0.0, "none", 0.0, None, None, 0, None, (),
                          f"no h > 0 works: {nod}", rtol, time.perf_counter() - t0,
                          graph_set=gs.name, disproof=nod)
    lbars = list(orthonormal_reduced(gs))
    if solver not in ("auto", "clarabel", "first-order"):
        raise ArgumentError(f"solver must be 'auto', 'clarabel' or 'first-order', got {solver!r}")
    fam = _HFamily(gs, lbars, lambda: make_cqlf_problem(lbars, ct=False, dt=True, solver=solver),
                   limit=b.h_nec, base=0.0)
    eng = _Engine(fam, rtol, max_solves, steps, progress)
    for cand in cheap_candidates(gs, h=_commuting_levels(b.h_nec, rtol)):
        eng.add(cand)
    eng.run()
    first_order = getattr(fam._problem, "dual_search", None) is not None
    if eng.best is not None and (eng.hi_basis == "solver" or (first_order and not eng.close())):
        # the upper end, proved: dual certificates of the solves that came back infeasible,
        # and if none proves a tight bound, one solve a little further up
        proved, no_cqlf = _prove_upper(gs, eng, rtol, eng.best.theta)
    else:
        proved, no_cqlf = None, None
    cert, res = eng.certificate(gs)
    hi, basis = eng.hi, eng.hi_basis
    seconds = time.perf_counter() - t0
    nec_up = h_nec_upper(gs, b.h_nec_graph)
    if cert is None:
        why = res.reason if res is not None else "no candidate P certifies any h > 0"
        return finish(MaxHResult(Verdict.INCONCLUSIVE, 0.0, hi if basis == "solver" else nec_up,
                          basis, b.h_nec, b.paper_bound, b.paper_theorem, eng.solves, None,
                          tuple(steps), f"no certificate: {why}", rtol, seconds,
                          graph_set=gs.name, h_hi_proved=min(nec_up, proved or math.inf),
                          h_hi_proved_basis="no-cqlf" if proved and proved < nec_up else "h_nec",
                          no_cqlf_check=no_cqlf))
    h_lo = float_below(cert.h)
    if basis == "solver" and h_lo >= hi:  # the exact certificate refutes the solver's claim
        hi, basis = b.h_nec, "h_nec"
    if basis == "h_nec":
        hi = nec_up
    if proved is not None and proved < nec_up:
        h_proved, proved_basis = proved, "no-cqlf"
    else:
        h_proved, proved_basis, no_cqlf = nec_up, "h_nec", None
    hi = min(hi, h_proved)
    if hi == h_proved:
        basis = proved_basis
    gap = (hi - h_lo) / hi if hi > 0 else 0.0
    parts = ["h_lo proved exactly (every h in (0, h_lo])"]
    if basis == "h_nec":
        parts.append(f"h_hi = h_nec: the DT mode of graph {b.h_nec_graph} alone fails from "
                     "there on")
    elif basis == "no-cqlf":
        parts.append("h_hi proved exactly: no common quadratic Lyapunov function exists for "
                     "h >= h_hi (dual certificate)")
    else:
        parts.append("h_hi: Clarabel finds no CQLF there (a solver claim, not a proof)")
        if proved_basis == "no-cqlf":
            parts.append(f"proved: no CQLF for h >= {h_proved:.10g}")
    if basis != "h_nec":
        parts.append(f"consensus itself may hold up to h_nec = {b.h_nec:.10g}")
    parts.append(f"relative gap {gap:.1e}")
    reason = "; ".join(parts)
    if gap > rtol:
        reason += (f". The bracket is wider than rtol = {rtol:g}: the search stopped after "
                   f"{eng.solves} solves (solver accuracy near the boundary, conditioning of "
                   "P, or budget)")
    return finish(MaxHResult(Verdict.CERTIFIED, h_lo, hi, basis, b.h_nec, b.paper_bound,
                             b.paper_theorem, eng.solves, cert, tuple(steps), reason, rtol,
                             seconds, graph_set=gs.name, h_hi_proved=h_proved,
                             h_hi_proved_basis=proved_basis, no_cqlf_check=no_cqlf))


def _commuting_levels(h_nec: float, rtol: float) -> list[float]:
    """The levels at which the commuting construction is tried: it degenerates near
    ``h_nec`` for Jordan blocks, so a few levels below it too."""
    return sorted({h_nec * (1 - f) for f in (0.25 * rtol, 0.5 * rtol, 1e-4, 1e-3, 1e-2)
                   if f >= 0.25 * rtol}, reverse=True)


def _degree_options(degree: int | str, options: Mapping[str, Any] | None) -> dict[str, Any]:
    """Validate ``degree`` and ``degree_options`` up front (one-line errors)."""
    degree_plan(degree)
    if options is not None and not isinstance(options, Mapping):
        raise ArgumentError(f"degree_options must be a mapping, got {type(options).__name__}")
    out = dict(options or {})
    known = {"target", "max_lifted_size", "rtol", "max_solves", "form", "time_budget"}
    unknown = sorted(set(out) - known)
    if unknown:
        raise ArgumentError(f"degree_options: unknown key(s) {', '.join(unknown)} "
                            f"(known: {', '.join(sorted(known))})")
    if "time_budget" in out:
        v = out["time_budget"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise ArgumentError(f"degree_options['time_budget'] must be > 0 seconds, got {v!r}")
    for key in ("target", "rtol"):
        if key in out:
            v = out[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v < 1:
                raise ArgumentError(f"degree_options[{key!r}] must be in (0, 1), got {v!r}")
    for key in ("max_lifted_size", "max_solves"):
        if key in out:
            v = out[key]
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ArgumentError(f"degree_options[{key!r}] must be an integer >= 1, "
                                    f"got {v!r}")
    if "form" in out and out["form"] not in FORMS:
        raise ArgumentError(f"degree_options['form'] must be one of {FORMS}, got {out['form']!r}")
    return out


# The counterexample search after the CQLF bracket gets a work budget tied to the rest:
# at most _FALSIFY_SHARE times the seconds the CQLF search took, but at least
# _FALSIFY_MIN_SECONDS (falsify_options["budget"] overrides it; None: no budget).
_FALSIFY_SHARE = 0.5
_FALSIFY_MIN_SECONDS = 1.0


def _with_falsification(gs: GraphSet, r: MaxHResult, t0: float,
                        options: dict[str, Any], nec_up: float,
                        progress: Progress | None = None) -> MaxHResult:
    """Add ``h_fals`` (a checked counterexample) to a max-h result; ``nec_up`` is the
    proved upper bound of ``h_nec`` (a single DT mode fails there). The search is anytime:
    when its budget ends the best checked ``h_fals`` so far is kept."""
    t1 = time.perf_counter()
    top = nec_up
    if not (math.isfinite(top) and top > 0):
        return r
    hi = Fraction(top)
    lo = Fraction(r.certificate.h) if r.certificate is not None else hi * Fraction(1, 10**6)
    if lo >= hi:
        lo = hi * (1 - Fraction(1, 10**12))
    options.setdefault("max_length", 16)
    if "norm" not in options and r.certificate is not None:
        options["norm"] = r.certificate.P_orthonormal()
    if "budget" not in options:
        options["budget"] = max(_FALSIFY_MIN_SECONDS, _FALSIFY_SHARE * r.seconds)
    budget = options["budget"]
    fsteps: list[SearchStep] = []

    def report(run: Any, best: Any) -> None:
        top = float_above(best.h) if best is not None else float(hi)
        step = SearchStep(len(r.trace) + len(fsteps) + 1, "falsify", run.h,
                          run.verdict.name.lower(), None, None, r.h_lo, top, run.seconds,
                          f"[h_fals] {run.products} cycles examined; best checked h_fals "
                          f"{top:.10g}")
        fsteps.append(step)
        if progress is not None:
            progress(step)

    cex, runs = smallest_falsified_h(gs, lo, hi, progress=report, **options)
    secs = time.perf_counter() - t1
    out_of_budget = budget is not None and secs >= float(budget)
    products = sum(x.products for x in runs)
    budget_note = (f"; the counterexample search stopped at its budget of {float(budget):.2g} s "
                   "(the best checked h_fals so far is reported)" if out_of_budget else "")
    if cex is None:
        note = (f"; no counterexample found below h_nec ({len(runs)} searches, "
                f"{products} cycles examined)") + budget_note
        return replace(r, reason=r.reason + note, falsify_searches=len(runs),
                       trace=r.trace + tuple(fsteps),
                       falsify_products=products, falsify_seconds=secs,
                       seconds=time.perf_counter() - t0)
    h_fals = float_above(cex.h)
    gap = (h_fals - r.h_lo) / h_fals
    lo_text = decimal_str(r.certificate.h if r.certificate is not None else r.h_lo, up=False)
    note = (f"; h_fals = {decimal_str(cex.h, up=True)}: the cycle {cycle_str(cex.cycle)} does "
            f"not converge there ({cex.evidence.method}), so the true limit lies in "
            f"[{lo_text}, {decimal_str(cex.h, up=True)}] (relative width {gap:.1e})") + budget_note
    return replace(r, reason=r.reason + note, h_fals=h_fals, counterexample=cex,
                   trace=r.trace + tuple(fsteps),
                   falsify_searches=len(runs), falsify_products=products,
                   falsify_seconds=secs, seconds=time.perf_counter() - t0)


def max_decay_rate(
    gs: GraphSet,
    h: float | str | Fraction,
    *,
    rtol: float = 1e-6,
    max_solves: int = 40,
    progress: Progress | None = None,
    degree: int | str = 2,
    degree_options: Mapping[str, Any] | None = None,
    sector: object = None,
) -> DecayRateResult:
    """The best certified decay rates at a sampling period ``h``.

    Three searches share their candidates: the largest CT rate ``rho_c`` (with consensus,
    ``kappa = 1``), the smallest DT factor ``kappa`` (with ``rho_c = 0``), and the largest
    combined rate ``alpha = min(rho_c, -ln(kappa)/2)`` certified by one ``P``.

    Parameters
    ----------
    gs : GraphSet
    h : float, str or Fraction
        Sampling period (read exactly: ``"0.6"`` is 3/5).
    rtol : float
        Relative tolerance of each search.
    max_solves : int
        SDP budget per search.
    progress : callable, optional
    degree : "auto" or even int
        Degree of ``V``: ``2`` (default) the CQLF; ``4``, ``6``, ...: also every degree up to
        it, each rate raised where a polynomial ``V`` certifies more; ``"auto"``: degrees 4, 6,
        8 while a rate is more than ``degree_options["target"]`` below its mode-wise limit and
        the lifted size is within budget (as in :func:`max_certified_h`). Rates keep the
        quadratic units (``|y| ~ exp(-rho_c t_c) kappa^(t_d / 2)``).
    degree_options : mapping, optional
        As in :func:`max_certified_h`.
    sector : Sector, pair or "G1,G2", optional
        The best rates of ``V`` certified for every odd coupling in the sector
        (:func:`lmicons.sector_rates.max_decay_rate_sector`).

    Returns
    -------
    DecayRateResult
        ``rho_c``, ``kappa``, ``alpha`` with their certificates (``certificate`` certifies
        ``alpha``), the mode-wise limits and the paper's printed formulas.

    Raises
    ------
    ArgumentError
        Bad ``h`` or ``rtol``.

    Examples
    --------
    >>> r = max_decay_rate(GraphSet.example("path-3"), "0.6")
    >>> round(r.rho_c, 5), round(r.kappa, 5), round(r.alpha, 5)       # not the paper's 0.16
    (1.0, 0.64, 0.22314)
    >>> r.certificate.check().valid
    True

    Notes
    -----
    For undirected sets (``P = I``) and single diagonalizable digraphs
    (``P = (V V^*)^{-1}``) the closed forms of docs/DESIGN.md section 5 are reached with no SDP.
    """
    if sector is not None:
        from .sector_rates import max_decay_rate_sector  # noqa: PLC0415 - no cycle

        sector_degree(degree)
        return max_decay_rate_sector(gs, h, sector, rtol=rtol, max_solves=max_solves,
                                     progress=progress)
    t0 = time.perf_counter()
    hq = to_level(h, "h")
    rtol = _check_rtol(rtol)
    _check_budget(max_solves)
    dopts = _degree_options(degree, degree_options)
    hf = float(hq)
    b = analytic_bounds(gs, hq)
    rho_lim, kap_lim, alpha_lim = b.rho_c_limit, b.kappa_limit, b.alpha_limit
    assert rho_lim is not None and kap_lim is not None
    dis = spanning_tree_disproof(gs) or dt_mode_disproof(gs, hq)
    if dis is not None:
        return DecayRateResult(Verdict.DISPROVED, hf, 0.0, 1.0, 0.0, rho_lim, kap_lim, alpha_lim,
                               None, None, None, 0, (), f"no consensus at h = {hq}: {dis}",
                               time.perf_counter() - t0, graph_set=gs.name,
                               paper_rates=b.paper_rates, disproof=dis)
    lbars = list(orthonormal_reduced(gs))
    steps: list[SearchStep] = []
    problems: dict[str, CQLFProblem] = {}

    def problem(key: str) -> Callable[[], CQLFProblem]:
        def make() -> CQLFProblem:
            if key not in problems:
                problems[key] = make_cqlf_problem(lbars, ct=(key == "ct+dt"), dt=True)
            return problems[key]
        return make

    a_lim = alpha_lim if alpha_lim is not None else rho_lim
    fams: list[_Family] = [
        _KappaFamily(gs, lbars, problem("dt"), limit=_dt_exponent(kap_lim), base=0.0, h=hq),
        _RhoFamily(gs, lbars, problem("ct+dt"), limit=rho_lim, base=0.0, h=hq),
        _AlphaFamily(gs, lbars, problem("ct+dt"), limit=a_lim, base=0.0, h=hq),
    ]
    cands = cheap_candidates(gs, h=hf)
    engines = []
    total = 0
    for fam in fams:
        eng = _Engine(fam, rtol, max_solves, steps, progress)
        for cand in cands:
            eng.add(cand)
        eng.run()
        total += eng.solves
        cands = cands + [p.cand for p in sorted(eng.pool, key=lambda p: -p.theta)[:2]
                         if p.cand.label.startswith("SDP")]
        engines.append(eng)
    results = [eng.certificate(gs) for eng in engines]
    (kc, _), (rc, _), (ac, ares) = results
    # the combined-rate certificate also certifies its own rho_c and kappa: keep the best
    if ac is not None and (rc is None or ac.rho_c > rc.rho_c):
        rc = ac
    if ac is not None and (kc is None or ac.kappa < kc.kappa):
        kc = ac
    seconds = time.perf_counter() - t0
    rho = float_below(rc.rho_c) if rc else 0.0
    kap = float_above(kc.kappa) if kc else 1.0
    alpha = ac.alpha if ac else 0.0
    if ac is None:
        why = ares.reason if ares is not None else "no candidate P certifies consensus at h"
        return DecayRateResult(Verdict.INCONCLUSIVE, hf, rho, kap, 0.0, rho_lim, kap_lim,
                               alpha_lim, None, rc, kc, total, tuple(steps),
                               f"no certificate of a combined rate: {why}", seconds,
                               graph_set=gs.name, paper_rates=b.paper_rates)
    reason = "every rate proved exactly by its certificate"
    if b.rates_closed_form:
        reason += ("; the mode-wise limits are the best values possible here (suprema; the "
                   "closed forms for undirected sets and single digraphs)")
    short = [name for name, got, lim in (("rho_c", rho, rho_lim), ("alpha", alpha, a_lim))
             if lim > 0 and got < lim * (1 - rtol)]
    if kc is not None and _dt_exponent(kap) < _dt_exponent(kap_lim) * (1 - rtol):
        short.append("kappa")
    if short:
        reason += (f"; {', '.join(short)} stayed more than rtol = {rtol:g} from the limit "
                   "(for directed switching sets the CQLF may be conservative; for a "
                   "non-diagonalizable L the supremum is not attained)")
    out = DecayRateResult(Verdict.CERTIFIED, hf, rho, kap, alpha, rho_lim, kap_lim, alpha_lim,
                          ac, rc, kc, total, tuple(steps), reason, seconds, graph_set=gs.name,
                          paper_rates=b.paper_rates)
    if degree_plan(degree)[0] >= 2 and max_solves > 0 and short:
        out = climb_rates(gs, out, degree=degree, progress=progress, **dopts)
    return out
