"""Counterexamples: a switching cycle that provably does not converge.

A :class:`Counterexample` holds the graph set, ``h`` and the cycle (DT steps and CT flows with
exact durations); file format ``lmicons-counterexample/1``. :meth:`Counterexample.check` (and
:func:`lmicons.check`) re-prove it with :func:`lmicons.counterexamples.cycles.check_cycle`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from ..counterexamples.cycles import CycleCheck, check_cycle, cycle_str, parse_cycle, step_to_list
from ..errors import ArgumentError, CertificateError, GraphSetError
from ..model.graphs import GraphSet
from .exact import fraction_str
from .jsonio import VERSION, JSONFile, exact_rational, now
from .scope import system_words

__all__ = ["COUNTEREXAMPLE_FORMAT", "Counterexample"]

COUNTEREXAMPLE_FORMAT = "lmicons-counterexample/1"


@dataclass(frozen=True)
class Counterexample(JSONFile):
    """A switching cycle that provably does not converge: consensus under arbitrary
    switching is false at ``h``.

    Attributes
    ----------
    graph_set : GraphSet
    h : Fraction
    cycle : tuple of tuple
        ``("DT", graph)`` / ``("CT", graph, tau)`` steps, first applied first; repeated
        forever it keeps some disagreement from decaying.
    evidence : CycleCheck
        The rigorous check that was made (re-run by :meth:`check`).

    Examples
    --------
    >>> import lmicons
    >>> cex = lmicons.find_counterexample(GraphSet.example("path-3"), "0.7").counterexample
    >>> cex.cycle, cex.check().valid
    ((('DT', 'P3'),), True)
    >>> Counterexample(cex.graph_set, Fraction(3, 5), cex.cycle, cex.evidence).check().valid
    False
    """

    graph_set: GraphSet
    h: Fraction
    cycle: tuple[tuple, ...]
    evidence: CycleCheck = field(repr=False)

    def check(self) -> CycleCheck:
        """Re-prove that the cycle does not converge (exact / ball arithmetic, no solver)."""
        return check_cycle(self.graph_set, self.h, self.cycle)

    @property
    def claim(self) -> str:
        """The statement this counterexample proves, in words."""
        gs = self.graph_set
        return (f"{system_words(gs)} does NOT reach consensus under arbitrary switching at h = "
                f"{fraction_str(self.h)}: repeating the cycle {cycle_str(self.cycle)} forever, "
                f"its transition matrix T on the disagreement subspace has spectral radius "
                f">= 1, so an eigenvector's disagreement never decays.")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; ``h`` and the durations are exact strings."""
        return {
            "format": COUNTEREXAMPLE_FORMAT, "claim": self.claim,
            "h": fraction_str(self.h), "cycle": [step_to_list(s) for s in self.cycle],
            "cycle_text": cycle_str(self.cycle),
            "basis": "T = A_k ... A_1 on y_i = x_i - x_n; DT step A = I - h Lrat_g, CT step "
                     "A = expm(-Lrat_g tau)",
            "evidence": self.evidence.to_dict(),
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"lmicons": VERSION, "created": now()},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "counterexample") -> Counterexample:
        """Read a counterexample from its JSON dictionary (exact strings); the evidence is
        recomputed by checking it."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("h", "cycle", "graph_set") if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != COUNTEREXAMPLE_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {COUNTEREXAMPLE_FORMAT!r})")
        h = exact_rational(data["h"], "h", source)
        if h <= 0:
            raise CertificateError(f"{source}: h must be > 0, got {data['h']!r}")
        if not isinstance(data["cycle"], list):
            raise CertificateError(f"{source}: cycle must be a list of steps such as "
                                   f"[\"DT\", \"G1\"], got {data['cycle']!r}")
        try:
            gs = GraphSet.from_dict(data["graph_set"], source="graph_set")
        except GraphSetError as exc:
            raise CertificateError(f"{source}: {exc}") from None
        try:
            cycle = parse_cycle(gs, [tuple(s) if isinstance(s, list) else s
                                     for s in data["cycle"]])
            evidence = check_cycle(gs, h, cycle)
        except ArgumentError as exc:
            raise CertificateError(f"{source}: {exc}") from None
        return cls(gs, h, cycle, evidence)

    def __str__(self) -> str:
        return (f"Counterexample for {self.graph_set.name!r} at h = {fraction_str(self.h)}: "
                f"{cycle_str(self.cycle)} ({self.evidence.method})")

