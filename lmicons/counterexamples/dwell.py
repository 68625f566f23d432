"""Dwell-respecting counterexamples: periodic signals that obey the dwell times and diverge.

A :class:`DwellCounterexample` (file format ``lmicons-dwell-counterexample/1``) holds the
graph set, ``h``, the model and a switching cycle whose runs, read cyclically, all respect
the dwell times (:func:`lmicons.model.dwell.cycle_dwell_violation`); its check proves that
and then that the cycle does not converge (:func:`lmicons.counterexamples.cycles.check_cycle`: DT
steps exactly, CT flows in ball arithmetic). Repeated forever it is a signal of the model along
which some disagreement never decays: consensus under the model is false at ``h``.

The search works on *runs* as letters: ``A_s^k`` for ``k = K .. 2K - 1`` (every DT run of
``>= K`` steps is a product of such runs; at most :data:`MAX_RUN_LETTERS` lengths per graph)
and ``expm(-Lbar_s t)`` for the CT durations ``t`` searched (each ``>= tau``). Every product
of letters is dwell-respecting (consecutive runs of one mode merge into a longer one), so
:func:`lmicons.counterexamples.smp.max_growth_product` over them finds dwell-respecting cycles only.
:func:`smallest_falsified_h_dwell` walks down to the crossing of the best one found, as
:func:`lmicons.smallest_falsified_h` does for arbitrary switching; every budget counts work.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.linalg

from ..errors import ArgumentError, CertificateError, GraphSetError
from ..model.dwell import Dwell, as_dwell, cycle_dwell_violation
from ..model.graphs import GraphSet
from ..model.subspace import orthonormal_reduced
from ..proofs.exact import fraction_str, round_up, to_level
from ..proofs.jsonio import VERSION, JSONFile, exact_rational, json_float, now
from ..proofs.scope import system_words
from ..results import Verdict
from ..solvers.work import pinned
from .cycles import CycleCheck, check_cycle, cycle_str, parse_cycle, step_to_list
from .hfals import _Cycles, _pruning_norm
from .smp import max_growth_product, product_budget

__all__ = ["DWELL_COUNTEREXAMPLE_FORMAT", "DwellCounterexample", "DwellFalsifyResult",
           "dwell_letters", "find_counterexample_dwell",
           "smallest_falsified_h_dwell", "MAX_RUN_LETTERS"]

DWELL_COUNTEREXAMPLE_FORMAT = "lmicons-dwell-counterexample/1"

#: DT run lengths per graph used as letters: ``K .. min(2K - 1, K + MAX_RUN_LETTERS - 1)``.
MAX_RUN_LETTERS = 6
_BEAT = 1e-9


# ---------------------------------------------------------------------------- the file
@dataclass(frozen=True)
class DwellCounterexample(JSONFile):
    """A dwell-respecting switching cycle that provably does not converge.

    Attributes
    ----------
    graph_set : GraphSet
    h : Fraction
    dwell : Dwell
    cycle : tuple of tuple
        ``("DT", g)`` / ``("CT", g, tau)`` steps, first applied first, repeated forever.
    evidence : CycleCheck

    Examples
    --------
    >>> gs = GraphSet.example("path-3")                                 # h_nec = 2/3
    >>> c = DwellCounterexample(gs, Fraction(7, 10), Dwell(4), (("DT", "P3"),), None)
    >>> c.check().valid
    True
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> bad = (("DT", "G1"), ("DT", "G2"), ("DT", "G2"))              # a run of 1 < K
    >>> DwellCounterexample(gs, Fraction(9, 10), Dwell(2), bad, None).check().reason
    'the cycle is not a signal of the model: a DT run of G1 lasts 1 step(s) < K = 2'
    """

    graph_set: GraphSet
    h: Fraction
    dwell: Dwell
    cycle: tuple[tuple, ...]
    evidence: CycleCheck | None = field(repr=False)

    def check(self) -> CycleCheck:
        """Re-prove it: the cycle respects the model, and it does not converge."""
        why = cycle_dwell_violation(self.cycle, self.dwell)
        if why:
            return CycleCheck(False, f"the cycle is not a signal of the model: {why}", 0.0,
                              float("nan"), "none")
        return check_cycle(self.graph_set, self.h, self.cycle)

    @property
    def claim(self) -> str:
        gs = self.graph_set
        return (f"{system_words(gs)} does NOT reach consensus at h = {fraction_str(self.h)} "
                f"under the dwell-time model ({self.dwell}): the cycle {cycle_str(self.cycle)}, "
                "repeated forever, respects the dwell times (every run, read cyclically) and "
                "its transition matrix on the disagreement subspace has spectral radius >= 1.")

    def to_dict(self) -> dict[str, Any]:
        ev = self.evidence if self.evidence is not None else self.check()
        return {"format": DWELL_COUNTEREXAMPLE_FORMAT, "claim": self.claim,
                "h": fraction_str(self.h), "dwell": self.dwell.to_dict(),
                "cycle": [step_to_list(s) for s in self.cycle],
                "cycle_text": cycle_str(self.cycle),
                "basis": "T = A_k ... A_1 on y_i = x_i - x_n; DT step A = I - h Lrat_g, CT "
                         "step A = expm(-Lrat_g tau)",
                "evidence": ev.to_dict(), "graph_set": self.graph_set.to_dict(),
                "provenance": {"lmicons": VERSION, "created": now()}}

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "counterexample"
                  ) -> DwellCounterexample:
        """Read one from its JSON dictionary; the evidence is recomputed by checking it."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("h", "dwell", "cycle", "graph_set") if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != DWELL_COUNTEREXAMPLE_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {DWELL_COUNTEREXAMPLE_FORMAT!r})")
        h = exact_rational(data["h"], "h", source)
        if h <= 0:
            raise CertificateError(f"{source}: h must be > 0")
        d = data["dwell"]
        try:
            if not isinstance(d, dict) or isinstance(d.get("K"), bool) or not isinstance(
                    d.get("K"), int):
                raise ArgumentError("dwell must be an object with an integer K, tau, ct")
            dwell = Dwell(d["K"], exact_rational(d.get("tau", "0"), "dwell.tau", source),
                          d.get("ct", True))
            gs = GraphSet.from_dict(data["graph_set"], source="graph_set")
            if not isinstance(data["cycle"], list):
                raise ArgumentError("cycle must be a list of steps")
            cycle = parse_cycle(gs, [tuple(s) if isinstance(s, list) else s
                                     for s in data["cycle"]])
        except (ArgumentError, GraphSetError) as exc:
            raise CertificateError(f"{source}: {exc}") from None
        out = cls(gs, h, dwell, cycle, None)
        return cls(gs, h, dwell, cycle, out.check())

    def __str__(self) -> str:
        return (f"Dwell counterexample for {self.graph_set.name!r} at h = "
                f"{fraction_str(self.h)} ({self.dwell}): {cycle_str(self.cycle)}")


