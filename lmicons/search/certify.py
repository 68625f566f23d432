"""Decide one claim: ``certify(graph_set, h, rho_c=0, kappa=1, degree="auto")``.

The answer is CERTIFIED (an exact certificate), DISPROVED (a mode or a switching cycle that
breaks the claim, checked rigorously), or INCONCLUSIVE (neither, with the reason). The order
is

1. disproofs (a graph without spanning tree; a DT mode that does not converge at ``h``; a
   mode whose own decay is slower than the claimed rates),
2. the quadratic certificate, found the way :func:`lmicons.max_certified_h` finds one: the
   closed-form candidates, then the same search engine (probe, scaled Dinkelbach steps with
   jumps to each ``P``'s own level, solver retries), aimed at the claim - so a level the
   search certifies is also certified here,
3. when no certificate is proved: a search for a switching cycle that does not converge
   (:func:`lmicons.find_counterexample`, deepening up to a work budget, checked rigorously),
   which disproves the claim,
4. then polynomial Lyapunov functions of degree 4, 6, 8 (``degree="auto"``, within the lifted
   size budget of :mod:`lmicons.search.polynomial`), each proved exactly.
"""

from __future__ import annotations

import time
from dataclasses import replace
from fractions import Fraction
from typing import Any

import numpy as np

from ..counterexamples.bestcycle import best_cycle
from ..counterexamples.disproof import ct_mode_disproof, dt_mode_status, rate_disproof
from ..counterexamples.falsify import find_counterexample
from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..model.network import mixed_delay_problem, with_model
from ..model.sector import as_sector
from ..model.subspace import BALL_ENCLOSURE_MAX_DIM
from ..proofs.exact import to_level
from ..proofs.stochastic import stochastic_certificate
from ..proofs.verify import CheckResult
from ..results import CertifyResult, Verdict
from ..solvers.work import Deadline, pinned
from ..stages import stage
from .evidence import evidence
from .invariant_polytope import polytope_certificate
from .ladder import LADDER_SOLVES, POLYTOPE_BUDGET, RUNG_SOLVES, kind_of, plan_ladder
from .pathcomplete import certify_path_complete
from .polynomial import certify_at_degree, degree_plan, sector_degree
from .protocol import at_gain_certify
from .quadratic import cqlf_gate, quadratic_claim
from .sector import certify_sprocedure

__all__ = ["certify"]

