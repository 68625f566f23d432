"""Dwell-time questions at one ``h`` and over a list of dwells.

* :func:`certify_dwell` - a certificate or a counterexample at a given ``h``
  (``certify(..., dwell=)``);
* :func:`min_dwell` - the smallest DT dwell ``K`` certified at a given ``h`` (and the largest
  disproved);
* :func:`dwell_table` - the largest certified ``h`` for each dwell in a list.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from fractions import Fraction
from typing import Any

from ..counterexamples.disproof import ct_mode_disproof
from ..counterexamples.dwell import DwellCounterexample, find_counterexample_dwell
from ..dwellresults import DwellCertifyResult, DwellRow, DwellTable, MinDwellResult
from ..errors import ArgumentError
from ..model.bounds import analytic_bounds
from ..model.dwell import Dwell, as_dwell, dwell_graph, variants_for
from ..model.graphs import GraphSet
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
    arbitrary_certificate,
    max_h_dwell,
    with_falsification,
)
from .engine import Engine, check_budget
from .maxh import max_certified_h
from .quadratic import quadratic_claim

__all__ = ["certify_dwell", "dwell_table", "min_dwell"]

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
    >>> certify_dwell(gs, "0.79", Dwell(2, ct=False)).verdict.name          # K = 1: 0.783
    'CERTIFIED'
    >>> certify_dwell(gs, "0.81", Dwell(2, ct=False)).verdict.name          # h_fals 0.8086
    'DISPROVED'
    """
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
                exact = [dyadic_symmetric_matrix(orth_to_rational(P, gs.p), bits=52)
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


# ---------------------------------------------------------------------------- the table
@pinned
def dwell_table(gs: GraphSet, K: Sequence[int] = (1, 2, 3, 5), *, tau: object = 0,
                ct: bool = True, rtol: float = 1e-6, max_solves: int = 24,
                falsify: bool = True, falsify_options: Mapping[str, Any] | None = None,
                interval: bool = True, progress: Progress | None = None) -> DwellTable:
    """The largest certified ``h`` for each DT dwell ``K`` in a list (same ``tau``, ``ct``).

    The ``K = 1`` certificate is computed once, and so is the arbitrary-switching answer of any
    kind (:func:`lmicons.max_certified_h`: a polytope, SOS, ... certificate proves every
    dwell); each row starts from the previous row's certificate (a certificate for ``K``
    proves every ``K' >= K``), so ``h_lo`` never decreases down the table and never falls
    below the arbitrary-switching ``h_lo``; and a counterexample of a longer dwell is one of
    every shorter dwell (its runs are long enough for both), so the cycle searches run from the
    longest dwell down, each started from the counterexample below it in the table
    (``falsify_options``: see :func:`lmicons.counterexamples.dwell.smallest_falsified_h_dwell`).

    Returns
    -------
    DwellTable

    Examples
    --------
    >>> import lmicons
    >>> t = dwell_table(lmicons.GraphSet.example("directed-switching-pair"), [1, 3],
    ...                 ct=False, falsify=False, interval=False)
    >>> [r.dwell.K for r in t.rows], t.rows[1].h_lo > t.rows[0].h_lo
    ([1, 3], True)
    """
    t0 = time.perf_counter()
    Ks = sorted({int(k) for k in K})
    if not Ks or Ks[0] < 1:
        raise ArgumentError(f"K must be a non-empty list of integers >= 1, got {K!r}")
    arb, cq, s0, _ = arbitrary_certificate(gs, rtol=rtol, max_solves=max_solves)
    # the arbitrary-switching answer of any kind (max_certified_h's): every row is >= it
    best_any = max_certified_h(gs, rtol=rtol, max_solves=max_solves).certificate
    results: list[Any] = []
    prev: DwellCertificate | None = None
    b = analytic_bounds(gs)
    for k in Ks:
        d = Dwell(k, tau, ct)
        r = max_h_dwell(gs, d, rtol=rtol, max_solves=max_solves, falsify=False,
                        interval=interval, start=prev, arbitrary=arb, cqlf=cq,
                        best_arbitrary=best_any, progress=progress)
        if k == Ks[0]:
            r = replace(r, sdp_solves=r.sdp_solves + s0)
        if r.certificate is not None:
            prev = r.certificate
        results.append(r)
    if falsify:       # longest dwell first: its counterexample starts the shorter ones' walks
        known = None
        for i in range(len(results) - 1, -1, -1):
            t1 = time.perf_counter()
            r = with_falsification(gs, results[i], dict(falsify_options or {}), start=known)
            results[i] = replace(r, seconds=r.seconds + time.perf_counter() - t1)
            known = results[i].counterexample or known
    rows = [DwellRow(r.dwell, r.h_lo, r.h_cover, r.h_fals, b.h_nec, r.sdp_solves, r.seconds,
                     r.verdict.name, r) for r in results]
    return DwellTable(gs.name, tuple(rows), b.h_nec, time.perf_counter() - t0)


@pinned
def min_dwell(gs: GraphSet, h: object, *, tau: object = 0, ct: bool = True,
              K_max: int = 64, max_solves: int = 16, falsify: bool = True) -> MinDwellResult:
    """The smallest DT dwell ``K`` certified at ``h`` (and the largest one disproved).

    ``K = 1, 2, 4, 8, ...`` until one is certified (or ``K_max``), then bisection between
    the last failure and it (a certificate for ``K`` proves every ``K' >= K``, and a
    cycle whose DT runs all last ``>= K`` disproves every ``K' <= K``).

    Returns
    -------
    MinDwellResult

    Examples
    --------
    >>> import lmicons
    >>> r = min_dwell(lmicons.GraphSet.example("directed-switching-pair"), "0.79",
    ...               ct=False)
    >>> r.K_falsified, r.K_certified                  # K = 1 is open there: [0.783, 0.806]
    (None, 2)
    """
    t0 = time.perf_counter()
    hq = to_level(h, "h")
    if isinstance(K_max, bool) or not isinstance(K_max, int) or K_max < 1:
        raise ArgumentError(f"K_max must be an integer >= 1, got {K_max!r}")
    tried: list[tuple[int, str]] = []
    results: dict[int, DwellCertifyResult] = {}

    def attempt(k: int) -> DwellCertifyResult:
        r = certify_dwell(gs, hq, Dwell(k, tau, ct), max_solves=max_solves, falsify=falsify)
        results[k] = r
        tried.append((k, r.verdict.name))
        return r

    def hopeless(r: DwellCertifyResult) -> bool:
        """No spanning tree, or one DT mode diverges held forever: no dwell helps."""
        cex = r.counterexample
        return r.verdict is Verdict.DISPROVED and (cex is None or len(cex.cycle) == 1)

    arb = max_certified_h(gs, max_solves=max_solves)
    if arb.certificate is not None and arb.certificate.h >= hq:
        # arbitrary switching is certified at h (by the max-h answer's certificate, of any
        # kind, which proves every h' <= its h): K = 1, every dwell
        return MinDwellResult(hq, 1, None, arb.certificate, None, Fraction(tau), ct,
                              ((1, "CERTIFIED"),), "K = 1 certified: arbitrary switching "
                              f"({arb.kind} certificate up to h = {arb.h_lo:.10g})",
                              time.perf_counter() - t0, gs.name)
    good = bad = None
    last_bad, k, stop = 0, 1, False
    while not stop:                     # K = 1, 2, 4, ... (and K_max), until one certifies
        r = attempt(k)
        if r.verdict is Verdict.CERTIFIED:
            good = k
            break
        if hopeless(r):
            break
        if r.verdict is Verdict.DISPROVED:
            bad = k
        last_bad = k
        stop = k >= K_max
        k = min(2 * k, K_max)
    if good is not None:                # bisection between the last failure and it
        lo, hi = last_bad, good
        while hi - lo > 1:
            mid = (lo + hi) // 2
            r = attempt(mid)
            if r.verdict is Verdict.CERTIFIED:
                hi = mid
            else:
                if r.verdict is Verdict.DISPROVED:
                    bad = max(bad or 0, mid)
                lo = mid
        good = hi
    cert = results[good].certificate if good is not None else None
    cexs = [results[k].counterexample for k in sorted(results)
            if results[k].counterexample is not None]
    cex = cexs[-1] if cexs else None
    single = cex is not None and len(cex.cycle) == 1
    if single:
        reason = "a DT mode alone does not converge at this h: no dwell time helps"
    elif good is None:
        reason = f"no dwell up to K = {K_max} certified"
    else:
        reason = f"K = {good} certified"
        reason += (f"; K = {bad} disproved by a dwell-respecting cycle" if bad is not None
                   else "; no smaller K disproved")
    return MinDwellResult(hq, good, None if single else bad, cert, cex, Fraction(tau), ct,
                          tuple(tried), reason, time.perf_counter() - t0, gs.name)
