"""Results of the dwell-time searches (small frozen dataclasses with ``to_dict``).

* :class:`DwellMaxHResult` - :func:`lmicons.max_certified_h` with ``dwell=``;
* :class:`DwellCertifyResult` - :func:`lmicons.certify` with ``dwell=``;
* :class:`MinDwellResult` - :func:`lmicons.min_dwell`: the smallest certified
  dwell at a given ``h``;
* :class:`DwellTable` (rows :class:`DwellRow`) - :func:`lmicons.dwell_table`: the
  largest ``h`` for each dwell in a list.

The attribute names of :class:`DwellMaxHResult` and :class:`DwellCertifyResult` are those of
:class:`lmicons.MaxHResult` and :class:`lmicons.CertifyResult` where the meaning is the same,
so that the study runner and the CLI read them alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from .model.dwell import Dwell
from .proofs.exact import fraction_str
from .proofs.jsonio import json_float
from .results import SearchStep, Verdict

__all__ = ["DwellCertifyResult", "DwellMaxHResult", "DwellRow", "DwellTable",
           "MinDwellResult"]


def _q(x: Fraction | None) -> str | None:
    return None if x is None else fraction_str(x)


@dataclass(frozen=True)
class DwellMaxHResult:
    """The largest ``h`` certified under a dwell-time model, bracketed.

    Attributes
    ----------
    verdict : Verdict
        CERTIFIED when ``certificate`` holds (proved at ``h_lo`` itself); DISPROVED when no
        ``h`` works (a graph without spanning tree); INCONCLUSIVE otherwise.
    dwell : Dwell
    h_lo : float
        The certificate's ``h`` (rounded down): consensus under the model is proved *at*
        ``h_lo``. The certificate also proves ``[h_from, h_lo]``; below, see ``h_cover``.
    h_from : float
        Lower end of the interval the certificate's breakpoints prove (``h_lo`` if none).
    h_cover : float
        Consensus under the model is proved at every ``h`` in ``(0, h_cover]``: by the
        arbitrary-switching certificate ``arbitrary`` up to its ``h``, and by the
        certificates in ``cover`` (intervals) above it. ``h_cover <= h_lo``.
    h_hi : float
        ``h_fals`` when a dwell-respecting counterexample was found, else a proved upper
        bound of ``h_nec`` (a DT mode held forever does not converge there).
    h_hi_basis : str
        ``"counterexample"`` or ``"h_nec"``.
    h_fals : float or None
        The smallest ``h`` at which a checked dwell-respecting cycle does not converge: the
        limit ``sup {h : consensus under the model at every h' in (0, h]}`` lies in
        ``[h_cover, h_fals]`` (a dwell-respecting cycle diverging at ``h_fals`` says nothing
        about other ``h``: the property need not be monotone in ``h``).
    h_nec : float
    certificate : DwellCertificate or None
        Or a certificate of arbitrary switching of any kind (``max_certified_h(gs)``'s: a
        polytope, SOS, path-complete, ...) when none of the model's own does better: it proves
        every dwell at every ``h' <= h`` (:func:`lmicons.proofs.dwell.proves_dwell`).
    counterexample : DwellCounterexample or None
    arbitrary : DwellCertificate or None
        The ``K = 1`` certificate (arbitrary switching, every ``h' <= its h``).
    cover : tuple of DwellCertificate
        Certificates whose intervals prove ``(h_arbitrary, h_cover]`` (the main certificate
        last when it takes part).
    h_solver : float or None
        The solver found no certificate of the searched switch graphs at or above this ``h``
        (a claim about the method, not a proof).
    sdp_solves : int
    falsify_searches, falsify_products : int
    trace : tuple of SearchStep
    reason : str
    rtol : float
    seconds : float
    graph_set : str
    """

    verdict: Verdict
    dwell: Dwell
    h_lo: float
    h_from: float
    h_cover: float
    h_hi: float
    h_hi_basis: str
    h_fals: float | None
    h_nec: float
    certificate: Any = field(repr=False)
    counterexample: Any = field(repr=False)
    arbitrary: Any = field(repr=False)
    cover: tuple[Any, ...] = field(repr=False)
    h_solver: float | None
    sdp_solves: int
    falsify_searches: int
    falsify_products: int
    trace: tuple[SearchStep, ...] = field(repr=False)
    reason: str
    rtol: float
    seconds: float
    graph_set: str = ""

    # the names the study runner reads (lmicons.MaxHResult's)
    @property
    def h_hi_proved(self) -> float:
        """The proved upper end (``h_fals`` or ``h_nec``): ``h_hi``."""
        return self.h_hi

    @property
    def h_hi_proved_basis(self) -> str:
        return self.h_hi_basis

    @property
    def degree(self) -> int | None:
        """Quadratic pieces: 2; a certificate of another kind: its degree (None for a
        polytope or stochastic one, 2d for SOS)."""
        kind = self.kind
        if kind == "sos":
            return 2 * self.certificate.d
        return None if kind in ("polytope", "stochastic") else 2

    @property
    def kind(self) -> str:
        """``"dwell"`` (pieces on a switch graph, ``K = 1`` included), or the kind of the
        arbitrary-switching certificate that proves the model (``"polytope"``, ``"sos"``,
        ``"path-complete"``, ``"cqlf"``, ``"stochastic"``)."""
        name = type(self.certificate).__name__
        return {"PolytopeCertificate": "polytope", "ComplexPolytopeCertificate": "polytope",
                "PolynomialCertificate": "sos", "PathCompleteCertificate": "path-complete",
                "Certificate": "cqlf", "StochasticCertificate": "stochastic"}.get(name, "dwell")

    @property
    def gap(self) -> float:
        """Relative width ``(h_hi - h_lo) / h_hi`` of the bracket."""
        return (self.h_hi - self.h_lo) / self.h_hi if self.h_hi > 0 else 0.0

    @property
    def falsified_gap(self) -> float | None:
        """``(h_fals - h_lo) / h_fals`` (None without ``h_fals``)."""
        if self.h_fals is None or self.h_fals <= 0:
            return None
        return (self.h_fals - self.h_lo) / self.h_fals

    def to_dict(self) -> dict[str, Any]:
        return {
            "verdict": self.verdict.name, "dwell": self.dwell.to_dict(),
            "h_lo": json_float(self.h_lo), "h_from": json_float(self.h_from),
            "h_cover": json_float(self.h_cover), "h_hi": json_float(self.h_hi),
            "h_hi_basis": self.h_hi_basis, "h_fals": json_float(self.h_fals),
            "h_nec": json_float(self.h_nec), "gap": json_float(self.gap),
            "h_lo_exact": None if self.certificate is None else _q(self.certificate.h),
            "h_fals_exact": None if self.counterexample is None
            else _q(self.counterexample.h),
            "h_solver": json_float(self.h_solver), "sdp_solves": self.sdp_solves,
            "falsify_searches": self.falsify_searches,
            "falsify_products": self.falsify_products,
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "counterexample": None if self.counterexample is None
            else self.counterexample.to_dict(),
            "cover": [c.to_dict() for c in self.cover],
            "reason": self.reason, "rtol": self.rtol, "seconds": self.seconds,
            "graph_set": self.graph_set}

    def __str__(self) -> str:
        lines = [f"{self.verdict.name}: dwell {self.dwell} on {self.graph_set!r}"]
        if self.certificate is not None:
            lines.append(f"  h_lo    = {self.h_lo:.10g}   (proved at h_lo; "
                         f"every h in (0, {self.h_cover:.10g}] proved)")
        hb = "dwell-respecting cycle" if self.h_hi_basis == "counterexample" else "h_nec"
        lines.append(f"  h_hi    = {self.h_hi:.10g}   ({hb})")
        lines.append(f"  h_nec   = {self.h_nec:.10g}")
        if self.certificate is not None and self.h_hi > 0:
            lines.append(f"  bracket = {self.gap:.3%}")
        lines.append(f"  {self.reason}")
        return "\n".join(lines)


@dataclass(frozen=True)
class DwellCertifyResult:
    """Does the network reach consensus at ``h`` under the dwell-time model?

    Attributes
    ----------
    verdict : Verdict
        CERTIFIED (a checked :class:`~lmicons.proofs.dwell.DwellCertificate`, or a certificate
        of arbitrary switching of any kind: it proves every dwell), DISPROVED (a checked
        dwell-respecting counterexample) or INCONCLUSIVE.
    dwell : Dwell
    h : float
    h_exact : Fraction
    certificate, counterexample
        The evidence (None when absent).
    check : CheckResult or CycleCheck or None
        The check that was run on the evidence.
    method : str
    sdp_solves : int
    reason : str
    seconds : float
    graph_set : str
    """

    verdict: Verdict
    dwell: Dwell
    h: float
    h_exact: Fraction
    certificate: Any = field(repr=False)
    counterexample: Any = field(repr=False)
    check: Any = field(repr=False)
    method: str
    sdp_solves: int
    reason: str
    seconds: float
    graph_set: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"verdict": self.verdict.name, "dwell": self.dwell.to_dict(),
                "h": _q(self.h_exact), "method": self.method, "sdp_solves": self.sdp_solves,
                "certificate": None if self.certificate is None
                else self.certificate.to_dict(),
                "counterexample": None if self.counterexample is None
                else self.counterexample.to_dict(),
                "reason": self.reason, "seconds": self.seconds, "graph_set": self.graph_set}

    def __str__(self) -> str:
        return (f"{self.verdict.name}: h = {fraction_str(self.h_exact)}, dwell {self.dwell} "
                f"on {self.graph_set!r}\n  {self.reason}")


@dataclass(frozen=True)
class MinDwellResult:
    """The smallest DT dwell ``K`` certified at ``h`` (for a given ``tau`` and ``ct``).

    Attributes
    ----------
    h_exact : Fraction
    K_certified : int or None
        The smallest ``K`` tried with a certificate (every ``K' >= K`` follows from it).
    K_falsified : int or None
        The largest ``K`` tried at which a checked cycle with every DT run ``>= K`` does not
        converge: every ``K' <= K_falsified`` fails too. So the smallest sufficient dwell is
        in ``(K_falsified, K_certified]``.
    certificate, counterexample
    tau : Fraction
    ct : bool
    tried : tuple of (int, str)
        Each ``K`` tried and its verdict name.
    reason : str
    seconds : float
    graph_set : str
    """

    h_exact: Fraction
    K_certified: int | None
    K_falsified: int | None
    certificate: Any = field(repr=False)
    counterexample: Any = field(repr=False)
    tau: Fraction
    ct: bool
    tried: tuple[tuple[int, str], ...]
    reason: str
    seconds: float
    graph_set: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"h": _q(self.h_exact), "K_certified": self.K_certified,
                "K_falsified": self.K_falsified, "tau": _q(self.tau), "ct": self.ct,
                "tried": [list(t) for t in self.tried],
                "certificate": None if self.certificate is None
                else self.certificate.to_dict(),
                "counterexample": None if self.counterexample is None
                else self.counterexample.to_dict(),
                "reason": self.reason, "seconds": self.seconds, "graph_set": self.graph_set}

    def __str__(self) -> str:
        lo = "none" if self.K_falsified is None else str(self.K_falsified)
        hi = "none" if self.K_certified is None else str(self.K_certified)
        return (f"smallest sufficient DT dwell at h = {fraction_str(self.h_exact)} on "
                f"{self.graph_set!r}: K in ({lo}, {hi}]\n  {self.reason}")


@dataclass(frozen=True)
class DwellRow:
    """One dwell of :class:`DwellTable` (see :class:`DwellMaxHResult` for the fields)."""

    dwell: Dwell
    h_lo: float
    h_cover: float
    h_fals: float | None
    h_nec: float
    sdp_solves: int
    seconds: float
    verdict: str
    result: DwellMaxHResult = field(repr=False)

    @property
    def h_hi(self) -> float:
        return self.result.h_hi

    @property
    def gap(self) -> float:
        return self.result.gap

    def to_dict(self) -> dict[str, Any]:
        return {"K": self.dwell.K, "tau": _q(self.dwell.tau), "ct": self.dwell.ct,
                "h_lo": json_float(self.h_lo), "h_cover": json_float(self.h_cover),
                "h_fals": json_float(self.h_fals), "h_hi": json_float(self.h_hi),
                "h_nec": json_float(self.h_nec), "gap": json_float(self.gap),
                "sdp_solves": self.sdp_solves, "seconds": self.seconds,
                "verdict": self.verdict}


@dataclass(frozen=True)
class DwellTable:
    """The largest certified ``h`` for each dwell in a list (:func:`dwell_table`).

    Attributes
    ----------
    graph_set : str
    rows : tuple of DwellRow
        In increasing dwell; ``h_lo`` never decreases along them (a certificate for a dwell
        also proves every longer one).
    h_nec : float
    seconds : float
    """

    graph_set: str
    rows: tuple[DwellRow, ...]
    h_nec: float
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {"graph_set": self.graph_set, "h_nec": json_float(self.h_nec),
                "seconds": self.seconds, "rows": [r.to_dict() for r in self.rows]}

    def __str__(self) -> str:
        head = (f"{'K':>3} {'tau':>8} {'h_lo':>12} {'(0, h] to':>12} {'h_hi':>12} "
                f"{'bracket':>8} {'solves':>6} {'s':>6}")
        lines = [f"dwell table for {self.graph_set!r} (h_nec = {self.h_nec:.10g})", head]
        for r in self.rows:
            tau = "DT only" if not r.dwell.ct else fraction_str(r.dwell.tau)
            hi = r.h_hi
            lines.append(f"{r.dwell.K:>3} {tau:>8} {r.h_lo:>12.8f} {r.h_cover:>12.8f} "
                         f"{hi:>12.8f} {r.gap:>8.3%} {r.sdp_solves:>6} {r.seconds:>6.1f}")
        lines.append("h_lo: proved at h_lo itself; '(0, h] to': proved at every h up to it; "
                     "h_hi: a dwell-respecting cycle diverges there (or h_nec)")
        return "\n".join(lines)


def finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else x
