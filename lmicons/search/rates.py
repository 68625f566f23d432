"""The best certified decay rates at ``h``: :func:`max_decay_rate`.

Three searches share their candidates (:mod:`lmicons.search.engine`, the families of
:mod:`lmicons.search.cqlf`): the largest CT rate ``rho_c`` (with consensus, ``kappa = 1``), the
smallest DT factor ``kappa`` (with ``rho_c = 0``), and the largest combined rate ``alpha =
min(rho_c, -ln(kappa)/2)`` certified by one ``P``; then every other kind that certifies
consensus at ``h`` (:mod:`lmicons.search.rate_kinds`: polytope norms give the DT factor
``lambda`` and the CT rate ``(1 - lambda)/h``, path-complete certificates their DT factor), so
that the rate answer is never INCONCLUSIVE where :func:`lmicons.certify` is CERTIFIED, and
polynomial ``V`` of higher degrees where asked (:func:`lmicons.search.ladder.climb_rates`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from fractions import Fraction
from typing import Any

from ..counterexamples.disproof import ct_mode_disproof, dt_mode_disproof
from ..errors import ArgumentError
from ..model.bounds import analytic_bounds
from ..model.graphs import GraphSet
from ..model.network import with_model
from ..model.sector import as_sector
from ..model.subspace import orthonormal_reduced
from ..proofs.exact import float_above, float_below, to_level
from ..results import DecayRateResult, SearchStep, Verdict
from ..solvers.firstorder import make_cqlf_problem
from ..solvers.lmi import CQLFProblem
from ..solvers.work import Deadline, ambient_time_limit, pinned
from ..stages import stage
from .candidates import cheap_candidates
from .cqlf import AlphaFamily, KappaFamily, RhoFamily
from .engine import Engine, Family, check_budget, check_rtol, dt_exponent
from .ladder import METHODS, PC_MAX_ORDER, RUNG_SOLVES, climb_rates
from .maxh import _degree_options
from .polynomial import degree_plan, sector_degree
from .protocol import at_gain_rates
from .quadratic import cqlf_gate
from .rate_kinds import other_kinds, path_complete_kappa
from .sector_rates import rates_sprocedure

__all__ = ["max_decay_rate"]

Progress = Callable[[SearchStep], None]


@pinned
@ambient_time_limit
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
    method: str = "auto",
    order: int | None = None,
    time_limit: float | None = None,
    agent: object = None,
    delay: object = None,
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
        the lifted size is within budget (as in :func:`max_certified_h`). The default differs
        from :func:`max_certified_h`'s on purpose: the rates' SOS ladder runs three searches
        per degree and costs minutes where the quadratic one takes a second (measured on
        directed-switching-pair at h = 0.5, shared 2-core machine: 0.14 s with degree 2,
        128 s with "auto"). Rates keep the
        quadratic units (``|y| ~ exp(-rho_c t_c) kappa^(t_d / 2)``).
    degree_options : mapping, optional
        As in :func:`max_certified_h`.
    sector : Sector, pair or "G1,G2", optional
        The best rates of ``V`` certified for every odd coupling in the sector
        (:func:`lmicons.search.sector_rates.rates_sprocedure`).
    method : {"auto", "cqlf", "sos", "path-complete", "polytope"}
        The kinds, named as in :func:`max_certified_h`: ``"auto"`` (default) the CQLF and the
        SOS degrees that ``degree`` asks for; ``"cqlf"`` the quadratic certificate only;
        ``"sos"`` the SOS degrees (``degree="auto"`` when ``degree`` is 2);
        ``"path-complete"``: also lower the DT factor with path-complete certificates of
        orders 1 to ``order`` (default 4; :func:`lmicons.min_kappa_path_complete`). They claim
        a DT factor per DT step and no CT rate, so ``rho_c`` and ``alpha`` keep their
        quadratic (or SOS) certificates and ``kappa_certificate`` may become path-complete.
        ``"polytope"``: the CQLF and a polytope norm (its ``lambda`` gives ``kappa =
        lambda^2`` and ``rho_c = (1 - lambda)/h``); ``"auto"`` tries the polytope too, where the
        quadratic rates fall short of their limits or certify nothing.
    order : int, optional
    time_limit : float, optional
        Seconds of wall-clock time (default None: the budgets count work); a result it cut
        says so in ``time_limited``.
    agent : Agent, str or mapping, optional
        The agents' dynamics (:class:`lmicons.Agent`, a preset such as
        ``"double-integrator:kp=1,kv=2"``, or the file layout): the question is answered for
        the reduced family of those agents (:func:`lmicons.model.network.with_model`).
        Default: the graph set's own agent, the single integrator when it has none.
        Sampled-data (``"zoh"``) agents have no CT mode: only the DT factor ``kappa`` is
        certified (``rho_c`` and ``alpha`` are reported as 0).
    delay : Delay, str or mapping, optional
        A DT delay (as in :func:`max_certified_h`): the DT factor of the lifted family.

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
    t0 = time.perf_counter()
    deadline = Deadline(time_limit)
    hq = to_level(h, "h")
    gs = with_model(gs, agent, h=hq, sector=sector, delay=delay)
    rtol = check_rtol(rtol)
    check_budget(max_solves)
    if gs.pointwise or gs.delay is not None:
        from .pointwise import rates_pointwise  # noqa: PLC0415 - it calls certify

        return rates_pointwise(gs, hq, rtol=rtol, max_solves=max_solves, progress=progress,
                               deadline=deadline)
    if sector is not None:
        sec = as_sector(sector)
        sector_degree(degree, sector)
        if max_solves < 1:
            raise ArgumentError(f"max_solves must be an integer >= 1, got {max_solves!r}")
        if sec.is_linear:
            # the linear protocol at gamma h; CT rates times gamma
            return at_gain_rates(max_decay_rate(
                gs, sec.gamma1 * hq, rtol=rtol, max_solves=max_solves, progress=progress,
                degree=degree, degree_options=degree_options, method=method, order=order,
                time_limit=time_limit), sec, hq)
        return rates_sprocedure(gs, hq, sec, rtol=rtol, max_solves=max_solves,
                                progress=progress, method=method)
    if method not in METHODS:
        raise ArgumentError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if method == "cqlf":            # the quadratic certificate only, as degree=2
        degree = 2
    elif method == "sos" and degree == 2:
        degree = "auto"             # the SOS degrees within the size gates
    dopts = _degree_options(degree, degree_options)
    hf = float(hq)
    with stage("analytic bounds (mode-wise limits)"):
        b = analytic_bounds(gs, hq)
    rho_lim, kap_lim, alpha_lim = b.rho_c_limit, b.kappa_limit, b.alpha_limit
    assert rho_lim is not None and kap_lim is not None
    gate = cqlf_gate(gs)
    if gate is not None:
        return DecayRateResult(Verdict.INCONCLUSIVE, hf, 0.0, 1.0, 0.0, rho_lim, kap_lim,
                               alpha_lim, None, None, None, 0, (), f"no rate certified: {gate}",
                               time.perf_counter() - t0, graph_set=gs.name,
                               paper_rates=b.paper_rates)
    with stage("mode disproofs"):
        dis = ct_mode_disproof(gs) or dt_mode_disproof(gs, hq)
    if dis is not None:
        return DecayRateResult(Verdict.DISPROVED, hf, 0.0, 1.0, 0.0, rho_lim, kap_lim, alpha_lim,
                               None, None, None, 0, (), f"no consensus at h = {hq}: {dis}",
                               time.perf_counter() - t0, graph_set=gs.name, model=gs.model,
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
    fams: list[Family] = [
        KappaFamily(gs, lbars, problem("dt"), limit=dt_exponent(kap_lim), base=0.0, h=hq),
        RhoFamily(gs, lbars, problem("ct+dt"), limit=rho_lim, base=0.0, h=hq),
        AlphaFamily(gs, lbars, problem("ct+dt"), limit=a_lim, base=0.0, h=hq),
    ]
    cands = cheap_candidates(gs, h=hf)
    engines = []
    total = 0
    for fam in fams:
        eng = Engine(fam, rtol, max_solves, steps, progress, deadline=deadline)
        with stage(f"{fam.name} search"):
            for cand in cands:
                eng.add(cand)
            eng.run()
        total += eng.solves
        cands = cands + [p.cand for p in sorted(eng.pool, key=lambda p: -p.theta)[:2]
                         if p.cand.label.startswith("SDP")]
        engines.append(eng)
    with stage("exact checks"):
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
        out = DecayRateResult(Verdict.INCONCLUSIVE, hf, rho, kap, 0.0, rho_lim, kap_lim,
                              alpha_lim, None, rc, kc, total, tuple(steps),
                              f"no quadratic certificate of a combined rate: {why}", seconds,
                              graph_set=gs.name, model=gs.model, paper_rates=b.paper_rates)
        # every other kind that certifies consensus (as certify does), and its rates
        out = other_kinds(gs, hq, out, max_solves=max_solves, method="auto", order=order,
                          deadline=deadline, progress=progress)
        if method == "path-complete" and max_solves > 0 and out.verdict is not \
                Verdict.DISPROVED:
            out = path_complete_kappa(gs, hq, out, order or PC_MAX_ORDER, rtol=dopts.get(
                "rtol", 1e-4), max_solves=dopts.get("max_solves", RUNG_SOLVES),
                progress=progress, deadline=deadline)
        if deadline.hit:
            out = replace(out, time_limited=True, reason=out.reason + deadline.note())
        return out
    reason = "every rate proved exactly by its certificate"
    if b.rates_closed_form:
        reason += ("; the mode-wise limits are the best values possible here (suprema; the "
                   "closed forms for undirected sets and single digraphs)")
    short = [name for name, got, lim in (("rho_c", rho, rho_lim), ("alpha", alpha, a_lim))
             if lim > 0 and got < lim * (1 - rtol)]
    if kc is not None and dt_exponent(kap) < dt_exponent(kap_lim) * (1 - rtol):
        short.append("kappa")
    if short:
        reason += (f"; {', '.join(short)} stayed more than rtol = {rtol:g} from the limit "
                   "(for directed switching sets the CQLF may be conservative; for a "
                   "non-diagonalizable L the supremum is not attained)")
    out = DecayRateResult(Verdict.CERTIFIED, hf, rho, kap, alpha, rho_lim, kap_lim, alpha_lim,
                          ac, rc, kc, total, tuple(steps), reason, seconds, graph_set=gs.name,
                          model=gs.model,
                          paper_rates=b.paper_rates)
    if degree_plan(degree)[0] >= 2 and max_solves > 0 and short:
        out = climb_rates(gs, out, degree=degree, progress=progress, deadline=deadline,
                          **dopts)
    if short and not b.rates_closed_form and method in ("auto", "polytope"):
        # a polytope norm may prove more than the quadratic V (both are kept per rate)
        out = other_kinds(gs, hq, out, max_solves=max_solves, method="auto", order=order,
                          deadline=deadline, progress=progress)
    if method == "path-complete" and max_solves > 0 and "kappa" in short:
        out = path_complete_kappa(gs, hq, out, order or PC_MAX_ORDER, rtol=dopts.get(
            "rtol", 1e-4), max_solves=dopts.get("max_solves", RUNG_SOLVES),
            progress=progress, deadline=deadline)
    if deadline.hit:
        out = replace(out, time_limited=True, reason=out.reason + deadline.note())
    return out