#: longest cycle certify() searches (the budget usually stops it first)
CERTIFY_MAX_LENGTH = 32
@pinned
def certify(
    gs: GraphSet,
    h: float | str | Fraction,
    *,
    rho_c: float | str | Fraction = 0,
    kappa: float | str | Fraction = 1,
    use_sdp: bool = True,
    falsify: bool = True,
    falsify_max_length: int | None = None,
    degree: int | str = "auto",
    sector: object = None,
    method: str = "auto",
    order: int | None = None,
    time_limit: float | None = None,
    dwell: object = None,
    agent: object = None,
    delay: object = None,
) -> CertifyResult:
    """Certify, disprove, or fail to decide consensus under arbitrary switching at ``h``.

    Parameters
    ----------
    gs : GraphSet
    h : float, str or Fraction
        Sampling period, read exactly (``"0.4056"`` is 4056/10000; a float is read as the
        decimal it prints as).
    rho_c : float, str or Fraction
        CT rate to certify (``|y| ~ exp(-rho_c t)``; for a quadratic ``V``,
        ``dV/dt <= -2 rho_c V``); 0 asks for convergence only.
    kappa : float, str or Fraction
        DT factor to certify (for a quadratic ``V``, ``V(k+1) <= kappa V(k)``),
        ``0 < kappa <= 1``.
    use_sdp : bool
        Allow SDP solves when the closed-form candidates do not suffice.
    falsify : bool
        When no certificate is found, search switching cycles (DT maps and CT flows) for one
        that does not converge; a rigorously checked one makes the answer DISPROVED
        (consensus, and so any rate claim, fails at ``h``).
    falsify_max_length : int, optional
        Longest cycle searched. Default: deepen up to :data:`CERTIFY_MAX_LENGTH` steps while
        the products examined stay within the search's work budget
        (:func:`lmicons.counterexamples.smp.product_budget`, scaled with ``n``).
    degree : "auto" or even int
        Degree of the Lyapunov function ``V``. ``2``: quadratic only. ``4``, ``6``, ...:
        that degree first (a polynomial SOS certificate); if it proves nothing, the rungs
        below it that fit (quadratic, the cycle search, the lower degrees within the lifted
        size budget), so a degree too large for the set falls back. ``"auto"`` (default): quadratic
        first, then (if neither a certificate nor a counterexample settles the claim) degrees
        4, 6, 8 while the lifted size stays within
        :data:`lmicons.search.ladder.MAX_LIFTED` (35).
    sector : Sector, pair or "G1,G2", optional
        Certify the paper's nonlinear protocol ``u_i = sum_j a_ij f(x_j - x_i)`` (DT:
        ``h`` times it) for *every* odd coupling ``f`` in the sector ``[gamma1, gamma2]``
        (:func:`lmicons.search.sector.certify_sprocedure`): the certificate is then a
        :class:`~lmicons.proofs.sector.SectorCertificate`.
    method : {"auto", "cqlf", "sos", "path-complete", "polytope"}
        The rungs tried after the quadratic certificate and the cycle search, as in
        :func:`lmicons.max_certified_h` (:func:`lmicons.search.ladder.plan_ladder`): ``"auto"``
        (default) the stochastic bound (consensus claims), an invariant polytope on the best
        cycle at ``h`` (consensus claims, up to 12 agents), SOS degrees while they fit,
        path-complete orders 1-4 while they fit (claims without a CT rate); one kind: that
        kind alone.
    order : int, optional
        Highest De Bruijn order of the path-complete rungs (default
        :data:`lmicons.search.ladder.PC_MAX_ORDER`, 4).
    time_limit : float, optional
        Seconds of wall-clock time (default None: every budget counts work, and the same
        input gives the same verdict everywhere); a verdict cut by it says so in
        ``time_limited``. Not used by a proper sector's S-procedure search or by ``dwell=``
        (their budgets count solves).
    dwell : Dwell, int or mapping, optional
        Switching with dwell times instead (an int is the DT dwell ``K``):
        :func:`lmicons.search.dwelldecide.certify_dwell`, a
        :class:`~lmicons.proofs.dwell.DwellCertificate`.
    agent : Agent, str or mapping, optional
        The agents' dynamics (:class:`lmicons.Agent`, a preset such as
        ``"double-integrator:kp=1,kv=2"``, or the file layout): the question is answered for
        the reduced family of those agents (:func:`lmicons.model.network.with_model`).
        Default: the graph set's own agent, the single integrator when it has none.
        Sampled-data (``"zoh"``) agents: the claim is at ``h`` alone, for DT-only
        switching (no CT rate).
    delay : Delay, str or mapping, optional
        A DT communication delay (:class:`lmicons.Delay` with ``d`` steps and ``ct`` false,
        or ``"d=2"``): DT-only switching of the lifted history ``(x(k), ..., x(k - d))``, a
        pointwise family (each claim at its own ``h``). Mixed CT/DT switching with a delay
        is not covered (the answer says so; CT delays: :func:`lmicons.max_delay`).

    Returns
    -------
    CertifyResult
        ``.verdict`` (:class:`Verdict`), ``.reason``, ``.margins``, and ``.certificate``
        (CERTIFIED: a :class:`lmicons.Certificate`, or the certificate of the rung that proved
        it: stochastic, polytope, :class:`lmicons.PolynomialCertificate`, path-complete) or
        ``.disproof`` / ``.counterexample`` (DISPROVED).

    Raises
    ------
    ArgumentError
        ``h <= 0``, ``rho_c < 0``, ``kappa`` outside ``(0, 1]``, a bad ``degree``, or not
        numbers.

    Examples
    --------
    >>> gs = GraphSet.example("paper-example-1")
    >>> r = certify(gs, "0.4056")
    >>> r.verdict, r.certificate.h
    (<Verdict.CERTIFIED: 'certified'>, Fraction(507, 1250))
    >>> certify(gs, "0.82").verdict.name          # above h_nec = 0.811171
    'DISPROVED'
    >>> certify(GraphSet.example("path-3"), "0.6", kappa="0.16").verdict.name  # paper's k
    'DISPROVED'
    >>> r = certify(GraphSet.example("switching-chains-3"), "0.6")   # each mode: h_nec = 1
    >>> r.verdict.name, r.counterexample.cycle
    ('DISPROVED', (('DT', 'G1'), ('DT', 'G2')))
    >>> pair = GraphSet.example("directed-switching-pair")   # no CQLF above h = 0.7507
    >>> r = certify(pair, "0.79")       # the ladder: an invariant polytope first
    >>> r.verdict.name, type(r.certificate).__name__
    ('CERTIFIED', 'PolytopeCertificate')
    >>> certify(pair, "0.79", method="sos").certificate.degree     # or a quartic V
    4
    """
    gs = with_model(gs, agent, h=to_level(h, "h"), sector=sector, dwell=dwell, delay=delay)
    deadline = Deadline(time_limit)
    with deadline.ambient():
        r = _certify(gs, h, rho_c=rho_c, kappa=kappa, use_sdp=use_sdp, falsify=falsify,
                     falsify_max_length=falsify_max_length, degree=degree, sector=sector,
                     method=method, order=order, time_limit=time_limit, dwell=dwell,
                     deadline=deadline)
    if isinstance(r, CertifyResult) and r.certificate is not None and r.kind is None:
        r = replace(r, kind=kind_of(r.certificate))
    if isinstance(r, CertifyResult) and deadline.hit and not r.time_limited:
        r = replace(r, time_limited=True, reason=r.reason + deadline.note())
    return r


