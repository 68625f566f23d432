"""The largest ``h`` an invariant polytope proves below a candidate cycle's crossing.

:func:`max_h_polytope` builds the polytope
(:func:`lmicons.search.invariant_polytope.build_polytope`) at ``h = h_cross (1 - eps)`` below the
cycle's crossing ``rho(Pi(h_cross)) = 1`` and shrinks ``eps`` toward ``rtol``; the cycle itself,
checked exactly just above the crossing (:func:`lmicons.counterexamples.cycles.check_cycle`), is the
other side of the bracket. When the cycle is the spectrum-maximizing product, the bracket closes on
the exact limit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from ..counterexamples.cycles import check_cycle, step_to_list
from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..proofs.counterexample import Counterexample
from ..proofs.exact import fraction_str, round_down, round_up
from ..proofs.polytope import PolytopeCertificate
from .invariant_polytope import PolytopeAttempt, _dt_indices, build_polytope, cycle_crossing

__all__ = ["PolytopeSearchResult", "max_h_polytope"]


@dataclass(frozen=True)
class PolytopeSearchResult:
    """The largest ``h`` proved by an invariant polytope below a cycle's crossing.

    Attributes
    ----------
    cycle : tuple of steps
    h_cross : float or None
        The cycle's crossing ``rho(Pi(h)) = 1`` (float bisection).
    certificate : PolytopeCertificate or None
        At the largest ``h`` certified (``h_lo``).
    counterexample : Counterexample or None
        The cycle, exactly checked to diverge at a rational ``h_fals`` just above the crossing.
    attempts : tuple of PolytopeAttempt
    reason : str
    seconds : float
    """

    cycle: tuple
    h_cross: float | None
    certificate: PolytopeCertificate | None
    counterexample: Counterexample | None
    attempts: tuple[PolytopeAttempt, ...] = field(repr=False)
    reason: str = ""
    seconds: float = 0.0

    @property
    def h_lo(self) -> Fraction | None:
        """The certified ``h`` (None without a certificate)."""
        return None if self.certificate is None else self.certificate.h

    @property
    def h_fals(self) -> Fraction | None:
        """The checked counterexample's ``h`` (None without one)."""
        return None if self.counterexample is None else self.counterexample.h

    @property
    def bracket(self) -> float | None:
        """``(h_fals - h_lo) / h_fals``, both ends proved; None unless both exist."""
        if self.h_lo is None or self.h_fals is None:
            return None
        return float((self.h_fals - self.h_lo) / self.h_fals)

    def to_dict(self) -> dict[str, Any]:
        return {"cycle": [step_to_list(s) for s in self.cycle], "cycle_length": len(self.cycle),
                "h_cross": self.h_cross,
                "h_lo": None if self.h_lo is None else fraction_str(self.h_lo),
                "h_fals": None if self.h_fals is None else fraction_str(self.h_fals),
                "bracket": self.bracket, "reason": self.reason, "seconds": self.seconds,
                "attempts": [a.to_dict() for a in self.attempts]}

    def __str__(self) -> str:
        if self.certificate is None:
            return f"no polytope certificate: {self.reason}"
        hi = "unchecked" if self.h_fals is None else f"{float(self.h_fals):.10g}"
        br = "" if self.bracket is None else f", bracket {self.bracket:.3g}"
        return (f"polytope certificate at h = {float(self.h_lo):.10g} "
                f"({self.certificate.n_vertices} vertices), counterexample at {hi}{br}")


def _counterexample_above(gs: GraphSet, steps: tuple, h_cross: float) -> Counterexample | None:
    for rel in (1e-11, 1e-9, 1e-7, 1e-5):
        h = round_up(h_cross * (1 + rel), 13)
        ev = check_cycle(gs, h, steps)
        if ev.valid:
            return Counterexample(gs, h, steps, ev)
    return None


