"""Pointwise families: DT maps that are not of the Euler form ``I - h F`` in ``h``.

For sampled-data (``"zoh"``) agents the DT map of mode ``s`` at ``h`` is
``Phi_s(h) = I (x) e^{hA} - L_s (x) Gamma(h) K``; at one ``h`` it is ``I - h G_s(h)`` with
``G_s(h) = (I - Phi_s(h)) / h``, a finite family of the usual kind (:meth:`GraphSet.at`),
and every certificate kind and counterexample of lmicons applies to it at that ``h``. But the
maps are not convex in ``h`` (sampled-data stability need not be monotone in ``h``), so a
certificate at ``h`` claims that ``h`` alone, and there are no CT modes (DT-only switching).

:func:`max_h_pointwise` searches the largest ``h`` the search can certify, each claim at its
own ``h``: the single modes' crossings ``rho(Phi_s(h)) = 1`` first (a floating-point scan
along ``h``, each crossing checked rigorously just above it: the upper end ``h_fals``), then
a bisection of :func:`lmicons.certify` calls on the bound families below it; where a call is
disproved by a switching cycle, the upper end walks down to that cycle's own crossing (a float
bisection on ``rho(T(h)) = 1``, proved just above it) and the next call goes just below it, as
the Euler path's ``h_fals`` does (on directed-switching-pair with ``d = 1``: 2 calls in place
of 22, and a lower ``h_fals``). The result says
what is claimed: ``h_lo`` is certified at ``h_lo`` and ``h_fals`` disproved at ``h_fals``;
nothing is claimed about the ``h`` in between or below (no cover certificates).
:func:`rates_pointwise` is the DT factor at one ``h`` (there is no CT rate).
"""

from __future__ import annotations

import math
import time
from fractions import Fraction
from typing import Any

import numpy as np

from ..counterexamples.cycles import check_cycle
from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..model.network import mixed_delay_problem
from ..model.subspace import orthonormal_reduced
from ..proofs.counterexample import Counterexample
from ..proofs.exact import float_above, float_below, round_down, round_up
from ..results import DecayRateResult, MaxHResult, SearchStep, Verdict
from ..solvers.work import Deadline

__all__ = ["CERTIFY_CALLS", "max_h_pointwise", "mode_crossings", "rates_pointwise"]

#: certify() calls one pointwise search may make (its work budget)
CERTIFY_CALLS = 24

# the floating-point scan of the single modes: points per decade, decades
_SCAN_PER_DECADE = 40
_SCAN_DECADES = 5


def _rho(gs: GraphSet, h: float) -> np.ndarray:
    """Spectral radius of every mode's map at ``h`` (floating point)."""
    bound = gs.at(Fraction(h))
    return np.array([max(abs(np.linalg.eigvals(np.eye(G.shape[0]) - h * G)))
                     for G in orthonormal_reduced(bound)])


def mode_crossings(gs: GraphSet) -> dict[str, float]:
    """The smallest ``h`` at which each mode's map alone stops converging, as floating point
    sees it (``inf`` where the scan finds none).

    A geometric scan of ``h`` over ``5`` decades below ``20 / max |nu|`` (``nu`` the
    eigenvalues of the CT generators), then a bisection on the first crossing. A proposal
    only: the caller proves it (:func:`lmicons.counterexamples.cycles.check_cycle`).

    Examples
    --------
    >>> from lmicons import Agent
    >>> gs = GraphSet.example("path-3").with_agent(
    ...     Agent.double_integrator(1, 1, discretization="zoh"))
    >>> round(mode_crossings(gs)["P3"], 6)     # min(2 kv/kp, 2/(kv lambda_max)) = 2/3
    0.666667
    """
    euler = gs.with_delay(None)            # the undelayed Euler family sets the scale
    if euler.agent is not None:
        euler = euler.with_agent(euler.agent.__class__(euler.agent.A, euler.agent.B,
                                                       euler.agent.K))
    scale = max(float(np.max(np.abs(np.linalg.eigvals(F)))) for F in orthonormal_reduced(euler))
    top = 20.0 / max(scale, 1e-12)
    grid = top * 10.0 ** (-np.arange(_SCAN_PER_DECADE * _SCAN_DECADES, -1, -1)
                          / _SCAN_PER_DECADE)
    out: dict[str, float] = {g: math.inf for g in gs.graph_names}
    prev = None
    for h in grid:
        rho = _rho(gs, float(h))
        for s, g in enumerate(gs.graph_names):
            if out[g] == math.inf and rho[s] >= 1.0:
                lo = float(prev) if prev is not None else 0.0
                hi = float(h)
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if mid <= 0:
                        break
                    if _rho(gs, mid)[s] >= 1.0:
                        hi = mid
                    else:
                        lo = mid
                out[g] = hi
        prev = h
        if all(v < math.inf for v in out.values()):
            break
    return out


