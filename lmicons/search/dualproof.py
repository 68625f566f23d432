"""Proved upper ends of the CQLF bracket: dual (Farkas) certificates that no CQLF exists.

* :func:`dual_h_bound` - the bound ``h_D`` of dual matrices ``Z_s >= 0`` of the DT blocks;
* :func:`prove_no_cqlf` - round them to rationals and prove exactly that no CQLF exists at any
  ``h' >= H`` (:func:`lmicons.proofs.verify.verify_no_cqlf`);
* :func:`prove_upper`, :func:`prove_upper_first_order` - the upper end of a search engine's
  bracket, from the duals of its infeasible solves (Clarabel) or from a dual search (the
  first-order solver of :mod:`lmicons.solvers.firstorder`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..model.graphs import GraphSet
from ..model.subspace import basis_matrix
from ..proofs.exact import float_above, round_up
from ..proofs.verify import CheckResult, verify_no_cqlf
from ..solvers.lmi import lyapunov_terms

__all__ = ["dual_h_bound", "prove_no_cqlf", "prove_upper", "prove_upper_first_order"]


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
    Minv = np.linalg.inv(basis_matrix(gs))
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
    ``P > 0`` satisfies every DT LMI (:func:`lmicons.proofs.verify.verify_no_cqlf` proves it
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
    >>> from lmicons.model.subspace import orthonormal_reduced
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


def prove_upper(gs: GraphSet, eng: Any, rtol: float, h_lo: float
                 ) -> tuple[float | None, CheckResult | None]:
    """Smallest ``H`` with an exact proof that no CQLF exists for ``h >= H``, from the
    duals of a search engine's infeasible solves (an :class:`lmicons.search.engine.Engine` of the
    ``h`` family, which may make a few more solves for them)."""
    if eng.deadline is not None and eng.deadline.expired():
        return None, None        # the time limit is spent: the upper end stays unproved
    if getattr(eng.fam._problem, "dual_search", None) is not None:
        return prove_upper_first_order(gs, eng, rtol, h_lo)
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


def prove_upper_first_order(gs: GraphSet, eng: Any, rtol: float, h_lo: float
                             ) -> tuple[float | None, CheckResult | None]:
    """The dual side at scale: the first-order solver's own dual search (weights
    ``Z_s >= 0`` minimising ``h_D(Z)``, see
    :meth:`lmicons.solvers.firstorder.FirstOrderCQLF.dual_search`) aimed just inside the target
    bracket, then proved exactly by :func:`prove_no_cqlf`."""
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
    at = None if eng.deadline is None else eng.deadline.at
    while (0 <= i < len(fracs) and i not in tried and prob.dual_iterations < prob.budget_iters
           and not (eng.deadline is not None and eng.deadline.expired())):
        tried.add(i)
        target = h_lo / (1 - min(fracs[i] * wide, 0.9))
        if target >= eng.fam.limit:
            if direction > 0:
                break
            i, direction = i - 1, -1
            continue
        d = prob.dual_search(target, start=start, max_iters=share, deadline=at)
        ok = d.h_bound is not None and h_lo < d.h_bound < eng.fam.limit
        bound = "none" if d.h_bound is None else f"{d.h_bound:.10g}"
        note = (f"first-order dual search at h = {target:.10g}: h_D = {bound} "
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
