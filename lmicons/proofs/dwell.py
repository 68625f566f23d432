"""Dwell-time certificates: multiple quadratic Lyapunov functions on a switch graph.

A :class:`DwellCertificate` (file format ``lmicons-dwell-certificate/1``) holds the graph set,
the model (:class:`lmicons.model.dwell.Dwell`: ``K``, ``tau``, ``ct``), ``h``, the switch-graph
variant, one exact rational piece per node of the switch graph
(:func:`lmicons.model.dwell.dwell_graph`: its nodes, edges with their maps and flows are
recorded in the file, and must be the ones the model requires) and optional breakpoints
``h > b_1 > ... > b_J``. :meth:`DwellCertificate.check` re-proves it
(:func:`lmicons.proofs.dwellcheck.verify_dwell`): DT and identity conditions exactly over the
rationals, CT conditions (matrix exponentials) in ball arithmetic, the breakpoint intervals
by exact Taylor bounds.

What a valid check proves (proofs/README.md, "Dwell-time certificates"): consensus, uniformly
exponentially, under every switching signal of the model at ``h`` (and at every ``h'`` in
``[b_J, h]``); with ``K = 1`` (variant ``"dt"``: the De Bruijn graph of order 1 of
:mod:`lmicons.proofs.pathcomplete`, the same pieces) under arbitrary CT/DT switching at every
``h' in (0, h]``. A certificate for a model also proves every model with fewer signals
(longer dwell times, or no CT modes): :meth:`DwellCertificate.proves`.

:func:`from_path_complete` and :func:`from_cqlf` turn an order-1 path-complete certificate or
a CQLF into dwell certificates (the searches start from them).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import ArgumentError, CertificateError, GraphSetError
from ..model.dwell import Dwell, DwellGraph, as_dwell, dwell_graph, variants_for
from ..model.graphs import GraphSet
from ..model.subspace import rational_to_orth
from .complex_polytope import ComplexPolytopeCertificate
from .dwellcheck import maps_summary, verify_dwell
from .exact import fraction_str
from .jsonio import VERSION, JSONFile, exact_rational, matrix_strings, now, rational_matrix
from .pathcomplete import PathCompleteCertificate
from .polynomial import PolynomialCertificate
from .polytope import PolytopeCertificate
from .quadratic import Certificate
from .scope import in_notation, system_words
from .stochastic import StochasticCertificate
from .verify import CheckResult

__all__ = ["ARBITRARY_KINDS", "DWELL_FORMAT", "DwellCertificate", "from_cqlf",
           "from_path_complete", "proves_dwell"]

DWELL_FORMAT = "lmicons-dwell-certificate/1"

Matrix = tuple[tuple[Fraction, ...], ...]


@dataclass(frozen=True)
class DwellCertificate(JSONFile):
    """An exactly (DT) and rigorously (CT) checkable dwell-time certificate.

    Attributes
    ----------
    graph_set : GraphSet
    h : Fraction
        Sampling period.
    dwell : Dwell
        The model: DT runs ``>= K`` steps, CT runs ``>= tau``, CT modes or not.
    variant : str
        ``"dt"``, ``"runs"`` or ``"memory"`` (:mod:`lmicons.model.dwell`).
    pieces : tuple of matrices
        ``P_u`` per node of the switch graph, exact rationals in the basis
        ``y_i = x_i - x_n``.
    breakpoints : tuple of Fraction
        ``h > b_1 > ... > b_J > 0``: the claim also holds at every ``h'`` in ``[b_J, h]``.
    graph : DwellGraph or None
        The recorded switch graph (None: the one the model requires).
    method : str
        Provenance.
    created : str
        ISO timestamp.

    Examples
    --------
    >>> from lmicons.model.subspace import identity_rational
    >>> gs = GraphSet.example("path-3")
    >>> I = tuple(tuple(r) for r in identity_rational(3))
    >>> half = tuple(tuple(x / 2 for x in r) for r in I)
    >>> c = DwellCertificate(gs, Fraction(3, 5), Dwell(2), "memory", (I, half))
    >>> c.check().valid, c.proves(Dwell(3, 1)), c.proves(Dwell(1))
    (True, True, False)
    """

    graph_set: GraphSet
    h: Fraction
    dwell: Dwell
    variant: str
    pieces: tuple[Matrix, ...] = field(repr=False)
    breakpoints: tuple[Fraction, ...] = ()
    graph: DwellGraph | None = field(default=None, repr=False)
    method: str = ""
    created: str = ""

    # ------------------------------------------------------------------ what it claims
    @property
    def h_from(self) -> Fraction:
        """The lower end of the interval of ``h`` the check proves (``h`` if no breakpoints;
        for ``K = 1`` every ``h' in (0, h]`` is claimed in any case)."""
        return self.breakpoints[-1] if self.breakpoints else self.h

    @property
    def arbitrary(self) -> bool:
        """Whether it proves arbitrary CT/DT switching (``K = 1``, variant ``"dt"``)."""
        return self.dwell.K == 1

    def proves(self, dwell: Any) -> bool:
        """Whether the certificate's claim covers the model ``dwell`` (a valid check is still
        needed): arbitrary switching covers every model; otherwise ``dwell`` must have no more
        signals than the certificate's model (:meth:`Dwell.covers`)."""
        d = as_dwell(dwell)
        return self.arbitrary or d.covers(self.dwell)

    @property
    def claim(self) -> str:
        """The statement this certificate proves, in words."""
        gs = self.graph_set
        head = f"{system_words(gs)} reaches consensus, uniformly exponentially, "
        hs = fraction_str(self.h)
        nodes = len(self.pieces)
        if self.arbitrary:
            return in_notation(gs, head + "under arbitrary switching between the CT modes "
                    "dx/dt = -L_s x "
                    f"and the DT modes x+ = (I - h L_s) x at h = {hs} and at every h' in "
                    f"(0, {hs}], hence under every dwell-time constraint: {nodes} quadratic "
                    "pieces, one per DT graph, on the De Bruijn graph of order 1 (the DT maps "
                    "at h have joint spectral radius < 1, and the extremal-norm argument of "
                    "proofs/README.md covers every h' <= h and the CT flows).")
        d = self.dwell
        signals = (f"every switching signal in which each DT graph, once active, is held for "
                   f"at least K = {d.K} consecutive DT steps x+ = (I - h L_s) x")
        if d.ct:
            signals += (", each CT graph dx/dt = -L_s x for at least tau = "
                        f"{fraction_str(d.tau)} time units" if d.tau > 0 else
                        ", CT modes dx/dt = -L_s x for any positive durations")
            signals += " and the signal otherwise moves freely between CT and DT modes"
        else:
            signals += " (DT modes only: no CT segments)"
        where = f"at h = {hs}"
        if self.breakpoints:
            where = f"at every h' in [{fraction_str(self.h_from)}, {hs}]"
        return in_notation(gs, head + f"{where} under {signals} (every run but the first and "
                "the last, "
                "which may last forever), and under every longer dwell time: multiple "
                f"quadratic Lyapunov functions, {nodes} pieces on the switch graph "
                f"{self.variant!r} ({len(self._graph.edges)} edges, {len(self._graph.flows)} "
                "flows; proofs/README.md, Dwell-time certificates).")

    @property
    def _graph(self) -> DwellGraph:
        if self.graph is not None:
            return self.graph
        return dwell_graph(self.graph_set.graph_names, self.dwell, self.variant)

    # ------------------------------------------------------------------ check
    def check(self) -> CheckResult:
        """Re-prove the certificate (no solver): :func:`lmicons.proofs.dwellcheck.verify_dwell`."""
        try:
            Dwell(self.dwell.K, self.dwell.tau, self.dwell.ct)
        except ValueError as exc:
            return CheckResult(False, f"invalid model: {exc}")
        return verify_dwell(self.graph_set, self.h, self.dwell, self.variant, self.pieces,
                            self.breakpoints, self.graph)

    def lmis(self) -> list[str]:
        """The conditions the certificate proves, in words (one per line)."""
        return maps_summary(self._graph)

    def pieces_orthonormal(self) -> np.ndarray:
        """The pieces in the orthonormal (Helmert) basis, stacked ``(nodes, n-1, n-1)``."""
        return np.stack([rational_to_orth(np.array([[float(v) for v in r] for r in P]),
                                         self.graph_set)
                         for P in self.pieces])

    # ------------------------------------------------------------------ file
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; every number needed for the check is an exact string."""
        return {
            "format": DWELL_FORMAT,
            "claim": self.claim,
            "h": fraction_str(self.h),
            "dwell": self.dwell.to_dict(),
            "variant": self.variant,
            "breakpoints": [fraction_str(b) for b in self.breakpoints],
            "approximately": {"h": float(self.h), "h_from": float(self.h_from)},
            "basis": "y_i = x_i - x_n for i = 1..n-1 (agents in graph_set.nodes order); "
                     "V_u(y) = y^T P_u y for node u; an edge [u, v, map] claims "
                     "P_u - M^T P_v M > 0 with M = (I - h Lrat_g)^k ([\"A\", g, k]), "
                     "expm(-Lrat_g tau) ([\"E\", g, tau]) or I ([\"I\"]); a flow [u, g] "
                     "claims Lrat_g^T P_u + P_u Lrat_g > 0; (Lrat_s)_ij = (L_s)_ij - "
                     "(L_s)_nj",
            "graph": self._graph.to_dict(),
            "lmis": self.lmis(),
            "pieces": [matrix_strings(P) for P in self.pieces],
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"method": self.method, "lmicons": VERSION, "created": self.created},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "certificate") -> DwellCertificate:
        """Read a certificate from its JSON dictionary (numbers must be exact strings)."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("h", "dwell", "variant", "graph", "pieces", "graph_set")
                   if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != DWELL_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {DWELL_FORMAT!r})")
        try:
            gs = GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
        except GraphSetError as exc:
            raise CertificateError(str(exc)) from None
        d = data["dwell"]
        if not isinstance(d, dict) or set(d) != {"K", "tau", "ct"}:
            raise CertificateError(f"{source}: dwell must be an object with K, tau and ct")
        if isinstance(d["K"], bool) or not isinstance(d["K"], int):
            raise CertificateError(f"{source}: dwell.K must be an integer")
        try:
            dwell = Dwell(d["K"], exact_rational(d["tau"], "dwell.tau", source), d["ct"])
        except ArgumentError as exc:
            raise CertificateError(f"{source}: {exc}") from None
        variant = data["variant"]
        if variant not in ("dt", "runs", "memory"):
            raise CertificateError(f"{source}: variant must be 'dt', 'runs' or 'memory', got "
                                   f"{variant!r}")
        raw = data["pieces"]
        if not isinstance(raw, list):
            raise CertificateError(f"{source}: pieces must be a list of matrices")
        k = gs.dim
        pieces = tuple(rational_matrix(P, k, k, f"pieces[{u}]", source)
                       for u, P in enumerate(raw))
        bps = data.get("breakpoints") or []
        if not isinstance(bps, list):
            raise CertificateError(f"{source}: breakpoints must be a list of rationals")
        breakpoints = tuple(exact_rational(b, f"breakpoints[{i}]", source)
                            for i, b in enumerate(bps))
        graph = DwellGraph.from_dict(data["graph"], source)
        prov = data.get("provenance") or {}
        return cls(gs, exact_rational(data["h"], "h", source), dwell, variant, pieces,
                   breakpoints, graph, method=str(prov.get("method", "")),
                   created=str(prov.get("created", "")))

    def __str__(self) -> str:
        where = f"h = {fraction_str(self.h)}"
        if self.breakpoints:
            where = f"h in [{float(self.h_from):.10g}, {float(self.h):.10g}]"
        return (f"Dwell certificate ({self.dwell}; {len(self.pieces)} pieces, variant "
                f"{self.variant!r}) for {self.graph_set.name!r}: {where} ({self.method})")