def _cycle_rho(gs: GraphSet, cycle: tuple, h: float) -> float:
    """``rho(T)^(1/len)`` of a DT cycle's transition matrix at ``h`` (floating point)."""
    maps = dict(zip(gs.graph_names, orthonormal_reduced(gs.at(Fraction(h))), strict=True))
    N = next(iter(maps.values())).shape[0]
    T = np.eye(N)
    for step in cycle:
        T = (np.eye(N) - h * maps[step[1]]) @ T
    return float(np.max(np.abs(np.linalg.eigvals(T)))) ** (1.0 / len(cycle))


def _cycle_fals(gs: GraphSet, cycle: tuple, lo: float, hi: float
                ) -> tuple[Fraction, Counterexample] | None:
    """The lowest ``h`` in ``(lo, hi)`` at which a DT cycle found at ``hi`` is proved not to
    converge: a floating-point bisection on its crossing ``rho(T(h)) = 1`` (the maps are not
    of the Euler form, so this is *a* crossing, the one the bisection meets), then the
    rigorous check just above it. None where the cycle has CT steps or nothing is proved."""
    if not cycle or any(step[0] != "DT" for step in cycle):
        return None
    a, b = max(lo, 0.0), hi
    if a > 0 and _cycle_rho(gs, cycle, a) >= 1.0:
        return None
    for _ in range(60):
        mid = 0.5 * (a + b)
        if not a < mid < b:
            break
        if _cycle_rho(gs, cycle, mid) >= 1.0:
            b = mid
        else:
            a = mid
    for bump in (1e-12, 1e-9, 1e-6):
        hq = round_up(b * (1 + bump))
        if not hq < Fraction(hi):
            break
        bound = gs.at(hq)
        c = check_cycle(bound, hq, list(cycle))
        if c.valid:
            return hq, Counterexample(bound, hq, tuple(cycle), c)
    return None


def _single_mode_fals(gs: GraphSet, crossings: dict[str, float]
                      ) -> tuple[Fraction | None, Counterexample | None]:
    """The lowest crossing proved: the mode's map alone at ``h`` just above it."""
    best: tuple[Fraction, Counterexample] | None = None
    for g, hc in sorted(crossings.items(), key=lambda kv: kv[1]):
        if not math.isfinite(hc):
            continue
        for bump in (1e-12, 1e-9, 1e-6):
            hq = round_up(hc * (1 + bump))
            bound = gs.at(hq)
            c = check_cycle(bound, hq, [("DT", g)])
            if c.valid:
                if best is None or hq < best[0]:
                    best = (hq, Counterexample(bound, hq, (("DT", g),), c))
                break
        if best is not None:
            break
    return (None, None) if best is None else best


