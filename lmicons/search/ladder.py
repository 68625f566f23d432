"""The ladder: one driver over a list of rungs, each a certificate kind.

:func:`lmicons.max_certified_h` searches the common quadratic Lyapunov function (CQLF) and the
counterexample search's ``h_fals`` (the crossing of the best switching cycle found); where the
bracket ``[h_lo, h_fals]`` is still wide, :func:`climb_max_h` climbs the rungs
:func:`plan_ladder` lists, in order, each started from the best level certified so far (a rung
counts only when it certifies more, so the ladder never goes down). The kinds:

* ``"stochastic"`` - ``h d_max < 1`` with a spanning tree in every graph
  (:mod:`lmicons.proofs.stochastic`, ``O(m n^2)``): the first rung of every search, before the CQLF;
* ``"cqlf"`` - the CQLF (:mod:`lmicons.search.maxh`);
* ``"polytope"`` - an invariant polytope built on the cycle behind ``h_fals``
  (:mod:`lmicons.search.polytope`): when that cycle is the spectrum-maximizing product (real,
  simple and dominant leading eigenvalue), the bracket closes on the exact limit; where
  other products come close, a second build half the ladder target below the crossing
  still closes it to the target. First above the CQLF up to :data:`POLYTOPE_MAX_N` agents,
  because it is the cheapest where it applies (0.01-0.2 s on 4-6 agents, 30-60 s at 10
  agents with 900-1600 vertices, benchmarks/bench_polytope_scale.py) and its budget bounds
  what it costs where it does not (the measured rule at :data:`POLYTOPE_BUDGET`);
* ``"sos"`` - polynomial Lyapunov functions of degree ``2d`` (:mod:`lmicons.search.polynomial`)
  while the lifted size ``M = C(n - 2 + d, d)`` stays within :data:`MAX_LIFTED`;
* ``"path-complete"`` - quadratic pieces on De Bruijn graphs of order 1, 2, 3, 4
  (:mod:`lmicons.search.pathcomplete`), where they fit :data:`PC_MAX_UNKNOWNS` (Clarabel) or
  :data:`PC_MAX_EDGE_WORK` (first order); order 4 where it fits.

Budgets count work, never seconds: every SDP rung has :data:`RUNG_SOLVES` solves and the whole
``"auto"`` ladder :data:`LADDER_SOLVES`; the polytope rung has an LP and vertex budget
(:data:`POLYTOPE_BUDGET`); the size gates keep the defaults fast. A wall-clock limit is only
the caller's explicit ``time_limit`` (a :class:`lmicons.solvers.work.Deadline`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any

import numpy as np

from ..counterexamples.cycles import cycle_str
from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..proofs.exact import decimal_str, float_above, float_below
from ..proofs.lift import lifted_size
from ..results import LadderStep, MaxHResult, SearchStep, Verdict
from ..solvers.work import Deadline
from ..stages import stage
from .ladder_plan import (
    AUTO_MAX_DEGREE,
    LADDER_SOLVES,
    LADDER_TARGET,
    MAX_LIFTED,
    METHODS,
    PC_MAX_EDGE_WORK,
    PC_MAX_ORDER,
    PC_MAX_UNKNOWNS,
    POLYTOPE_BUDGET,
    POLYTOPE_MAX_N,
    REFINE_WORK,
    RUNG_SOLVES,
    Rung,
    certificate_rung,
    kind_of,
    plan_ladder,
    predicted_work,
    refine_allowance,
    rung_budget,
)
from .polynomial import Level, degree_plan, max_h_at_degree, search_at_degree

__all__ = ["LADDER_TARGET", "MAX_LIFTED", "RUNG_SOLVES", "LADDER_SOLVES", "AUTO_MAX_DEGREE",
           "PC_MAX_ORDER", "PC_MAX_UNKNOWNS", "PC_MAX_EDGE_WORK", "POLYTOPE_MAX_N",
           "POLYTOPE_BUDGET", "METHODS", "REFINE_WORK", "Rung", "plan_ladder", "rung_budget",
           "predicted_work", "refine_allowance", "climb_max_h", "climb_rates", "kind_of",
           "certificate_rung"]

# the polytope rung's second build is at half LADDER_TARGET below the crossing: useless once
# the bracket is narrower than that
_WIDE_BUILD = LADDER_TARGET / 2

#: the polytope rung's own candidate search: cycles of up to this many steps ...
CANDIDATE_MAX_LENGTH = 32
#: ... in at most this many searches (each of the counterexample search's product budget)
CANDIDATE_SEARCHES = 4
#: then the candidate's repeated block taken more or fewer times, up to this many steps
#: (:func:`lmicons.counterexamples.powers.power_variants`) ...
POWER_MAX_LENGTH = 128
#: ... the fastest few of these (at h_fals) located and checked exactly
POWER_CANDIDATES = 3


@dataclass
class _Best:
    """The best certificate so far, by kind."""

    h: float
    cert: Any
    kind: str
    order: int
    claim: float | None = None     # the solver's "no certificate of this kind above"


def climb_max_h(gs: GraphSet, r: MaxHResult, *, degree: int | str = "auto",
                method: str = "auto", order: int | None = None, upper: float, nec_up: float,
                stochastic: Any = None, target: float = LADDER_TARGET,
                max_lifted_size: int = MAX_LIFTED, rtol: float = 1e-4,
                max_solves: int = RUNG_SOLVES, ladder_solves: int = LADDER_SOLVES,
                form: str = "sos", solver: str = "auto", deadline: Deadline | None = None,
                progress: Callable[[SearchStep], None] | None = None) -> MaxHResult:
    """Climb the ladder above a quadratic :class:`lmicons.MaxHResult`.

    Parameters
    ----------
    gs : GraphSet
    r : MaxHResult
        The CQLF result (with ``h_fals`` when the counterexample search ran).
    degree, method, order
        The plan (:func:`plan_ladder`). ``"auto"``: while the bracket ``(upper - h_lo) /
        upper`` is wider than ``target`` and the ladder's solves stay within
        ``ladder_solves``; without ``h_fals`` (``upper = h_nec``) SOS and path-complete
        rungs go on only while the last one raised ``h_lo`` by more than ``target``
        (relative). Otherwise every rung of the plan, stopping early only when the bracket is
        closed to ``rtol``.
    upper : float
        Where consensus provably fails: ``h_fals``, or ``h_nec`` (rounded up).
    nec_up : float
        ``h_nec`` rounded up (proved).
    stochastic : StochasticCertificate, optional
        The stochastic rung's certificate (computed before the CQLF), if any.
    target, max_lifted_size, rtol, form
        See :func:`plan_ladder` and :func:`lmicons.search.polynomial.max_h_at_degree`.
    max_solves : int
        SDP solves per rung.
    ladder_solves : int
        SDP solves of the whole ``"auto"`` ladder: a rung starts only while some are left.
    solver : {"auto", "clarabel", "first-order"}
        For the path-complete rungs.
    deadline : Deadline, optional
        The caller's explicit time limit; none by default.
    progress : callable, optional

    Returns
    -------
    MaxHResult
        With ``ladder`` (a rung per kind and order, the stochastic rung and the CQLF first),
        ``h_lo``, ``certificate``, ``kind`` and ``degree`` of the best rung; ``h_hi`` is that
        rung's upper end; ``h_fals`` lowered when the polytope rung's cycle check is lower.

    Raises
    ------
    RuntimeError
        A certificate at or above a checked counterexample (impossible unless a check is
        wrong; never reported as a result).
    """
    from .pathcomplete import max_h_path_complete  # noqa: PLC0415
    from .polytope import max_h_polytope  # noqa: PLC0415

    rungs, auto = plan_ladder(gs, degree, method=method, order=order,
                              max_lifted_size=max_lifted_size, solver=solver)
    N = gs.dim
    steps = list(r.trace)
    best = _Best(r.h_lo if r.certificate is not None else 0.0, r.certificate, "cqlf", 1)
    pc_start = r.certificate                # the path-complete rungs start from this

    def width(h: float) -> float:
        if not math.isfinite(upper):
            return 1.0          # no proved upper end: [h_lo, inf) is the whole line
        return (upper - h) / upper if upper > 0 else 0.0

    ladder: list[LadderStep] = []
    if stochastic is not None:
        hs = float_below(stochastic.h)
        ladder.append(LadderStep("stochastic", 0, gs.m, hs, None, None, width(hs), 0, 0.0,
                                 "h d_max < 1, a spanning tree in every graph"))
        if hs > best.h * (1 + r.rtol):    # a tie goes to the CQLF (it also certifies rates)
            best = _Best(hs, stochastic, "stochastic", 0)
    proved2 = r.h_hi_proved if r.h_hi_proved_basis == "no-cqlf" else None
    ladder.append(LadderStep("cqlf", 1, N, r.h_lo if r.certificate is not None else None,
                             r.h_hi, proved2, width(best.h), r.sdp_solves,
                             r.seconds - r.falsify_seconds,
                             "CQLF" if r.certificate is not None else r.reason))
    if not (math.isfinite(upper) and upper > 0) or r.verdict is Verdict.DISPROVED:
        if best.kind == "stochastic" and r.verdict is not Verdict.DISPROVED:
            # nothing to climb towards (no proved upper end), but the stochastic rung
            # certified more than the CQLF
            return replace(r, verdict=Verdict.CERTIFIED, h_lo=best.h, certificate=best.cert,
                           degree=None, kind="stochastic", ladder=tuple(ladder),
                           h_hi=upper, h_hi_basis="h_nec", h_hi_proved=nec_up,
                           h_hi_proved_basis="h_nec", no_cqlf_check=None,
                           reason=_reason(r, best, None, 1.0))
        return r
    t0 = time.perf_counter()
    solves = 0
    cex = r.counterexample
    prev = best.h
    sdp_rungs = 0
    ran = 0                                 # rungs run (a method asked for runs at least one)
    goal = r.rtol                           # the caller's target width of the bracket
    allowance, spent = refine_allowance(gs), 0.0
    for rung in rungs:
        if width(best.h) <= (goal if auto else rtol) and (ran or method == "auto"):
            break
        if (auto and rung.kind != "polytope" and sdp_rungs and r.h_fals is None
                and best.h - prev <= target * best.h):
            break  # no h_fals to aim at, and the last rung gained little
        skip = rung.skip
        if skip is None and rung.kind != "polytope" and (
                (auto and solves >= ladder_solves) or max_solves == 0):
            skip = f"the ladder's work budget of {ladder_solves} SDP solves is spent"
        if skip is None and deadline is not None and deadline.expired():
            skip = "the time limit is spent"
        if skip is None and rung.kind == "polytope":
            skip = _polytope_skip(cex)
        budget = (max_solves if not auto else
                  min(rung_budget(rung, gs, max_solves), ladder_solves - solves))
        if skip is None and auto and width(best.h) <= target:
            # below the target: only while the rung's predicted work fits what is left of
            # the refinement allowance (the stop rule, docs/DESIGN.md)
            builds = 1 if width(best.h) <= _WIDE_BUILD else 2
            work = predicted_work(rung, gs, budget, builds)
            if spent + work > allowance:
                skip = (f"the bracket is within the target {target:g}, and the rung's "
                        f"predicted work {work:.3g} exceeds what is left of the refinement "
                        f"allowance ({allowance - spent:.3g} of {allowance:.3g} units)")
            else:
                spent += work
        if skip is not None:
            ladder.append(LadderStep(rung.kind, rung.order, rung.size, None, None, None,
                                     width(best.h), 0, 0.0, f"skipped: {skip}"))
            if rung.skip is None and rung.kind != "polytope" and "allowance" not in skip:
                break      # the work budget or the time limit is spent: nothing more runs
            continue       # a size gate or an unsuitable cycle: the next kind may still run
        ran += 1
        with stage(f"ladder: {rung.label}"):
            if rung.kind == "polytope":
                t1 = time.perf_counter()
                cex = _deeper_candidate(gs, cex, best.h, goal, r.certificate)
                res = max_h_polytope(gs, cex.cycle, None, rtol=min(max(goal, 1e-9), 1e-6),
                                     above=best.h, **POLYTOPE_BUDGET)
                lps = sum(getattr(a, "lps", 0) for a in res.attempts)
                got = None if res.certificate is None else float_below(res.certificate.h)
                if res.counterexample is not None and res.counterexample.h < cex.h:
                    cex = res.counterexample      # the candidate's own crossing, checked exactly
                if got is not None and got > best.h:
                    best = _Best(got, res.certificate, "polytope", 0)
                upper = min(upper, float_above(cex.h))
                ladder.append(LadderStep("polytope", len(cex.cycle),
                                         0 if res.certificate is None else
                                         len(res.certificate.vertices), got, None, None,
                                         width(best.h), lps, time.perf_counter() - t1,
                                         "certified" if got is not None else res.reason))
                continue
            prev = best.h
            sdp_rungs += 1
            # below the target the rung's own search aims at the caller's goal, not the
            # coarser per-rung tolerance (the SOS and path-complete searches stop within it)
            rung_rtol = min(rtol, max(goal, 1e-6)) if auto and width(best.h) <= target \
                else rtol
            if rung.kind == "sos":
                res = max_h_at_degree(gs, rung.order, best.h, upper, rtol=rung_rtol,
                                      max_solves=budget, form=form, progress=progress,
                                      steps=steps, deadline=deadline)
                solves += res.solves
                if res.certificate is not None and float(res.certificate.h) > best.h:
                    best = _Best(res.h_lo, res.certificate, "sos", rung.order, res.h_hi)
                ladder.append(LadderStep("sos", rung.order, rung.size, res.h_lo, res.h_hi,
                                         None, width(best.h), res.solves, res.seconds,
                                         "certified" if res.certificate is not None
                                         else res.reason))
            else:
                pres = max_h_path_complete(gs, rung.order, best.h, upper, rtol=rung_rtol,
                                           max_solves=budget, solver=solver, start=pc_start,
                                           progress=progress, steps=steps, deadline=deadline)
                solves += pres.solves
                h_pc = pres.h_lo if pres.certificate is not None else None
                if pres.certificate is not None:
                    pc_start = pres.certificate
                    if h_pc > best.h:
                        best = _Best(h_pc, pres.certificate, "path-complete", rung.order,
                                     pres.h_hi)
                ladder.append(LadderStep("path-complete", rung.order, pres.nodes, h_pc,
                                         pres.h_hi, None, width(best.h), pres.solves,
                                         pres.seconds, "certified" if pres.certificate
                                         is not None else pres.reason))
    if cex is not None and best.cert is not None and Fraction(best.cert.h) >= cex.h:
        raise RuntimeError(f"internal contradiction: a checked certificate at h = "
                           f"{best.cert.h} and a checked counterexample at h = "
                           f"{cex.h} (please report this graph set)")
    seconds = r.seconds + (time.perf_counter() - t0)
    timed = bool(deadline is not None and deadline.hit)
    common = dict(ladder=tuple(ladder), trace=tuple(steps), sdp_solves=r.sdp_solves + solves,
                  seconds=seconds, time_limited=r.time_limited or timed)
    if cex is not r.counterexample:
        h_fals = float_above(cex.h)
        common.update(counterexample=cex, h_fals=h_fals)
    if best.kind == "cqlf":
        if cex is not r.counterexample:
            common["reason"] = r.reason + (f"; the polytope rung's cycle {cycle_str(cex.cycle)} "
                                           f"diverges from h = {decimal_str(cex.h, up=True)}: "
                                           f"h_fals lowered")
        return replace(r, **common)
    if best.claim is not None:
        hi, basis = best.claim, "solver"
    else:
        hi, basis = upper, "h_fals" if cex is not None and upper == float_above(cex.h) \
            else "h_nec"
    return replace(r, verdict=Verdict.CERTIFIED, h_lo=best.h, certificate=best.cert,
                   degree=_degree(best), kind=best.kind, h_hi=hi, h_hi_basis=basis,
                   h_hi_proved=nec_up, h_hi_proved_basis="h_nec", no_cqlf_check=None,
                   reason=_reason(r, best, cex, width(best.h)), **common)


def _deeper_candidate(gs: GraphSet, cex: Any, lo: float, rtol: float, cert: Any) -> Any:
    """The polytope rung's candidate: the counterexample search's cycle, or a better one that
    a deeper search (cycles of up to :data:`CANDIDATE_MAX_LENGTH` steps, at most
    :data:`CANDIDATE_SEARCHES` searches of the usual product budget) finds diverging below
    it - checked exactly, so it also lowers ``h_fals``. A polytope grown from a cycle that is
    not the spectrum-maximizing one cannot close; on rings the fastest cycles are often longer
    than the first search's 16 steps (a 5-agent weighted ring with one digraph: 20 steps,
    0.5% below the 14-step cycle's crossing)."""
    from ..counterexamples.hfals import smallest_falsified_h  # noqa: PLC0415

    norm = cert.P_orthonormal() if hasattr(cert, "P_orthonormal") else "auto"
    lo_q = min(Fraction(lo), Fraction(cex.h) * (1 - Fraction(1, 10**9))) if lo > 0 else \
        Fraction(cex.h) / 2
    try:
        res = smallest_falsified_h(gs, lo_q, cex.h, rtol=max(rtol, 1e-12),
                                   max_searches=CANDIDATE_SEARCHES,
                                   max_length=CANDIDATE_MAX_LENGTH, norm=norm)
    except ArgumentError:
        return cex
    better = res.counterexample
    if better is None or not better.h < cex.h:
        better = cex
    return _longer_powers(gs, better)


