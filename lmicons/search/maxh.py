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

import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

from ..counterexamples.disproof import ct_mode_disproof
from ..errors import ArgumentError
from ..model.bounds import analytic_bounds
from ..model.graphs import GraphSet
from ..model.network import with_model
from ..model.sector import as_sector
from ..proofs.stochastic import stochastic_certificate
from ..results import MaxHResult, SearchStep, Verdict
from ..solvers.polylmi import FORMS
from ..solvers.work import Deadline, ambient_time_limit, pinned
from ..stages import stage
from .candidates import Candidate, cheap_candidates, own_h, own_rates
from .dualproof import dual_h_bound, prove_no_cqlf
from .engine import check_budget, check_rtol
from .ladder import climb_max_h, plan_ladder
from .polynomial import degree_plan, sector_degree
from .protocol import at_gain_max_h
from .quadratic import max_h_cqlf
from .sector import max_h_sprocedure
from .upper import with_falsification as _with_falsification

__all__ = ["max_certified_h", "own_h", "own_rates", "cheap_candidates", "Candidate",
           "dual_h_bound", "prove_no_cqlf"]

Progress = Callable[[SearchStep], None]


@pinned
@ambient_time_limit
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
    agent: object = None,
    delay: object = None,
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
    agent : Agent, str or mapping, optional
        The agents' dynamics (:class:`lmicons.Agent`, a preset such as
        ``"double-integrator:kp=1,kv=2"``, or the file layout): the question is answered for
        the reduced family of those agents (:func:`lmicons.model.network.with_model`).
        Default: the graph set's own agent, the single integrator when it has none.
        Sampled-data (``"zoh"``) agents: :func:`lmicons.search.pointwise.max_h_pointwise`
        (every claim at its own ``h`` alone, DT-only switching).
    delay : Delay, str or mapping, optional
        A DT communication delay (:class:`lmicons.Delay` with ``d`` steps and ``ct`` false,
        or ``"d=2"``): DT-only switching of the lifted history ``(x(k), ..., x(k - d))``, a
        pointwise family (each claim at its own ``h``). Mixed CT/DT switching with a delay
        is not covered (the answer says so; CT delays: :func:`lmicons.max_delay`).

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
    gs = with_model(gs, agent, sector=sector, dwell=dwell, delay=delay)
    if gs.pointwise or gs.delay is not None:
        from .pointwise import max_h_pointwise  # noqa: PLC0415 - it calls certify

        return max_h_pointwise(gs, rtol=rtol, progress=progress, falsify=falsify,
                               degree=degree, method=method, order=order,
                               time_limit=time_limit)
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
    with stage("analytic bounds (h_nec)"):
        b = analytic_bounds(gs)
    steps: list[SearchStep] = []

    def finish(r: MaxHResult) -> MaxHResult:
        if falsify:
            fopts = dict(falsify_options or {})
            if deadline.at is not None and "time_limit" not in fopts and "budget" not in fopts:
                fopts["time_limit"] = deadline.remaining()
            with stage("counterexample search (h_fals)"):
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
                          graph_set=gs.name, model=gs.model, disproof=nod)
    if solver not in ("auto", "clarabel", "first-order"):
        raise ArgumentError(f"solver must be 'auto', 'clarabel' or 'first-order', got {solver!r}")
    # the first rung of every directed search: the stochastic bound, O(m n^2); where it
    # reaches h_nec there is nothing left for an SDP to certify
    stochastic = None
    if climbs and method == "auto" and not gs.undirected:
        with stage("stochastic bound"):
            stochastic, _ = stochastic_certificate(gs)
    cqlf_solves = max_solves
    if stochastic is not None and float(stochastic.h) >= b.h_nec * (1 - 0.5 * rtol):
        cqlf_solves = 0
    with stage("CQLF search"):
        nec_up, r = max_h_cqlf(gs, rtol=rtol, max_solves=cqlf_solves, solver=solver,
                               progress=progress, steps=steps, deadline=deadline, bounds=b,
                               t0=t0)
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
