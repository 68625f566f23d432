"""What the API returns: verdicts, search steps and results.

* :class:`Verdict` - CERTIFIED (exact proof), DISPROVED (a checked counterexample),
  INCONCLUSIVE (neither; the reason says why).
* :class:`Disproof` - a mode that does not converge (or decays too slowly), with evidence.
* :class:`SearchStep` - one step of a search (trace and progress line).
* :class:`CertifyResult`, :class:`MaxHResult`, :class:`DecayRateResult`,
  :class:`FalsifyResult` - small frozen dataclasses with the status, the numbers and the
  evidence; they print well and serialize to JSON (``to_dict``).

The proofs they carry are their own kinds: :mod:`lmicons.proofs.quadratic` (certificates) and
:mod:`lmicons.proofs.counterexample` (switching cycles).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from .counterexamples.cycles import CycleCheck, cycle_str, step_to_list
from .proofs.exact import fraction_str
from .proofs.jsonio import json_float

if TYPE_CHECKING:  # pragma: no cover
    from .proofs.counterexample import Counterexample
    from .proofs.polynomial import PolynomialCertificate
    from .proofs.quadratic import Certificate
    from .proofs.verify import CheckResult

# the shared vocabulary and the results of the searches live in their own modules
from .searchresults import RUNG_NAMES, DecayRateResult, DegreeStep, LadderStep, MaxHResult
from .verdicts import Disproof, SearchStep, Verdict, _model_text, _sector_dict, _sector_text

__all__ = ["Verdict", "Disproof", "SearchStep", "CertifyResult", "LadderStep", "DegreeStep",
           "MaxHResult", "DecayRateResult", "FalsifyResult", "RUNG_NAMES"]


@dataclass(frozen=True)
class CertifyResult:
    """Result of :func:`lmicons.certify`.

    Attributes
    ----------
    verdict : Verdict
    reason : str
    h, rho_c, kappa : float
        The claim that was tested (exact values in ``h_exact`` etc. and in the certificate).
    h_exact, rho_c_exact, kappa_exact : Fraction
    margins : dict
        The evidence, as named margins (positive: room left). CERTIFIED: those of the kind that
        certified (:func:`lmicons.search.evidence.evidence`; for a quadratic certificate the
        smallest eigenvalue of each LMI block of its ``P``, orthonormal basis, ``trace P = n -
        1``); otherwise those of the best quadratic candidate tried (negative: how far it
        failed); empty when none was tried.
    certificate : Certificate or None
        Present iff CERTIFIED.
    disproof : Disproof or None
        The mode that breaks the claim (DISPROVED by a single mode).
    counterexample : Counterexample or None
        The switching cycle that does not converge (DISPROVED by switching).
    check : CheckResult or None
        The exact check that was run (valid iff CERTIFIED).
    method : str
    sdp_solves : int
    seconds : float
    sector : Sector or None
        For the nonlinear protocol (``certify(..., sector=)``): the class of couplings the
        claim is about; ``certificate`` is then a
        :class:`~lmicons.proofs.sector.SectorCertificate` and ``counterexample`` a
        :class:`~lmicons.proofs.sector.SectorCounterexample`. None for the linear
        protocol.
    time_limited : bool
        An explicit ``time_limit`` cut a search (see :class:`MaxHResult`).
    kind : str or None
        The kind of ``certificate``, as in :attr:`MaxHResult.kind` (``"cqlf"``, ``"sos"``,
        ``"path-complete"``, ``"polytope"``, ``"stochastic"``, ``"s-procedure"``); None
        without a certificate.

    Examples
    --------
    >>> import lmicons
    >>> r = lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6")
    >>> r.verdict.name, r.h_exact, r.method, r.sdp_solves
    ('CERTIFIED', Fraction(3, 5), 'P = I', 0)
    >>> r.check.valid, r.disproof is None
    (True, True)
    """

    verdict: Verdict
    reason: str
    h: float
    rho_c: float
    kappa: float
    h_exact: Fraction
    rho_c_exact: Fraction
    kappa_exact: Fraction
    margins: dict[str, float] = field(default_factory=dict)
    certificate: Certificate | PolynomialCertificate | None = None
    disproof: Disproof | None = None
    check: CheckResult | None = None
    method: str = ""
    sdp_solves: int = 0
    seconds: float = 0.0
    graph_set: str = ""
    counterexample: Counterexample | None = None
    sector: Any = None
    time_limited: bool = False
    model: str = "single integrator"
    kind: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "verdict": self.verdict.name, "reason": self.reason, "graph_set": self.graph_set,
            "model": self.model, "kind": self.kind,
            "sector": _sector_dict(self.sector),
            "counterexample": None if self.counterexample is None
            else self.counterexample.to_dict(),
            "h": fraction_str(self.h_exact), "rho_c": fraction_str(self.rho_c_exact),
            "kappa": fraction_str(self.kappa_exact),
            "margins": {k: json_float(v) for k, v in self.margins.items()},
            "method": self.method, "sdp_solves": self.sdp_solves, "seconds": self.seconds,
            "time_limited": self.time_limited,
            "disproof": None if self.disproof is None else self.disproof.to_dict(),
            "check": None if self.check is None else self.check.to_dict(),
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
        }

    def __str__(self) -> str:
        lines = [f"{self.verdict.name}: {self.graph_set} at h = {fraction_str(self.h_exact)}"
                 + ("" if self.rho_c_exact == 0 and self.kappa_exact == 1 else
                    f", rho_c = {fraction_str(self.rho_c_exact)}, "
                    f"kappa = {fraction_str(self.kappa_exact)}")
                 + _sector_text(self.sector) + _model_text(self.model),
                 f"  {self.reason}"]
        quadratic = self.certificate is None or type(self.certificate).__name__ in (
            "Certificate", "SectorCertificate")
        if self.margins:
            worst = min(self.margins.items(), key=lambda kv: kv[1])
            if quadratic:
                lines.append(f"  candidate P: {self.method}; smallest LMI eigenvalue "
                             f"{worst[1]:.3e} ({worst[0]})")
            else:
                lines.append(f"  evidence: smallest margin {worst[1]:.3e} ({worst[0]})")
        if self.check is not None and self.verdict is Verdict.CERTIFIED:
            lines.append(f"  exact check: {len(self.check.checks)} conditions proved over the "
                         f"rationals in {self.check.seconds:.3f}s")
        if self.sdp_solves:
            lines.append(f"  SDP solves: {self.sdp_solves}")
        return "\n".join(lines)


@dataclass(frozen=True)
class FalsifyResult:
    """Result of :func:`lmicons.find_counterexample`.

    Attributes
    ----------
    verdict : Verdict
        DISPROVED when a cycle was proved not to converge, else INCONCLUSIVE.
    reason : str
    graph_set : str
    h : float
    h_exact : Fraction
    max_length : int
    taus : tuple of Fraction
        CT durations searched.
    modes : str
    norm : str
        The pruning norm used.
    products : int
        Products (cycles) examined.
    checks : int
        Rigorous checks made.
    exhaustive : bool
        No length was truncated and the check budget did not run out: every cycle of up to
        ``max_length`` steps over the searched steps was covered (in floating point).
    growth_lower : float
        Best growth per step ``rho(T)^(1/length)`` seen (floating point).
    growth_upper : float or None
        Gripenberg's bound on the growth of every switching among exactly these steps, when
        the search was exhaustive (floating point).
    best_cycle : tuple
        The cycle with the largest growth per step seen.
    seconds : float
    cycle : tuple or None
        The disproving cycle (DISPROVED only).
    check : CycleCheck or None
        The rigorous check of ``cycle`` (or of ``candidate``).
    counterexample : Counterexample or None
    candidate : tuple or None
        A cycle floating point says grows, whose rigorous check failed (INCONCLUSIVE).
    searched_length : int
        Every cycle of up to this many steps was examined (floating point).
    budget_hit : bool
        The work budget (cycles examined) ended the search before ``max_length``.
    time_limited : bool
        The explicit ``time_limit`` ended the search (the result depends on the machine).
    sector : Sector or None
        For ``find_counterexample(..., sector=)``: the search was made for the coupling
        ``gamma2 z`` (in the sector); cycles and durations are the nonlinear protocol's.

    Examples
    --------
    >>> import lmicons
    >>> r = lmicons.find_counterexample(lmicons.GraphSet.example("path-3"), "0.7")
    >>> r.verdict.name, r.products > 0, r.counterexample.check().valid
    ('DISPROVED', True, True)
    """

    verdict: Verdict
    reason: str
    graph_set: str
    h: float
    h_exact: Fraction
    max_length: int
    taus: tuple[Fraction, ...]
    modes: str
    norm: str
    products: int
    checks: int
    exhaustive: bool
    growth_lower: float
    growth_upper: float | None
    best_cycle: tuple
    seconds: float
    cycle: tuple | None = None
    check: CycleCheck | None = None
    counterexample: Counterexample | None = None
    candidate: tuple | None = None
    searched_length: int = 0
    budget_hit: bool = False
    sector: Any = None
    time_limited: bool = False
    model: str = "single integrator"

    def to_dict(self) -> dict[str, Any]:
        def cyc(c: tuple | None) -> Any:
            return None if c is None else [step_to_list(s) for s in c]
        return {
            "verdict": self.verdict.name, "reason": self.reason, "graph_set": self.graph_set,
            "model": self.model, "sector": _sector_dict(self.sector),
            "h": fraction_str(self.h_exact), "max_length": self.max_length,
            "taus": [fraction_str(t) for t in self.taus], "modes": self.modes,
            "norm": self.norm, "products": self.products, "checks": self.checks,
            "exhaustive": self.exhaustive, "searched_length": self.searched_length,
            "budget_hit": self.budget_hit, "time_limited": self.time_limited,
            "growth_lower": json_float(self.growth_lower),
            "growth_upper": json_float(self.growth_upper),
            "best_cycle": cyc(self.best_cycle), "cycle": cyc(self.cycle),
            "candidate": cyc(self.candidate),
            "check": None if self.check is None else self.check.to_dict(),
            "seconds": self.seconds,
            "counterexample": None if self.counterexample is None
            else self.counterexample.to_dict(),
        }

    def __str__(self) -> str:
        lines = [f"{self.verdict.name}: counterexample search for {self.graph_set} at "
                 f"h = {fraction_str(self.h_exact)}" + _sector_text(self.sector)
                 + _model_text(self.model), ""]
        if self.cycle is not None:
            lines.append(f"  cycle                {cycle_str(self.cycle)}")
            lines.append(f"  rho(T)               {self.check.rho:.10g}  (rigorous lower "
                         f"bound {self.check.rho_lower:.10g}, {self.check.method})")
        elif self.candidate is not None:
            lines.append(f"  candidate (unproved) {cycle_str(self.candidate)}")
        if self.best_cycle and self.cycle is None:
            lines.append(f"  best cycle seen      {cycle_str(self.best_cycle)}")
        lines.append(f"  growth per step      {self.growth_lower:.10g} (best seen)"
                     + ("" if self.growth_upper is None else
                        f", <= {self.growth_upper:.10g} for these steps (Gripenberg)"))
        taus = ", ".join(fraction_str(t) for t in self.taus) or "none"
        lines.append(f"  searched             cycles of <= {self.max_length} steps, modes "
                     f"{self.modes}, CT tau in {{{taus}}}, norm: {self.norm}")
        lines.append(f"  cycles examined      {self.products}, every cycle of up to "
                     f"{self.searched_length} steps"
                     + ("" if self.exhaustive else
                        " (time limit reached)" if self.time_limited else
                        " (work budget reached)" if self.budget_hit else " (levels truncated)"))
        lines.append(f"  rigorous checks      {self.checks}")
        lines.append(f"  time                 {self.seconds:.2f} s")
        lines.append(f"  {self.reason}")
        return "\n".join(lines)
