"""Delay certificates: one Lyapunov-Krasovskii functional for CT switching with a delay.

A :class:`DelayCertificate` (file format ``lmicons-delay-certificate/1``) holds the graph set,
the delay structure, the Bessel-Legendre order ``N`` of the functional, the delays
``tau_from <= tau`` and the matrices ``P, Q, R`` as exact rationals (coordinates of
:func:`lmicons.proofs.delay_lk.lk_maps`). :meth:`DelayCertificate.check` re-proves it with
:func:`lmicons.proofs.delay_lk.verify_delay_lk` (no solver). What a valid check proves
(proofs/README.md, "Delay certificates"): under arbitrary switching among the CT modes (any
piecewise-constant signal), with the delay of the structure, the agents reach consensus
exponentially at every ``tau' in [tau_from, tau]``; with ``tau_from = 0`` that includes the
undelayed CT switching.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from ..errors import CertificateError, GraphSetError
from ..model.delay import STRUCTURES
from ..model.graphs import GraphSet
from .delay_lk import MAX_ORDER, lk_maps, verify_delay_lk
from .exact import fraction_str
from .jsonio import (
    VERSION,
    ConsensusOnly,
    JSONFile,
    exact_rational,
    matrix_strings,
    now,
    rational_matrix,
)
from .verify import CheckResult

__all__ = ["DELAY_FORMAT", "DelayCertificate", "functional_name"]

DELAY_FORMAT = "lmicons-delay-certificate/1"

Matrix = tuple[tuple[Fraction, ...], ...]


def functional_name(order: int) -> str:
    """The functional of order ``N`` in words.

    Examples
    --------
    >>> functional_name(0)
    'Jensen-based LK functional (Bessel-Legendre order 0)'
    >>> functional_name(2)
    'Bessel-Legendre LK functional of order 2'
    """
    if order == 0:
        return "Jensen-based LK functional (Bessel-Legendre order 0)"
    if order == 1:
        return "Wirtinger-based LK functional (Bessel-Legendre order 1)"
    return f"Bessel-Legendre LK functional of order {order}"


_MODES = {"relative": "x'(t) = -L_s x(t - tau)",
          "neighbours": "x'(t) = -D_s x(t) + A_s x(t - tau)"}


@dataclass(frozen=True)
class DelayCertificate(ConsensusOnly, JSONFile):
    """An exactly checkable Lyapunov-Krasovskii certificate for CT switching with a delay.

    Attributes
    ----------
    graph_set : GraphSet
    structure : str
        ``"relative"`` or ``"neighbours"``.
    order : int
        Bessel-Legendre order ``N`` (0: Jensen, 1: Wirtinger).
    tau : Fraction
        The largest delay claimed.
    tau_from : Fraction
        The smallest delay claimed (``0``: the interval ``[0, tau]``, the undelayed switching
        included).
    P, Q, R : tuple of tuple of Fraction
    method : str
        Provenance.
    created : str

    Examples
    --------
    >>> import lmicons
    >>> r = lmicons.certify_delay(lmicons.GraphSet.example("path-3"), "0.5")
    >>> cert = r.certificate
    >>> cert.check().valid, cert.tau_from, DelayCertificate.from_dict(cert.to_dict()) == cert
    (True, Fraction(0, 1), True)
    """

    graph_set: GraphSet
    structure: str
    order: int
    tau: Fraction
    tau_from: Fraction
    P: Matrix = field(repr=False)
    Q: Matrix = field(repr=False)
    R: Matrix = field(repr=False)
    method: str = field(default="", compare=False)
    created: str = field(default="", compare=False)

    @property
    def functional(self) -> str:
        return functional_name(self.order)

    @property
    def claim(self) -> str:
        """The statement this certificate proves, in words."""
        gs = self.graph_set
        span = (f"every delay tau in [{fraction_str(self.tau_from)}, {fraction_str(self.tau)}]"
                if self.tau_from != self.tau else f"the delay tau = {fraction_str(self.tau)}")
        return (f"The agents of graph set {gs.name!r} ({gs.m} graph(s), {gs.n} agents) reach "
                f"consensus under arbitrary switching between the CT modes "
                f"{_MODES.get(self.structure, '?')} ({self.structure} delay structure) at "
                f"{span}: one {self.functional} with the exact P, Q, R below decreases along "
                f"every mode (proofs/README.md, 'Delay certificates').")

    def check(self) -> CheckResult:
        """Re-prove the certificate exactly (no solver): :func:`verify_delay_lk`."""
        return verify_delay_lk(self.graph_set, self.structure, self.order, self.tau_from,
                               self.tau, self.P, self.Q, self.R)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; every number an exact string."""
        maps = lk_maps(self.graph_set, self.structure, self.order) \
            if self.structure in STRUCTURES and 0 <= self.order <= MAX_ORDER else None
        return {
            "format": DELAY_FORMAT,
            "claim": self.claim,
            "functional": self.functional,
            "structure": self.structure,
            "order": self.order,
            "tau": fraction_str(self.tau),
            "tau_from": fraction_str(self.tau_from),
            "approximately": {"tau": float(self.tau), "tau_from": float(self.tau_from)},
            "coordinates": None if maps is None else {
                "eta": [b[0] for b in maps.eta], "zeta": [b[0] for b in maps.zeta],
                "y": "y_i = x_i - x_n", "R acts on": "y'" if maps.z_kind == "y" else "x'"},
            "conditions": ["Q > 0", "R > 0",
                           "P + (1/tau) diag(0, Q, 3 Ey^T Q Ey, ..., (2N-1) Ey^T Q Ey) > 0",
                           "for every graph s and tau' in {tau_from, tau}: -Phi_s(tau') > 0 "
                           "(lmicons.proofs.delay_lk)"],
            "P": matrix_strings(self.P),
            "Q": matrix_strings(self.Q),
            "R": matrix_strings(self.R),
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"method": self.method, "lmicons": VERSION,
                           "created": self.created or now()},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "certificate") -> DelayCertificate:
        """Read a certificate from its JSON dictionary (exact strings)."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("structure", "order", "tau", "tau_from", "P", "Q", "R",
                               "graph_set") if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != DELAY_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {DELAY_FORMAT!r})")
        try:
            gs = GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
        except GraphSetError as exc:
            raise CertificateError(str(exc)) from None
        structure = data["structure"]
        if structure not in STRUCTURES:
            raise CertificateError(f"{source}: structure must be one of "
                                   f"{', '.join(STRUCTURES)}, got {structure!r}")
        order = data["order"]
        if isinstance(order, bool) or not isinstance(order, int) or not 0 <= order <= MAX_ORDER:
            raise CertificateError(f"{source}: order must be an integer in [0, {MAX_ORDER}], "
                                   f"got {order!r}")
        if gs.agent is not None:
            raise CertificateError(f"{source}: delay certificates cover single integrators "
                                   "only (the graph set has an agent model)")
        maps = lk_maps(gs, structure, order)
        sizes = {"P": maps.dim_eta, "Q": maps.k, "R": maps.r}
        mats = {k: rational_matrix(data[k], s, s, k, source) for k, s in sizes.items()}
        prov = data.get("provenance") or {}
        return cls(gs, structure, order, exact_rational(data["tau"], "tau", source),
                   exact_rational(data["tau_from"], "tau_from", source), mats["P"], mats["Q"],
                   mats["R"], method=str(prov.get("method", "")),
                   created=str(prov.get("created", "")))

    def __str__(self) -> str:
        span = (f"tau in [{fraction_str(self.tau_from)}, {fraction_str(self.tau)}]"
                if self.tau_from != self.tau else f"tau = {fraction_str(self.tau)}")
        return (f"Delay certificate for {self.graph_set.name!r} ({self.structure}): {span} "
                f"(~{float(self.tau):.10g}), {self.functional}")