# ---------------------------------------------------------------------------- letters
def _default_taus(h: Fraction, dwell: Dwell) -> tuple[Fraction, ...]:
    if dwell.tau > 0:
        return (dwell.tau, 2 * dwell.tau)
    return (h / 2, 2 * h)


def dwell_letters(gs: GraphSet, h: Fraction, dwell: Dwell,
                  taus: Sequence[Fraction] | None = None
                  ) -> tuple[list[tuple[tuple, ...]], list[np.ndarray]]:
    """The runs the search composes: their steps and their maps (orthonormal basis).

    Examples
    --------
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> runs, mats = dwell_letters(gs, Fraction(4, 5), Dwell(2, ct=False))
    >>> [len(r) for r in runs], mats[1].shape
    ([2, 3, 2, 3], (4, 4))
    """
    lbars = orthonormal_reduced(gs)
    k = gs.dim
    tq = _default_taus(h, dwell) if taus is None else tuple(Fraction(t) for t in taus)
    if dwell.ct and any(t < dwell.tau or t <= 0 for t in tq):
        raise ArgumentError(f"every CT duration searched must be >= tau = "
                            f"{fraction_str(dwell.tau)} and > 0")
    runs: list[tuple[tuple, ...]] = []
    mats: list[np.ndarray] = []
    last = min(2 * dwell.K - 1, dwell.K + MAX_RUN_LETTERS - 1)
    for g, Lb in zip(gs.graph_names, lbars, strict=True):
        A = np.eye(k) - float(h) * Lb
        for j in range(dwell.K, last + 1):
            runs.append((("DT", g),) * j)
            mats.append(np.linalg.matrix_power(A, j))
        if dwell.ct:
            for t in tq:
                runs.append((("CT", g, t),))
                mats.append(scipy.linalg.expm(-float(t) * Lb))
    return runs, mats


@dataclass(frozen=True)
class _Search:
    cycles: tuple[tuple, ...]
    growths: tuple[float, ...]
    products: int
    searched_runs: int
    exhaustive: bool


