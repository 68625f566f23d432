"""Certificates of a linear sector ``[gamma, gamma]`` that wrap a linear certificate.

For ``gamma1 = gamma2 = gamma`` the class of couplings is the one linear coupling
``f(z) = gamma z``: the nonlinear protocol at ``h`` *is* the linear protocol with the
Laplacians ``gamma L_s``, whose DT maps are ``I - (gamma h) L_s`` and whose CT flows are
``expm(-L_s (gamma t))``. So a certificate of the linear protocol at ``gamma h`` (any kind of
:data:`LINEAR_KINDS`: quadratic, polynomial, polytope, stochastic, path-complete) proves the
claim for the sector at ``h``; CT rates scale by ``gamma`` (the CT time runs ``gamma`` times
faster), DT factors are unchanged.

A quadratic certificate is wrapped as a :class:`lmicons.SectorCertificate` without multipliers
(its own format, as before); every other kind is wrapped here, as a
:class:`LinearSectorCertificate` (format ``lmicons-linear-sector-certificate/1``) that holds
the sector, ``h`` and the linear certificate itself. Its check requires the wrapped
proof to be a certificate of the linear protocol (:data:`LINEAR_KINDS`: never a counterexample,
a sector certificate or another wrapper), re-proves it with that kind's own exact check and
compares its ``h`` with ``gamma h`` exactly; the wrapper's graph set is the wrapped
certificate's (it stores no other).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from ..errors import CertificateError
from ..model.graphs import GraphSet
from ..model.sector import Sector
from .complex_polytope import COMPLEX_POLYTOPE_FORMAT, ComplexPolytopeCertificate
from .exact import fraction_str
from .jsonio import VERSION, JSONFile, exact_rational
from .pathcomplete import PATHCOMPLETE_FORMAT, PathCompleteCertificate
from .polynomial import POLYNOMIAL_FORMAT, PolynomialCertificate
from .polytope import POLYTOPE_FORMAT, PolytopeCertificate
from .quadratic import FORMAT, Certificate, RatedProof
from .scope import single_integrator_problem
from .sector import _sector
from .stochastic import STOCHASTIC_FORMAT, StochasticCertificate
from .verify import CheckResult

__all__ = ["LINEAR_KINDS", "LINEAR_SECTOR_FORMAT", "LinearSectorCertificate"]

LINEAR_SECTOR_FORMAT = "lmicons-linear-sector-certificate/1"

#: The kinds a wrapper may hold: certificates whose valid check proves consensus of the
#: *linear* protocol (gain 1) at their ``h``. Not a counterexample (its valid check proves the
#: opposite), nor a sector certificate (it proves the gains of its own sector, not gain 1: a
#: valid certificate of [1/4, 1/2] at h says nothing about f(z) = z at h), nor a wrapper.
LINEAR_KINDS: tuple[type, ...] = (Certificate, PolynomialCertificate, PolytopeCertificate,
                                  ComplexPolytopeCertificate, StochasticCertificate,
                                  PathCompleteCertificate)

# the file formats of LINEAR_KINDS (the registry of lmicons.proofs.registry holds these and more;
# it imports this module, so the wrapper keeps its own short table)
_LINEAR_FORMATS: dict[str, type] = {
    FORMAT: Certificate, POLYNOMIAL_FORMAT: PolynomialCertificate,
    POLYTOPE_FORMAT: PolytopeCertificate, STOCHASTIC_FORMAT: StochasticCertificate,
    PATHCOMPLETE_FORMAT: PathCompleteCertificate,
    COMPLEX_POLYTOPE_FORMAT: ComplexPolytopeCertificate,
}


@dataclass(frozen=True)
class LinearSectorCertificate(JSONFile, RatedProof):
    """A linear certificate at ``gamma h`` read as the certificate of the sector
    ``[gamma, gamma]`` at ``h``.

    Attributes
    ----------
    sector : Sector
        A linear sector (``gamma1 = gamma2``).
    h : Fraction
        The nonlinear protocol's sampling period.
    linear : proof file
        A certificate of the linear protocol at ``gamma h``, of one of the kinds of
        :data:`LINEAR_KINDS` (its graph set is the wrapper's).

    Examples
    --------
    >>> import lmicons
    >>> pair = lmicons.GraphSet.example("directed-switching-pair")
    >>> r = lmicons.certify(pair, "0.395", sector=(2, 2))      # the linear system at h = 0.79
    >>> type(r.certificate).__name__, type(r.certificate.linear).__name__
    ('LinearSectorCertificate', 'PolytopeCertificate')
    >>> r.certificate.check().valid
    True
    """

    sector: Sector
    h: Fraction
    linear: Any

    @property
    def graph_set(self) -> GraphSet:  # type: ignore[override]
        return self.linear.graph_set

    @property
    def gamma(self) -> Fraction:
        return self.sector.gamma1

    @property
    def rho_c(self) -> Fraction:  # type: ignore[override]
        """The CT rate for the sector: ``gamma`` times the linear certificate's."""
        return self.gamma * Fraction(getattr(self.linear, "rho_c", 0))

    @property
    def kappa(self) -> Fraction:  # type: ignore[override]
        return Fraction(getattr(self.linear, "kappa", 1))

    @property
    def method(self) -> str:
        return getattr(self.linear, "method", "")

    @property
    def degree(self) -> int:
        return getattr(self.linear, "degree", 2)

    @property
    def claim(self) -> str:
        g = fraction_str(self.gamma)
        return (f"For the coupling f(z) = {g} z (the linear sector [{g}, {g}]): "
                + self._consensus_at_h()
                + f"; it is the linear protocol at gamma h = {fraction_str(self.gamma * self.h)}"
                f", proved by the wrapped certificate ({self.linear.to_dict().get('format')}): "
                + getattr(self.linear, "claim", ""))

    def check(self) -> CheckResult:
        """Re-prove the wrapped certificate exactly and check that it is the linear protocol
        of this sector at ``gamma h`` on the same graph set."""
        why = single_integrator_problem(self.graph_set, "linear-sector")
        if why:
            return CheckResult(False, why)
        if not isinstance(self.linear, LINEAR_KINDS):
            return CheckResult(False, f"the wrapped proof is a {type(self.linear).__name__}, "
                                      "not a certificate of the linear protocol (one of "
                                      + ", ".join(k.__name__ for k in LINEAR_KINDS) + ")")
        if not self.sector.is_linear:
            return CheckResult(False, f"the sector {self.sector} is not linear "
                                      "(gamma1 != gamma2): a linear certificate proves nothing "
                                      "for it")
        if self.h <= 0:
            return CheckResult(False, f"h = {self.h} is not > 0")
        want = self.gamma * self.h
        if Fraction(self.linear.h) != want:
            return CheckResult(False, f"the wrapped certificate is at h = "
                                      f"{fraction_str(Fraction(self.linear.h))}, not at gamma h = "
                                      f"{fraction_str(want)}")
        res = self.linear.check()
        note = (f" (the linear protocol with gain {fraction_str(self.gamma)}: the wrapped "
                f"certificate at gamma h = {fraction_str(want)})")
        return CheckResult(res.valid, res.reason + note, getattr(res, "checks", ()),
                           getattr(res, "seconds", 0.0))

    def P_orthonormal(self) -> Any:
        """The pruning norm of the wrapped certificate, where it has one."""
        return self.linear.P_orthonormal()

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": LINEAR_SECTOR_FORMAT,
            "claim": self.claim,
            "sector": self.sector.to_dict(),
            "h": fraction_str(self.h),
            "linear": self.linear.to_dict(),
            "provenance": {"method": self.method, "lmicons": VERSION},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "linear sector certificate"
                  ) -> LinearSectorCertificate:
        """Read the wrapper and the certificate it wraps (whose own reader checks its form)."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("sector", "h", "linear") if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        inner = data["linear"]
        fmt = inner.get("format") if isinstance(inner, dict) else None
        kind = _LINEAR_FORMATS.get(fmt) if isinstance(fmt, str) else None
        if kind not in LINEAR_KINDS:
            raise CertificateError(f"{source}: 'linear' must be a certificate of the linear "
                                   f"protocol (quadratic, polynomial, polytope or stochastic), "
                                   f"got format {fmt!r}")
        return cls(_sector(data["sector"], source), exact_rational(data["h"], "h", source),
                   kind.from_dict(inner, source=f"{source}: linear"))

    def __str__(self) -> str:
        return (f"Linear-sector certificate for {self.graph_set.name!r}: gamma = "
                f"{fraction_str(self.gamma)}, h = {fraction_str(self.h)}, wrapping {self.linear}")