def _longer_powers(gs: GraphSet, cex: Any) -> Any:
    """The candidate with its repeated block taken more (or fewer) times, when that cycle
    diverges at a smaller ``h`` (checked exactly): the fastest cycle is often a block
    repeated more often than the searched length allows
    (:mod:`lmicons.counterexamples.powers`; a 5-agent double-integrator pair: 35 steps
    ``G1 (G1 G2)^17``, whose polytope closes the bracket to 5e-7, where the 32-step search
    found ``G1 (G1 G2)^15``)."""
    from ..counterexamples.powers import power_variants  # noqa: PLC0415
    from .invariant_polytope import _float_lrat, cycle_crossing  # noqa: PLC0415
    from .polytope import _counterexample_above  # noqa: PLC0415

    if any(step[0] != "DT" for step in cex.cycle):
        return cex
    names = list(gs.graph_names)
    word = [names.index(step[1]) for step in cex.cycle]
    h = float(cex.h)
    N = gs.dim
    letters = [np.eye(N) - h * L for L in _float_lrat(gs)]
    best = cex
    tried = 0
    for g, w in power_variants(letters, word, max_length=POWER_MAX_LENGTH):
        if g <= 1 or tried >= POWER_CANDIDATES:
            break              # below 1 at h_fals: no crossing below it
        if len(w) == len(word):
            continue           # the candidate itself (a rotation of it)
        tried += 1
        steps = tuple(("DT", names[i]) for i in w)
        hc = cycle_crossing(gs, steps, hi=h)
        if hc is None:
            continue
        c = _counterexample_above(gs, steps, hc)
        if c is not None and c.h < best.h:
            best = c
    return best