def _search(gs: GraphSet, h: Fraction, dwell: Dwell, *, norm: Any, lower: float | None,
            max_length: int, max_products: int | None, taus: Sequence[Fraction] | None,
            max_candidates: int = 10) -> _Search:
    runs, mats = dwell_letters(gs, h, dwell, taus)
    keep = [i for i, M in enumerate(mats) if np.all(np.isfinite(M))]
    runs, mats = [runs[i] for i in keep], [mats[i] for i in keep]
    P = None if isinstance(norm, str) else norm
    r = max_growth_product(mats, max_length=max_length, max_products=max_products, norm_P=P,
                           lower=lower, max_candidates=max_candidates)
    cycles = tuple(tuple(s for i in w for s in runs[i]) for w in r.words)
    return _Search(cycles, r.growths, r.products, r.covered, r.exhaustive)


def _passes(d: Dwell) -> tuple[Dwell, ...]:
    """The letter sets searched, in order: DT runs alone, then (with CT modes) with CT
    flows too (a DT-only cycle is a signal of the model either way)."""
    return (Dwell(d.K, d.tau, False), d) if d.ct else (d,)


def _check_candidates(gs: GraphSet, h: Fraction, d: Dwell, s: _Search,
                      last: CycleCheck | None, tried: int, max_checks: int
                      ) -> tuple[DwellCounterexample | None, CycleCheck | None, int]:
    """Check a search's growing cycles (best first) until one is proved or the check
    budget ends."""
    for cycle, g in zip(s.cycles, s.growths, strict=True):
        if g < 1 - _BEAT or tried >= max_checks:
            break
        tried += 1
        last = check_cycle(gs, h, cycle)
        if last.valid:
            return DwellCounterexample(gs, h, d, cycle, last), last, tried
    return None, last, tried


# ---------------------------------------------------------------------------- h_fals
@dataclass(frozen=True)
class DwellFalsified:
    """Result of :func:`smallest_falsified_h_dwell`."""

    counterexample: DwellCounterexample | None
    searches: int
    products: int
    checks: int
    settled: bool
    reason: str
    seconds: float

    @property
    def h_fals(self) -> Fraction | None:
        return None if self.counterexample is None else self.counterexample.h


