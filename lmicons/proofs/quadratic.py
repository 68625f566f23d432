"""Quadratic certificates: a common quadratic Lyapunov function ``V(y) = y^T P y``.

A :class:`Certificate` holds everything needed to re-check a claim with no solver: the graph
set (exact weights), ``h``, ``rho_c``, ``kappa`` and ``P`` as exact rationals in the basis
``y_i = x_i - x_n``. File format ``lmicons-certificate/1``; :meth:`Certificate.check` (and
:func:`lmicons.check`) re-prove it with :func:`lmicons.proofs.verify.verify_lmis`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..errors import CertificateError, GraphSetError
from ..model.graphs import GraphSet
from ..model.subspace import rational_to_orth
from .exact import arb_lower, float_below, fraction_str
from .jsonio import VERSION, JSONFile, exact_rational, matrix_strings, rational_matrix
from .scope import modes_words, system_words
from .verify import CheckResult, verify_lmis

__all__ = ["FORMAT", "Certificate", "RatedProof", "alpha_lower_bound"]

FORMAT = "lmicons-certificate/1"


def alpha_lower_bound(rho_c: Fraction, kappa: Fraction) -> float:
    """Rigorous lower bound (a float) of the paper's combined rate
    ``alpha = min(rho_c, -ln(kappa) / 2)`` for exact ``rho_c`` and ``0 < kappa <= 1``.

    The logarithm is evaluated in arb ball arithmetic and its enclosure's lower end taken.

    Examples
    --------
    >>> round(alpha_lower_bound(Fraction(1), Fraction(64, 100)), 9)
    0.223143551
    """
    if kappa <= 0:
        raise ValueError("kappa must be > 0")
    ball = -flint.arb(flint.fmpq(kappa.numerator, kappa.denominator)).log() / 2
    return min(float_below(rho_c), float_below(arb_lower(ball)))



class RatedProof:
    """What every Lyapunov proof kind with rates ``(rho_c, kappa)`` shares (a mixin of the
    certificate dataclasses): the combined rate, and the sentence a claim starts with."""

    graph_set: GraphSet
    h: Fraction
    rho_c: Fraction
    kappa: Fraction

    @property
    def alpha(self) -> float:
        """Lower bound of the combined rate ``min(rho_c, -ln(kappa)/2)`` (float)."""
        return alpha_lower_bound(self.rho_c, self.kappa)

    def _consensus_at_h(self) -> str:
        gs = self.graph_set
        return (f"{system_words(gs)} reaches consensus under arbitrary switching between "
                f"{modes_words(gs)} at h = {fraction_str(self.h)}")


@dataclass(frozen=True)
class Certificate(JSONFile, RatedProof):
    """An exactly checkable CQLF certificate.

    Attributes
    ----------
    graph_set : GraphSet
    h : Fraction
        Sampling period.
    rho_c : Fraction
        Certified CT rate: ``dV/dt <= -2 rho_c V`` in every CT mode.
    kappa : Fraction
        Certified DT factor: ``V(k+1) <= kappa V(k)`` in every DT mode.
    P : tuple of tuple of Fraction
        ``V = y^T P y`` with ``y_i = x_i - x_n`` (i = 1..n-1, agents in ``graph_set.nodes``
        order).
    method : str
        How ``P`` was found (``"P = I"``, ``"SDP (Clarabel)"``, ...): provenance only.
    created : str
        ISO timestamp.

    Examples
    --------
    >>> import lmicons
    >>> cert = lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6").certificate
    >>> cert.h, cert.check().valid
    (Fraction(3, 5), True)
    """

    graph_set: GraphSet
    h: Fraction
    rho_c: Fraction
    kappa: Fraction
    P: tuple[tuple[Fraction, ...], ...] = field(repr=False)
    method: str = ""
    created: str = ""

    @property
    def claim(self) -> str:
        """The statement this certificate proves, in words."""
        base = self._consensus_at_h()
        if self.graph_set.pointwise:          # DT-only: no CT mode, no CT rate
            if self.kappa == 1:
                return base + " (that h alone)."
            return (base + f" (that h alone), with V(y) = y^T P y decaying as V+ <= kappa V "
                    f"(kappa = {fraction_str(self.kappa)}) in every DT mode (no CT mode).")
        if self.rho_c == 0 and self.kappa == 1:
            return base + f" (and at every h in (0, {fraction_str(self.h)}])."
        return (base + f", with V(y) = y^T P y decaying as dV/dt <= -2 rho_c V "
                f"(rho_c = {fraction_str(self.rho_c)}) in CT modes and V+ <= kappa V "
                f"(kappa = {fraction_str(self.kappa)}) in DT modes, so "
                f"V(t) <= exp(-2 alpha t) V(0) with alpha >= {self.alpha:.9g} (t = t_c + t_d).")

    def P_orthonormal(self) -> np.ndarray:
        """``P`` in the orthonormal (Helmert) basis, as floats."""
        return rational_to_orth(np.array([[float(v) for v in row] for row in self.P]),
                                self.graph_set)

    def check(self) -> CheckResult:
        """Re-prove the certificate exactly (no solver). See
        :func:`lmicons.proofs.verify.verify_lmis`."""
        return verify_lmis(self.graph_set, self.h, self.rho_c, self.kappa, self.P)

    def lmis(self) -> list[str]:
        """The matrix inequalities the certificate proves, in words (one per line).

        Returns
        -------
        list of str

        Examples
        --------
        >>> import lmicons
        >>> lmicons.certify(GraphSet.example("path-3"), "0.6").certificate.lmis()[0]
        'P > 0'
        """
        names = ["P > 0"]
        for g in self.graph_set.graph_names:
            names.append(f"CT {g}: Lrat^T P + P Lrat - 2 rho_c P > 0")
            names.append(f"DT {g}: kappa P - (I - h Lrat)^T P (I - h Lrat) > 0")
        return names

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; every number needed for the check is an exact string."""
        return {
            "format": FORMAT,
            "claim": self.claim,
            "h": fraction_str(self.h),
            "rho_c": fraction_str(self.rho_c),
            "kappa": fraction_str(self.kappa),
            "alpha_lower_bound": self.alpha,
            "approximately": {"h": float(self.h), "rho_c": float(self.rho_c),
                              "kappa": float(self.kappa)},
            "basis": "y_i = x_i - x_n for i = 1..n-1 (agents in graph_set.nodes order); "
                     "V(y) = y^T P y; Lrat_s = E L_s R with (Lrat_s)_ij = (L_s)_ij - (L_s)_nj",
            "lmis": self.lmis(),
            "P": matrix_strings(self.P),
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"method": self.method, "lmicons": VERSION, "created": self.created},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "certificate") -> Certificate:
        """Read a certificate from its JSON dictionary (numbers must be exact strings)."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("h", "rho_c", "kappa", "P", "graph_set") if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        fmt = data.get("format", FORMAT)
        if fmt != FORMAT:
            raise CertificateError(f"{source}: unknown format {fmt!r} (expected {FORMAT!r})")

        def rat(v: Any, what: str) -> Fraction:
            return exact_rational(v, what, source)

        try:
            gs = GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
        except GraphSetError as exc:
            raise CertificateError(str(exc)) from None
        k = gs.dim
        Pq = rational_matrix(data["P"], k, k, "P", source)
        prov = data.get("provenance") or {}
        return cls(gs, rat(data["h"], "h"), rat(data["rho_c"], "rho_c"),
                   rat(data["kappa"], "kappa"), Pq, method=str(prov.get("method", "")),
                   created=str(prov.get("created", "")))

    def __str__(self) -> str:
        return (f"Certificate for {self.graph_set.name!r}: h = {fraction_str(self.h)}, "
                f"rho_c = {fraction_str(self.rho_c)}, kappa = {fraction_str(self.kappa)} "
                f"({self.method})")