# ---------------------------------------------------------------------------- conversions
#: The kinds whose valid check proves consensus under arbitrary CT/DT switching at every
#: ``h' <= h`` (proofs/README.md), hence under every dwell-time model
ARBITRARY_KINDS: tuple[type, ...] = (Certificate, PolynomialCertificate, PathCompleteCertificate,
                                     PolytopeCertificate, ComplexPolytopeCertificate,
                                     StochasticCertificate)


def proves_dwell(cert: Any, dwell: Any) -> bool:
    """Whether a certificate's claim covers the dwell model ``dwell`` (a valid check is still
    needed): a dwell certificate by its model (:meth:`DwellCertificate.proves`); a
    certificate of arbitrary switching of any kind (:data:`ARBITRARY_KINDS`: it proves every
    signal at every ``h' <= h``) always.

    Examples
    --------
    >>> import lmicons
    >>> pair = GraphSet.example("directed-switching-pair")
    >>> proves_dwell(lmicons.certify(pair, "0.79").certificate, Dwell(3, ct=False))
    True
    """
    if isinstance(cert, DwellCertificate):
        return cert.proves(dwell)
    return isinstance(cert, ARBITRARY_KINDS)


def from_path_complete(cert: PathCompleteCertificate) -> DwellCertificate:
    """An order-1 path-complete certificate as a ``K = 1`` dwell certificate (the same
    pieces: the ``"dt"`` switch graph at ``K = 1`` is the De Bruijn graph of order 1).

    Raises
    ------
    ArgumentError
        A certificate of another order.

    Examples
    --------
    >>> import lmicons
    >>> pc = lmicons.certify_path_complete(GraphSet.example("directed-switching-pair"),
    ...                                    "0.78", 1).certificate
    >>> from_path_complete(pc).check().valid
    True
    """
    if cert.order != 1:
        raise ArgumentError(f"only order-1 path-complete certificates convert, got order "
                            f"{cert.order}")
    gs = cert.graph_set
    where = {w[0]: P for w, P in zip(cert.graph.nodes, cert.pieces, strict=True)}
    pieces = tuple(where[g] for g in gs.graph_names)
    return DwellCertificate(gs, cert.h, Dwell(1), "dt", pieces,
                            method=f"path-complete order 1: {cert.method}".strip(),
                            created=now())


