"""The largest ``h`` of a dwell certificate, through the common engine
(:mod:`lmicons.search.engine`).

* :func:`max_h_dwell` - the largest ``h`` with a dwell certificate (``max_certified_h(...,
  dwell=)``), bracketed by the crossing of the best dwell-respecting cycle found;
* :func:`arbitrary_certificate` - the ``K = 1`` certificate (CQLF, then path-complete order 1);
* :class:`DwellHFamily` - the engine's family over one switch graph.

:mod:`lmicons.search.dwelldecide` answers the questions at one ``h`` (``certify_dwell``,
``min_dwell``) and over a list of dwells (``dwell_table``).

What is claimed where (docs/guide/dwell.md): a dwell certificate is proved at its own ``h``
(the ``K``-step maps are not monotone in ``h``, so a certificate at ``h`` does not by itself
prove smaller ``h``); :func:`extend_interval` proves the same pieces on an interval below it
(exact Taylor bounds at breakpoints), and the ``K = 1`` (arbitrary-switching) certificate
proves every ``h'`` up to its own ``h`` for every model. :func:`max_h_dwell` reports
``h_lo`` (proved at ``h_lo``) and ``h_cover`` (proved at every ``h`` in ``(0, h_cover]``,
filling the stretch between the two with further certificates within a work budget).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from fractions import Fraction
from typing import Any

import numpy as np

from ..counterexamples.disproof import ct_mode_disproof, h_nec_upper
from ..counterexamples.dwell import (
    DwellCounterexample,
    smallest_falsified_h_dwell,
)
from ..dwellresults import (
    DwellMaxHResult,
)
from ..errors import ArgumentError
from ..model.bounds import analytic_bounds
from ..model.dwell import Dwell, as_dwell, dwell_graph, variants_for
from ..model.graphs import GraphSet
from ..model.network import with_model
from ..model.subspace import orth_to_rational, orthonormal_reduced
from ..proofs.dwell import DwellCertificate, from_cqlf, from_path_complete, proves_dwell
from ..proofs.exact import (
    dyadic_symmetric_matrix,
    float_below,
    round_down,
    round_up,
)
from ..proofs.jsonio import now
from ..proofs.pathcomplete import lift_certificate
from ..proofs.quadratic import Certificate
from ..proofs.verify import CheckResult
from ..results import SearchStep, Verdict
from ..solvers.dwelllmi import DwellProblem, NumericGraph, numeric_graph, own_h_dwell
from ..solvers.pclmi import pieces_condition
from ..solvers.work import pinned
from .candidates import Candidate
from .dwellinterval import MAX_COVER, cover_below, extend_interval
from .engine import Engine, Family, check_budget, check_rtol
from .quadratic import cqlf_gate, max_h_cqlf

__all__ = ["DwellHFamily", "arbitrary_certificate", "max_h_dwell", "with_falsification"]

Progress = Callable[[SearchStep], None]

# the options of smallest_falsified_h_dwell that falsify_options may set
_FALSIFY_OPTIONS = ("rtol", "max_searches", "max_checks", "max_length", "max_products", "norm",
                    "taus")


# ---------------------------------------------------------------------------- the family
class DwellHFamily(Family):
    """The largest ``h`` of a dwell certificate on one switch graph (pieces stacked
    ``(nodes, N, N)``, orthonormal basis). Its own level is the upper end of the stretch of
    ``h`` that holds the level a candidate was solved at (:func:`own_h_dwell`)."""

    limit_basis = "upper"
    probe_gap = None

    def __init__(self, gs: GraphSet, lbars: list[np.ndarray], make_problem: Callable[[], Any],
                 limit: float, base: float, *, dwell: Dwell, variant: str,
                 ng: NumericGraph) -> None:
        super().__init__(gs, lbars, make_problem, limit, base)
        self.dwell, self.variant, self.ng = dwell, variant, ng
        self.name = f"dwell {variant}"
        self.scan_hi = limit * (1 + 1e-6)

    @property
    def claims_h(self) -> bool:
        return True

    def own_level(self, cand: Candidate, near: float | None = None) -> float:
        return self.value(cand.P, near)

    def value(self, P: np.ndarray, near: float | None = None) -> float:
        return own_h_dwell(P, self.ng, near=near, hi=self.scan_hi)

    def condition(self, P: np.ndarray) -> float:
        return pieces_condition(P)

    def rational(self, cand: Candidate) -> Any:
        if cand.exact is not None:
            return [[list(r) for r in Pu] for Pu in cand.exact]
        return [dyadic_symmetric_matrix(orth_to_rational(Pu, self.gs), bits=52)
                for Pu in cand.P]

    def verify(self, gs, h, rho, kappa, exact) -> CheckResult:
        if rho != 0 or kappa != 1:
            return CheckResult(False, "a dwell certificate claims consensus only")
        return _verify(gs, h, self.dwell, self.variant, exact)

    def make_certificate(self, gs, h, rho, kappa, exact, method) -> DwellCertificate:
        pieces = tuple(tuple(tuple(r) for r in Pu) for Pu in exact)
        return DwellCertificate(gs, h, self.dwell, self.variant, pieces, method=method,
                                created=now())

    def levels(self, theta: float) -> dict[str, float]:
        return {"h": theta, "rho": 0.0, "kappa": 1.0}

    def dlevels(self, theta: float) -> dict[str, float]:
        return {"h": 1.0}

    def exact_levels(self, theta, P, slack):
        return round_down(theta * (1 - slack)), Fraction(0), Fraction(1)


def _verify(gs, h, dwell, variant, exact) -> CheckResult:
    from ..proofs.dwellcheck import verify_dwell  # noqa: PLC0415

    return verify_dwell(gs, h, dwell, variant, exact)


def _candidate(cert: DwellCertificate, label: str) -> Candidate:
    Ps = cert.pieces_orthonormal()
    Ps = Ps * (Ps.shape[0] * Ps.shape[1] / float(sum(np.trace(P) for P in Ps)))
    return Candidate(label, Ps, cert.pieces, claim_h=cert.h)


# ---------------------------------------------------------------------------- K = 1
@pinned
def arbitrary_certificate(gs: GraphSet, *, rtol: float = 1e-4, max_solves: int = 16,
                          progress: Progress | None = None
                          ) -> tuple[DwellCertificate | None, Certificate | None, int, str]:
    """The ``K = 1`` certificate (arbitrary switching, every ``h' <= h``): the CQLF search
    (:func:`lmicons.search.quadratic.max_h_cqlf`), then the path-complete rung of
    order 1 started from it (:func:`lmicons.max_h_path_complete`), as a dwell certificate.

    Returns
    -------
    (DwellCertificate or None, Certificate or None, int, str)
        The certificate, the CQLF behind it (a start for other searches), the SDP solves,
        and what happened.
    """
    from .pathcomplete import max_h_path_complete  # noqa: PLC0415

    _, cq = max_h_cqlf(gs, rtol=rtol, max_solves=max_solves, progress=progress)
    cqlf = cq.certificate if isinstance(cq.certificate, Certificate) else None
    solves = cq.sdp_solves
    if cq.certificate is None:
        return None, None, solves, f"no CQLF ({cq.reason})"
    b = analytic_bounds(gs)
    pc = max_h_path_complete(gs, 1, cq.h_lo, b.h_nec, rtol=rtol, max_solves=max_solves,
                             start=cqlf, progress=progress)
    solves += pc.solves
    if pc.certified:
        return from_path_complete(pc.certificate), cqlf, solves, pc.reason
    if cqlf is not None:
        return from_path_complete(lift_certificate(cqlf, 1)), cqlf, solves, "the CQLF"
    return None, None, solves, pc.reason


# ---------------------------------------------------------------------------- the engine
def _engine_search(gs: GraphSet, d: Dwell, var: str, *, lbars: list[np.ndarray],
                   limit: float, base: float, rtol: float, max_solves: int,
                   seeds: Sequence[Candidate], steps: list[SearchStep],
                   progress: Progress | None) -> tuple[DwellCertificate | None, Engine]:
    graph = dwell_graph(gs.graph_names, d, var)
    ng = numeric_graph(graph, gs.graph_names, lbars)
    fam = DwellHFamily(gs, lbars, lambda: DwellProblem(ng), limit=limit, base=base,
                       dwell=d, variant=var, ng=ng)
    eng = Engine(fam, rtol, max_solves, steps, progress)
    for c in seeds:
        eng.add(c, kind="start")
    eng.run()
    cert, _ = eng.certificate(gs, method_prefix=f"dwell ({var}): ")
    return cert, eng


def _seeds(gs: GraphSet, d: Dwell, var: str, *, arbitrary: DwellCertificate | None,
           cqlf: Certificate | None, start: DwellCertificate | None) -> list[Candidate]:
    out = []
    nodes = len(dwell_graph(gs.graph_names, d, var).nodes)
    if isinstance(start, DwellCertificate) and start.variant == var \
            and len(start.pieces) == nodes and not start.arbitrary:
        out.append(_candidate(replace(start, dwell=d, breakpoints=(), graph=None),
                              f"the certificate for {start.dwell} (start)"))
    if var == "dt" and arbitrary is not None:
        out.append(_candidate(replace(arbitrary, dwell=d), "the K = 1 pieces (start)"))
    if cqlf is not None:
        c = from_cqlf(cqlf, d, var)
        if c is not None:
            out.append(_candidate(c, "the CQLF (start)"))
    return out


# ---------------------------------------------------------------------------- max h
@pinned
def max_h_dwell(gs: GraphSet, dwell: Any, *, rtol: float = 1e-6, max_solves: int = 24,
                variant: str = "auto", falsify: bool = True,
                falsify_options: Mapping[str, Any] | None = None, interval: bool = True,
                max_cover: int = MAX_COVER, start: DwellCertificate | None = None,
                arbitrary: DwellCertificate | None = None, cqlf: Certificate | None = None,
                falsify_start: DwellCounterexample | None = None,
                best_arbitrary: Any = None,
                progress: Progress | None = None) -> DwellMaxHResult:
    """The largest ``h`` with a dwell certificate, bracketed by a dwell-respecting cycle.

    Parameters
    ----------
    gs : GraphSet
    dwell : Dwell, int or mapping
        The model (:func:`lmicons.model.dwell.as_dwell`).
    rtol : float
        Relative tolerance of each search.
    max_solves : int
        SDP budget of each search (the ``K = 1`` searches and each switch-graph variant).
    variant : {"auto", "dt", "runs", "memory"}
        The switch graph (``"auto"``: every variant that fits the model, the best kept).
    falsify : bool
        Also search the upper end: the crossing of the best dwell-respecting cycle
        (:func:`lmicons.counterexamples.dwell.smallest_falsified_h_dwell`, with
        ``falsify_options``).
    interval : bool
        Prove the certificate on an interval below ``h_lo`` and cover ``(0, h_lo]`` with at
        most ``max_cover`` further certificates (:func:`extend_interval`).
    start, arbitrary, cqlf : optional
        Certificates already known (a shorter dwell's, the ``K = 1`` one, a CQLF): they
        start the search and are not recomputed (:func:`dwell_table` passes them along).
    falsify_start : DwellCounterexample, optional
        A counterexample already known (a longer dwell's): the cycle search starts from it.
    best_arbitrary : certificate, optional
        A certificate of arbitrary switching of any kind (:data:`lmicons.proofs.dwell.
        ARBITRARY_KINDS`; ``max_certified_h(gs)``'s, which ``max_certified_h(gs, dwell=)``
        and :func:`lmicons.dwell_table` pass): it proves every dwell at every ``h' <= its h``,
        so the answer is never below it.
    progress : callable, optional

    Returns
    -------
    DwellMaxHResult

    Raises
    ------
    ArgumentError
        Bad dwell, variant or budgets.

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("directed-switching-pair")
    >>> r = max_h_dwell(gs, Dwell(3, ct=False), falsify=False)
    >>> r.h_lo > 0.8068, r.h_cover == r.h_lo, r.certificate.check().valid
    (True, True, True)
    """
    with_model(gs, dwell=True)      # pointwise families: not covered
    t0 = time.perf_counter()
    d = as_dwell(dwell)
    rtol = check_rtol(rtol)
    check_budget(max_solves)
    if variant != "auto" and variant not in variants_for(d):
        raise ArgumentError(f"variant {variant!r} does not fit {d}; valid: auto, "
                            f"{', '.join(variants_for(d))}")
    fopts = dict(falsify_options or {})
    unknown = sorted(set(fopts) - set(_FALSIFY_OPTIONS))
    if unknown:
        raise ArgumentError(f"falsify_options: unknown key(s) {', '.join(unknown)} for the "
                            f"dwell cycle search (valid: {', '.join(_FALSIFY_OPTIONS)})")
    fopts = {k: v for k, v in fopts.items() if v is not None}
    steps: list[SearchStep] = []
    b = analytic_bounds(gs)
    nod = ct_mode_disproof(gs)
    if nod is not None:
        return DwellMaxHResult(Verdict.DISPROVED, d, 0.0, 0.0, 0.0, 0.0, "h_nec", None, 0.0,
                               None, None, None, (), None, 0, 0, 0, (),
                               f"no h > 0 works: {nod}", rtol, time.perf_counter() - t0,
                               gs.name)
    gate = cqlf_gate(gs)
    if gate is not None:      # the dwell certificates are quadratic pieces: the same gate
        return DwellMaxHResult(Verdict.INCONCLUSIVE, d, 0.0, 0.0, 0.0, b.h_nec, "h_nec", None,
                               b.h_nec, None, None, None, (), None, 0, 0, 0, (),
                               f"no dwell certificate: {gate}", rtol,
                               time.perf_counter() - t0, gs.name)
    nec_up = h_nec_upper(gs, b.h_nec_graph)
    solves = 0
    notes = []
    if arbitrary is None:
        arbitrary, cq, s, why = arbitrary_certificate(gs, rtol=rtol, max_solves=max_solves,
                                                      progress=progress)
        cqlf = cqlf or cq
        solves += s
        if arbitrary is None:
            notes.append(f"no arbitrary-switching certificate: {why}")
    certs = [c for c in (arbitrary,) if c is not None]
    if best_arbitrary is not None and proves_dwell(best_arbitrary, d) and (
            arbitrary is None or best_arbitrary.h > arbitrary.h):
        certs.append(best_arbitrary)
    if start is not None and proves_dwell(start, d) and start.check().valid:
        certs.append(start)
    lbars = list(orthonormal_reduced(gs))
    h_solver = None
    if d.K > 1:
        base = float(max((c.h for c in certs), default=Fraction(0))) * (1 - rtol)
        for var in (variants_for(d) if variant == "auto" else (variant,)):
            seeds = _seeds(gs, d, var, arbitrary=arbitrary, cqlf=cqlf, start=start)
            cert, eng = _engine_search(gs, d, var, lbars=lbars, limit=b.h_nec, base=base,
                                       rtol=rtol, max_solves=max_solves, seeds=seeds,
                                       steps=steps, progress=progress)
            solves += eng.solves
            if eng.hi_basis == "solver":
                h_solver = eng.hi if h_solver is None else max(h_solver, eng.hi)
            if cert is not None:
                certs.append(cert)
    best = max(certs, key=lambda c: (c.h, not _arbitrary(c)), default=None)
    cover: list[DwellCertificate] = []
    h_arb = max((c.h for c in certs if _arbitrary(c)), default=Fraction(0))
    if best is not None and not _arbitrary(best) and interval:
        best = extend_interval(best, h_arb)
        if best.h_from > h_arb and max_cover > 0:
            more, s = cover_below(gs, best, h_arb, lbars, max_cover)
            solves += s
            cover = more
    h_cover = _h_cover(best, cover, h_arb)
    if best is None:
        verdict, h_lo = Verdict.INCONCLUSIVE, 0.0
        head = "no dwell certificate found"
    else:
        verdict, h_lo = Verdict.CERTIFIED, float_below(best.h)
        head = (f"h_lo = {h_lo:.10g} proved at h_lo ({best.method}); every h in "
                f"(0, {float_below(h_cover):.10g}] proved")
        if _arbitrary(best):
            head += " (an arbitrary-switching certificate: no dwell certificate did better)"
    if h_solver is not None:
        notes.append(f"the solver finds no certificate of these switch graphs at "
                     f"{h_solver:.10g} (a claim about the method)")
    reason = head + f"; h_nec: h_hi = {nec_up:.10g}" + ("; " + "; ".join(notes) if notes
                                                         else "")
    h_from = getattr(best, "h_from", None) if best is not None else None
    h_from = best.h if best is not None and h_from is None else h_from
    r = DwellMaxHResult(verdict, d, h_lo, float_below(h_from) if best is not None else 0.0,
                        float_below(h_cover) if h_cover > 0 else 0.0, nec_up, "h_nec", None,
                        b.h_nec, best, None, arbitrary, tuple(cover), h_solver, solves, 0, 0,
                        tuple(steps), reason, rtol, time.perf_counter() - t0, gs.name)
    if falsify:
        r = with_falsification(gs, r, fopts, start=falsify_start)
    return replace(r, seconds=time.perf_counter() - t0)


def with_falsification(gs: GraphSet, r: DwellMaxHResult, options: Mapping[str, Any],
                       start: DwellCounterexample | None = None) -> DwellMaxHResult:
    """``r`` with its upper end searched: the crossing of the best dwell-respecting cycle
    between ``h_lo`` and ``h_nec``
    (:func:`lmicons.counterexamples.dwell.smallest_falsified_h_dwell`, started from ``start`` when
    given)."""
    b = analytic_bounds(gs)
    lo = r.certificate.h if r.certificate is not None else round_down(b.h_nec * 1e-3)
    hi = round_up(r.h_hi * (1 + 1e-12), 15) if r.h_hi_basis == "h_nec" else \
        round_up(r.h_hi, 15)
    if not lo < hi:
        return r
    fr = smallest_falsified_h_dwell(gs, lo, hi, r.dwell, start=start, **options)
    cex = fr.counterexample
    if cex is None:
        return replace(r, falsify_searches=fr.searches, falsify_products=fr.products,
                       reason=r.reason + f"; {fr.reason}")
    h_f = float(cex.h)
    reason = r.reason.replace(f"; h_nec: h_hi = {r.h_hi:.10g}",
                              f"; counterexample: h_hi = {h_f:.10g}")
    return replace(r, counterexample=cex, h_fals=h_f, h_hi=h_f, h_hi_basis="counterexample",
                   falsify_searches=fr.searches, falsify_products=fr.products,
                   reason=reason + f"; {fr.reason}")


def _arbitrary(cert: Any) -> bool:
    """A certificate of arbitrary switching: ``K = 1``, or another kind altogether."""
    return not isinstance(cert, DwellCertificate) or cert.arbitrary


def _h_cover(best: DwellCertificate | None, cover: Sequence[DwellCertificate],
             h_arb: Fraction) -> Fraction:
    """The largest ``h`` with ``(0, h]`` inside the union of ``(0, h_arb]`` and the
    certificates' intervals."""
    if best is None:
        return Fraction(0)
    if _arbitrary(best):
        return best.h
    top = h_arb
    pieces = sorted([(c.h_from, c.h) for c in [*cover, best]])
    for lo, hi in pieces:
        if lo <= top:
            top = max(top, hi)
    return top


