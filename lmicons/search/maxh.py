"""The largest certified ``h``: :func:`max_certified_h` (the rates at one ``h`` are
:func:`lmicons.search.rates.max_decay_rate`).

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
solver says, nothing is *certified* until :func:`lmicons.proofs.verify.verify_lmis` proves the
rounded rational certificate exactly.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from fractions import Fraction
from typing import Any

from ..counterexamples.cycles import check_cycle, cycle_str
from ..counterexamples.disproof import ct_mode_disproof
from ..counterexamples.falsify import smallest_falsified_h
from ..errors import ArgumentError
from ..model.bounds import analytic_bounds
from ..model.graphs import GraphSet
from ..model.sector import Sector, as_sector, linear_text
from ..proofs.counterexample import Counterexample
from ..proofs.exact import decimal_str, float_above
from ..proofs.stochastic import stochastic_certificate
from ..results import MaxHResult, SearchStep, Verdict
from ..solvers.polylmi import FORMS
from ..solvers.work import Deadline, pinned
from .candidates import Candidate, cheap_candidates, own_h, own_rates
from .dualproof import dual_h_bound, prove_no_cqlf
from .engine import check_budget, check_rtol
from .ladder import climb_max_h, plan_ladder
from .polynomial import degree_plan, sector_degree
from .protocol import at_gain_max_h, wrap_counterexample
from .quadratic import max_h_cqlf
from .sector import max_h_sprocedure

__all__ = ["max_certified_h", "own_h", "own_rates", "cheap_candidates", "Candidate",
           "dual_h_bound", "prove_no_cqlf"]

Progress = Callable[[SearchStep], None]


@pinned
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
    time_limit: float | None = None,
    method: str = "auto",
    order: int | None = None,
    dwell: object = None,
) -> MaxHResult:
    """The largest sampling period with an exact certificate, bracketed.

    On directed sets first the stochastic bound (``h d_max < 1``), then the common quadratic
    Lyapunov function (CQLF) search and the counterexample search (``h_fals``: the crossing of
    the best switching cycle found), then, where the bracket is still wide, the ladder of
    :mod:`lmicons.search.ladder`: an invariant polytope on the cycle behind ``h_fals`` (the exact
    limit when that cycle is the spectrum-maximizing product), polynomial Lyapunov functions
    of degree 4, 6, 8 with SOS certificates while their lifted size fits, and path-complete
    Lyapunov functions (quadratic pieces on De Bruijn graphs of order 1 to 4) where those
    fit; each rung starts from the best level below it, so the ladder never goes down.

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
        :func:`lmicons.counterexamples.falsify.smallest_falsified_h` between ``h_lo`` and ``h_nec``.
        When ``h_lo`` reaches ``h_nec`` this is one rigorous single-mode check (no search).
    falsify_options : mapping, optional
        Passed to :func:`lmicons.counterexamples.falsify.smallest_falsified_h` (``rtol`` default
        1e-3, ``max_searches`` 12, and the search's ``max_length`` default 16, ``taus``, ...). The
        pruning norm defaults to the certificate's ``P``.
    degree : "auto" or even int
        Degree of the Lyapunov function. ``2``: the CQLF only. ``"auto"`` (default): the
        ladder (see ``method``) while the bracket ``[h_lo, h_fals]`` (or ``[h_lo, h_nec]``) is
        wider than ``degree_options["target"]`` (default 5e-3), within its size gates (SOS:
        the lifted size ``M = C(n - 2 + d, d)`` within ``degree_options["max_lifted_size"]``,
        default 35: degree 8 up to 5 agents, 6 up to 6, 4 up to 8) and its work budget. An
        integer ``D``: every SOS degree up to ``D``, whatever the size (``method="sos"``).
    degree_options : mapping, optional
        ``target``, ``max_lifted_size``, ``ladder_solves`` (SDP solves of the whole
        ``"auto"`` ladder above the CQLF, default :data:`lmicons.search.ladder.LADDER_SOLVES`),
        ``rtol`` (per rung, default 1e-4), ``max_solves`` (per rung, default 12), ``form``
        (``"sos"``, default, or ``"plain"``).
    sector : Sector, pair or "G1,G2", optional
        Bracket the limit for every odd coupling ``f`` in the sector (the paper's nonlinear
        protocol, :func:`lmicons.search.sector.max_h_sprocedure`): ``h_lo`` by an
        S-procedure certificate (undirected sets: the exact limit, no SDP), ``h_fals`` and
        ``h_nec`` for ``f = gamma2 z``, Corollary 1's bound as ``paper_bound``.
    solver : {"auto", "clarabel", "first-order"}
        The SDP seam: Clarabel (interior point) below ``n = FO_CROSSOVER`` agents, the
        first-order solver of :mod:`lmicons.solvers.firstorder` from there on (``"auto"``), or
        one of them forced.
    method : {"auto", "cqlf", "sos", "path-complete", "polytope"}
        Which kinds the ladder climbs (:func:`lmicons.search.ladder.plan_ladder`): ``"auto"``
        (default) all of them, cheapest first, within size gates and the work budget; one
        kind: that kind alone (SOS up to ``degree``, path-complete up to ``order``, whatever
        the size); ``"cqlf"``: none (as ``degree=2``).
    order : int, optional
        Highest De Bruijn order of the path-complete rungs (default
        :data:`lmicons.search.ladder.PC_MAX_ORDER`, 4).
    dwell : Dwell, int or mapping, optional
        Switching with dwell times instead (an int is the DT dwell ``K``):
        :func:`lmicons.search.dwell.max_h_dwell` (``falsify_options`` go to its cycle search).
    time_limit : float, optional
        Seconds of wall-clock time; no search starts a new step after it (the best proved
        results so far are returned, with ``time_limited=True`` and a note in the reason).
        Default None: every budget counts work (solves, iterations, cycles examined), so the
        same input gives the same result on every machine and under any load. Not used by a
        proper sector's S-procedure search or by ``dwell=`` (their budgets count solves).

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
    if dwell is not None:
        from .dwell import max_h_dwell  # noqa: PLC0415 - no cycle

        # one answer per question: the arbitrary-switching answer proves every dwell
        arb = max_certified_h(gs, rtol=rtol, max_solves=max_solves, progress=progress,
                              time_limit=time_limit)
        return max_h_dwell(gs, dwell, rtol=max(rtol, 1e-6), max_solves=max_solves,
                           falsify=falsify, falsify_options=falsify_options, progress=progress,
                           best_arbitrary=arb.certificate)
    t0 = time.perf_counter()
    deadline = Deadline(time_limit)
    rtol = check_rtol(rtol)
    check_budget(max_solves)
    if falsify_options is not None and not isinstance(falsify_options, Mapping):
        raise ArgumentError(f"falsify_options must be a mapping, got "
                            f"{type(falsify_options).__name__}")
    for key in ("max_length", "max_searches", "max_level", "max_checks"):
        v = (falsify_options or {}).get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            raise ArgumentError(f"falsify_options[{key!r}] must be an integer >= 1, got {v!r}")
    sec = None if sector is None else as_sector(sector)
    if sec is not None:
        sector_degree(degree, sector)
        if max_solves < 1:
            raise ArgumentError(f"max_solves must be an integer >= 1, got {max_solves!r}")
        if sec.is_linear:
            # the linear protocol at gamma h, its whole ladder; every level divided by gamma
            return at_gain_max_h(max_certified_h(
                gs, rtol=rtol, max_solves=max_solves, progress=progress, falsify=falsify,
                falsify_options=falsify_options, degree=degree, degree_options=degree_options,
                solver=solver, method=method, order=order, time_limit=time_limit), sec)
        # the S-procedure family; counterexamples may use the gain gamma2
        r, nec_lin = max_h_sprocedure(gs, sec, rtol=rtol, max_solves=max_solves,
                                      progress=progress, method=method)
        if not falsify or r.verdict is Verdict.DISPROVED:
            return r
        return _with_falsification(gs, r, t0, dict(falsify_options or {}), nec_lin,
                                   sector=sec)
    dopts = _degree_options(degree, degree_options)
    plan_ladder(gs, degree, method=method, order=order)          # one-line errors up front
    climbs = method != "cqlf" and not (method == "auto" and degree_plan(degree) == (1, False))
    bud = (falsify_options or {}).get("budget")
    if bud is not None and (isinstance(bud, bool) or not isinstance(bud, (int, float))
                            or not bud > 0):
        raise ArgumentError(f"falsify_options['budget'] must be a positive number of seconds "
                            f"or None, got {bud!r}")
    b = analytic_bounds(gs)
    steps: list[SearchStep] = []

    def finish(r: MaxHResult) -> MaxHResult:
        if falsify:
            fopts = dict(falsify_options or {})
            if deadline.at is not None and "time_limit" not in fopts and "budget" not in fopts:
                fopts["time_limit"] = deadline.remaining()
            r = _with_falsification(gs, r, t0, fopts, nec_up, progress)
        closed = r.certificate is not None and r.gap <= rtol and r.h_hi_basis == "h_nec"
        if climbs and (stochastic is not None or not (max_solves == 0 or closed)):
            # (when the CQLF reaches h_nec there is nothing above it to certify)
            upper = r.h_fals if r.h_fals is not None else nec_up
            if max_solves == 0:              # no SDP at all: only the LP and exact rungs
                dopts["ladder_solves"] = dopts["max_solves"] = 0
            r = climb_max_h(gs, r, degree=degree, method=method, order=order, upper=upper,
                            nec_up=nec_up, stochastic=stochastic, solver=solver,
                            progress=progress, deadline=deadline, **dopts)
        if deadline.hit:
            r = replace(r, time_limited=True, reason=r.reason + deadline.note())
        return r

    nod = ct_mode_disproof(gs)
    if nod is not None:
        return MaxHResult(Verdict.DISPROVED, 0.0, 0.0, "none", 0.0, None, None, 0, None, (),
                          f"no h > 0 works: {nod}", rtol, time.perf_counter() - t0,
                          graph_set=gs.name, disproof=nod)
    if solver not in ("auto", "clarabel", "first-order"):
        raise ArgumentError(f"solver must be 'auto', 'clarabel' or 'first-order', got {solver!r}")
    # the first rung of every directed search: the stochastic bound, O(m n^2); where it
    # reaches h_nec there is nothing left for an SDP to certify
    stochastic = None
    if climbs and method == "auto" and not gs.undirected:
        stochastic, _ = stochastic_certificate(gs)
    cqlf_solves = max_solves
    if stochastic is not None and float(stochastic.h) >= b.h_nec * (1 - 0.5 * rtol):
        cqlf_solves = 0
    nec_up, r = max_h_cqlf(gs, rtol=rtol, max_solves=cqlf_solves, solver=solver,
                           progress=progress, steps=steps, deadline=deadline, bounds=b, t0=t0)
    return r if r.verdict is Verdict.DISPROVED else finish(r)


def _degree_options(degree: int | str, options: Mapping[str, Any] | None) -> dict[str, Any]:
    """Validate ``degree`` and ``degree_options`` up front (one-line errors)."""
    degree_plan(degree)
    if options is not None and not isinstance(options, Mapping):
        raise ArgumentError(f"degree_options must be a mapping, got {type(options).__name__}")
    out = dict(options or {})
    if "time_budget" in out:
        raise ArgumentError("degree_options['time_budget'] (seconds) is gone: the ladder's "
                            "budget counts SDP solves (degree_options['ladder_solves']); pass "
                            "time_limit= for a wall-clock limit")
    known = {"target", "max_lifted_size", "rtol", "max_solves", "form", "ladder_solves"}
    unknown = sorted(set(out) - known)
    if unknown:
        raise ArgumentError(f"degree_options: unknown key(s) {', '.join(unknown)} "
                            f"(known: {', '.join(sorted(known))})")
    for key in ("target", "rtol"):
        if key in out:
            v = out[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v < 1:
                raise ArgumentError(f"degree_options[{key!r}] must be in (0, 1), got {v!r}")
    for key in ("max_lifted_size", "max_solves", "ladder_solves"):
        if key in out:
            v = out[key]
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ArgumentError(f"degree_options[{key!r}] must be an integer >= 1, "
                                    f"got {v!r}")
    if "form" in out and out["form"] not in FORMS:
        raise ArgumentError(f"degree_options['form'] must be one of {FORMS}, got {out['form']!r}")
    return out


# The counterexample search after the CQLF bracket: cycles of up to _FALSIFY_MAX_LENGTH steps;
# its budgets count work (lmicons.counterexamples.hfals: searches, products per search scaled with
# n, checks), never seconds, unless falsify_options["time_limit"] (or the deprecated "budget") asks
# for it.
_FALSIFY_MAX_LENGTH = 16


def _with_falsification(gs: GraphSet, r: MaxHResult, t0: float,
                        options: dict[str, Any], nec_up: float | Fraction,
                        progress: Progress | None = None, sector: Sector | None = None
                        ) -> MaxHResult:
    """Add ``h_fals`` (a checked counterexample) to a max-h result; ``nec_up`` is the
    proved upper bound of the linear ``h_nec`` (a single DT mode fails there). ``h_fals`` is
    the crossing of the best cycle found (:func:`lmicons.smallest_falsified_h`).

    For a sector the counterexample may use the gain ``gamma2`` (``f(z) = gamma2 z`` is in
    the class): the linear search runs at ``gamma2 h`` and its cycle is translated back
    (:func:`lmicons.search.protocol.wrap_counterexample`); on an undirected set the closed form is
    the limit, and one single-mode check at ``nec_up`` settles ``h_fals``."""
    t1 = time.perf_counter()
    g = Fraction(1) if sector is None else sector.gamma2
    top = nec_up
    if not (math.isfinite(top) and top > 0):
        return r
    hi = Fraction(top)
    lo = g * Fraction(r.certificate.h) if r.certificate is not None else hi * Fraction(1, 10**6)
    if lo >= hi:
        lo = hi * (1 - Fraction(1, 10**12))
    options.setdefault("max_length", _FALSIFY_MAX_LENGTH)
    if "norm" not in options and r.certificate is not None:
        options["norm"] = r.certificate.P_orthonormal()
    fsteps: list[SearchStep] = []

    def report(run: Any, best: Any) -> None:
        top = float_above(best.h / g) if best is not None else float(hi / g)
        status = "disproved" if run.beats_lower else "inconclusive"
        step = SearchStep(len(r.trace) + len(fsteps) + 1, "falsify", float(run.h / g), status,
                          None, None, r.h_lo, top, run.seconds,
                          f"[h_fals] {run.products} products, cycles of up to "
                          f"{run.searched_length} steps; best checked h_fals {top:.10g}")
        fsteps.append(step)
        if progress is not None:
            progress(step)

    if sector is not None and gs.undirected:
        cex, runs, products, cut, settled = None, (), 0, "", ""
        for name in gs.graph_names:
            c = check_cycle(gs, hi, [("DT", name)])
            if c.valid:
                cex = Counterexample(gs, hi, (("DT", name),), c)
                break
        limited = False
    else:
        res = smallest_falsified_h(gs, lo, hi, progress=report, **options)
        cex, runs, products, limited = res.counterexample, res.runs, res.products, \
            res.time_limited
        cut = ("; the time limit cut the counterexample search (the best checked h_fals so "
               "far is reported; it depends on the machine)" if limited else "")
        settled = (f"; no cycle of up to {res.settled_length} steps grows faster at h_fals"
                   if res.settled else "")
    secs = time.perf_counter() - t1
    below = "h_nec" if sector is None else "h_nec / gamma2"
    if cex is None:
        note = (f"; no counterexample found below {below} ({len(runs)} searches, "
                f"{products} products examined)") + cut
        return replace(r, reason=r.reason + note, falsify_searches=len(runs),
                       trace=r.trace + tuple(fsteps),
                       falsify_products=products, falsify_seconds=secs,
                       time_limited=r.time_limited or limited,
                       seconds=time.perf_counter() - t0)
    shown = cex if sector is None else wrap_counterexample(cex, sector, g)
    assert shown is not None
    h_fals = float_above(shown.h)
    gap = (h_fals - r.h_lo) / h_fals
    lo_text = decimal_str(r.certificate.h if r.certificate is not None else r.h_lo, up=False)
    up_text = decimal_str(shown.h, up=True)
    if sector is None:
        what, where = f"the cycle {cycle_str(cex.cycle)}", "the true limit"
    else:
        what = f"with f(z) = {linear_text(g)} the cycle {cycle_str(shown.cycle)}"
        where = "the true limit for the sector"
    note = (f"; h_fals = {up_text}: {what} does not converge there ({cex.evidence.method}), "
            f"so {where} lies in [{lo_text}, {up_text}] (relative width {gap:.1e})"
            ) + settled + cut
    return replace(r, reason=r.reason + note, h_fals=h_fals, counterexample=shown,
                   trace=r.trace + tuple(fsteps),
                   falsify_searches=len(runs), falsify_products=products,
                   falsify_seconds=secs, seconds=time.perf_counter() - t0,
                   time_limited=r.time_limited or limited)