def from_cqlf(cert: Certificate, dwell: Any, variant: str | None = None,
              eps: Sequence[Fraction] = (Fraction(1, 2 ** 20), Fraction(1, 2 ** 10),
                                         Fraction(1, 2 ** 30))) -> DwellCertificate | None:
    """A CQLF ``P`` as a dwell certificate for ``dwell`` (checked; None if it fails).

    Every DT node gets ``P``; CT nodes ``P`` (variant ``"runs"``: the CQLF decays along every
    CT flow) or ``(1 - eps) P`` (variant ``"memory"``: the identity edge needs room).

    Examples
    --------
    >>> import lmicons
    >>> c = lmicons.certify(GraphSet.example("directed-switching-pair"), "0.7").certificate
    >>> from_cqlf(c, 3).check().valid
    True
    """
    d = as_dwell(dwell)
    var = variant or variants_for(d)[0]
    graph = dwell_graph(cert.graph_set.graph_names, d, var)
    P = cert.P
    tries = eps if var == "memory" else (Fraction(0),)
    for e in tries:
        Q = tuple(tuple(x * (1 - e) for x in row) for row in P)
        pieces = tuple(Q if w[0] == "CT*" else P for w in graph.nodes)
        out = DwellCertificate(cert.graph_set, cert.h, d, var, pieces,
                               method=f"from a CQLF: {cert.method}".strip(), created=now())
        if out.check().valid:
            return out
    return None