def _certify(
    gs: GraphSet,
    h: float | str | Fraction,
    *,
    rho_c: float | str | Fraction = 0,
    kappa: float | str | Fraction = 1,
    use_sdp: bool = True,
    falsify: bool = True,
    falsify_max_length: int | None = None,
    degree: int | str = "auto",
    sector: object = None,
    method: str = "auto",
    order: int | None = None,
    time_limit: float | None = None,
    dwell: object = None,
    deadline: Deadline,
) -> CertifyResult:
    """The body of :func:`certify` (its deadline made ambient by the caller)."""
    if dwell is not None:
        from ..dwellresults import DwellCertifyResult  # noqa: PLC0415
        from ..model.dwell import as_dwell  # noqa: PLC0415
        from .dwelldecide import certify_dwell  # noqa: PLC0415 - no cycle

        d = as_dwell(dwell)
        # one answer per question: a certificate of arbitrary switching proves every dwell
        # (a cycle that breaks arbitrary switching ends that attempt early; it need not
        # respect the dwell, so the dwell's own search decides then)
        arb = certify(gs, h, use_sdp=use_sdp, falsify=True, time_limit=time_limit)
        if arb.verdict is Verdict.CERTIFIED:
            return DwellCertifyResult(Verdict.CERTIFIED, d, arb.h, arb.h_exact,
                                      arb.certificate, None, arb.check, kind_of(
                                          arb.certificate), arb.sdp_solves,
                                      f"arbitrary switching certified at h, so every dwell: "
                                      f"{arb.reason}", arb.seconds, gs.name)
        return certify_dwell(gs, h, d, falsify=falsify, max_solves=16 if use_sdp else 0)
    t0 = time.perf_counter()
    hq = to_level(h, "h")
    rq = to_level(rho_c, "rho_c", positive=False)
    if gs.pointwise and rq > 0:
        raise ArgumentError("rho_c: a sampled-data (zoh) model has no CT mode, so it has no "
                            "CT rate; certify kappa (the DT factor) instead")
    kq = to_level(kappa, "kappa")
    if not kq <= 1:
        raise ArgumentError(f"kappa must be in (0, 1], got {kappa!r}")
    if sector is not None:
        sec = as_sector(sector)
        sector_degree(degree, sector)
        if sec.is_linear:
            # the linear protocol at gamma h, with its whole ladder; its proofs are wrapped
            g = sec.gamma1
            r = certify(gs, g * hq, rho_c=rq / g, kappa=kq, use_sdp=use_sdp, falsify=falsify,
                        falsify_max_length=falsify_max_length, degree=degree, method=method,
                        order=order, time_limit=time_limit)
            return replace(at_gain_certify(r, sec, hq, rq), seconds=time.perf_counter() - t0)
        # the S-procedure family; counterexamples may use the gain gamma2
        return certify_sprocedure(gs, hq, sec, rq, kq, use_sdp=use_sdp, falsify=falsify,
                                  falsify_max_length=falsify_max_length, method=method)
    dmax, auto = degree_plan(degree)
    if falsify_max_length is not None and (isinstance(falsify_max_length, bool) or not
                                           isinstance(falsify_max_length, int)
                                           or falsify_max_length < 1):
        raise ArgumentError(f"falsify_max_length must be an integer >= 1, got "
                            f"{falsify_max_length!r}")

    def result(verdict: Verdict, reason: str, **kw: object) -> CertifyResult:
        # any verdict reached after the time limit cut a search says so (as in max-h)
        kw.setdefault("time_limited", deadline.hit)
        return CertifyResult(verdict, reason, float(hq), float(rq), float(kq), hq, rq, kq,
                             seconds=time.perf_counter() - t0, graph_set=gs.name,
                             model=gs.model, **kw)

    mixed = mixed_delay_problem(gs)
    if mixed:
        return result(Verdict.INCONCLUSIVE, mixed)
    solves = 0
    notes: list[str] = []
    consensus = rq == 0 and kq == 1
    with stage("mode disproofs (spanning trees)"):
        dis = ct_mode_disproof(gs)
    if dis is not None:
        return result(Verdict.DISPROVED, str(dis), disproof=dis)
    big = cqlf_gate(gs)
    stochastic_tried = False
    if big is not None and consensus and method == "auto" and auto:
        # beyond the quadratic certificate's size gate the cheap exact kind comes first: its
        # check is O(m n^2), where the DT-mode tests alone may cost more
        stochastic_tried = True
        with stage("stochastic bound"):
            st, why_st = stochastic_certificate(gs, hq)
        if st is not None:
            return result(Verdict.CERTIFIED, f"{st.method}: {st.check().reason}",
                          certificate=st, check=st.check(), method=st.method)
        notes.append(f"stochastic bound: {why_st}")
    with stage("mode disproofs (DT modes)"):
        dis, undecided = dt_mode_status(gs, hq)
    if dis is None and (rq > 0 or kq < 1):
        with stage("mode disproofs (rates)"):
            dis = rate_disproof(gs, hq, rq, kq)
    if dis is not None:
        return result(Verdict.DISPROVED, str(dis), disproof=dis)
    notes += list(undecided)
    head: list[str] = []         # what a certificate's reason starts with
    margins: dict[str, float] = {}
    method_label = ""
    bestP = None
    rungs, _ = plan_ladder(gs, degree, method=method, order=order)
    if not auto and dmax > 1 and use_sdp:
        # the degree asked for first; if it proves nothing, the rungs below it that fit
        pc, why, calls, _ = certify_at_degree(gs, dmax, hq, rq, kq)
        solves += calls
        if pc is not None:
            return result(Verdict.CERTIFIED, why, margins=evidence(pc), certificate=pc,
                          check=pc.check(), method=pc.method, sdp_solves=solves)
        head = [why + f"; falling back to the rungs below degree {2 * dmax} that fit"]
        notes += head
        rungs = [r for r in rungs if r.kind == "sos" and r.order < dmax and r.skip is None]
    with stage("quadratic certificate (CQLF)"):
        cert, why, margins, method_label, calls, bestP, proof = quadratic_claim(
            gs, hq, rq, kq, use_sdp, deadline)
    solves += calls
    if cert is not None:  # proof: the exact check of exactly this certificate
        return result(Verdict.CERTIFIED, "; ".join(head + [why]), margins=margins,
                      certificate=cert, check=proof, method=method_label, sdp_solves=solves)
    notes.append(why)

    def certified(c: Any, why: str, res: CheckResult, calls: int = 0) -> CertifyResult:
        # the evidence of the kind that certified, not the failed quadratic candidate's
        return result(Verdict.CERTIFIED, "; ".join(head + [why]), margins=evidence(c),
                      certificate=c, check=res, method=c.method, sdp_solves=solves + calls)

    if consensus and method == "auto" and auto and not stochastic_tried:
        # the stochastic bound: exact, O(m n^2)
        with stage("stochastic bound"):
            st, _ = stochastic_certificate(gs, hq)
        if st is not None:
            return certified(st, f"{st.method}: {st.check().reason}", st.check())
    candidate: tuple | None = None           # the polytope's cycle: the best one seen at h
    if falsify and gs.dim > BALL_ENCLOSURE_MAX_DIM:
        notes.append(f"the switching-cycle search is not run at dimension {gs.dim}: no "
                     f"rigorous check of a cycle is made above {BALL_ENCLOSURE_MAX_DIM}")
    elif falsify:
        # pruning norm: the best P of the quadratic search, else the least-violating CQLF
        # (one SDP, when SDPs are allowed), else the Euclidean norm
        norm: object = "auto" if use_sdp else "identity"
        if bestP is not None and np.all(np.isfinite(bestP)):
            w = np.linalg.eigvalsh(0.5 * (bestP + bestP.T))
            if w[0] > 1e-10 * w[-1]:
                norm = bestP
        length = falsify_max_length or CERTIFY_MAX_LENGTH
        with stage("switching-cycle search"):
            f = find_counterexample(gs, hq, max_length=length, norm=norm,
                                    time_limit=deadline.remaining())
        deadline.hit = deadline.hit or f.time_limited
        if f.counterexample is not None:
            return result(Verdict.DISPROVED, f"no certificate, and consensus fails: {f.reason}",
                          counterexample=f.counterexample, margins=margins,
                          method=method_label, sdp_solves=solves)
        notes.append(f"the switching-cycle search found no counterexample either "
                     f"({f.products} cycles of up to {f.searched_length} steps examined"
                     + (", a floating-point candidate failed its rigorous check"
                        if f.candidate is not None else "") + ")")
        if f.best_cycle and all(st[0] == "DT" for st in f.best_cycle):
            candidate = f.best_cycle
    ladder_solves = 0
    for rung in rungs if use_sdp else []:
        if rung.skip is not None:
            notes.append(f"{rung.label} not tried: {rung.skip}")
            continue
        if deadline.expired() or ladder_solves >= LADDER_SOLVES:
            notes.append(f"{rung.label} and the rungs above it not tried: "
                         + ("the time limit is spent" if deadline.hit else
                            f"the work budget of {LADDER_SOLVES} SDP solves is spent"))
            break
        with stage(rung.label):
            out = _rung(gs, rung, hq, rq, kq, consensus, candidate, deadline)
        solves += out[2]
        ladder_solves += out[2]
        if out[0] is not None:
            return certified(out[0], out[1], out[0].check() if out[3] is None else out[3])
        if out[1]:
            notes.append(out[1])
    reason = "; ".join(notes) if notes else "no certificate found"
    reason += (". Consensus may still hold (Lyapunov certificates are only sufficient "
               "for directed switching sets)")
    if deadline.hit:
        reason += deadline.note()
    return result(Verdict.INCONCLUSIVE, reason, margins=margins, method=method_label,
                  sdp_solves=solves, time_limited=deadline.hit)