def max_h_pointwise(gs: GraphSet, *, rtol: float = 1e-6, progress: Any = None,
                    falsify: bool = True, degree: Any = "auto", method: str = "auto",
                    order: int | None = None, time_limit: float | None = None,
                    max_calls: int = CERTIFY_CALLS) -> MaxHResult:
    """The largest ``h`` certified for a pointwise family (each claim at its own ``h``).

    Parameters
    ----------
    gs : GraphSet
        With a sampled-data (``"zoh"``) agent, not yet bound to an ``h``.
    rtol : float
        Relative width at which the bisection stops.
    progress : callable, optional
        Called with a :class:`SearchStep` after each certify call.
    falsify, degree, method, order : optional
        Passed to :func:`lmicons.certify` at each ``h``.
    time_limit : float, optional
        Seconds (default None: the budget counts certify calls).
    max_calls : int
        Certify calls at most (:data:`CERTIFY_CALLS`).

    Returns
    -------
    MaxHResult
        ``pointwise=True``: ``h_lo`` certified at ``h_lo`` alone (DT-only switching),
        ``h_fals`` disproved at ``h_fals`` (the lowest checked counterexample found: a single
        mode's crossing, or a switching cycle at a bisection point).

    Examples
    --------
    >>> from lmicons import Agent
    >>> gs = GraphSet.example("path-3").with_agent(
    ...     Agent.double_integrator(1, 1, discretization="zoh"))
    >>> r = max_h_pointwise(gs, rtol=1e-4)
    >>> r.verdict.name, r.pointwise, round(r.h_lo, 3), round(r.h_fals, 4)
    ('CERTIFIED', True, 0.667, 0.6667)

    Notes
    -----
    About ``log2(1/rtol)`` certify calls below the single modes' crossing (each as costly as
    :func:`lmicons.certify` on a set of dimension ``(n - 1) p``), within ``max_calls``.
    """
    from .certify import certify  # noqa: PLC0415 - certify imports this module's caller

    t0 = time.perf_counter()
    mixed = mixed_delay_problem(gs)
    if mixed:
        return MaxHResult(Verdict.INCONCLUSIVE, 0.0, math.inf, "none", math.inf, None, None, 0,
                          None, (), mixed, rtol, time.perf_counter() - t0, graph_set=gs.name,
                          model=gs.model, pointwise=True)
    if not gs.pointwise:
        raise ArgumentError("max_h_pointwise is for pointwise families (sampled-data agents, "
                            "DT delays)")
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 0 < rtol < 1:
        raise ArgumentError(f"rtol must be in (0, 1), got {rtol!r}")
    deadline = Deadline(time_limit)
    steps: list[SearchStep] = []
    crossings = mode_crossings(gs)
    h_fals, cex = _single_mode_fals(gs, crossings)
    hi = float(h_fals) if h_fals is not None else min(
        (v for v in crossings.values()), default=math.inf)
    if not math.isfinite(hi):
        hi = 20.0 / max(1e-12, max(float(np.max(np.abs(np.linalg.eigvals(G))))
                                   for G in orthonormal_reduced(gs.at(Fraction(1)))))
    lo_cert: Any = None
    lo = 0.0
    calls = solves = 0
    trial = hi * (1 - rtol / 4)
    while calls < max_calls and not deadline.expired():
        hq = round_down(trial)
        if hq <= 0:
            break
        r = certify(gs.at(hq), hq, falsify=falsify, degree=degree, method=method, order=order,
                    time_limit=deadline.remaining())
        calls += 1
        solves += r.sdp_solves
        status = r.verdict.name.lower()
        walked = False
        if r.verdict is Verdict.CERTIFIED:
            lo, lo_cert = float_below(hq), r.certificate     # what is proved, rounded down
        else:
            if r.counterexample is not None and (h_fals is None or hq < h_fals):
                h_fals, cex = hq, r.counterexample
                # walk down to the cycle's own crossing (as h_fals on the Euler path): the
                # next trial goes just below it, not to the midpoint
                down = _cycle_fals(gs, tuple(r.counterexample.cycle), lo, float(hq))
                if down is not None and down[0] < h_fals:
                    h_fals, cex = down
                    walked = True
            hi = min(hi, float(hq), float(h_fals) if h_fals is not None else math.inf)
        step = SearchStep(len(steps) + 1, "pointwise", float(hq), status, None, None, lo, hi,
                          r.seconds, f"[h] certify at this h ({r.method or status})")
        steps.append(step)
        if progress is not None:
            progress(step)
        if hi <= lo or (hi - lo) <= rtol * hi:
            break
        near = hi * (1 - rtol / 4)
        trial = near if walked and near > lo else (0.5 * (lo + hi) if lo > 0 else hi * 0.5)
    verdict = Verdict.CERTIFIED if lo_cert is not None else Verdict.INCONCLUSIVE
    fals = None if h_fals is None else float_above(h_fals)
    width = None if fals is None or lo_cert is None else (fals - lo) / fals
    what = "a DT delay" if gs.lag else "sampled-data (zoh) agents"
    reason = (f"{what}: the DT maps are not of the Euler form in h, so every claim is "
              "at its own h alone (DT-only switching; no cover certificates): "
              + (f"consensus certified at h_lo = {lo:.10g}" if lo_cert is not None else
                 "no h certified")
              + (f", disproved at h_fals = {fals:.10g}" if fals is not None else "")
              + (f" (relative distance {width:.2e}); nothing is claimed about the h between "
                 "or below" if width is not None else "")
              + f"; {calls} certify call(s)")
    if fals is not None and hi < fals * (1 - 1e-12):
        reason += (f"; certify was not conclusive at h = {hi:.10g} (neither certified nor "
                   "disproved there: nothing is proved at it)")
    if deadline.hit:
        reason += deadline.note()
    # the upper end is what is proved: the checked counterexample (the bisection's own upper
    # end may be an inconclusive point, which proves nothing)
    hh = fals if fals is not None else math.inf
    return MaxHResult(verdict, lo, hh, "h_fals" if fals is not None else "none",
                      fals if fals is not None else math.inf, None, None, solves, lo_cert,
                      tuple(steps), reason, rtol, time.perf_counter() - t0, graph_set=gs.name,
                      model=gs.model, h_fals=fals, counterexample=cex,
                      kind=_kind(lo_cert), time_limited=deadline.hit, pointwise=True)


