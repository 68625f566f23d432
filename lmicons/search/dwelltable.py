"""The dwell questions over several dwells: :func:`dwell_table` (the largest certified ``h`` for
each DT dwell ``K``) and :func:`min_dwell` (the smallest ``K`` certified at ``h``).

Both compare the dwell searches (:mod:`lmicons.search.dwell`, :mod:`lmicons.search.dwelldecide`)
with the default arbitrary-switching answer (:func:`lmicons.max_certified_h`, a certificate of
any kind: it proves every dwell), so no row falls below it (issue 25). A module of its own so
that :mod:`lmicons.search.dwelldecide`, which ``certify`` imports, need not import the max-h
search (which imports ``certify`` for pointwise families).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from fractions import Fraction
from typing import Any

from ..dwellresults import DwellCertifyResult, DwellRow, DwellTable, MinDwellResult
from ..errors import ArgumentError
from ..model.bounds import analytic_bounds
from ..model.dwell import Dwell
from ..model.graphs import GraphSet
from ..model.network import with_model
from ..proofs.dwell import DwellCertificate
from ..proofs.exact import to_level
from ..results import SearchStep, Verdict
from ..solvers.work import pinned
from ..stages import stage
from .dwell import arbitrary_certificate, max_h_dwell, with_falsification
from .dwelldecide import certify_dwell
from .maxh import max_certified_h

__all__ = ["dwell_table", "min_dwell"]

Progress = Callable[[SearchStep], None]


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
    with_model(gs, dwell=True)      # pointwise families: not covered
    t0 = time.perf_counter()
    Ks = sorted({int(k) for k in K})
    if not Ks or Ks[0] < 1:
        raise ArgumentError(f"K must be a non-empty list of integers >= 1, got {K!r}")
    with stage("arbitrary switching (K = 1)"):
        arb, cq, s0, _ = arbitrary_certificate(gs, rtol=rtol, max_solves=max_solves)
        # the arbitrary-switching answer of any kind (max_certified_h's): every row is >= it
        best_any = max_certified_h(gs, rtol=rtol, max_solves=max_solves).certificate
    results: list[Any] = []
    prev: DwellCertificate | None = None
    b = analytic_bounds(gs)
    for i, k in enumerate(Ks):
        d = Dwell(k, tau, ct)
        with stage(f"dwell K = {k} (row {i + 1} of {len(Ks)})"):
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
            with stage(f"dwell K = {Ks[i]}: counterexample search"):
                r = with_falsification(gs, results[i], dict(falsify_options or {}),
                                       start=known)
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
    >>> r.K_falsified, r.K_certified          # arbitrary switching is certified at 0.79
    (None, 1)
    """
    with_model(gs, dwell=True)      # pointwise families: not covered
    t0 = time.perf_counter()
    hq = to_level(h, "h")
    if isinstance(K_max, bool) or not isinstance(K_max, int) or K_max < 1:
        raise ArgumentError(f"K_max must be an integer >= 1, got {K_max!r}")
    tried: list[tuple[int, str]] = []
    results: dict[int, DwellCertifyResult] = {}

    def attempt(k: int) -> DwellCertifyResult:
        with stage(f"dwell K = {k}"):
            r = certify_dwell(gs, hq, Dwell(k, tau, ct), max_solves=max_solves,
                              falsify=falsify)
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
