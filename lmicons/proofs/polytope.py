"""Invariant-polytope certificates: an exactly checked polytope norm that every DT map contracts.

A :class:`PolytopeCertificate` (file format ``lmicons-polytope-certificate/1``) holds the graph
set, ``h``, a rational ``lambda < 1`` and, as exact rationals in the basis ``y_i = x_i - x_n``
(dimension ``N = n - 1``):

* the vertices ``v_1 .. v_M`` of the symmetric polytope
  ``absco(V) = {sum_j c_j v_j : sum_j |c_j| <= 1}``;
* per graph ``s`` and per vertex ``j``, coefficients ``c_{j,1} .. c_{j,M}`` with
  ``(I - h Lrat_s) v_j = sum_k c_{j,k} v_k`` exactly and ``sum_k |c_{j,k}| <= lambda``.

:func:`verify_polytope` re-proves it with no solver: it checks ``0 <= lambda < 1`` and
``h > 0``, that the vertices span ``R^N`` (exact rank ``N``: otherwise the gauge of
``absco(V)`` is not a norm), that every graph has exactly one coefficient row per vertex of
length ``M``, and then the matrix identity ``A_s V = V C_s`` (``V`` the ``N x M`` matrix of the
vertices, column ``j`` of ``C_s`` the coefficients of vertex ``j``) and every column sum
``sum_k |c_{j,k}| <= lambda``, all over the rationals (python-flint ``fmpq_mat``).

What a valid check proves (proofs/README.md, "Polytope certificates"): in the polytope norm
``||y||_V = min{sum |c_j| : y = sum c_j v_j}`` every DT map has ``||I - h Lrat_s||_V <= lambda``,
so the DT family at ``h`` has joint spectral radius ``<= lambda < 1``; the norm is convex, so
``||I - h' Lrat_s||_V <= 1 - (h'/h)(1 - lambda)`` for ``h' in (0, h]`` and every CT flow
contracts, ``||expm(-Lrat_s tau)||_V <= exp(-(tau/h)(1 - lambda))``: consensus under arbitrary
CT/DT switching at every ``h' in (0, h]``. The cycle the polytope was grown from is provenance
only; nothing in the check depends on it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from ..counterexamples.cycles import cycle_str, parse_cycle, step_to_list
from ..errors import ArgumentError, CertificateError, GraphSetError
from ..model.graphs import GraphSet
from .absco import verify_absco
from .exact import fraction_str
from .jsonio import VERSION, JSONFile, exact_rational, matrix_strings
from .quadratic import alpha_lower_bound
from .scope import extension_words, modes_words, system_words
from .verify import CheckResult

__all__ = ["POLYTOPE_FORMAT", "PolytopeCertificate", "PolytopeRates", "verify_polytope"]

POLYTOPE_FORMAT = "lmicons-polytope-certificate/1"

Matrix = tuple[tuple[Fraction, ...], ...]


def verify_polytope(
    gs: GraphSet,
    h: Fraction,
    lam: Fraction,
    vertices: Sequence[Sequence[Fraction]],
    coefficients: Mapping[str, Sequence[Sequence[Fraction]]],
) -> CheckResult:
    """Prove (or refute) exactly that ``absco(vertices)`` is a polytope norm in which every
    DT map ``I - h Lrat_s`` has norm ``<= lam < 1``.

    Parameters
    ----------
    gs : GraphSet
        Exact weights are used.
    h : Fraction
        ``h > 0``.
    lam : Fraction
        ``0 <= lam < 1``.
    vertices : M x N rationals
        ``v_j`` in the basis ``y_i = x_i - x_n`` (``N = n - 1``).
    coefficients : mapping graph name -> M x M rationals
        Row ``j`` of graph ``s``: ``c`` with ``(I - h Lrat_s) v_j = sum_k c_k v_k``.

    Returns
    -------
    CheckResult
        Valid iff every identity holds exactly, every row's ``sum |c_k| <= lam``, ``lam < 1``
        and the vertices have rank ``N``. ``checks`` holds one entry per graph (its
        ``positive_definite`` field means "passed"). The check is
        :func:`lmicons.proofs.absco.verify_absco`, the one both polytope kinds share, on the
        nonzero coefficients of each row.

    Examples
    --------
    ``path-3`` at ``h = 1/2``: ``A = I - Lrat/2`` maps ``e_1`` to ``(1/2, 1/2)`` and ``e_2`` to
    ``(0, -1/2)``; with the vertices ``e_1, e_2, e_1 + e_2`` every image has coefficient sum
    ``1/2``.

    >>> from fractions import Fraction as F
    >>> gs = GraphSet.example("path-3")
    >>> V = [[F(1), F(0)], [F(0), F(1)], [F(1), F(1)]]
    >>> C = [[0, 0, F(1, 2)], [0, F(-1, 2), 0], [F(1, 2), 0, 0]]
    >>> r = verify_polytope(gs, F(1, 2), F(1, 2), V, {"P3": C})
    >>> r.valid, r.reason[:32]
    (True, 'every DT map maps the 3 vertices')
    >>> C[2] = [0, 0, F(1, 2)]                  # but A (e_1 + e_2) = (1/2, 0), not (1/2, 1/2)
    >>> print(verify_polytope(gs, F(1, 2), F(1, 2), V, {"P3": C}).reason)
    DT P3: (I - h Lrat) v_3 != sum_k c_k v_k (component 2 differs by -1/2)
    """
    M = len(vertices)
    names = set(gs.graph_names)
    # the dense rows of this format, as the sparse rows of the common check
    sparse: dict[str, list[list[tuple[int, Fraction, Fraction]]]] = {}
    zero = Fraction(0)
    for name, grows in coefficients.items():
        if name in names and len(grows) == M:
            for j, row in enumerate(grows):
                if len(row) != M:
                    return CheckResult(False, f"DT {name}: the coefficients of vertex {j + 1} "
                                              f"have length {len(row)}, expected {M}")
        sparse[name] = [[(k, Fraction(c), zero) for k, c in enumerate(row) if c]
                        for row in grows]
    return verify_absco(gs, h, lam, vertices, sparse)


class PolytopeRates:
    """The rates a polytope norm proves (a mixin of both polytope kinds): with
    ``||I - h F_s||_V <= lambda`` for every DT map, ``||y||_V`` shrinks by ``lambda`` per DT
    step at ``h`` and by ``exp(-(1 - lambda) tau / h)`` along a CT flow of duration ``tau``
    (proofs/README.md, "Polytope certificates"). In lmicons' units (those of a quadratic
    certificate: ``|y| ~ exp(-rho_c t_c) kappa^(t_d / 2)``) that is ``rho_c = (1 - lambda) /
    h`` and ``kappa = lambda^2``.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from fractions import Fraction as F
    >>> cert = PolytopeCertificate(GraphSet.example("path-3"), F(1, 2), F(1, 2),
    ...     ((F(1), F(0)), (F(0), F(1)), (F(1), F(1))),
    ...     (("P3", ((0, 0, F(1, 2)), (0, F(-1, 2), 0), (F(1, 2), 0, 0))),))
    >>> cert.rho_c, cert.kappa, round(cert.alpha, 9)      # min(1, -ln(1/2))
    (Fraction(1, 1), Fraction(1, 4), 0.693147181)
    """

    graph_set: GraphSet
    h: Fraction
    lam: Fraction

    @property
    def rho_c(self) -> Fraction:
        """The CT rate ``(1 - lambda) / h`` (|y| ~ exp(-rho_c t) along every CT flow); 0 for
        a pointwise family (sampled data, DT delays: DT-only switching at ``h``, no CT mode)."""
        if getattr(self.graph_set, "pointwise", False):
            return Fraction(0)
        return (1 - Fraction(self.lam)) / Fraction(self.h)

    @property
    def kappa(self) -> Fraction:
        """The DT factor ``lambda^2`` in quadratic units (|y| ~ lambda^t per DT step)."""
        return Fraction(self.lam) ** 2

    @property
    def alpha(self) -> float:
        """Lower bound of the combined rate ``min(rho_c, -ln(kappa) / 2)`` (float)."""
        if self.lam == 0:
            return float(self.rho_c)
        return alpha_lower_bound(self.rho_c, self.kappa)


@dataclass(frozen=True)
class PolytopeCertificate(PolytopeRates, JSONFile):
    """An exactly checkable invariant-polytope (extremal polytope norm) certificate.

    Attributes
    ----------
    graph_set : GraphSet
    h : Fraction
        Sampling period.
    lam : Fraction
        ``lambda < 1``: every DT map has polytope norm ``<= lambda`` (``"lambda"`` in the file).
    vertices : tuple of tuple of Fraction
        ``M`` vertices ``v_j`` (length ``n - 1``, basis ``y_i = x_i - x_n``).
    coefficients : tuple of (graph, rows)
        Per graph, ``M`` rows of ``M`` coefficients: ``(I - h Lrat_s) v_j = sum_k c_jk v_k``.
    cycle : tuple of steps
        The candidate switching cycle the polytope was grown from (provenance only).
    method : str
        Provenance.
    created : str
        ISO timestamp.

    Examples
    --------
    >>> from fractions import Fraction as F
    >>> gs = GraphSet.example("path-3")
    >>> cert = PolytopeCertificate(gs, F(1, 2), F(1, 2), ((F(1), F(0)), (F(0), F(1)),
    ...     (F(1), F(1))), (("P3", ((0, 0, F(1, 2)), (0, F(-1, 2), 0), (F(1, 2), 0, 0))),))
    >>> cert.check().valid, cert.n_vertices
    (True, 3)
    """

    graph_set: GraphSet
    h: Fraction
    lam: Fraction
    vertices: Matrix = field(repr=False)
    coefficients: tuple[tuple[str, Matrix], ...] = field(repr=False)
    cycle: tuple[tuple, ...] = ()
    method: str = ""
    created: str = ""

    @property
    def n_vertices(self) -> int:
        """Number of vertices ``M`` (the polytope has ``2 M`` vertices ``+- v_j`` at most)."""
        return len(self.vertices)

    @property
    def claim(self) -> str:
        """The statement this certificate proves, in words."""
        gs = self.graph_set
        h = fraction_str(self.h)
        where = (f"at h = {h}" if gs.pointwise else f"at every h' in (0, {h}]")
        modes = modes_words(gs, "h'")
        also = (f" ({extension_words(gs)})." if gs.pointwise else
                ", and the convex norm also contracts every DT map at h' <= h and every CT "
                f"flow, at the rate (1 - lambda)/h = {float(self.rho_c):.10g} "
                "(proofs/README.md).")
        return (f"{system_words(gs)} reaches consensus under arbitrary switching between "
                f"{modes} {where}: "
                f"every DT map at h = {h} has norm <= lambda = {fraction_str(self.lam)} < 1 in "
                f"the polytope norm of the {self.n_vertices} vertices below, so the DT family's "
                f"joint spectral radius is <= lambda" + also)

    def check(self) -> CheckResult:
        """Re-prove the certificate exactly (no solver): :func:`verify_polytope`."""
        return verify_polytope(self.graph_set, self.h, self.lam, self.vertices,
                               dict(self.coefficients))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; every number needed for the check is an exact string."""
        return {
            "format": POLYTOPE_FORMAT,
            "claim": self.claim,
            "h": fraction_str(self.h),
            "lambda": fraction_str(self.lam),
            "approximately": {"h": float(self.h), "lambda": float(self.lam)},
            "basis": "y_i = x_i - x_n for i = 1..n-1 (agents in graph_set.nodes order); "
                     "Lrat_s = E L_s R with (Lrat_s)_ij = (L_s)_ij - (L_s)_nj; the polytope is "
                     "absco(V) = {sum_j c_j v_j : sum_j |c_j| <= 1}",
            "conditions": [f"DT {g}: (I - h Lrat_{g}) v_j = sum_k coefficients[{g}][j][k] v_k "
                           f"and sum_k |coefficients[{g}][j][k]| <= lambda, for every vertex j"
                           for g in self.graph_set.graph_names],
            "vertices": matrix_strings(self.vertices),
            "coefficients": {g: matrix_strings(rows) for g, rows in self.coefficients},
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"method": self.method,
                           "cycle": [step_to_list(s) for s in self.cycle],
                           "cycle_text": cycle_str(self.cycle) if self.cycle else "",
                           "note": "the cycle is informative only: the check does not use it",
                           "lmicons": VERSION, "created": self.created},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "certificate"
                  ) -> PolytopeCertificate:
        """Read a certificate from its JSON dictionary (numbers must be exact strings).

        Shapes are checked by :meth:`check` (a dropped row fails there with its reason), so
        a malformed file still loads when its entries are rationals.
        """
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        need = ("h", "lambda", "vertices", "coefficients", "graph_set")
        missing = [k for k in need if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != POLYTOPE_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {POLYTOPE_FORMAT!r})")
        try:
            gs = GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
        except GraphSetError as exc:
            raise CertificateError(str(exc)) from None

        def rows_of(X: Any, what: str) -> Matrix:
            if not isinstance(X, list) or any(not isinstance(r, list) for r in X):
                raise CertificateError(f"{source}: {what} must be a list of lists")
            return tuple(tuple(exact_rational(v, f"{what}[{i + 1}][{j + 1}]", source)
                               for j, v in enumerate(r)) for i, r in enumerate(X))

        verts = rows_of(data["vertices"], "vertices")
        raw = data["coefficients"]
        if not isinstance(raw, dict):
            raise CertificateError(f"{source}: coefficients must map graph names to lists of "
                                   "coefficient rows")
        coeffs = tuple((str(g), rows_of(X, f"coefficients[{g}]")) for g, X in raw.items())
        prov = data.get("provenance") or {}
        cycle: tuple[tuple, ...] = ()
        if prov.get("cycle"):
            try:
                cycle = parse_cycle(gs, [tuple(s) if isinstance(s, list) else s
                                         for s in prov["cycle"]])
            except ArgumentError:
                cycle = ()   # provenance only
        return cls(gs, exact_rational(data["h"], "h", source),
                   exact_rational(data["lambda"], "lambda", source), verts, coeffs,
                   cycle=cycle, method=str(prov.get("method", "")),
                   created=str(prov.get("created", "")))

    def __str__(self) -> str:
        return (f"Polytope certificate for {self.graph_set.name!r}: h = {fraction_str(self.h)}, "
                f"lambda = {float(self.lam):.12g}, {self.n_vertices} vertices ({self.method})")