def _rung(gs: GraphSet, rung: Any, hq: Fraction, rq: Fraction, kq: Fraction, consensus: bool,
          candidate: tuple | None, deadline: Deadline
          ) -> tuple[Any, str, int, CheckResult | None]:
    """One rung of certify's ladder at the claim: (certificate or None, what it says, SDP
    solves, the certificate's exact check if already made)."""
    if rung.kind == "polytope":
        if not consensus:
            return None, "", 0, None      # a polytope norm proves consensus, not rates
        if candidate is None:
            candidate = best_cycle(gs, hq).best
        if candidate is None or any(st[0] != "DT" for st in candidate):
            return None, "", 0, None
        budget = {k: v for k, v in POLYTOPE_BUDGET.items() if k != "max_attempts"}
        pcert, why_p = polytope_certificate(gs, hq, candidate, **budget)
        if pcert is not None:
            res = pcert.check()
            return pcert, f"{pcert.method} proved exactly: {res.reason}", 0, res
        return None, f"polytope: {why_p}", 0, None
    if rung.kind == "sos":
        pc, why, calls, _ = certify_at_degree(gs, rung.order, hq, rq, kq)
        return pc, why, calls, None
    if rung.kind == "path-complete" and rq == 0:
        pres = certify_path_complete(gs, hq, rung.order, kappa=kq, max_solves=RUNG_SOLVES,
                                     deadline=deadline)
        if pres.certificate is not None:
            return (pres.certificate, f"path-complete order {rung.order}: {pres.reason}",
                    pres.solves, None)
        return None, f"path-complete order {rung.order}: {pres.reason}", pres.solves, None
    return None, "", 0, None
