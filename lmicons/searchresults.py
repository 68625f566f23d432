"""What the searches return: the bracket on the largest ``h``, the ladder, the best rates.

* :class:`MaxHResult` - :func:`lmicons.max_certified_h`: ``h_lo`` certified, ``h_hi`` and its
  basis, the falsified ``h_fals``, the trace and the ladder (:class:`LadderStep`, one per rung).
* :class:`DecayRateResult` - :func:`lmicons.max_decay_rate`: the certified rates at ``h``.

Re-exported by :mod:`lmicons.results`, with the results of one question at one ``h``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .counterexamples.cycles import cycle_str
from .proofs.exact import decimal_str, fraction_str
from .proofs.jsonio import json_float
from .verdicts import Disproof, SearchStep, Verdict, _model_text, _sector_dict, _sector_text

if TYPE_CHECKING:  # pragma: no cover
    from .proofs.counterexample import Counterexample
    from .proofs.polynomial import PolynomialCertificate
    from .proofs.quadratic import Certificate
    from .proofs.verify import CheckResult

__all__ = ["RUNG_NAMES", "LadderStep", "DegreeStep", "MaxHResult", "DecayRateResult"]


#: How each kind of rung is named in the ladder table
RUNG_NAMES = {"cqlf": "CQLF", "sos": "SOS", "path-complete": "path-complete",
              "polytope": "polytope", "stochastic": "stochastic"}


@dataclass(frozen=True)
class LadderStep:
    """One rung of the ladder of :func:`lmicons.max_certified_h`.

    Attributes
    ----------
    kind : str
        The certificate kind: ``"cqlf"`` (the common quadratic Lyapunov function, the first
        rung), ``"sos"`` (a polynomial ``V`` of degree ``2 * order``), ``"path-complete"``
        (quadratic pieces on a De Bruijn graph of order ``order``), ``"polytope"`` (an
        invariant polytope), ``"stochastic"`` (the stochastic-matrix bound).
    order : int
        The SOS half-degree, the De Bruijn order (the CQLF is order 1 as an SOS rung, order
        0 as a path-complete one: ``order`` is 1 for it), the cycle length of a polytope's
        candidate; 0 where it has no meaning.
    size : int
        What the rung's cost grows with: the lifted size ``M`` (SOS; ``n - 1`` for the CQLF),
        the number of quadratic pieces (path-complete), the number of vertices (polytope).
    h_lo : float or None
        The largest ``h`` this rung certified exactly (None: none above the level below, or
        not run).
    h_hi : float or None
        This rung's upper end as its search left it (a solver claim about the method, not
        about consensus); for the CQLF the CQLF bracket's ``h_hi``.
    h_hi_proved : float or None
        CQLF only: no CQLF exists above it (exact dual certificate), when proved.
    bracket : float or None
        Relative width ``(h_fals - h_lo) / h_fals`` of the bracket on the true limit after
        this rung (best ``h_lo`` so far).
    solves : int
        SDP solver calls (LPs for a polytope).
    seconds : float
    note : str
        What happened (``"certified"``, ``"skipped: ..."``, the reason of a failure).

    Examples
    --------
    >>> s = LadderStep("sos", 2, 10, 0.7958, 0.79584, None, 0.0128, 8, 0.3, "certified")
    >>> s.degree, s.name
    (4, 'SOS degree 4')
    """

    kind: str
    order: int
    size: int
    h_lo: float | None
    h_hi: float | None
    h_hi_proved: float | None
    bracket: float | None
    solves: int
    seconds: float
    note: str = ""

    @property
    def degree(self) -> int | None:
        """Degree of ``V``: 2 for the quadratic kinds, ``2 * order`` for SOS, None for the
        polytope and stochastic kinds (not polynomial Lyapunov functions)."""
        if self.kind == "sos":
            return 2 * self.order
        return 2 if self.kind in ("cqlf", "path-complete") else None

    @property
    def lifted_size(self) -> int:
        """``size`` (the lifted size ``M`` for SOS rungs)."""
        return self.size

    @property
    def name(self) -> str:
        """The rung as the ladder table names it (``"SOS degree 6"``, ``"path-complete
        order 2"``, ...)."""
        if self.kind == "cqlf":
            return "CQLF"
        if self.kind == "sos":
            return f"SOS degree {2 * self.order}"
        if self.kind == "path-complete":
            return f"path-complete order {self.order}"
        return RUNG_NAMES.get(self.kind, self.kind)

    def to_dict(self) -> dict[str, Any]:
        out = {k: getattr(self, k) for k in ("kind", "order", "size", "h_lo", "h_hi",
                                             "h_hi_proved", "bracket", "solves", "seconds",
                                             "note")}
        out.update(name=self.name, degree=self.degree, lifted_size=self.lifted_size)
        return out


#: The former name of :class:`LadderStep` (the ladder had SOS rungs only)
DegreeStep = LadderStep


@dataclass(frozen=True)
class MaxHResult:
    """Result of :func:`lmicons.max_certified_h`.

    Attributes
    ----------
    verdict : Verdict
        CERTIFIED when ``h_lo`` carries an exact certificate; DISPROVED when no ``h`` works
        (a graph without spanning tree); INCONCLUSIVE otherwise.
    h_lo : float
        Largest certified sampling period, over every degree of the ladder (exact value in
        ``certificate.h``); 0.0 if none. The certificate also proves every ``h`` in
        ``(0, h_lo]``.
    h_hi : float
        Upper end of the certifying method's bracket (the degree of ``certificate``): at and
        above ``h_hi`` consensus provably fails (``h_hi_basis == "h_nec"``), or no CQLF
        exists, proved by an exact dual certificate (``"no-cqlf"``, degree 2), or the solver
        found no certificate of that degree (``"solver"``, a claim about the method).
    h_hi_basis : str
    h_hi_proved : float
        The smallest proved upper end (``"h_nec"`` or ``"no-cqlf"``); equals ``h_hi`` unless
        the solver's claim is tighter than what could be proved (the solver's accuracy near
        the boundary limits the dual proofs to about 1e-5 relative). When a polynomial
        certificate beats the quadratic one this is ``h_nec``; the degree-2 rung of
        ``ladder`` keeps the proved CQLF bound.
    h_hi_proved_basis : str
    no_cqlf_check : CheckResult or None
        The exact check of the dual certificate behind ``"no-cqlf"``.
    h_fals : float or None
        The smallest ``h`` at which a checked counterexample was found (a switching cycle
        that does not converge; rounded up to a float): consensus under arbitrary switching
        fails there, so the true limit lies in ``[h_lo, h_fals]``. None when none was found
        (or the search was switched off).
    counterexample : Counterexample or None
        The cycle behind ``h_fals`` (its exact ``h`` is ``counterexample.h``).
    falsify_searches, falsify_products : int
        Counterexample searches made and cycles they examined.
    falsify_seconds : float
    h_nec : float
    paper_bound : float or None
    paper_theorem : str or None
    sdp_solves : int
    certificate : Certificate, PolynomialCertificate or None
        The certificate of ``h_lo``: quadratic, or polynomial of degree ``degree``.
    trace : tuple of SearchStep
    reason : str
    rtol : float
    seconds : float
    disproof : Disproof or None
    ladder : tuple of LadderStep
        One rung per kind and order tried (the CQLF first), with its ``h_lo``, bracket width,
        solves and time; empty when only the CQLF was searched.
    degree : int or None
        Degree of ``certificate`` as a Lyapunov function (2 for a CQLF and for path-complete
        pieces; None for a polytope or stochastic certificate).
    kind : str
        Kind of ``certificate``: ``"cqlf"``, ``"sos"``, ``"path-complete"``, ``"polytope"``
        or ``"stochastic"`` (see :class:`LadderStep`).
    time_limited : bool
        An explicit ``time_limit`` cut a search (the result then depends on the machine's
        speed and load; without a time limit every budget counts work and the same input
        gives the same result everywhere).
    sector : Sector or None
        For ``max_certified_h(..., sector=)``: ``h_lo`` holds for every coupling in the
        sector, ``h_nec`` is the linear ``h_nec / gamma2``, ``h_fals`` comes from the linear
        coupling ``gamma2 z``, ``paper_bound`` is Corollary 1's (undirected sets). None for
        the linear protocol.

    Examples
    --------
    >>> import lmicons
    >>> r = lmicons.max_certified_h(lmicons.GraphSet.example("path-3"))       # h_nec = 2/3
    >>> r.verdict.name, round(r.h_lo, 6), round(r.h_hi, 6), r.h_hi_basis
    ('CERTIFIED', 0.666667, 0.666667, 'h_nec')
    >>> r.gap < r.rtol
    True
    """

    verdict: Verdict
    h_lo: float
    h_hi: float
    h_hi_basis: str
    h_nec: float
    paper_bound: float | None
    paper_theorem: str | None
    sdp_solves: int
    certificate: Certificate | PolynomialCertificate | None
    trace: tuple[SearchStep, ...]
    reason: str
    rtol: float
    seconds: float
    graph_set: str = ""
    disproof: Disproof | None = None
    h_hi_proved: float = math.inf
    h_hi_proved_basis: str = "none"
    no_cqlf_check: CheckResult | None = None
    h_fals: float | None = None
    counterexample: Counterexample | None = None
    falsify_searches: int = 0
    falsify_products: int = 0
    falsify_seconds: float = 0.0
    ladder: tuple[LadderStep, ...] = ()
    degree: int | None = 2
    sector: Any = None
    kind: str = "cqlf"
    time_limited: bool = False
    model: str = "single integrator"
    pointwise: bool = False

    @property
    def gap(self) -> float:
        """Relative width ``(h_hi - h_lo) / h_hi`` of the bracket."""
        if not self.h_hi > 0:
            return 0.0
        return (self.h_hi - self.h_lo) / self.h_hi if math.isfinite(self.h_hi) else 1.0

    @property
    def falsified_gap(self) -> float | None:
        """Relative width ``(h_fals - h_lo) / h_fals`` of the bracket on the true limit
        (None without ``h_fals``)."""
        if self.h_fals is None or self.h_fals <= 0:
            return None
        return (self.h_fals - self.h_lo) / self.h_fals

    def to_dict(self) -> dict[str, Any]:
        return {
            "verdict": self.verdict.name, "graph_set": self.graph_set, "model": self.model,
            "sector": _sector_dict(self.sector), "h_lo": self.h_lo,
            "h_lo_exact": None if self.certificate is None else fraction_str(self.certificate.h),
            "h_hi": self.h_hi, "h_hi_basis": self.h_hi_basis, "gap": self.gap,
            "h_hi_proved": json_float(self.h_hi_proved),
            "h_hi_proved_basis": self.h_hi_proved_basis,
            "no_cqlf_check": None if self.no_cqlf_check is None else self.no_cqlf_check.to_dict(),
            "h_fals": self.h_fals,
            "h_fals_exact": None if self.counterexample is None
            else fraction_str(self.counterexample.h),
            "falsified_gap": self.falsified_gap,
            "counterexample": None if self.counterexample is None
            else self.counterexample.to_dict(),
            "falsify_searches": self.falsify_searches,
            "falsify_products": self.falsify_products,
            "falsify_seconds": self.falsify_seconds,
            "h_nec": self.h_nec, "paper_bound": self.paper_bound,
            "paper_theorem": self.paper_theorem, "sdp_solves": self.sdp_solves,
            "rtol": self.rtol, "seconds": self.seconds, "reason": self.reason,
            "disproof": None if self.disproof is None else self.disproof.to_dict(),
            "trace": [s.to_dict() for s in self.trace],
            "degree": self.degree, "kind": self.kind, "time_limited": self.time_limited,
            "pointwise": self.pointwise,
            "ladder": [r.to_dict() for r in self.ladder],
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
        }

    def __str__(self) -> str:
        method = {"cqlf": "CQLF", "sos": f"degree-{self.degree} V"}.get(
            self.kind, f"{RUNG_NAMES.get(self.kind, self.kind)} certificate")
        names = {"h_nec": "consensus fails (h_nec), proved",
                 "solver": f"no {method} (solver claim)",
                 "no-cqlf": "no CQLF, proved (dual certificate)", "none": "no h > 0 works",
                 "h_fals": "consensus fails (h_fals), proved",
                 "s-procedure": "no S-procedure certificate (solver claim)",
                 "h_nec/gamma2": "consensus fails (f = gamma2 z: h_nec / gamma2), proved"}
        basis = names.get(self.h_hi_basis, self.h_hi_basis)
        lines = [f"{self.verdict.name}: largest certified h for {self.graph_set}"
                 + _sector_text(self.sector) + _model_text(self.model), ""]
        # printed lower ends are rounded down and upper ends up: the printed bracket
        # always contains the proved one
        lo = decimal_str(self.certificate.h if self.certificate is not None else self.h_lo,
                         up=False)
        lines.append(("  h_lo (certified here)     " if self.pointwise else
                      "  h_lo (certified, exact)   ") + lo
                     + ("" if self.certificate is None else
                        f"   = {fraction_str(self.certificate.h)}"))
        hi = decimal_str(self.h_hi, up=True) if math.isfinite(self.h_hi) else "inf"
        # h_hi is shown only where it says something of its own: the certifying method's
        # limit (a solver claim or a proof about the method); when it is h_fals or h_nec
        # the bracket on the true limit below says it
        if self.h_hi_basis not in ("h_nec", "h_fals", "h_nec/gamma2", "none"):
            lines.append(f"  h_hi (method's limit)     {hi}   [{basis}]")
            if self.h_hi_basis in ("solver", "s-procedure") and math.isfinite(
                    self.h_hi_proved):
                lines.append(f"  h_hi, proved              "
                             f"{decimal_str(self.h_hi_proved, up=True)}   "
                             f"[{names.get(self.h_hi_proved_basis, self.h_hi_proved_basis)}]")
            lines.append(f"  relative gap              {self.gap:.2e}   (to h_hi)")
        if self.counterexample is not None:
            cyc = cycle_str(self.counterexample.cycle)
            cyc = cyc if len(cyc) <= 60 else cyc[:57] + "..."
            fals = decimal_str(self.counterexample.h, up=True)
            lines.append(f"  h_fals (disproved)        {fals}   [{cyc}]")
            if self.pointwise:
                lines.append(f"  (each claim at its own h alone; relative distance "
                             f"{self.falsified_gap:.2e})")
            else:
                lines.append(f"  true limit in             [{lo}, {fals}]"
                             f"   (relative width {self.falsified_gap:.2e})")
        else:
            if self.falsify_searches:
                lines.append(f"  h_fals                    none found "
                             f"({self.falsify_searches} searches)")
            up = self.h_hi if self.h_hi_basis in ("h_nec", "h_nec/gamma2") else (
                self.h_hi_proved if self.h_hi_proved_basis == "h_nec" else math.inf)
            if self.verdict is not Verdict.DISPROVED and 0 < up < math.inf and not \
                    self.pointwise:
                width = (up - self.h_lo) / up
                lines.append(f"  true limit in             [{lo}, {decimal_str(up, up=True)}]"
                             f"   (relative width {width:.2e}; the upper end is h_nec)")
        if not self.pointwise:
            lines.append(f"  h_nec (necessary)         {self.h_nec:.10g}"
                         + ("" if self.sector is None else "   [= h_nec / gamma2]"))
        if self.paper_bound is not None:
            lines.append(f"  paper bound ({self.paper_theorem})    {self.paper_bound:.10g}")
        else:
            lines.append("  paper bound               none (no theorem of the paper applies)")
        lines.append(f"  SDP solves                {self.sdp_solves}")
        lines.append(f"  time                      {self.seconds:.2f} s")
        if self.certificate is not None:
            lines.append(f"  certificate               {self.certificate.method}")
        if any(r.kind not in ("cqlf", "stochastic") and (r.solves or r.h_lo is not None)
               for r in self.ladder) or self.kind == "stochastic":
            lines += ["", "  ladder (each rung starts from the best level below it):",
                      f"    {'rung':<22}  {'size':>5}  {'h_lo (certified)':>16}  "
                      f"{'bracket width':>13}  {'solves':>6}  {'seconds':>7}"]
            for r in self.ladder:
                hl = "-" if r.h_lo is None else decimal_str(r.h_lo, up=False)
                bw = "-" if r.bracket is None else f"{r.bracket:.2e}"
                lines.append(f"    {r.name:<22}  {r.size:>5}  {hl:>16}  {bw:>13}  "
                             f"{r.solves:>6}  {r.seconds:>7.2f}"
                             + ("" if r.h_lo is not None or not r.note else f"  ({r.note})"))
            lines.append("")
        if self.time_limited:
            lines.append("  time limited              yes: an explicit time_limit cut a search")
        lines.append(f"  {self.reason}")
        return "\n".join(lines)


@dataclass(frozen=True)
class DecayRateResult:
    """Result of :func:`lmicons.max_decay_rate` at a fixed ``h``.

    Attributes
    ----------
    verdict : Verdict
        CERTIFIED when a certificate of any kind proves consensus at ``h`` (the one
        ``certify`` would give, or a better one); the rates are what the certificates prove,
        0 (``kappa`` 1) for a kind that claims none. DISPROVED when a mode or a switching
        cycle breaks consensus at ``h``.
    h : float
    rho_c : float
        Best certified CT rate (with consensus at ``h``); 0.0 if none.
    kappa : float
        Best certified DT factor; 1.0 if none.
    alpha : float
        Best certified combined rate ``min(rho_c', -ln(kappa')/2)`` of one ``P``.
    rho_c_limit, kappa_limit, alpha_limit : float
        Mode-wise limits (no CQLF does better; the best values for undirected sets and for
        one digraph).
    certificate : Certificate, PolytopeCertificate, ... or None
        Certifies ``alpha`` (its ``rho_c`` and ``kappa`` jointly): quadratic, polynomial, a
        polytope norm (``rho_c = (1 - lambda)/h``, ``kappa = lambda^2``), or a kind that
        certifies consensus with no CT rate (path-complete, stochastic: ``alpha = 0``).
    rho_c_certificate, kappa_certificate : certificate or None
    sdp_solves : int
    trace : tuple of SearchStep
    reason : str
    seconds : float
    sector : Sector or None
        For ``max_decay_rate(..., sector=)``: the rates hold for every coupling in the sector.
    counterexample : Counterexample or None
        DISPROVED by switching: the cycle that does not converge at ``h`` (as ``certify``).

    Examples
    --------
    >>> import lmicons
    >>> r = lmicons.max_decay_rate(lmicons.GraphSet.example("path-3"), "0.6")
    >>> r.verdict.name, round(r.kappa, 6), round(r.kappa_limit, 6)
    ('CERTIFIED', 0.64, 0.64)
    >>> r.certificate.check().valid
    True
    """

    verdict: Verdict
    h: float
    rho_c: float
    kappa: float
    alpha: float
    rho_c_limit: float
    kappa_limit: float
    alpha_limit: float | None
    certificate: Certificate | PolynomialCertificate | None
    rho_c_certificate: Certificate | None
    kappa_certificate: Certificate | None
    sdp_solves: int
    trace: tuple[SearchStep, ...]
    reason: str
    seconds: float
    graph_set: str = ""
    paper_rates: Any = None
    disproof: Disproof | None = None
    sector: Any = None
    time_limited: bool = False
    model: str = "single integrator"
    counterexample: Counterexample | None = None

    def to_dict(self) -> dict[str, Any]:
        def c(x: Certificate | None) -> Any:
            return None if x is None else x.to_dict()
        return {
            "verdict": self.verdict.name, "graph_set": self.graph_set, "model": self.model,
            "sector": _sector_dict(self.sector), "h": self.h,
            "time_limited": self.time_limited,
            "rho_c": self.rho_c, "kappa": self.kappa, "alpha": self.alpha,
            "rho_c_exact": None if self.rho_c_certificate is None
            else fraction_str(self.rho_c_certificate.rho_c),
            "kappa_exact": None if self.kappa_certificate is None
            else fraction_str(self.kappa_certificate.kappa),
            "rho_c_limit": self.rho_c_limit, "kappa_limit": self.kappa_limit,
            "alpha_limit": json_float(self.alpha_limit),
            "paper_rates": None if self.paper_rates is None else self.paper_rates.to_dict(),
            "sdp_solves": self.sdp_solves, "seconds": self.seconds, "reason": self.reason,
            "disproof": None if self.disproof is None else self.disproof.to_dict(),
            "counterexample": c(self.counterexample),
            "trace": [s.to_dict() for s in self.trace],
            "certificate": c(self.certificate), "rho_c_certificate": c(self.rho_c_certificate),
            "kappa_certificate": c(self.kappa_certificate),
        }

    def __str__(self) -> str:
        def f(x: float | None) -> str:
            return "n/a" if x is None else f"{x:.10g}"
        lines = [f"{self.verdict.name}: best certified decay rates for {self.graph_set} at "
                 f"h = {self.h:g}" + _sector_text(self.sector) + _model_text(self.model), ""]
        lines.append(f"  {'':<26}{'certified':>16}{'mode-wise limit':>18}")
        lines.append(f"  {'rho_c (CT rate)':<26}{f(self.rho_c):>16}{f(self.rho_c_limit):>18}")
        lines.append(f"  {'kappa (DT factor)':<26}{f(self.kappa):>16}{f(self.kappa_limit):>18}")
        lines.append(f"  {'alpha (combined)':<26}{f(self.alpha):>16}{f(self.alpha_limit):>18}")
        c = self.certificate
        own = [f"{k} = {float(getattr(c, k)):.10g}" for k in ("rho_c", "kappa")
               if c is not None and getattr(c, k, None) is not None]
        if own:
            # the rows are certified separately; alpha's one V certifies both rates together,
            # each weaker than its row (rate --save writes it)
            lines.append(f"  alpha's certificate: one V with {' and '.join(own)} together "
                         "(the rows above are each certified on their own)")
        if self.paper_rates is not None:
            p = self.paper_rates
            lines.append(f"  paper's printed formulas ({p.theorem}): rho_c = {p.rho_c:.7g}, "
                         f"kappa = {p.kappa:.7g}, alpha = {p.alpha:.7g}")
        lines.append(f"  SDP solves {self.sdp_solves}, time {self.seconds:.2f} s")
        lines.append(f"  {self.reason}")
        return "\n".join(lines)