def max_h_polytope(
    gs: GraphSet,
    cycle: Any,
    h_cross: float | None = None,
    *,
    rtol: float = 1e-6,
    max_attempts: int = 8,
    widen: float = 10.0,
    above: float | None = None,
    **options: Any,
) -> PolytopeSearchResult:
    """The largest ``h`` below a cycle's crossing that an invariant polytope proves.

    Parameters
    ----------
    gs : GraphSet
    cycle : iterable of ``("DT", graph)`` steps
        The candidate spectrum-maximizing cycle (from a cycle search).
    h_cross : float, optional
        Its crossing ``rho(Pi(h)) = 1``; found by :func:`cycle_crossing` when omitted.
    rtol : float
        The first build is at ``h = h_cross (1 - rtol/2)``; on failure ``eps`` grows by
        ``widen`` (up to 0.1), and after a success the gap to the last failure is bisected
        (in ``log eps``) while attempts remain.
    max_attempts : int
        Builds allowed (each a :func:`build_polytope`).
    widen : float
        The factor ``eps`` grows by after a failure (> 1). Further below the crossing the
        polytope needs fewer vertices (:func:`build_polytope`'s ``margin``), so a large
        factor trades bracket for success in one step.
    above : float, optional
        An ``h`` already certified (e.g. by another kind): no build is made at or below it.
    **options
        Passed to :func:`build_polytope` (the work budget of each build).

    Returns
    -------
    PolytopeSearchResult
        The certificate at the largest ``h`` proved, the cycle checked exactly just above
        its crossing (the other side of the bracket), every attempt, and the reason.

    Raises
    ------
    ArgumentError
        ``widen <= 1``, or a cycle with CT steps.

    Examples
    --------
    >>> gs = GraphSet.example("path-3")
    >>> r = max_h_polytope(gs, [("DT", "P3")], rtol=1e-4)
    >>> r.bracket <= 1e-4, r.certificate.check().valid, float(r.h_fals) > 2 / 3
    (True, True, True)
    """
    t0 = time.perf_counter()
    if not widen > 1:
        raise ArgumentError(f"widen must be > 1, got {widen}")
    steps, _ = _dt_indices(gs, cycle)
    if h_cross is None:
        h_cross = cycle_crossing(gs, steps)
    if h_cross is None:
        return PolytopeSearchResult(steps, None, None, None, (), "the cycle's spectral radius "
                                    "stays below 1 on the scanned range: no crossing, so it "
                                    "names no limit", time.perf_counter() - t0)
    cex = _counterexample_above(gs, steps, h_cross)
    attempts: list[PolytopeAttempt] = []
    best: PolytopeAttempt | None = None
    eps_ok: float | None = None         # smallest eps certified so far (the largest h)
    eps_fail: float | None = None       # largest eps below eps_ok that failed
    eps = rtol / 2
    while len(attempts) < max_attempts:
        h = round_down(h_cross * (1 - eps), 12)
        if above is not None and h <= above:
            break        # nothing to gain: a certificate there exists already
        a = build_polytope(gs, h, steps, **options)
        attempts.append(a)
        if a.certificate is not None:
            best, eps_ok = a, eps
        elif a.reason.startswith(("the leading eigenvalue", "the invariant polytope spans")):
            break        # the cycle itself does not qualify; moving h will not help
        else:
            eps_fail = eps
        if eps_ok is None:
            if eps >= 0.1:
                break
            eps = min(widen * eps, 0.1)
        else:
            if eps_fail is None or eps_ok / eps_fail < 1.5:
                break
            eps = math.sqrt(eps_ok * eps_fail)
    secs = time.perf_counter() - t0
    if best is None:
        why = (attempts[-1].reason if attempts else
               f"every build would be at or below the h already certified ({above:.10g})")
        return PolytopeSearchResult(steps, h_cross, None, cex, tuple(attempts),
                                    f"no polytope certificate in {len(attempts)} attempt(s): "
                                    f"{why}", secs)
    top = ("the cycle diverges exactly at h_fals = " + f"{float(cex.h):.12g}" if cex else
           "the cycle's divergence above the crossing was not proved exactly")
    return PolytopeSearchResult(steps, h_cross, best.certificate, cex, tuple(attempts),
                                f"certified at h = {float(best.h):.12g} with "
                                f"{best.vertices} vertices (lambda = {best.lam:.12g}); {top}",
                                secs)