@pinned
def smallest_falsified_h_dwell(gs: GraphSet, lo: object, hi: object, dwell: Any, *,
                               rtol: float = 1e-3, max_searches: int = 8,
                               max_checks: int = 30, max_length: int = 16,
                               max_products: int | None = None, norm: Any = "auto",
                               taus: Sequence[object] | None = None,
                               start: DwellCounterexample | None = None) -> DwellFalsified:
    """The smallest ``h`` in ``(lo, hi]`` with a checked dwell-respecting counterexample.

    The single DT modes first (one mode held forever respects every dwell: its crossing is
    that graph's ``h_nec``), then, at the best counterexample's ``h``, a search over runs
    (:func:`dwell_letters`) for cycles that grow there; the lowest crossing that checks is
    the next counterexample, until none grows (settled) or a budget ends it.

    Parameters
    ----------
    gs : GraphSet
    lo, hi : rational-like
        The bracket to search (``lo``: e.g. the certified ``h``).
    dwell : Dwell, int or mapping
    rtol : float
        Stop once ``(h_fals - lo) / h_fals <= rtol``.
    max_searches, max_checks, max_length, max_products
        Work budgets: searches, rigorous checks, runs per cycle, products per search
        (default :func:`lmicons.counterexamples.smp.product_budget`).
    norm : "auto", "identity" or array
        Pruning norm (``"auto"``: the least-violating CQLF at ``lo``, one SDP).
    taus : sequence, optional
        CT durations searched (each ``>= tau``; default ``tau, 2 tau``, or ``h/2, 2h`` when
        ``tau = 0``).
    start : DwellCounterexample, optional
        A counterexample already known (e.g. of a longer dwell, whose signals are also
        signals of this model): the walk starts from it when it checks for this model.

    Returns
    -------
    DwellFalsified

    Examples
    --------
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> r = smallest_falsified_h_dwell(gs, "0.79", "0.82", Dwell(2, ct=False))
    >>> 0.80 < float(r.h_fals) < 0.81117, r.counterexample.check().valid
    (True, True)
    """
    t0 = time.perf_counter()
    d = as_dwell(dwell)
    loq, hiq = to_level(lo, "lo"), to_level(hi, "hi")
    if loq >= hiq:
        raise ArgumentError(f"lo = {float(loq):.10g} must be below hi = {float(hiq):.10g}")
    tq = None if taus is None else tuple(to_level(t, f"taus[{i}]") for i, t in enumerate(taus))
    cyc = _Cycles(gs)
    checks = [0]
    budget = product_budget(gs.dim) if max_products is None else int(max_products)

    def at_crossing(cycle: tuple, top: Fraction) -> DwellCounterexample | None:
        cross = cyc.crossing(cycle, float(loq), float(top))
        for bump in (1e-10, 1e-8, 1e-6):
            hr = max(round_up(cross * (1 + bump), 12), loq)
            if hr >= top or checks[0] >= max_checks:
                return None
            checks[0] += 1
            c = check_cycle(gs, hr, cycle)
            if c.valid:
                return DwellCounterexample(gs, hr, d, tuple(cycle), c)
        return None

    best: DwellCounterexample | None = None
    if start is not None and loq < start.h <= hiq:
        mine = DwellCounterexample(gs, start.h, d, tuple(start.cycle), None)
        chk = mine.check()
        if chk.valid:
            best = DwellCounterexample(gs, start.h, d, tuple(start.cycle), chk)
    singles = [] if best is not None else sorted(((("DT", g),) for g in gs.graph_names),
                     key=lambda c: cyc.crossing(c, float(loq), float(hiq)))
    for cycle in singles:
        best = at_crossing(cycle, hiq)
        if best is not None:
            break
    if best is None:
        for g in gs.graph_names:
            if checks[0] >= max_checks:
                break
            checks[0] += 1
            c = check_cycle(gs, hiq, [("DT", g)])
            if c.valid:
                best = DwellCounterexample(gs, hiq, d, (("DT", g),), c)
                break
    P = _pruning_norm(gs, loq, norm)
    P = P if not isinstance(P, str) else "identity"
    searches = products = 0
    covered = max_length
    stop = "searches"
    while True:
        if best is not None and best.h - loq <= Fraction(rtol) * best.h:
            stop = "closed"
            break
        if searches >= max_searches:
            break
        if checks[0] >= max_checks:
            stop = "checks"
            break
        h = hiq if best is None else best.h
        found, beat = None, []
        # DT runs alone first (deeper for the same work: CT flows prune badly), then with CT
        for dd in _passes(d):
            s = _search(gs, h, dd, norm=P, lower=1.0, max_length=max_length,
                        max_products=budget, taus=tq)
            searches += 1
            products += s.products
            covered = s.searched_runs if not dd.ct else min(covered, s.searched_runs)
            beat = [c for c, g in zip(s.cycles, s.growths, strict=True) if g > 1 + _BEAT]
            order = sorted((cyc.crossing(c, float(loq), float(h)), i)
                           for i, c in enumerate(beat[:5]))
            for _, i in order:
                cex = at_crossing(beat[i], h)
                if cex is not None and (best is None or cex.h < best.h):
                    found = cex
                    break
            if found is not None:
                break
        if found is None:
            stop = "settled" if not beat else "unproved"
            break
        best = found
    why = {"closed": "the bracket is closed to rtol",
           "settled": "no dwell-respecting cycle of up to "
                      f"{covered} runs found that grows there (floating point"
                      + ("" if covered >= max_length else
                         f"; the work budget ended the search before {max_length}") + ")",
           "searches": "the budget of searches ended the walk",
           "checks": "the budget of rigorous checks ended the walk",
           "unproved": "cycles that grow in floating point failed their rigorous checks"}[stop]
    head = ("no checked counterexample" if best is None else
            f"h_fals = {float(best.h):.12g}: {cycle_str(best.cycle)} ({len(best.cycle)} steps)")
    return DwellFalsified(best, searches, products, checks[0], stop == "settled",
                          f"{head}; {why} ({searches} searches, {products} products, "
                          f"{checks[0]} checks)", time.perf_counter() - t0)


