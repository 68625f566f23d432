"""Results of the CT delay questions (small frozen dataclasses with ``to_dict``).

* :class:`DelayCertifyResult` - :func:`lmicons.certify_delay`: consensus of CT switching at
  one delay ``tau``;
* :class:`MaxDelayResult` - :func:`lmicons.max_delay`: the bracket
  ``[tau_lo certified, tau_fals disproved]`` on the largest delay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from .proofs.exact import decimal_str, fraction_str
from .proofs.jsonio import json_float
from .verdicts import SearchStep, Verdict

__all__ = ["DelayCertifyResult", "MaxDelayResult", "ModeLimit"]


def _q(x: Fraction | None) -> str | None:
    return None if x is None else fraction_str(x)


@dataclass(frozen=True)
class ModeLimit:
    """The exact delay limit of one CT mode alone.

    Attributes
    ----------
    graph : str
    tau_star : float
        ``min_i (pi/2 - |arg mu_i|) / |mu_i|`` (relative; ``pi / (2 lambda_max)`` for an
        undirected graph), ``inf`` for the neighbours structure (every ``tau``), ``0`` when
        the graph has no spanning tree (no ``tau`` works).
    lo, hi : Fraction or None
        A rigorous enclosure of ``tau_star`` (None when it is infinite or 0, or when the
        graph is beyond the eigenvalue enclosures' size gate: then ``tau_star`` is a
        floating-point estimate, and no counterexample is built from it).
    """

    graph: str
    tau_star: float
    lo: Fraction | None = None
    hi: Fraction | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"graph": self.graph, "tau_star": json_float(self.tau_star),
                "tau_star_is_inf": math.isinf(self.tau_star), "lo": _q(self.lo),
                "hi": _q(self.hi)}


@dataclass(frozen=True)
class DelayCertifyResult:
    """Consensus of CT switching with the delay ``tau``: certified, disproved or inconclusive.

    Attributes
    ----------
    verdict : Verdict
    tau : Fraction
    structure : str
    order : int
        Bessel-Legendre order of the functional tried.
    certificate : DelayCertificate or None
        Proves ``[certificate.tau_from, certificate.tau]``, which contains ``tau``.
    counterexample : DelayCounterexample or None
    reason : str
    sdp_solves : int
    seconds : float
    graph_set : str
    """

    verdict: Verdict
    tau: Fraction
    structure: str
    order: int
    certificate: Any = field(repr=False)
    counterexample: Any = field(repr=False)
    reason: str
    sdp_solves: int
    seconds: float
    graph_set: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"verdict": self.verdict.name, "tau": fraction_str(self.tau),
                "tau_float": float(self.tau), "structure": self.structure,
                "order": self.order, "reason": self.reason, "sdp_solves": self.sdp_solves,
                "seconds": self.seconds, "graph_set": self.graph_set,
                "certificate": None if self.certificate is None else self.certificate.to_dict(),
                "counterexample": None if self.counterexample is None
                else self.counterexample.to_dict()}

    def __str__(self) -> str:
        lines = [f"{self.verdict.name}: {self.graph_set} with the CT delay tau = "
                 f"{fraction_str(self.tau)} ({self.structure})"]
        if self.certificate is not None:
            lines.append(f"  certificate: {self.certificate}")
        if self.counterexample is not None:
            lines.append(f"  counterexample: {self.counterexample}")
        lines.append(f"  SDP solves {self.sdp_solves}, time {self.seconds:.2f} s")
        lines.append(f"  {self.reason}")
        return "\n".join(lines)


@dataclass(frozen=True)
class MaxDelayResult:
    """The largest delay ``tau`` for CT switching alone, bracketed.

    The true limit ``sup {tau : consensus at every tau' in [0, tau]}`` lies in
    ``[tau_lo, tau_fals]``: the certificate proves the whole interval ``[0, tau_lo]`` (relative
    structure; a neighbours certificate proves ``tau_lo`` alone: its ``tau_from``), the
    counterexample one mode that fails at ``tau_fals`` (staying in it is a switching signal).

    Attributes
    ----------
    verdict : Verdict
        CERTIFIED when ``certificate`` holds; DISPROVED when no ``tau`` works (a graph without
        a spanning tree); INCONCLUSIVE otherwise.
    structure : str
    order : int
        Bessel-Legendre order of the functional.
    tau_lo : float
        The certificate's ``tau`` (0 without one).
    tau_fals : float or None
        The delay of the counterexample (relative structure: just above ``tau_nec``); None for
        the neighbours structure, whose single modes converge at every ``tau``.
    tau_nec : float
        ``min`` over the modes of their exact limits (:class:`ModeLimit`): the switched limit
        cannot exceed it (``inf`` for the neighbours structure).
    mode_limits : tuple of ModeLimit
    tau_solver : float or None
        The solver found no certificate of this order at or above it (a claim about the
        method, not a proof).
    certificate, counterexample
    trace : tuple of SearchStep
    sdp_solves : int
    reason : str
    rtol : float
    seconds : float
    graph_set : str
    """

    verdict: Verdict
    structure: str
    order: int
    tau_lo: float
    tau_fals: float | None
    tau_nec: float
    mode_limits: tuple[ModeLimit, ...]
    tau_solver: float | None
    certificate: Any = field(repr=False)
    counterexample: Any = field(repr=False)
    trace: tuple[SearchStep, ...] = field(repr=False)
    sdp_solves: int = 0
    reason: str = ""
    rtol: float = 0.0
    seconds: float = 0.0
    graph_set: str = ""

    @property
    def fraction(self) -> float | None:
        """``tau_lo / tau_nec`` (None when ``tau_nec`` is infinite or 0)."""
        if not math.isfinite(self.tau_nec) or self.tau_nec <= 0:
            return None
        return self.tau_lo / self.tau_nec

    @property
    def gap(self) -> float | None:
        """``(tau_fals - tau_lo) / tau_fals`` (None without ``tau_fals``)."""
        if self.tau_fals is None or self.tau_fals <= 0:
            return None
        return (self.tau_fals - self.tau_lo) / self.tau_fals

    def to_dict(self) -> dict[str, Any]:
        return {
            "verdict": self.verdict.name, "structure": self.structure, "order": self.order,
            "tau_lo": json_float(self.tau_lo),
            "tau_lo_exact": None if self.certificate is None else _q(self.certificate.tau),
            "tau_fals": json_float(self.tau_fals),
            "tau_fals_exact": None if self.counterexample is None
            else _q(self.counterexample.tau),
            "tau_nec": json_float(self.tau_nec), "tau_nec_is_inf": math.isinf(self.tau_nec),
            "fraction": json_float(self.fraction), "gap": json_float(self.gap),
            "mode_limits": [m.to_dict() for m in self.mode_limits],
            "tau_solver": json_float(self.tau_solver), "sdp_solves": self.sdp_solves,
            "reason": self.reason, "rtol": self.rtol, "seconds": self.seconds,
            "graph_set": self.graph_set,
            "trace": [s.to_dict() for s in self.trace],
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "counterexample": None if self.counterexample is None
            else self.counterexample.to_dict(),
        }

    def __str__(self) -> str:
        lines = [f"{self.verdict.name}: largest CT delay tau for {self.graph_set} "
                 f"({self.structure} structure)", ""]
        lo = (decimal_str(self.certificate.tau, up=False) if self.certificate is not None
              else "none")
        lines.append(f"  tau_lo (certified, exact)   {lo}"
                     + ("" if self.certificate is None else
                        f"   = {fraction_str(self.certificate.tau)}   [every tau in "
                        f"[{fraction_str(self.certificate.tau_from)}, tau_lo]]"))
        if self.counterexample is not None:
            c = self.counterexample
            fals = decimal_str(c.tau, up=True)
            lines.append(f"  tau_fals (disproved)        {fals}   [mode {c.graph} alone: "
                         + ("a root with Re s > 0]" if c.kind == "root" else "no spanning tree]"))
            if self.certificate is not None:
                lines.append(f"  true limit in               [{lo}, {fals}]   (relative width "
                             f"{self.gap:.2e})")
        else:
            lines.append("  tau_fals                    none: " + (
                "every single mode converges at every tau (neighbours structure)"
                if self.structure == "neighbours" else "no counterexample checked"))
        nec = "inf" if math.isinf(self.tau_nec) else f"{self.tau_nec:.10g}"
        lines.append(f"  tau_nec (single modes)      {nec}")
        if self.fraction is not None:
            lines.append(f"  tau_lo / tau_nec            {self.fraction:.4f}")
        if self.tau_solver is not None:
            lines.append(f"  no certificate from         {self.tau_solver:.10g}   "
                         f"[solver claim, order {self.order}]")
        lines.append("  functional                  "
                     + ("none" if self.certificate is None else self.certificate.functional))
        lines.append(f"  SDP solves                  {self.sdp_solves}")
        lines.append(f"  time                        {self.seconds:.2f} s")
        lines += ["", f"  {'mode':<16}{'exact limit (alone)':>22}"]
        for m in self.mode_limits:
            v = "inf" if math.isinf(m.tau_star) else f"{m.tau_star:.10g}"
            lines.append(f"  {m.graph:<16}{v:>22}")
        lines += ["", f"  {self.reason}"]
        return "\n".join(lines)