def _polytope_skip(cex: Any) -> str | None:
    """Why the polytope rung cannot run on the counterexample search's cycle (or None)."""
    if cex is None:
        return "no cycle named the candidate (no h_fals)"
    if any(step[0] != "DT" for step in cex.cycle):
        return "the cycle behind h_fals has CT steps (the polytope is built on DT maps)"
    return None


def _degree(best: _Best) -> int | None:
    return {"sos": 2 * best.order, "path-complete": 2, "cqlf": 2}.get(best.kind)


def _what(best: _Best) -> str:
    c = best.cert
    if best.kind == "sos":
        return (f"a polynomial Lyapunov function of degree {2 * best.order} (exact SOS "
                "certificate)")
    if best.kind == "path-complete":
        return (f"a path-complete Lyapunov function ({len(c.pieces)} quadratic pieces on the "
                f"De Bruijn graph of order {best.order})")
    if best.kind == "polytope":
        what = ("a balanced complex polytope" if type(c).__name__.startswith("Complex")
                else "an invariant polytope")
        return (f"{what} ({len(c.vertices)} vertices; its norm contracts every DT map by "
                f"lambda = {decimal_str(c.lam, up=True)})")
    return "the stochastic bound (h d_max < 1, a spanning tree in every graph)"


def _reason(r: MaxHResult, best: _Best, cex: Any, width: float) -> str:
    """The reason of a max-h result whose best certificate is not the CQLF."""
    lo_text = decimal_str(best.cert.h, up=False)
    parts = [f"h_lo proved exactly by {_what(best)}; every h in (0, h_lo]"]
    if r.certificate is not None:
        q = f"CQLF: certified up to {decimal_str(r.certificate.h, up=False)}"
        if r.h_hi_proved_basis == "no-cqlf":
            q += f", no CQLF for h >= {decimal_str(r.h_hi_proved, up=True)} (proved)"
        parts.append(q)
    if best.claim is not None:
        parts.append("h_hi: Clarabel finds no certificate of this kind and order there (a "
                     "solver claim about the method, not about consensus)")
    if cex is not None:
        parts.append(f"h_fals = {decimal_str(cex.h, up=True)}: the cycle "
                     f"{cycle_str(cex.cycle)} does not converge there "
                     f"({cex.evidence.method}), so the true limit lies in "
                     f"[{lo_text}, {decimal_str(cex.h, up=True)}] (relative width "
                     f"{width:.1e})")
    else:
        parts.append(f"consensus itself may hold up to h_nec = {r.h_nec:.10g}")
    for mark in ("the counterexample search stopped", "the counterexample search's work"):
        stop = r.reason.find(mark)
        if stop >= 0:   # keep what the counterexample search said of its budget
            end = r.reason.find(";", stop)
            parts.append(r.reason[stop:] if end < 0 else r.reason[stop:end])
    return "; ".join(parts)