def _kind(cert: Any) -> str:
    if cert is None:
        return "cqlf"
    from .ladder_plan import certificate_rung  # noqa: PLC0415

    return certificate_rung(cert)[0]


def rates_pointwise(gs: GraphSet, hq: Fraction, *, rtol: float, max_solves: int,
                    progress: Any = None, deadline: Deadline | None = None) -> DecayRateResult:
    """The certified DT factor of a pointwise family bound to ``hq`` (no CT rate: the model
    has no CT mode); ``alpha = -ln(kappa) / 2`` per DT step.

    Examples
    --------
    >>> from lmicons import Agent
    >>> gs = GraphSet.example("path-3").with_agent(
    ...     Agent.double_integrator(1, 2, discretization="zoh")).at("1/4")
    >>> r = rates_pointwise(gs, Fraction(1, 4), rtol=1e-6, max_solves=20)
    >>> r.verdict.name, r.rho_c, r.kappa <= r.kappa_limit * (1 + 1e-6) or r.kappa
    ('CERTIFIED', 0.0, True)
    """
    from ..counterexamples.disproof import dt_mode_disproof  # noqa: PLC0415
    from ..model.bounds import analytic_bounds  # noqa: PLC0415
    from ..solvers.firstorder import make_cqlf_problem  # noqa: PLC0415
    from .candidates import cheap_candidates  # noqa: PLC0415
    from .cqlf import KappaFamily  # noqa: PLC0415
    from .engine import Engine  # noqa: PLC0415
    from .family import dt_exponent  # noqa: PLC0415

    t0 = time.perf_counter()
    mixed = mixed_delay_problem(gs)
    if mixed:
        raise ArgumentError(mixed)
    b = analytic_bounds(gs, hq)
    kap_lim = b.kappa_limit
    assert kap_lim is not None
    dis = dt_mode_disproof(gs, hq)
    hf = float(hq)
    if dis is not None:
        return DecayRateResult(Verdict.DISPROVED, hf, 0.0, 1.0, 0.0, 0.0, kap_lim, None, None,
                               None, None, 0, (), f"no consensus at h = {hq}: {dis}",
                               time.perf_counter() - t0, graph_set=gs.name, model=gs.model,
                               disproof=dis)
    lbars = list(orthonormal_reduced(gs))
    steps: list[SearchStep] = []
    fam = KappaFamily(gs, lbars, lambda: make_cqlf_problem(lbars, ct=False, dt=True),
                      limit=dt_exponent(kap_lim), base=0.0, h=hq)
    eng = Engine(fam, rtol, max_solves, steps, progress, deadline=deadline)
    for cand in cheap_candidates(gs, h=hf):
        eng.add(cand)
    eng.run()
    kc, res = eng.certificate(gs)
    seconds = time.perf_counter() - t0
    if kc is None:
        why = res.reason if res is not None else "no candidate P certifies consensus at h"
        return DecayRateResult(Verdict.INCONCLUSIVE, hf, 0.0, 1.0, 0.0, 0.0, kap_lim, None,
                               None, None, None, eng.solves, tuple(steps),
                               f"no certificate of a DT factor: {why}", seconds,
                               graph_set=gs.name, model=gs.model)
    kap = float_above(kc.kappa)
    alpha = -0.5 * math.log(kap) if 0 < kap < 1 else 0.0
    what = "a DT delay" if gs.lag else "sampled-data (zoh) agents"
    reason = (f"{what}: DT-only switching at this h, so the rate is the DT factor kappa per "
              "step (no CT mode, no CT rate); alpha = -ln(kappa)/2 per DT step")
    return DecayRateResult(Verdict.CERTIFIED, hf, 0.0, kap, alpha, 0.0, kap_lim,
                           -0.5 * math.log(kap_lim) if 0 < kap_lim < 1 else None, kc, None, kc,
                           eng.solves, tuple(steps), reason, seconds, graph_set=gs.name,
                           model=gs.model)
