"""Dwell-time questions at one ``h``: :func:`certify_dwell`, a certificate or a counterexample
at a given ``h`` (``certify(..., dwell=)``). Over a list of dwells and for the smallest dwell at
``h``: :mod:`lmicons.search.dwelltable` (``dwell_table``, ``min_dwell``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

from ..counterexamples.disproof import ct_mode_disproof
from ..counterexamples.dwell import DwellCounterexample, find_counterexample_dwell
from ..dwellresults import DwellCertifyResult
from ..model.bounds import analytic_bounds
from ..model.dwell import as_dwell, dwell_graph, variants_for
from ..model.graphs import GraphSet
from ..model.network import with_model
from ..model.subspace import orth_to_rational, orthonormal_reduced
from ..proofs.dwell import DwellCertificate, from_cqlf, from_path_complete
from ..proofs.exact import dyadic_symmetric_matrix, to_level
from ..proofs.jsonio import now
from ..proofs.pathcomplete import lift_certificate
from ..proofs.quadratic import Certificate
from ..results import SearchStep, Verdict
from ..solvers.dwelllmi import DwellProblem, numeric_graph
from ..solvers.work import pinned
from .candidates import Candidate
from .dwell import (
    DwellHFamily,
    _verify,
)
from .engine import Engine, check_budget
from .quadratic import cqlf_gate, quadratic_claim

__all__ = ["certify_dwell"]

Progress = Callable[[SearchStep], None]


@pinned
def certify_dwell(gs: GraphSet, h: object, dwell: Any, *, max_solves: int = 16,
                  falsify: bool = True, variant: str = "auto",
                  progress: Progress | None = None) -> DwellCertifyResult:
    """Certify or disprove consensus at ``h`` under the dwell-time model.

    In order: a DT mode that diverges held forever (DISPROVED); a CQLF at ``h`` turned into
    a dwell certificate; one well-centred solve of each switch-graph variant at ``h``, then
    the engine aimed at ``h``; the ``K = 1`` certificate (path-complete, order 1) at ``h``;
    the dwell-respecting cycle search at ``h``.

    Returns
    -------
    DwellCertifyResult

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("directed-switching-pair")
    >>> certify_dwell(gs, "0.79", lmicons.Dwell(2, ct=False)).verdict.name  # CQLF: 0.7507
    'CERTIFIED'
    >>> certify_dwell(gs, "0.81", lmicons.Dwell(2, ct=False)).verdict.name  # h_fals 0.8086
    'DISPROVED'
    """
    with_model(gs, dwell=True)      # pointwise families: not covered
    from .pathcomplete import certify_path_complete  # noqa: PLC0415

    t0 = time.perf_counter()
    d = as_dwell(dwell)
    hq = to_level(h, "h")
    check_budget(max_solves)
    solves = 0

    def done(verdict, reason, cert=None, cex=None, chk=None, method=""):
        return DwellCertifyResult(verdict, d, float(hq), hq, cert, cex, chk, method, solves,
                                  reason, time.perf_counter() - t0, gs.name)

    nod = ct_mode_disproof(gs)
    if nod is not None:
        return done(Verdict.DISPROVED, f"no h > 0 works: {nod}")
    gate = cqlf_gate(gs)
    if gate is not None:      # the dwell certificates are quadratic pieces: the same gate
        return done(Verdict.INCONCLUSIVE, f"no dwell certificate: {gate}", method="none")
    from ..counterexamples.cycles import check_cycle  # noqa: PLC0415

    for g in gs.graph_names:
        c = check_cycle(gs, hq, [("DT", g)])
        if c.valid:
            cex = DwellCounterexample(gs, hq, d, (("DT", g),), c)
            return done(Verdict.DISPROVED, f"the DT mode of {g} held forever does not "
                        f"converge (every dwell allows it): {c.reason}", cex=cex, chk=c,
                        method="single mode")
    q, _, _, _, q_solves, _, _ = quadratic_claim(gs, hq, Fraction(0), Fraction(1), max_solves > 0)
    solves += q_solves
    cqlf = q if isinstance(q, Certificate) else None
    if cqlf is not None:
        for var in variants_for(d):
            c = from_cqlf(cqlf, d, var) if d.K > 1 else from_path_complete(
                lift_certificate(cqlf, 1))
            if c is not None:
                chk = c.check()
                if chk.valid:
                    return done(Verdict.CERTIFIED, f"a CQLF at h: {chk.reason}", c,
                                chk=chk, method="cqlf")
    lbars = list(orthonormal_reduced(gs))
    last = ""
    if d.K > 1 and max_solves > 0:
        for var in variants_for(d) if variant == "auto" else (variant,):
            graph = dwell_graph(gs.graph_names, d, var)
            ng = numeric_graph(graph, gs.graph_names, lbars)
            prob = DwellProblem(ng)
            out = prob.solve(h=float(hq))
            solves += out.calls
            if out.accurate and out.margin is not None and out.margin > 0:
                exact = [dyadic_symmetric_matrix(orth_to_rational(P, gs), bits=52)
                         for P in out.P]
                chk = _verify(gs, hq, d, var, exact)
                if chk.valid:
                    pieces = tuple(tuple(tuple(r) for r in P) for P in exact)
                    cert = DwellCertificate(gs, hq, d, var, pieces,
                                            method=f"dwell ({var}): one solve at h",
                                            created=now())
                    return done(Verdict.CERTIFIED, f"one solve at h, proved: {chk.reason}",
                                cert, chk=chk, method=f"dwell {var}")
                last = chk.reason
            fam_cert, eng = _aimed(gs, d, var, hq, lbars, ng, max_solves, out, progress)
            solves += eng.solves
            chk = fam_cert.check() if fam_cert is not None else None
            if chk is not None and chk.valid:
                return done(Verdict.CERTIFIED, f"the engine aimed at h, proved: {chk.reason}",
                            fam_cert, chk=chk, method=f"dwell {var}")
    pc = certify_path_complete(gs, hq, 1, max_solves=max_solves)
    solves += pc.solves
    if pc.certified:
        c = from_path_complete(pc.certificate)
        chk = c.check()
        if chk.valid:
            return done(Verdict.CERTIFIED, f"arbitrary switching at h (path-complete order "
                        f"1), so every dwell: {chk.reason}", c, chk=chk, method="path-complete")
    if falsify:
        fr = find_counterexample_dwell(gs, hq, d)
        if fr.counterexample is not None:
            return done(Verdict.DISPROVED, fr.reason, cex=fr.counterexample, chk=fr.check,
                        method="dwell cycle")
        last = (last + "; " if last else "") + fr.reason
    return done(Verdict.INCONCLUSIVE, "no certificate and no counterexample found"
                + (f" ({last})" if last else ""), method="none")


def _aimed(gs, d, var, hq, lbars, ng, max_solves, first, progress):
    """The engine on one variant, stopped once a candidate passes ``h``; the pooled
    candidates are then proved at ``h`` itself."""
    steps: list[SearchStep] = []
    b = analytic_bounds(gs)
    fam = DwellHFamily(gs, lbars, lambda: prob, limit=max(b.h_nec, float(hq) * (1 + 1e-6)),
                       base=0.0, dwell=d, variant=var, ng=ng)
    prob = DwellProblem(ng)
    eng = Engine(fam, 1e-6, max(0, max_solves - 1), steps, progress)
    if first is not None and first.accurate and first.P is not None:
        eng.add(Candidate("dwell SDP at h", first.P))
    eng.stop_at = float(hq)
    eng.run()
    for pooled in sorted(eng.pool, key=lambda p: -p.theta)[:6]:
        if not pooled.theta >= float(hq) * (1 - 1e-9):
            break
        exact = fam.rational(pooled.cand)
        if _verify(gs, hq, d, var, exact).valid:
            return fam.make_certificate(gs, hq, Fraction(0), Fraction(1), exact,
                                        f"dwell ({var}): {pooled.cand.label}"), eng
    return None, eng