# ---------------------------------------------------------------------------- at one h
@dataclass(frozen=True)
class DwellFalsifyResult:
    """Result of :func:`lmicons.find_counterexample` with ``dwell=``.

    Attributes
    ----------
    verdict : Verdict
        DISPROVED with a checked dwell-respecting counterexample, else INCONCLUSIVE.
    dwell : Dwell
    h, h_exact
    cycle : tuple or None
    counterexample : DwellCounterexample or None
    check : CycleCheck or None
    growth : float
        Best growth per run found (floating point).
    products : int
    searched_length : int
        Runs per cycle examined completely.
    exhaustive : bool
    reason : str
    seconds : float
    graph_set : str
    """

    verdict: Verdict
    dwell: Dwell
    h: float
    h_exact: Fraction
    cycle: tuple | None
    counterexample: DwellCounterexample | None = field(repr=False)
    check: CycleCheck | None = field(repr=False)
    growth: float
    products: int
    searched_length: int
    exhaustive: bool
    reason: str
    seconds: float
    graph_set: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"verdict": self.verdict.name, "dwell": self.dwell.to_dict(),
                "h": fraction_str(self.h_exact),
                "cycle": None if self.cycle is None else [step_to_list(s) for s in self.cycle],
                "growth": json_float(self.growth), "products": self.products,
                "searched_length": self.searched_length, "exhaustive": self.exhaustive,
                "counterexample": None if self.counterexample is None
                else self.counterexample.to_dict(),
                "reason": self.reason, "seconds": self.seconds, "graph_set": self.graph_set}


@pinned
def find_counterexample_dwell(gs: GraphSet, h: object, dwell: Any, *, max_length: int = 16,
                              max_products: int | None = None, norm: Any = "auto",
                              taus: Sequence[object] | None = None,
                              max_checks: int = 20) -> DwellFalsifyResult:
    """Search a dwell-respecting cycle that does not converge at ``h``, and check it.

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
    dwell : Dwell, int or mapping
    max_length : int
        Runs per cycle (letters of :func:`dwell_letters`).
    max_products : int, optional
        Products examined (default :func:`lmicons.counterexamples.smp.product_budget`).
    norm : "auto", "identity" or array
    taus : sequence, optional
        CT durations searched (each ``>= tau``).
    max_checks : int
        Rigorous checks.

    Returns
    -------
    DwellFalsifyResult

    Examples
    --------
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> r = find_counterexample_dwell(gs, "0.8059", 1)        # arbitrary switching
    >>> r.verdict.name, len(r.cycle)
    ('DISPROVED', 16)
    >>> find_counterexample_dwell(gs, "0.8059", Dwell(3, ct=False)).verdict.name
    'INCONCLUSIVE'
    """
    t0 = time.perf_counter()
    d = as_dwell(dwell)
    hq = to_level(h, "h")
    tq = None if taus is None else tuple(to_level(t, f"taus[{i}]") for i, t in enumerate(taus))
    for g in gs.graph_names:                 # a DT mode held forever: every dwell allows it
        c = check_cycle(gs, hq, [("DT", g)])
        if c.valid:
            cex = DwellCounterexample(gs, hq, d, (("DT", g),), c)
            return DwellFalsifyResult(Verdict.DISPROVED, d, float(hq), hq, cex.cycle, cex, c,
                                      c.rho, 0, 1, False, f"the DT mode of {g} held forever "
                                      f"does not converge: {c.reason}",
                                      time.perf_counter() - t0, gs.name)
    P = _pruning_norm(gs, hq, norm)
    P = P if not isinstance(P, str) else "identity"
    budget = product_budget(gs.dim) if max_products is None else int(max_products)
    last: CycleCheck | None = None
    tried = 0
    for dd in _passes(d):
        s = _search(gs, hq, dd, norm=P, lower=None, max_length=max_length,
                    max_products=budget, taus=tq)
        done, last, tried = _check_candidates(gs, hq, d, s, last, tried, max_checks)
        if done is not None:
            return DwellFalsifyResult(Verdict.DISPROVED, d, float(hq), hq, done.cycle, done,
                                      done.evidence, s.growths[0], s.products, s.searched_runs,
                                      s.exhaustive, f"the dwell-respecting cycle "
                                      f"{cycle_str(done.cycle)} repeated forever does not "
                                      f"converge: {done.evidence.reason}",
                                      time.perf_counter() - t0, gs.name)
    best = s.growths[0] if s.growths else 0.0
    if last is not None:
        why = (f"floating point sees growth (per run {best:.10g}) but the rigorous check "
               f"failed: {last.reason}")
    else:
        why = (f"no dwell-respecting cycle of up to {s.searched_runs} runs found that "
               f"diverges (best growth per run {best:.10g}"
               + ("; exhaustive)" if s.exhaustive else "; the work budget ended the search)"))
    return DwellFalsifyResult(Verdict.INCONCLUSIVE, d, float(hq), hq, None, None, last, best,
                              s.products, s.searched_runs, s.exhaustive, why,
                              time.perf_counter() - t0, gs.name)
