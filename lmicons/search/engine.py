"""The level search: one engine (:class:`Engine`) over every family of certificates.

A *family* (:class:`Family`) maps a level ``theta`` (``h``, ``rho_c``, the DT exponent,
``alpha``, or a claim) to conditions whose solutions are certificates: it declares its solver
model once, says how to solve it at a level, the level a candidate certifies by itself, how to
round a candidate to an exact certificate and which verifier proves it, and optionally a dual
bound. The families are the CQLF's (:mod:`lmicons.search.cqlf`), the polynomial (SOS) ones of each
degree (:mod:`lmicons.search.polynomial`), the S-procedure's of a sector
(:mod:`lmicons.search.sector_family`), the path-complete ones (:mod:`lmicons.search.pathcomplete`)
and the dwell ones (:mod:`lmicons.search.dwell`).

The engine owns the strategy, written once (docs/DESIGN.md sections 4, 10, 11, 14): it pools
candidates, probes the limit, then steps, each solve jumping to the new candidate's *own*
level (not to the trial level):

* **Dinkelbach steps** when the family's problem takes a normalizer (a centre ``P_k`` and the
  derivative of its conditions in the level): scaled Dinkelbach chains posed just above the
  current level, with extrapolation when the steps shrink geometrically, retries with the plain
  normalisation and a bracket solve where a chain stalls;
* **bracket steps** otherwise (``Family.dinkelbach = False``): the midpoint of the bracket, then
  the secant of the margins with the Illinois correction, clipped inside the bracket.

Both share the stop rules (the bracket within ``rtol``, a claim reached, the solve budget, an
explicit deadline), the labels of the upper end (a solver's "no certificate here" is a
*solver claim*, a dual bound or an exact check a proof) and the exact rounding of the best
candidates (:meth:`Engine.certificate`). Nothing is certified until the family's verifier
proves the rounded certificate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..proofs.exact import float_below
from ..proofs.verify import CheckResult
from ..results import SearchStep
from ..solvers.work import Deadline
from .candidates import Candidate
from .family import CONVERGED, INFEASIBLE, Family, dt_exponent, kappa_up

__all__ = ["Family", "Pooled", "Engine", "check_budget", "check_rtol", "dt_exponent",
           "kappa_up"]

Progress = Callable[[SearchStep], None]

# the margins read as "infeasible at this level" and "at the boundary" (lmicons.search.family)
_INFEASIBLE, _CONVERGED = INFEASIBLE, CONVERGED
# Candidates with a worse condition number cannot keep their positive definiteness through
# the 52-bit rounding of the exact check; they are not pooled.
_MAX_COND = 1e12
# Dinkelbach chains start only from candidates conditioned better than this: a nearly
# singular P makes the normalisers G_s(P_k) degenerate and the steps meaningless.
_MAX_CHAIN_COND = 1e8
# the best candidates rounded and sent to the exact check
_ROUNDED = 6


# ---------------------------------------------------------------------------- the engine
@dataclass
class Pooled:
    theta: float
    cand: Candidate


@dataclass
class _Chain:
    """A Dinkelbach chain: its level, its centre, the levels it went through."""

    level: float
    P: np.ndarray
    coarse: bool
    hist: list[float] = field(default_factory=list)
    crawl: int = 0


class Engine:
    """Runs one family's level search and records its trace.

    Parameters
    ----------
    fam : Family
    rtol : float
        Stop when the bracket ``[best, top]`` is within ``rtol / 2`` (relative).
    max_solves : int
        Solver calls allowed.
    steps : list of SearchStep
        The trace is appended here.
    progress : callable, optional
        Called with every step.
    deadline : Deadline, optional
        An explicit time limit: no solve starts after it. None: the budget is solves.

    Attributes
    ----------
    pool : list of Pooled
        Every candidate that certifies something above the family's base.
    hi, hi_basis : float, str
        The upper end and what it rests on (the family's limit, or ``"solver"``: an accurate
        solve found no certificate there, a claim about the family, not a proof).
    top : float
        Where the search stops looking: ``hi``, or lower where a solve gave no information
        (bracket steps do not look above it again).
    solves : int
    stop_at : float or None
        Stop once a candidate's own level exceeds it (a claim to decide).
    """

    def __init__(self, fam: Family, rtol: float, max_solves: int, steps: list[SearchStep],
                 progress: Progress | None, deadline: Deadline | None = None) -> None:
        self.fam, self.rtol, self.max_solves = fam, rtol, max_solves
        self.deadline = deadline  # an explicit time limit only (None: the budget is solves)
        self.steps, self.progress = steps, progress
        self.pool: list[Pooled] = []
        self.hi = fam.limit
        self.hi_basis = fam.limit_basis
        self.duals: list[tuple[float, tuple[np.ndarray, ...]]] = []
        self.solves = 0
        self.stop_at: float | None = None   # stop once a candidate's own level exceeds it
        # the highest level an exact check has proved (the family's base until one passes):
        # what the trace states as the certified end of the bracket
        self.proved = fam.base
        self.gs_for_claims = fam.gs
        # bracket steps: no information above noinfo; the lower end of the bracket (the
        # levels the solver found feasible); the secant's two sides and the last one moved
        self.noinfo = math.inf
        self.floor = fam.base
        self._pos: tuple[float, float] | None = None
        self._neg: tuple[float, float] | None = None
        self._side = ""
        # Dinkelbach steps: the running chain, the starts used, the plain probes made
        self._chain: _Chain | None = None
        self._used: list[np.ndarray] = []
        self._tries = 0
        self._probe_level = fam.limit

    # bookkeeping
    @property
    def best(self) -> Pooled | None:
        return max(self.pool, key=lambda p: p.theta) if self.pool else None

    @property
    def top(self) -> float:
        return min(self.hi, self.noinfo)

    @property
    def bracketing(self) -> bool:
        return not self.fam.dinkelbach

    def _scale(self, x: float) -> float:
        return max(abs(x), 1e-12)

    def lower(self) -> float:
        """The lower end of the bracket: the best candidate's level, or the levels the
        solver found feasible (bracket steps), or the family's base."""
        b = self.best
        return max(b.theta if b is not None else -math.inf, self.floor)

    def close(self) -> bool:
        b = self.best
        if b is not None and self.stop_at is not None and b.theta > self.stop_at:
            return True   # certify(): a candidate reaches the claim, no need to go further
        lo = self.lower()
        return lo > -math.inf and self.top - lo <= 0.5 * self.rtol * self._scale(self.top)

    def bracket(self) -> tuple[float, float, str, float | None]:
        """The bracket as a step reports it, in displayed units: ``(lo, hi, certified,
        candidate)`` with ``lo <= hi``. The certified end is what exact checks have proved
        (the family's base until one passes), never a floating-point candidate's level; the
        other end is the search's top, kept at or above the certified end (a family whose
        own upper end lies below a level proved before it has nothing left to find)."""
        fam = self.fam
        proved = self.proved
        top = max(self.top, proved)
        tag = "lo" if proved > fam.base else ""
        a, z = fam.show(proved), fam.show(top)
        b = self.best
        cand = None if b is None or not math.isfinite(b.theta) else fam.show(b.theta)
        if fam.decreasing:          # the DT factor: smaller is better, the certified end is hi
            return z, a, "hi" if tag else "", cand
        return a, z, tag, cand

    def log(self, kind: str, level: float | None, status: str, margin: float | None,
            own: float | None, seconds: float, note: str = "") -> None:
        show = self.fam.show
        lo, hi, tag, cand = self.bracket()
        shown = None if level is None or not math.isfinite(level) else show(level)
        step = SearchStep(len(self.steps) + 1, kind, shown, status,
                          margin, None if own is None or not math.isfinite(own) else show(own),
                          lo, hi, seconds, (f"[{self.fam.name}] " + note).strip(),
                          certified=tag, candidate=cand)
        self.steps.append(step)
        if self.progress is not None:
            self.progress(step)

    def _admit(self, theta: float, cand: Candidate) -> str:
        """Put a candidate in the pool if it certifies something and can survive rounding."""
        if not (math.isfinite(theta) and theta > self.fam.base):
            return "certifies nothing here"
        cond = self.fam.condition(cand.P)
        if cand.exact is None and not cond < _MAX_COND:
            return f"rejected: cond(P) = {cond:.1e} is too large for a 52-bit certificate"
        self.pool.append(Pooled(theta, cand))
        if self.hi_basis == "solver" and theta >= self.hi:
            # a candidate beyond the solver's "no certificate" claim refutes the claim
            self.hi, self.hi_basis = self.fam.limit, self.fam.limit_basis
        return ""

    def add(self, cand: Candidate, kind: str = "candidate", seconds: float = 0.0) -> float:
        """Pool a candidate that needs no solve (a closed form, a lower rung's certificate)."""
        theta = self.fam.own_level(cand, None)
        if cand.claim_h is not None and cand.exact is not None and self.fam.claims_h:
            # an exact construction: its level is what the exact check proves, not what
            # floating point makes of an ill-conditioned P
            _, res = self.fam.prove(self.gs_for_claims, cand, cand.claim_h, Fraction(0),
                                    Fraction(1), cand.label)
            if res.valid:
                theta = max(theta, float_below(cand.claim_h)) if math.isfinite(theta) \
                    else float_below(cand.claim_h)
                self.proved = max(self.proved, math.nextafter(float_below(cand.claim_h),
                                                              -math.inf))
        note = self._admit(theta, cand)
        # a candidate that certifies nothing tried no level: none is shown
        shown = theta if not note and math.isfinite(theta) else None
        self.log(kind, shown, "no-sdp", None, shown, seconds,
                 (cand.label + ("; " + note if note else "")))
        return theta

    def solve(self, kind: str, theta: float, center: np.ndarray | None, coarse: bool = False,
              p_margin: bool = True
              ) -> tuple[bool, float | None, float | None, np.ndarray | None]:
        """One solve at level theta (if the budget allows).

        Returns (accurate, margin, own level of the new candidate, its P)."""
        left = self.max_solves - self.solves
        if left <= 0:
            return False, None, None, None
        fam = self.fam
        out = fam.solve(theta, center=center, coarse=coarse, p_margin=p_margin,
                        max_calls=min(2, left))
        self.solves += out.calls
        own = None
        admitted = False
        note = "no information at this step"
        if coarse:
            note = "coarse tolerance; " + note
        extra = getattr(fam.problem, "describe_last", None)
        if extra is not None:
            note = f"{note}; {extra()}"
        # bracket steps also pool what an inaccurate solve proposes (only the exact check
        # decides); it bounds nothing
        proposes = out.accurate or (self.bracketing and out.P is not None
                                    and out.margin is not None and out.margin > _CONVERGED)
        if proposes:
            assert out.P is not None and out.margin is not None
            cand = fam.candidate(out, theta)
            own = fam.own_level(cand, theta)
            if self.bracketing and math.isfinite(own):
                own = min(own, self.top)   # bracket steps do not look above their top
            why = self._admit(own, cand)
            admitted = not why
            note = why + (f"; {extra()}" if extra is not None else "")
        if out.accurate:
            # a first-order solver's negative margin is no claim of infeasibility
            claims = getattr(fam.problem, "claims_infeasibility", True)
            bound = None if coarse or not claims else fam.upper_bound(out, theta)
            if bound is not None and bound < self.hi and (
                    self.best is None or bound > self.best.theta):
                self.hi, self.hi_basis = bound, "solver"
                if self.bracketing:
                    note = "no certificate of this family at this level (solver claim)"
            if not coarse and out.margin < 0:
                dual = fam.dual_bound(out)
                if dual is not None and getattr(out, "dt_duals", None) is not None:
                    self.duals.append((dual, out.dt_duals))
        if self.bracketing:
            self._bracket(theta, out, admitted)
        self.log(kind, theta, out.status, out.margin, own, out.seconds, note)
        if not out.accurate:
            return False, None, None, None
        return True, out.margin, own, out.P

    def _bracket(self, theta: float, out: Any, admitted: bool) -> None:
        """What a solve at ``theta`` says of the bracket (bracket steps): a feasible accurate
        answer whose candidate was pooled is a point below the limit (the lower end moves up
        to it, its margin is the secant's positive side), a clearly infeasible one a point
        above it (a solver claim, the negative side); anything else is no information, and
        the search does not look above ``theta`` again. The Illinois correction halves the
        weight of the side that did not move twice in a row."""
        m = out.margin
        if admitted and out.accurate and m is not None and m > _CONVERGED:
            self.floor = max(self.floor, theta)
            self._pos = (theta, m)
            if self._side == "pos" and self._neg is not None:
                self._neg = (self._neg[0], 0.5 * self._neg[1])
            self._side = "pos"
        elif out.accurate and m is not None and m < _INFEASIBLE:
            # (the solver claim itself lowered hi)
            if self._neg is None or theta < self._neg[0]:
                self._neg = (theta, m)
            if self._side == "neg" and self._pos is not None:
                self._pos = (self._pos[0], 0.5 * self._pos[1])
            self._side = "neg"
        elif not admitted:
            self.noinfo = min(self.noinfo, theta)

    def budget(self) -> bool:
        if self.deadline is not None and self.solves and self.deadline.expired():
            return False
        return self.solves < self.max_solves

    def _starts(self, used: list[np.ndarray]) -> Pooled | None:
        """The best pooled candidate, well conditioned, not yet used to start a chain."""
        fresh = [p for p in self.pool
                 if not any(p.cand.P is u for u in used)
                 and self.fam.condition(p.cand.P) < _MAX_CHAIN_COND]
        return max(fresh, key=lambda p: p.theta) if fresh else None

    # ------------------------------------------------------------------------ the search
    def run(self) -> None:
        """The level search: a probe near the limit, then steps (Dinkelbach or bracket)
        until the bracket is within ``rtol``, a claim is reached, the strategy has nothing
        more to try or the budget is spent."""
        fam = self.fam
        if self.close() or not self.budget():
            return
        # 1. probe near the limit
        probe = fam.limit - 0.5 * self.rtol * self._scale(fam.limit)
        self._probe_level = probe
        b = self.best
        if fam.probe and (fam.probe_gap is None or b is None or (
                fam.limit - b.theta <= fam.probe_gap * self._scale(fam.limit))):
            self.solve("probe", probe, None if b is None else b.cand.P)
        # 2. steps
        step = self._dinkelbach_step if fam.dinkelbach else self._bracket_step
        while not self.close() and self.budget():
            if not step():
                return

    def _bracket_step(self) -> bool:
        """One bracket step: the midpoint of ``[lower, top]``, or the secant of the margins
        at the two sides (Illinois-corrected) kept 5% inside the bracket."""
        lo, top = self.lower(), self.top
        if not (math.isfinite(lo) and top > lo):
            return False
        width = top - lo
        theta, kind = lo + 0.5 * width, "bisect"
        pos, neg = self._pos, self._neg
        if self.fam.secant and pos is not None and neg is not None and pos[1] > 0 > neg[1]:
            guess = pos[0] + (neg[0] - pos[0]) * pos[1] / (pos[1] - neg[1])
            theta, kind = min(max(guess, lo + 0.05 * width), top - 0.05 * width), "secant"
        self.solve(self.fam.step_name or kind, theta, None)
        return True

    def _dinkelbach_step(self) -> bool:
        """One scaled Dinkelbach step of the running chain (a chain starts from the best
        well-conditioned pooled candidate not used yet; before any, plain probes lower and
        lower toward the base level). Every step jumps to the new P's own level and is posed
        just above the current one, so the step that finds no improvement is also the solve
        that bounds the bracket from above; geometric progress triggers an extrapolated probe.
        A chain that stalls below the best level gives way to the next start; one that stalls
        at the top ends the search. Returns False when the search is over."""
        fam, rtol = self.fam, self.rtol
        ch = self._chain
        if ch is None:
            start = self._starts(self._used)
            if start is None:
                if self._used or self._tries >= 5:
                    return False
                # no well-conditioned P yet: plain margins (P >= t I keeps P well
                # conditioned), at the best level found so far, then lower and lower
                b = self.best
                first = self._tries == 0 and b is not None
                self._probe_level = b.theta if first else \
                    fam.base + (self._probe_level - fam.base) / 4
                self.solve("probe", self._probe_level, None)
                self._tries += 1
                return True
            self._used.append(start.cand.P)
            # later chains start near the end: full accuracy
            ch = self._chain = _Chain(start.theta, start.cand.P, coarse=len(self._used) == 1,
                                      hist=[start.theta])
        # an inexact (first-order) solver: follow the own levels while they improve by more
        # than min_step rtol per solve; its margins are no bracket
        inexact = not getattr(fam.problem, "claims_infeasibility", True)
        min_step = getattr(fam.problem, "min_step", 0.25)
        level = ch.level
        target = level + 0.5 * rtol * self._scale(level)
        ok, margin, own, newP = self.solve("dinkelbach", target, ch.P, coarse=ch.coarse)
        if not ok:  # no answer: retry once with the plain normalisation
            ok, margin, own, newP = self.solve("dinkelbach", target, None)
        step = (own - level) if ok and own is not None and math.isfinite(own) else 0.0
        if not (ok and margin is not None and (margin > _CONVERGED or inexact)
                and step > min_step * rtol * self._scale(level)):
            if ch.coarse:
                ch.coarse = False  # a coarse answer decides nothing: redo it accurately
                return True
            self._chain = None
            if not inexact and ok and margin is not None and margin > _INFEASIBLE \
                    and self.budget():
                # "feasible" but no better P (solver accuracy at the boundary): ask once
                # more with the plain normalisation, for the bracket
                self.solve("bracket", target, None)
            # a chain that stalled clearly below the best level gives way to the next start
            # (a few rtol: the bracket solve's own P may sit a hair above the chain's end)
            best = self.best
            return best is None or self.close() or level < best.theta - 4 * rtol * \
                self._scale(best.theta)
        assert own is not None and newP is not None
        # full accuracy once the steps become small
        ch.coarse = ch.coarse and step > 1e3 * rtol * self._scale(level)
        level, P = own, newP
        ch.level, ch.P = level, P
        # steps far too small to reach the upper end (e.g. a Jordan block: the supremum is
        # not attained and P degenerates): stop after three of them
        ch.crawl = ch.crawl + 1 if step < 0.02 * (self.hi - level + step) else 0
        if ch.crawl >= 3 and not inexact:  # (a first-order search is budgeted instead)
            return False
        hist = ch.hist
        hist.append(level)
        if len(hist) >= 3 and self.budget():
            d1, d2 = hist[-2] - hist[-3], hist[-1] - hist[-2]
            # (not once the steps are within ~100 rtol: Dinkelbach is superlinear there)
            if d1 > 0 and 0 < d2 < d1 and d2 > 100 * rtol * self._scale(level):
                r = d2 / d1
                guess = min(hist[-1] + d2 * r / (1 - r),
                            self.hi - 0.5 * rtol * self._scale(self.hi))
                if guess > level + rtol * self._scale(level):
                    ok, _, own, newP = self.solve("extrapolate", guess, P, coarse=ch.coarse)
                    if ok and own is not None and own > level:
                        ch.level, ch.P = own, newP
                        hist.append(own)
        return True

    # ------------------------------------------------------------------------ rounding
    def certificate(self, gs: GraphSet, method_prefix: str = ""
                    ) -> tuple[Any, CheckResult | None]:
        """Round the best candidates to rationals and prove them exactly (the family's kind
        of certificate): each at its own level backed off by ``rtol/20``, ``rtol/5`` and
        ``rtol/2`` (an exact construction first at the level it was built for; after a
        bracket step also at the level its solve was posed at, where the solver found it
        feasible with a margin). Only claims above the family's base count."""
        fam = self.fam
        last: CheckResult | None = None
        for pooled in sorted(self.pool, key=lambda p: -p.theta)[:_ROUNDED]:
            if last is not None and self.deadline is not None and self.deadline.expired():
                break   # past an explicit time limit: the best candidate's checks only
            cand = pooled.cand
            claim = cand.claim_h if fam.claims_h else None
            slacks: list[float | None] = ([None] if claim is not None else []) + [
                self.rtol / 20, self.rtol / 5, self.rtol / 2]
            at = cand.level if self.bracketing else None
            if at is not None:
                slacks.append(-1.0)       # the level of its solve
            tried: set[tuple[Fraction, Fraction, Fraction]] = set()
            for slack in slacks:
                try:
                    if slack is None:
                        h, rho, kap = claim, Fraction(0), Fraction(1)
                    elif slack < 0:
                        h, rho, kap = fam.claim_at(at, cand, 0.0)
                    else:
                        h, rho, kap = fam.claim_at(pooled.theta, cand, slack)
                except (ArgumentError, ValueError, OverflowError):
                    break
                if h <= 0 or not (0 < kap <= 1):
                    break
                if not fam.level_of(h, rho, kap) > fam.base or (h, rho, kap) in tried:
                    continue
                tried.add((h, rho, kap))
                cert, res = fam.prove(gs, cand, h, rho, kap, method_prefix + cand.label)
                last = res
                if res.valid:   # one ulp below: a rounded level never overstates the proof
                    self.proved = max(self.proved, math.nextafter(fam.level_of(h, rho, kap),
                                                                  -math.inf))
                self.log("exact-check", fam.level_of(h, rho, kap),
                         "valid" if res.valid else "invalid", None, None, res.seconds,
                         res.reason if not res.valid else cand.label)
                if cert is not None:
                    return cert, res
        return None, last


def check_budget(max_solves: int) -> None:
    if isinstance(max_solves, bool) or not isinstance(max_solves, int) or max_solves < 0:
        raise ArgumentError(f"max_solves must be a non-negative integer, got {max_solves!r}")


def check_rtol(rtol: float) -> float:
    try:
        r = float(rtol)
    except (TypeError, ValueError):
        raise ArgumentError(f"rtol must be a number, got {rtol!r}") from None
    if not (math.isfinite(r) and 1e-12 <= r <= 0.5):
        raise ArgumentError(f"rtol must be in [1e-12, 0.5], got {rtol!r}")
    return r
