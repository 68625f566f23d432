"""DT delays at one ``h``: the largest delay in steps ``d`` for DT-only switching (issue 26).

:func:`max_delay_steps` (``lmicons.max_delay(gs, h=h)``) certifies ``d = 0, 1, 2, ...`` in
turn, each by :func:`lmicons.certify` on the lifted family of the history
``(x(k), ..., x(k - d))`` (:mod:`lmicons.model.lifting`: DT-only switching, every initial
history), and stops at the first ``d`` it does not certify. Every ``d <= d_lo`` is certified by
its own certificate (the lifted maps of different ``d`` are different families: nothing is
inferred from one ``d`` to another); ``d_fals`` is the first ``d`` disproved (a checked cycle
of the lifted maps, or one mode alone). The budget counts certify calls.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from ..errors import ArgumentError
from ..model.delay import STRUCTURES, Delay
from ..model.graphs import GraphSet
from ..proofs.exact import fraction_str, to_level
from ..verdicts import Verdict

__all__ = ["MAX_STEPS", "MaxDelayStepsResult", "max_delay_steps"]

#: the largest delay (in steps) :func:`max_delay_steps` tries by default
MAX_STEPS = 32


@dataclass(frozen=True)
class MaxDelayStepsResult:
    """The largest DT delay ``d`` (steps) at ``h`` for DT-only switching.

    Attributes
    ----------
    verdict : Verdict
        CERTIFIED when ``d = 0`` is (then ``d_lo >= 0``), DISPROVED when ``d = 0`` is already
        disproved (no delay works), INCONCLUSIVE otherwise.
    h : Fraction
    structure : str
    d_lo : int
        Every ``d`` in ``0..d_lo`` is certified (each by its certificate in ``certificates``);
        -1 when none.
    d_fals : int or None
        The first ``d`` disproved (``counterexample``); None when the search stopped on an
        inconclusive ``d`` or at ``max_steps``.
    certificates : tuple
        The certificate of each ``d`` in ``0..d_lo``, in order.
    counterexample : Counterexample or None
    reason : str
    seconds : float
    graph_set : str
    """

    verdict: Verdict
    h: Fraction
    structure: str
    d_lo: int
    d_fals: int | None
    certificates: tuple[Any, ...] = field(repr=False)
    counterexample: Any = field(repr=False, default=None)
    reason: str = ""
    seconds: float = 0.0
    graph_set: str = ""
    model: str = "single integrator"

    def to_dict(self) -> dict[str, Any]:
        return {"verdict": self.verdict.name, "h": fraction_str(self.h),
                "structure": self.structure, "d_lo": self.d_lo, "d_fals": self.d_fals,
                "graph_set": self.graph_set, "model": self.model, "reason": self.reason,
                "seconds": self.seconds,
                "certificates": [c.to_dict() for c in self.certificates],
                "counterexample": None if self.counterexample is None
                else self.counterexample.to_dict()}

    def __str__(self) -> str:
        lines = [f"{self.verdict.name}: largest DT delay (steps) for {self.graph_set} at "
                 f"h = {fraction_str(self.h)} ({self.structure} structure, DT-only switching)",
                 ""]
        lines.append(f"  d_lo (certified)   {self.d_lo if self.d_lo >= 0 else 'none'}"
                     + ("" if self.d_lo < 0 else "   [every d in 0..d_lo, each by its own "
                        "certificate]"))
        lines.append(f"  d_fals (disproved) {'none' if self.d_fals is None else self.d_fals}")
        for d, c in enumerate(self.certificates):
            lines.append(f"    d = {d}: {type(c).__name__} ({getattr(c, 'method', '')[:60]})")
        lines.append(f"  time               {self.seconds:.2f} s")
        lines += ["", f"  {self.reason}"]
        return "\n".join(lines)


def max_delay_steps(gs: GraphSet, h: object, *, structure: str = "relative",
                    max_steps: int = MAX_STEPS, **certify_options: Any) -> MaxDelayStepsResult:
    """The largest DT delay ``d`` (in steps) certified at ``h``, for DT-only switching.

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
        The sampling period (read exactly).
    structure : {"relative", "neighbours"}
    max_steps : int
        The largest ``d`` tried (its work budget: at most ``max_steps + 1`` certify calls).
    **certify_options
        Passed to :func:`lmicons.certify` (``method``, ``falsify``, ...).

    Returns
    -------
    MaxDelayStepsResult

    Raises
    ------
    ArgumentError
        Bad ``h``, ``structure`` or ``max_steps``.

    Examples
    --------
    >>> import lmicons
    >>> r = max_delay_steps(lmicons.GraphSet.example("path-3"), "0.25")
    >>> r.d_lo, r.d_fals          # 2 cos(d pi / (2d + 1)) / 3 > 0.25 iff d <= 1
    (1, 2)

    Notes
    -----
    Levin and May's oracle for one undirected graph, relative structure: ``x(k+1) = x(k) -
    a x(k - d)`` is stable iff ``0 < a < 2 cos(d pi / (2d + 1))``, so the largest ``d`` at
    ``h`` is the largest with ``h lambda_max < 2 cos(d pi / (2d + 1))``.
    """
    from .certify import certify  # noqa: PLC0415 - certify takes delay=

    t0 = time.perf_counter()
    hq = to_level(h, "h")
    if structure not in STRUCTURES:
        raise ArgumentError(f"structure must be one of {', '.join(STRUCTURES)}, got "
                            f"{structure!r}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 0:
        raise ArgumentError(f"max_steps must be an integer >= 0, got {max_steps!r}")
    certs: list[Any] = []
    cex = None
    d_fals: int | None = None
    why = ""
    for d in range(max_steps + 1):
        delay = None if d == 0 else Delay(d=d, structure=structure, ct=False)
        r = certify(gs, hq, delay=delay, **certify_options)
        if r.verdict is Verdict.CERTIFIED:
            certs.append(r.certificate)
            continue
        if r.verdict is Verdict.DISPROVED:
            d_fals = d
            cex = r.counterexample
        why = f"d = {d}: {r.verdict.name.lower()}: {r.reason}"
        break
    d_lo = len(certs) - 1
    if d_lo < 0:
        verdict = Verdict.DISPROVED if d_fals == 0 else Verdict.INCONCLUSIVE
    else:
        verdict = Verdict.CERTIFIED
    reason = (f"d = 0..{d_lo} certified, each by its own certificate of the lifted family"
              if d_lo >= 0 else "no d certified")
    if why:
        reason += f"; {why}"
    elif d_lo == max_steps:
        reason += f"; every d up to max_steps = {max_steps} certified"
    return MaxDelayStepsResult(verdict, hq, structure, d_lo, d_fals, tuple(certs), cex, reason,
                               time.perf_counter() - t0, gs.name, gs.model)