def climb_rates(gs: GraphSet, r: Any, *, degree: int | str, target: float = LADDER_TARGET,
                max_lifted_size: int = MAX_LIFTED, rtol: float = 1e-4,
                max_solves: int = RUNG_SOLVES, ladder_solves: int = LADDER_SOLVES,
                form: str = "sos", deadline: Deadline | None = None,
                progress: Callable[[SearchStep], None] | None = None) -> Any:
    """Improve the rates of a quadratic :class:`lmicons.DecayRateResult` with polynomial ``V``.

    For each of ``rho_c``, ``kappa`` and ``alpha``: degrees 4, 6, ... (``"auto"``: while the
    rate is more than ``target`` (relative) below its mode-wise limit and the lifted size is
    within ``max_lifted_size``, within ``ladder_solves`` SDP solves in all; an integer: every
    degree up to it). Rates keep the quadratic
    units (``|y| ~ exp(-rho_c t_c) kappa^(t_d / 2)``), so the rungs compare directly.

    Returns
    -------
    DecayRateResult
    """
    if r.verdict is Verdict.DISPROVED:
        return r
    dmax, auto = degree_plan(degree)
    h = Fraction(r.certificate.h) if r.certificate is not None else None
    if h is None:
        return r
    N = gs.dim
    steps = list(r.trace)
    solves = 0
    t0 = time.perf_counter()
    kap_lim = -0.5 * math.log(r.kappa_limit) if 0 < r.kappa_limit < 1 else 50.0
    got = {"rho_c": (r.rho_c, r.rho_c_certificate, r.rho_c_limit),
           "kappa": (-0.5 * math.log(r.kappa) if 0 < r.kappa < 1 else 0.0,
                     r.kappa_certificate, kap_lim),
           "alpha": (r.alpha, r.certificate,
                     r.alpha_limit if r.alpha_limit is not None else r.rho_c_limit)}
    notes = []
    for kind, (lo, cert, lim) in list(got.items()):
        if not (lim > 0 and math.isfinite(lim)):
            continue
        for d in range(2, dmax + 1):
            size = lifted_size(N, d)
            if auto and ((lim - lo) <= target * lim or size > max_lifted_size
                         or solves >= ladder_solves):
                break
            if not auto and (lim - lo) <= rtol * lim:
                break
            if deadline is not None and deadline.expired():
                break
            budget = min(max_solves, ladder_solves - solves) if auto else max_solves
            res = search_at_degree(gs, d, Level(kind, h), lo, lim, rtol=rtol,
                                   max_solves=budget, form=form, progress=progress,
                                   steps=steps, deadline=deadline)
            solves += res.solves
            if res.certificate is not None and res.h_lo is not None and res.h_lo > lo:
                lo, cert = res.h_lo, res.certificate
                notes.append(f"{kind} raised by a degree-{res.degree} V")
        got[kind] = (lo, cert, lim)
    rho, rcert, _ = got["rho_c"]
    kexp, kcert, _ = got["kappa"]
    alpha, acert, _ = got["alpha"]
    rho_f = float_below(rcert.rho_c) if rcert is not None else r.rho_c
    kap_f = float_above(kcert.kappa) if kcert is not None else r.kappa
    alpha_f = acert.alpha if acert is not None else r.alpha
    reason = r.reason + ("; " + ", ".join(notes) if notes else
                         "; higher degrees did not improve the rates")
    return replace(r, rho_c=rho_f, kappa=kap_f, alpha=alpha_f, certificate=acert,
                   rho_c_certificate=rcert, kappa_certificate=kcert,
                   sdp_solves=r.sdp_solves + solves, trace=tuple(steps),
                   seconds=r.seconds + time.perf_counter() - t0, reason=reason)
