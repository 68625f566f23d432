"""CT switching with a communication delay: certify one ``tau``, bracket the largest (issue 26).

* :func:`certify_delay` - consensus under arbitrary switching of the CT modes with the delay
  ``tau`` (``structure="relative"``: ``x' = -L_s x(t - tau)``; ``"neighbours"``:
  ``x' = -D_s x + A_s x(t - tau)``), by a Bessel-Legendre Lyapunov-Krasovskii certificate
  (:mod:`lmicons.proofs.delay`) or disproved by one mode (:mod:`lmicons.proofs.delay_root`);
* :func:`max_delay` - the bracket ``[tau_lo, tau_fals]`` on the largest ``tau``: ``tau_lo``
  certified on all of ``[0, tau_lo]`` (relative; neighbours: at ``tau_lo`` alone),
  ``tau_fals`` just above the smallest single-mode limit ``tau_nec``
  (relative), where one mode provably diverges.

The search is a bisection on ``tau`` whose lower end jumps to each candidate's own level (the
conditions are convex in ``tau``, so a candidate covers an interval); the budget counts solves.
Nothing is certified until the exact check of :func:`lmicons.proofs.delay_lk.verify_delay_lk`
passes. Single integrators only (agents with dynamics are not covered yet).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

from ..counterexamples.delay import find_delay_counterexample, mode_limits
from ..delayresults import DelayCertifyResult, MaxDelayResult
from ..errors import ArgumentError
from ..model.delay import STRUCTURES, Delay, as_delay
from ..model.graphs import GraphSet
from ..proofs.delay import DelayCertificate
from ..proofs.delay_lk import MAX_ORDER
from ..proofs.exact import (
    decimal_str,
    dyadic_symmetric_matrix,
    fraction_str,
    round_down,
    round_up,
    to_level,
)
from ..proofs.jsonio import now
from ..solvers.delaylmi import DelayLKProblem, DelayOutcome
from ..solvers.work import pinned
from ..verdicts import SearchStep, Verdict
from .delaysteps import MAX_STEPS, max_delay_steps

__all__ = ["DEFAULT_ORDER", "certify_delay", "max_delay"]

#: The default Bessel-Legendre order: the Wirtinger-based functional (benchmarks/bench_delay.py:
#: on four undirected switching sets order 0 reaches 0.80-0.86 of the single-mode limit,
#: order 1 0.874-0.961, orders 2 and 3 at most 0.3% more at 2x and 5-10x the time)
DEFAULT_ORDER = 1

#: Relative distance above ``tau_nec`` at which the counterexample of ``max_delay`` is built
FALS_GAP = 1e-9

Progress = Callable[[SearchStep], None]


def _check_args(gs: GraphSet, structure: str, order: int) -> None:
    if gs.agent is not None:
        raise ArgumentError("CT delays are covered for single integrators only: agents with "
                            f"dynamics ({gs.model}) are not covered")
    if structure not in STRUCTURES:
        raise ArgumentError(f"structure must be one of {', '.join(STRUCTURES)}, got "
                            f"{structure!r}")
    if isinstance(order, bool) or not isinstance(order, int) or not 0 <= order <= MAX_ORDER:
        raise ArgumentError(f"order must be an integer in [0, {MAX_ORDER}], got {order!r}")


def _certificate(prob: DelayLKProblem, out: DelayOutcome, tau: Fraction,
                 tau_from: Fraction, method: str) -> DelayCertificate | None:
    """Round a candidate to exact rationals and keep it only if its exact check passes."""
    P, Q, R = prob.rational(out)
    mats = [tuple(tuple(r) for r in dyadic_symmetric_matrix(X)) for X in (P, Q, R)]
    cert = DelayCertificate(prob.gs, prob.structure, prob.order, tau, tau_from, *mats,
                            method=method, created=now())
    return cert if cert.check().valid else None


def _resolve(tau: object, structure: str | None) -> tuple[Fraction, str]:
    if isinstance(tau, (Delay, dict)) or (isinstance(tau, str) and "=" in tau):
        d = as_delay(tau)
        if d.d is not None:
            raise ArgumentError("certify_delay answers CT delays (tau); DT delays (d) are not "
                                "covered here")
        if d.tau is None:
            raise ArgumentError("certify_delay needs a CT delay tau")
        if structure is not None and structure != d.structure:
            raise ArgumentError(f"structure={structure!r} disagrees with the delay's "
                                f"{d.structure!r}")
        return d.tau, d.structure
    return to_level(tau, "tau", positive=False), structure or "relative"


@pinned
def certify_delay(gs: GraphSet, tau: object, *, structure: str | None = None,
                  order: int = DEFAULT_ORDER, falsify: bool = True,
                  max_solves: int = 4) -> DelayCertifyResult:
    """Decide consensus under arbitrary switching of the CT modes with the delay ``tau``.

    Parameters
    ----------
    gs : GraphSet
        Single integrators.
    tau : rational-like or Delay
        The delay (exact, ``>= 0``), or a :class:`lmicons.Delay` (or its text,
        ``"tau=0.1,structure=neighbours"``) giving ``tau`` and the structure.
    structure : {"relative", "neighbours"}, optional
        Default ``"relative"`` (or the Delay's).
    order : int
        Bessel-Legendre order of the functional (0: Jensen, 1: Wirtinger).
    falsify : bool
        Look for a single-mode counterexample when no certificate is found.
    max_solves : int
        SDP solver calls allowed.

    Returns
    -------
    DelayCertifyResult
        CERTIFIED with a certificate of ``[0, tau]`` (or of ``tau`` alone); DISPROVED with a
        counterexample (a mode without spanning tree, or a proved root with ``Re s > 0``);
        otherwise INCONCLUSIVE with the reason.

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("path-3")      # one mode: tau* = pi/6 = 0.5235987756
    >>> lmicons.certify_delay(gs, "0.5").verdict, lmicons.certify_delay(gs, "0.53").verdict
    (<Verdict.CERTIFIED: 'certified'>, <Verdict.DISPROVED: 'disproved'>)
    >>> lmicons.certify_delay(gs, lmicons.Delay(tau=2, structure="neighbours")).verdict
    <Verdict.CERTIFIED: 'certified'>
    """
    t0 = time.perf_counter()
    tq, structure = _resolve(tau, structure)
    _check_args(gs, structure, order)
    if max_solves < 1:
        raise ArgumentError(f"max_solves must be >= 1, got {max_solves}")

    def result(verdict: Verdict, reason: str, cert=None, cex=None, solves=0) -> DelayCertifyResult:
        return DelayCertifyResult(verdict, tq, structure, order, cert, cex, reason, solves,
                                  time.perf_counter() - t0, gs.name)

    limits = mode_limits(gs, structure)
    bad = [m for m in limits if m.tau_star == 0]
    if bad:
        cex = find_delay_counterexample(gs, structure, tq)
        return result(Verdict.DISPROVED, f"graph {bad[0].graph} has no directed spanning tree: "
                                         "its mode alone never reaches consensus", cex=cex)
    above = [m for m in limits if m.lo is not None and tq > m.hi]
    if above and falsify:
        cex = find_delay_counterexample(gs, structure, tq)
        if cex is not None:
            return result(Verdict.DISPROVED, f"tau is above the exact limit "
                                             f"{above[0].tau_star:.10g} of mode "
                                             f"{cex.graph} alone: {cex.check().reason}", cex=cex)
    prob = DelayLKProblem(gs, structure, order)
    tf = float(tq)
    # tau = 0 is the undelayed switching: solve just above it, claim [0, 0]
    trial = tf if tf > 0 else 1e-3 / prob.sigma
    # relative: [0, tau] first, then tau alone (tau_from = tau makes the conditions at
    # tau_from those at tau); neighbours certificates claim one tau
    tries = [(trial, trial, tq)]
    if structure == "relative":
        tries.insert(0, (trial, 0.0, Fraction(0)))
        if tq == 0:
            tries = tries[:1]
    last = "no candidate"
    for tau_solve, tau_from_f, tau_from in tries:
        if prob.solves >= max_solves:
            break
        out = prob.solve(tau_solve, tau_from=tau_from_f, max_calls=2)
        if not out.candidate:
            last = (f"the SDP at tau = {tau_solve:.6g} found no candidate (status "
                    f"{out.status}, margin {out.margin})")
            continue
        cert = _certificate(prob, out, tq, tau_from, f"{prob.structure}, order {order}")
        if cert is not None:
            return result(Verdict.CERTIFIED, f"{cert.functional}: {cert.check().reason}",
                          cert=cert, solves=prob.solves)
        last = "the rounded candidate failed its exact check"
    why = f"no delay certificate of order {order} at tau = {fraction_str(tq)}: {last}"
    if above:
        why += f"; tau is above the limit {above[0].tau_star:.10g} of mode {above[0].graph}"
    return result(Verdict.INCONCLUSIVE, why, solves=prob.solves)


@pinned
def max_delay(gs: GraphSet, *, structure: str = "relative", order: int = DEFAULT_ORDER,
              rtol: float = 1e-3, max_solves: int = 16, falsify: bool = True,
              progress: Progress | None = None, h: object = None,
              max_steps: int | None = None) -> Any:
    """The largest delay: ``tau`` for CT switching alone, bracketed ``[tau_lo, tau_fals]``; or,
    with ``h``, the largest delay in DT steps ``d`` at ``h`` for DT-only switching.

    Parameters
    ----------
    gs : GraphSet
        Single integrators (CT delays); with ``h``, also agents with dynamics (Euler, relative
        structure).
    structure : {"relative", "neighbours"}
    order : int
        Bessel-Legendre order of the functional.
    rtol : float
        Stop when the search bracket is within ``rtol`` (relative).
    max_solves : int
        SDP solver calls allowed.
    falsify : bool
        Build the single-mode counterexample just above ``tau_nec`` (relative structure).
    progress : callable, optional
        Called with every :class:`lmicons.SearchStep`.
    h : rational-like, optional
        The sampling period of the DT question: :func:`lmicons.search.delaysteps.max_delay_steps`
        (``d = 0, 1, ...`` certified in turn on the lifted history, each by its own
        certificate; the CT options above are then not used).
    max_steps : int, optional
        With ``h``: the largest ``d`` tried (default
        :data:`lmicons.search.delaysteps.MAX_STEPS`).

    Returns
    -------
    MaxDelayResult, or MaxDelayStepsResult with ``h``

    Examples
    --------
    >>> import lmicons
    >>> r = lmicons.max_delay(lmicons.GraphSet.example("path-3"))   # tau* = pi/6
    >>> r.verdict, r.tau_lo <= 0.5235987756 <= r.tau_fals, r.fraction > 0.99
    (<Verdict.CERTIFIED: 'certified'>, True, True)
    """
    if h is not None:
        return max_delay_steps(gs, h, structure=structure,
                               max_steps=MAX_STEPS if max_steps is None else max_steps)
    t0 = time.perf_counter()
    _check_args(gs, structure, order)
    if not (0 < rtol < 1):
        raise ArgumentError(f"rtol must be in (0, 1), got {rtol}")
    if max_solves < 1:
        raise ArgumentError(f"max_solves must be >= 1, got {max_solves}")
    limits = mode_limits(gs, structure)
    tau_nec = min(m.tau_star for m in limits)
    steps: list[SearchStep] = []

    def result(verdict: Verdict, reason: str, *, cert=None, cex=None, solves=0,
               tau_solver=None) -> MaxDelayResult:
        return MaxDelayResult(verdict, structure, order,
                              0.0 if cert is None else float(cert.tau),
                              None if cex is None else float(cex.tau), tau_nec, limits,
                              tau_solver, cert, cex, tuple(steps), solves, reason, rtol,
                              time.perf_counter() - t0, gs.name)

    if tau_nec == 0:
        cex = find_delay_counterexample(gs, structure, 0)
        g = next(m.graph for m in limits if m.tau_star == 0)
        return result(Verdict.DISPROVED, f"graph {g} has no directed spanning tree: its mode "
                                         "alone never reaches consensus, at any tau", cex=cex)
    cex = None
    m = min(limits, key=lambda x: x.tau_star)
    if falsify and math.isfinite(tau_nec) and m.hi is not None:
        cex = find_delay_counterexample(gs, structure,
                                        round_up(float(m.hi) * (1 + FALS_GAP), 12))
    prob = DelayLKProblem(gs, structure, order)
    lo, hi = 0.0, tau_nec
    basis_hi = "tau_nec" if math.isfinite(hi) else "none"
    best: list[tuple[float, float, DelayOutcome]] = []   # (own level, trial, candidate)
    trial = 0.5 * hi if math.isfinite(hi) else 1.0 / prob.sigma
    while prob.solves < max_solves:
        t_step = time.perf_counter()
        out = prob.solve(trial)
        own = None
        if out.candidate:
            cap = hi if math.isfinite(hi) else 4 * trial
            own = prob.own_level(out, trial, cap=cap)
        if own is not None:
            best.append((own, trial, out))
            lo = max(lo, own)
        elif out.status == "optimal" or not out.candidate:
            hi, basis_hi = trial, "solver"
        step = SearchStep(len(steps) + 1, "bracket", trial, out.status, out.margin, own,
                          lo, hi, time.perf_counter() - t_step, f"[tau] order {order}")
        steps.append(step)
        if progress is not None:
            progress(step)
        if math.isfinite(hi) and hi - lo <= rtol * hi:
            break
        trial = 0.5 * (lo + hi) if math.isfinite(hi) else 2 * max(lo, trial)
        if trial <= 0:
            break
    cert = None
    for own, trial_level, out in sorted(best, key=lambda b: -b[0])[:3]:
        for f in (0.05, 0.2, 0.5):
            level = round_down(own * (1 - f * rtol), 10)
            if level < trial_level:
                level = round_down(trial_level, 12)
            start = Fraction(0) if structure == "relative" else level
            cert = _certificate(prob, out, level, start,
                                f"{structure}, order {order}, max_delay")
            if cert is not None:
                break
        if cert is not None:
            break
    tau_solver = hi if basis_hi == "solver" else None
    if cert is None:
        return result(Verdict.INCONCLUSIVE, f"no delay certificate of order {order} found "
                                            f"({prob.solves} solves)", cex=cex,
                      solves=prob.solves, tau_solver=tau_solver)
    span = "every tau in [0, tau_lo]" if cert.tau_from == 0 else "at tau_lo alone"
    parts = [f"tau_lo = {decimal_str(cert.tau, up=False)} proved exactly ({span}) by the "
             f"{cert.functional}"]
    if cex is not None:
        parts.append(f"tau_fals = {decimal_str(cex.tau, up=True)}: mode {cex.graph} alone "
                     f"diverges there (a root of its characteristic quasi-polynomial in "
                     f"Re s > 0, enclosed rigorously); tau_lo / tau_nec = "
                     f"{float(cert.tau) / tau_nec:.4f}")
    elif structure == "neighbours":
        parts.append("no single mode fails at any tau (neighbours structure: every mode with a "
                     "spanning tree converges for every delay), so no tau_fals exists")
    return result(Verdict.CERTIFIED, "; ".join(parts), cert=cert, cex=cex, solves=prob.solves,
                  tau_solver=tau_solver)
