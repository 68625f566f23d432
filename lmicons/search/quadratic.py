"""The CQLF searches on their own: the largest ``h`` with a common quadratic Lyapunov function
(:func:`max_h_cqlf`) and the quadratic certificate of one claim (:func:`quadratic_claim`).

They are the first rung of :func:`lmicons.max_certified_h` and of :func:`lmicons.certify`, and
what the dwell-time searches start from (the ``K = 1`` certificate); so they sit below all of
them, with no counterexample search and no ladder. Both run the one level search
(:class:`lmicons.search.engine.Engine`) over the CQLF families of :mod:`lmicons.search.cqlf`;
nothing is certified until :func:`lmicons.proofs.verify.verify_lmis` proves the rounded certificate
exactly.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from fractions import Fraction

import numpy as np

from ..counterexamples.disproof import ct_mode_disproof, h_nec_upper
from ..errors import ArgumentError
from ..model.bounds import AnalyticBounds, analytic_bounds
from ..model.graphs import GraphSet
from ..model.subspace import orthonormal_reduced
from ..proofs.exact import float_below, fraction_str
from ..proofs.jsonio import now
from ..proofs.quadratic import Certificate
from ..proofs.verify import CheckResult, verify_lmis
from ..results import MaxHResult, SearchStep, Verdict
from ..solvers.firstorder import make_cqlf_problem
from ..solvers.lmi import block_margins
from ..solvers.work import Deadline
from .candidates import Candidate, cheap_candidates, commuting_levels
from .cqlf import ClaimFamily, HFamily
from .dualproof import prove_upper
from .engine import Engine, Family, check_budget, check_rtol

__all__ = ["max_h_cqlf", "quadratic_claim", "CQLF_MAX_DIM", "cqlf_gate"]

#: Largest reduced dimension for the quadratic (CQLF) certificate: its exact check is an
#: O(k^3) computation over the rationals (measured in benchmarks/results/large_n.json: 1.5 s
#: at n = 100, 6-8 s at n = 300, 16-20 s at n = 500, so about 20 minutes at n = 2000). Above
#: it no CQLF is searched; the cheaper exact kinds (the stochastic bound) still run.
CQLF_MAX_DIM = 499


def cqlf_gate(gs: GraphSet) -> str | None:
    """Why no quadratic certificate is searched for ``gs`` (None: within the size gate).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> cqlf_gate(GraphSet.example("path-3")) is None
    True
    """
    if gs.dim <= CQLF_MAX_DIM:
        return None
    return (f"the quadratic certificate is not tried at dimension {gs.dim} (its exact check "
            f"is O(k^3) over the rationals; size gate CQLF_MAX_DIM = {CQLF_MAX_DIM})")

Progress = Callable[[SearchStep], None]

# SDP solves the quadratic search may spend on one claim
_CLAIM_SOLVES = 40     # max_certified_h's default budget: the same search, stopped earlier
# the rate search aims this far (relative) above the claim
_AIM = 2e-6
# the consensus search runs with max_certified_h's default tolerance (the same trajectory)
_SEARCH_RTOL = 1e-6


def quadratic_claim(gs: GraphSet, hq: Fraction, rq: Fraction, kq: Fraction, use_sdp: bool,
               deadline: Deadline | None = None
               ) -> tuple[Certificate | None, str, dict[str, float], str, int, np.ndarray | None,
                          CheckResult | None]:
    """The quadratic certificate of a claim ``(h, rho_c, kappa)``: closed forms, one SDP at
    the claim, then the search engine aimed at it (for consensus the very search of
    :func:`max_h_cqlf`, stopped once a candidate's own level passes ``h``).

    Returns
    -------
    tuple
        (certificate or None, reason, margins, method, SDP calls, best P, the exact check
        that proved the certificate).

    Examples
    --------
    >>> from fractions import Fraction
    >>> from lmicons import GraphSet
    >>> pair = GraphSet.example("directed-switching-pair")
    >>> cert, why, *_ = quadratic_claim(pair, Fraction(3, 4), Fraction(0), Fraction(1), True)
    >>> cert.check().valid
    True
    >>> quadratic_claim(pair, Fraction(76, 100), Fraction(0), Fraction(1), True)[0] is None
    True
    """
    gate = cqlf_gate(gs)
    if gate is not None:
        return None, gate, {}, "", 0, None, None
    lbars = list(orthonormal_reduced(gs))
    hf, rf, kf = float(hq), float(rq), float(kq)
    tried: list[tuple[Candidate, dict[str, float]]] = []
    # floating point only screens: a candidate within rounding of the boundary is still
    # sent to the exact check (P = I is exact, and may prove a claim with a 1e-20 margin)
    scale = (1.0 + max(float(np.linalg.norm(L, 2)) for L in lbars)) ** 2
    for cand in cheap_candidates(gs, h=hf):
        margins = block_margins(lbars, gs.graph_names, cand.P, h=hf, rho=rf, kappa=kf)
        tried.append((cand, margins))
        if min(margins.values()) > -1e-9 * scale or cand.claim_h is not None:
            res = verify_lmis(gs, hq, rq, kq, cand.rational(gs))
            if res.valid:
                cert = Certificate(gs, hq, rq, kq, tuple(tuple(r) for r in cand.rational(gs)),
                                   method=cand.label, created=now())
                return (cert, f"{cand.label} proved exactly: {res.reason}", margins,
                        cand.label, 0, cand.P, res)
    best_cand, best_margins = max(tried, key=lambda cm: min(cm[1].values()))
    if not use_sdp:
        return (None, "no closed-form candidate works and SDP is disabled (use_sdp=False)",
                best_margins, best_cand.label, 0, None, None)
    # 1. one well-centred SDP at the claim (P >= t I): enough far from the boundary
    # (Clarabel below the crossover size, the first-order solver above it, as in max-h)
    problem = make_cqlf_problem(lbars, ct=rq > 0, dt=True)
    label = getattr(problem, "label", "SDP (Clarabel, cvxpy)")
    out = problem.solve(h=hf, rho=rf, kappa=kf)
    calls = out.calls
    if out.accurate and out.margin is not None and out.margin > 0:
        P_rat = Candidate(label, out.P).rational(gs)
        res = verify_lmis(gs, hq, rq, kq, P_rat)
        if res.valid:
            cert = Certificate(gs, hq, rq, kq, tuple(tuple(r) for r in P_rat), method=label,
                               created=now())
            margins = block_margins(lbars, gs.graph_names, out.P, h=hf, rho=rf, kappa=kf)
            return (cert, f"{label} at h = {fraction_str(hq)} proved exactly: {res.reason}",
                    margins, label, calls, out.P, res)
    # 2. the search engine: for consensus the very search of max_certified_h (same
    # candidates, probe at h_nec, Dinkelbach chains, retries), stopped once a candidate's
    # own level passes h; for rates the claim as a level (theta = 1 is the claim)
    if rq == 0 and kq == 1:
        limit = analytic_bounds(gs).h_nec
        # a fresh model, as in max_certified_h (Clarabel's answers depend on its history)
        fam: Family = HFamily(gs, lbars, lambda: make_cqlf_problem(lbars, ct=False, dt=True),
                                limit=limit, base=0.0)
        target = hf
        eng = Engine(fam, _SEARCH_RTOL, _CLAIM_SOLVES, [], None, deadline=deadline)
        for cand in cheap_candidates(gs, h=commuting_levels(limit, _SEARCH_RTOL)):
            eng.add(cand)
    else:
        fam = ClaimFamily(gs, lbars, lambda: problem, limit=1 + _AIM, base=0.0, h=hf, rho=rf,
                           kappa=kf)
        target = 1.0
        eng = Engine(fam, _AIM / 2, _CLAIM_SOLVES, [], None, deadline=deadline)
        for cand, _ in tried:
            eng.add(cand)
    eng.stop_at = target
    eng.run()
    pool = sorted(eng.pool, key=lambda p: -p.theta)
    eng.solves += calls
    last = None
    for pooled in pool[:6]:
        if not pooled.theta >= target * (1 - 1e-9):
            break
        P_rat = pooled.cand.rational(gs)
        res = verify_lmis(gs, hq, rq, kq, P_rat)
        last = res
        if res.valid:
            cert = Certificate(gs, hq, rq, kq, tuple(tuple(r) for r in P_rat),
                               method=pooled.cand.label, created=now())
            margins = block_margins(lbars, gs.graph_names, pooled.cand.P, h=hf, rho=rf,
                                    kappa=kf)
            return (cert, f"{pooled.cand.label} at h = {fraction_str(hq)} proved exactly: "
                          f"{res.reason}", margins, pooled.cand.label, eng.solves,
                    pooled.cand.P, res)
    bestP = pool[0].cand.P if pool else None
    margins = (block_margins(lbars, gs.graph_names, bestP, h=hf, rho=rf, kappa=kf)
               if bestP is not None else best_margins)
    if last is not None:
        why = (f"the best candidate P reaches the claim numerically but failed the exact "
               f"check: {last.reason}")
    elif pool:
        reach = pool[0].theta / target if target else pool[0].theta
        what = "h" if (rq == 0 and kq == 1) else "of the claimed rates"
        why = (f"no common quadratic Lyapunov function found: the best P reaches "
               f"{reach:.6g} times the claimed {what} ({eng.solves} SDP solves)")
    else:
        why = f"no common quadratic Lyapunov function found ({eng.solves} SDP solves)"
    if eng.hi_basis == "solver" and eng.hi < target:
        why += (f"; Clarabel finds no CQLF for h >= {eng.hi:.10g} (a solver claim)"
                if rq == 0 and kq == 1 else
                f"; Clarabel finds no CQLF beyond {eng.hi:.6g} times the claimed rates "
                "(a solver claim)")
    return None, why, margins, label if pool else best_cand.label, eng.solves, bestP, None


def max_h_cqlf(gs: GraphSet, *, rtol: float = 1e-6, max_solves: int = 40,
               solver: str = "auto", progress: Progress | None = None,
               steps: list[SearchStep] | None = None, deadline: Deadline | None = None,
               bounds: AnalyticBounds | None = None, t0: float | None = None
               ) -> tuple[float, MaxHResult]:
    """The largest ``h`` with an exact CQLF certificate, and its proved upper end: the CQLF
    rung of :func:`lmicons.max_certified_h` alone (no counterexample search, no ladder).

    Parameters
    ----------
    gs : GraphSet
    rtol : float
        Relative tolerance of the bracket.
    max_solves : int
        SDP budget of the engine (0: closed-form candidates only).
    solver : {"auto", "clarabel", "first-order"}
    progress : callable, optional
        Called with every :class:`~lmicons.results.SearchStep`.
    steps : list, optional
        Collects the steps (the result's trace).
    deadline : Deadline, optional
        An explicit wall-clock limit.
    bounds : AnalyticBounds, optional
        The set's :func:`lmicons.analytic_bounds`, if already computed.
    t0 : float, optional
        The ``time.perf_counter()`` the result's seconds count from.

    Returns
    -------
    (float, MaxHResult)
        ``h_nec`` rounded up to a proved float (``inf`` when no spanning tree), and the result
        (``DISPROVED`` without a spanning tree, ``CERTIFIED`` with the CQLF, or
        ``INCONCLUSIVE``).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> up, r = max_h_cqlf(GraphSet.example("directed-switching-pair"), rtol=1e-4)
    >>> r.verdict.name, round(r.h_lo, 3), r.h_lo < up
    ('CERTIFIED', 0.751, True)
    """
    t0 = time.perf_counter() if t0 is None else t0
    rtol = check_rtol(rtol)
    check_budget(max_solves)
    b = analytic_bounds(gs) if bounds is None else bounds
    steps = [] if steps is None else steps
    nod = ct_mode_disproof(gs)
    if nod is not None:
        return math.inf, MaxHResult(Verdict.DISPROVED, 0.0, 0.0, "none", 0.0, None, None, 0,
                                    None, (), f"no h > 0 works: {nod}", rtol,
                                    time.perf_counter() - t0, graph_set=gs.name, model=gs.model,
                                    disproof=nod)
    if solver not in ("auto", "clarabel", "first-order"):
        raise ArgumentError(f"solver must be 'auto', 'clarabel' or 'first-order', got {solver!r}")
    gate = cqlf_gate(gs)
    if gate is not None:
        nec_up = h_nec_upper(gs, b.h_nec_graph)
        return nec_up, MaxHResult(Verdict.INCONCLUSIVE, 0.0, nec_up, "h_nec", b.h_nec,
                                  b.paper_bound, b.paper_theorem, 0, None, tuple(steps),
                                  f"no certificate: {gate}", rtol, time.perf_counter() - t0,
                                  graph_set=gs.name, h_hi_proved=nec_up,
                                  h_hi_proved_basis="h_nec")
    lbars = list(orthonormal_reduced(gs))
    fam = HFamily(gs, lbars, lambda: make_cqlf_problem(lbars, ct=False, dt=True, solver=solver),
                   limit=b.h_nec, base=0.0)
    eng = Engine(fam, rtol, max_solves, steps, progress, deadline=deadline)
    for cand in cheap_candidates(gs, h=commuting_levels(b.h_nec, rtol)):
        eng.add(cand)
    eng.run()
    first_order = getattr(fam._problem, "dual_search", None) is not None
    if eng.best is not None and (eng.hi_basis == "solver" or (first_order and not eng.close())):
        # the upper end, proved: dual certificates of the solves that came back infeasible,
        # and if none proves a tight bound, one solve a little further up
        proved, no_cqlf = prove_upper(gs, eng, rtol, eng.best.theta)
    else:
        proved, no_cqlf = None, None
    cert, res = eng.certificate(gs)
    hi, basis = eng.hi, eng.hi_basis
    seconds = time.perf_counter() - t0
    nec_up = h_nec_upper(gs, b.h_nec_graph)
    if cert is None:
        why = res.reason if res is not None else "no candidate P certifies any h > 0"
        return nec_up, (MaxHResult(Verdict.INCONCLUSIVE, 0.0, hi if basis == "solver" else nec_up,
                          basis, b.h_nec, b.paper_bound, b.paper_theorem, eng.solves, None,
                          tuple(steps), f"no certificate: {why}", rtol, seconds,
                          graph_set=gs.name, model=gs.model,
                          h_hi_proved=min(nec_up, proved or math.inf),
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
    gap = (hi - h_lo) / hi if 0 < hi < math.inf else 1.0 if hi > 0 else 0.0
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
    return nec_up, (MaxHResult(Verdict.CERTIFIED, h_lo, hi, basis, b.h_nec, b.paper_bound,
                             b.paper_theorem, eng.solves, cert, tuple(steps), reason, rtol,
                             seconds, graph_set=gs.name, model=gs.model, h_hi_proved=h_proved,
                             h_hi_proved_basis=proved_basis, no_cqlf_check=no_cqlf))
