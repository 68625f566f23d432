"""The vocabulary every result shares: the verdict, a disproof of a mode, one search step.

* :class:`Verdict` - CERTIFIED (exact proof), DISPROVED (a checked counterexample),
  INCONCLUSIVE (neither; the reason says why).
* :class:`Disproof` - a mode that does not converge (or decays too slowly), with evidence.
* :class:`SearchStep` - one step of a search (trace and progress line).

The results built from them are :mod:`lmicons.results` (one question at one ``h``) and
:mod:`lmicons.searchresults` (the searches over ``h`` and rates); both re-export these names.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any

from .proofs.jsonio import json_float

__all__ = ["Verdict", "Disproof", "SearchStep"]


class Verdict(enum.Enum):
    """The three answers lmicons gives.

    Examples
    --------
    >>> import lmicons
    >>> lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6").verdict
    <Verdict.CERTIFIED: 'certified'>
    >>> Verdict("disproved"), str(Verdict.INCONCLUSIVE)
    (<Verdict.DISPROVED: 'disproved'>, 'INCONCLUSIVE')
    """

    CERTIFIED = "certified"
    DISPROVED = "disproved"
    INCONCLUSIVE = "inconclusive"

    def __str__(self) -> str:
        return self.name


def _sector_dict(sector: Any) -> dict[str, str] | None:
    """The ``"sector"`` entry of a result's JSON (None for the linear protocol)."""
    return None if sector is None else sector.to_dict()


def _model_text(model: str) -> str:
    """`` (agents: ...)`` for a result about agents with dynamics, nothing otherwise."""
    return "" if not model or model == "single integrator" else f" (model: {model})"


def _sector_text(sector: Any) -> str:
    """The heading suffix of a result for a sector of couplings (see
    :mod:`lmicons.model.sector`)."""
    return "" if sector is None else f", every coupling f in the sector {sector}"


@dataclass(frozen=True)
class Disproof:
    """Evidence that a claim is false: a mode that, used forever, breaks it.

    Attributes
    ----------
    kind : str
        ``"no-spanning-tree"``, ``"dt-mode-not-converging"``, ``"ct-rate-too-high"`` or
        ``"dt-factor-too-low"``.
    graph : str
        The mode's graph.
    mode : str
        ``"CT"`` or ``"DT"``.
    eigenvalue : complex
        The offending eigenvalue of ``L_s`` (floating-point value, for reading).
    detail : str
        The argument in words.
    method : str
        How it was proved: ``"combinatorial"`` (condensation), ``"Schur-Cohn (exact)"`` or
        ``"arb root enclosure"``.

    Examples
    --------
    >>> import lmicons
    >>> d = lmicons.certify(lmicons.GraphSet.example("path-3"), "0.7").disproof   # h_nec = 2/3
    >>> d.kind, d.graph, d.mode, d.method
    ('dt-mode-not-converging', 'P3', 'DT', 'Schur-Cohn (exact)')
    >>> d.eigenvalue
    (3+0j)
    """

    kind: str
    graph: str
    mode: str
    eigenvalue: complex
    detail: str
    method: str

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "graph": self.graph, "mode": self.mode,
                "eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
                "detail": self.detail, "method": self.method}

    def __str__(self) -> str:
        return f"{self.mode} mode {self.graph}: {self.detail} [{self.method}]"


@dataclass(frozen=True)
class SearchStep:
    """One step of a search, for the trace and the progress line.

    Attributes
    ----------
    index : int
    kind : str
        ``"candidate"``, ``"probe"``, ``"dinkelbach"``, ``"extrapolate"``, ``"bracket"``,
        ``"exact-check"``, ``"falsify"``, ...
    level : float or None
        The level tried (``h`` or a rate, as displayed: the DT factor shows ``kappa``); None
        for a candidate that certifies nothing (it tried no level).
    status : str
        Solver status, or ``"no-sdp"`` for closed-form candidates, or the exact check's
        outcome.
    margin : float or None
    own_level : float or None
        The level the resulting ``P`` certifies by its own generalized eigenvalues (None when
        it certifies nothing).
    lo, hi : float
        The bracket after the step, ``lo <= hi`` (displayed units). The certified end (see
        ``certified``) is proved: an exact check passed there, so it never goes beyond what
        the result proves; the other end is the search's upper end (a proved bound, or a
        solver's claim about its family, see the result's ``h_hi_basis``).
    seconds : float
    note : str
    certified : str
        Which end of ``[lo, hi]`` an exact check has proved: ``"lo"`` (``h`` and the rates
        whose larger values are better), ``"hi"`` (the DT factor ``kappa``: smaller is
        better), or ``""`` when nothing is proved yet (the end is the family's trivial base,
        e.g. ``h = 0``).
    candidate : float or None
        The best level a floating-point candidate reaches so far: a proposal, not a proof
        (the exact check backs off a little below it), so it may lie beyond the certified
        end. None when there is no candidate.

    Examples
    --------
    >>> import lmicons
    >>> step = lmicons.max_certified_h(lmicons.GraphSet.example("path-3")).trace[0]
    >>> step.index, step.kind, step.status, step.note
    (1, 'candidate', 'no-sdp', '[h] P = I')
    >>> step.lo <= step.hi, step.certified
    (True, '')
    """

    index: int
    kind: str
    level: float | None
    status: str
    margin: float | None
    own_level: float | None
    lo: float
    hi: float
    seconds: float
    note: str = ""
    certified: str = ""
    candidate: float | None = None

    def to_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in ("index", "kind", "level", "status", "margin",
                                           "own_level", "lo", "hi", "seconds", "note",
                                           "certified", "candidate")}
        for k in ("level", "margin", "own_level", "lo", "hi", "candidate"):
            d[k] = json_float(d[k])     # no NaN in a result's dictionary (it equals itself)
        return d

    def bracket_text(self) -> str:
        """The bracket after the step in words: ``"[0.5 certified, 0.81]; candidate
        0.75"``."""
        lo, hi = f"{self.lo:.10g}", f"{self.hi:.10g}"
        if self.certified == "lo":
            lo += " certified"
        elif self.certified == "hi":
            hi += " certified"
        text = f"[{lo}, {hi}]"
        if self.candidate is not None and math.isfinite(self.candidate):
            text += f"; candidate {self.candidate:.10g}"
        return text

    def __str__(self) -> str:
        m = "" if self.margin is None else f" t={self.margin:+.3e}"
        o = "" if self.own_level is None else f" own={self.own_level:.10g}"
        at = "" if self.level is None else f" at {self.level:.10g}"
        return (f"#{self.index:<2d} {self.kind:<11}{at}: {self.status}{m}{o} "
                f"-> {self.bracket_text()} ({self.seconds:.2f}s) {self.note}").rstrip()
