"""The upper end of a max-h bracket: ``h_fals``, the crossing of the best diverging cycle.

:func:`with_falsification` adds it to a :class:`lmicons.MaxHResult` (for
:func:`lmicons.max_certified_h`, linear protocol or a sector of couplings), with the trace
steps of its searches.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from fractions import Fraction
from typing import Any

from ..counterexamples.cycles import check_cycle, cycle_str
from ..counterexamples.falsify import smallest_falsified_h
from ..model.graphs import GraphSet
from ..model.sector import Sector, linear_text
from ..proofs.counterexample import Counterexample
from ..proofs.exact import decimal_str, float_above
from ..results import MaxHResult, SearchStep
from .protocol import wrap_counterexample

__all__ = ["with_falsification"]

Progress = Callable[[SearchStep], None]

# The counterexample search after the CQLF bracket: cycles of up to _FALSIFY_MAX_LENGTH steps;
# its budgets count work (lmicons.counterexamples.hfals: searches, products per search scaled with
# n, checks), never seconds, unless falsify_options["time_limit"] (or the deprecated "budget") asks
# for it.
_FALSIFY_MAX_LENGTH = 16


def with_falsification(gs: GraphSet, r: MaxHResult, t0: float,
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
    seen: list[Fraction] = []         # the checked h_fals so far

    def report(run: Any, best: Any) -> None:
        top = float_above(best.h / g) if best is not None else float(hi / g)
        if best is not None and (not seen or best.h < seen[-1]):
            seen.append(best.h)      # this search lowered h_fals: a new checked cycle
            status, what = "disproved", f"checked h_fals {top:.10g}"
        elif best is not None:
            status = "no faster cycle"
            what = f"h_fals stays {top:.10g}"
        else:
            status, what = "none found", "no checked counterexample yet"
        step = SearchStep(len(r.trace) + len(fsteps) + 1, "falsify", float(run.h / g), status,
                          None, None, r.h_lo, max(top, r.h_lo), run.seconds,
                          f"[h_fals] {run.products} products, cycles of up to "
                          f"{run.searched_length} steps; {what}",
                          certified="lo" if r.certificate is not None else "")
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
