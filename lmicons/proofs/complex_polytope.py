"""Complex invariant-polytope certificates: a balanced complex polytope norm every DT map contracts.

When the fastest-growing switching cycle has a complex leading pair ``mu, conj(mu)`` (directed
rings, rings with chords, a single DT mode behind ``h_nec``), its orbit rotates, and no real
polytope with finitely many vertices is invariant at the cycle's own growth. The *balanced
complex polytope* ``absco(V) = {sum_k c_k v_k : c_k in C, sum_k |c_k| <= 1}`` of complex
vertices is (Guglielmi, Wirth and Zennaro, "Complex polytope extremality results for families
of matrices", SIAM J. Matrix Anal. Appl. 27(3), 721-743, 2005): it contains ``e^(i theta) v``
with ``v``.

A :class:`ComplexPolytopeCertificate` (file format ``lmicons-complex-polytope-certificate/1``)
holds the graph set, ``h``, a rational ``lambda < 1``, Gaussian-rational vertices
``v_1 .. v_M`` in ``Q[i]^N`` (the basis ``y_i = x_i - x_n`` of lmicons' exact checks,
``N = gs.dim``), and per graph ``s`` and vertex ``j`` the coefficients ``c_{j,k}`` in ``Q[i]``
of ``(I - h F_s) v_j = sum_k c_{j,k} v_k`` on the vertices they use (sparse rows). Its check,
:func:`lmicons.proofs.absco.verify_absco` - the one the real kind
(:mod:`lmicons.proofs.polytope`) uses - proves exactly that every identity holds, that every
``sum_k |c_{j,k}| <= lambda < 1`` (moduli bounded by rationals: ``|a + b i| <= u`` iff
``a^2 + b^2 <= u^2``), and that the vertices span ``C^N`` over ``C``.

Why a format of its own rather than a field of ``lmicons-polytope-certificate/1``: its entries
are Gaussian rationals (``"1/2-3/4i"``) and its rows sparse (the real format's dense
``M x M`` rows would hold ``m M^2`` strings, 27 million at 3000 vertices and three modes),
and a reader that predates it must refuse it by name (``unknown format``) rather than read
part of it. The claim, the check and the ladder kind (``"polytope"``) are the real kind's.

What a valid check proves (proofs/README.md, "Complex polytope certificates"): the gauge
``||z||_V = min{sum |c_k| : z = sum c_k v_k}`` is a norm on ``C^N`` (the vertices span), so
its restriction to ``R^N`` is a norm on the real disagreement subspace; every DT map has
``||I - h F_s||_V <= lambda``; by convexity every DT map at ``h' <= h`` and every CT flow
contracts: consensus under arbitrary CT/DT switching at every ``h' in (0, h]``, with the DT
factor ``lambda`` per step and the CT rate ``(1 - lambda) / h``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from ..counterexamples.cycles import cycle_str, parse_cycle, step_to_list
from ..errors import ArgumentError, CertificateError, GraphSetError
from ..model.graphs import GraphSet
from .absco import Gauss, gauss_str, verify_absco
from .exact import fraction_str
from .jsonio import VERSION, JSONFile, exact_rational
from .polytope import PolytopeRates
from .verify import CheckResult

__all__ = ["COMPLEX_POLYTOPE_FORMAT", "ComplexPolytopeCertificate", "parse_gauss"]

COMPLEX_POLYTOPE_FORMAT = "lmicons-complex-polytope-certificate/1"

Row = tuple[tuple[int, Gauss], ...]


def parse_gauss(value: Any, what: str, source: str) -> Gauss:
    """A Gaussian rational from a file entry: ``"a"``, ``"bi"``, ``"a+bi"`` or ``"a-bi"``
    (``a``, ``b`` exact rationals such as ``"1/3"``), or an integer.

    Raises
    ------
    CertificateError
        Not a string or integer, or not of that form (the message names the file and the
        entry).

    Examples
    --------
    >>> parse_gauss("1/2-3/4i", "v", "c.json"), parse_gauss("-i", "v", "c.json")
    ((Fraction(1, 2), Fraction(-3, 4)), (Fraction(0, 1), Fraction(-1, 1)))
    >>> parse_gauss(0.5, "vertices[1][1]", "c.json")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.CertificateError: c.json: vertices[1][1] must be an exact ...
    """
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise CertificateError(f"{source}: {what} must be an exact Gaussian rational string "
                               f"such as \"1/2-3/4i\", got {value!r}")
    s = str(value).strip()
    if not s.endswith("i"):
        return exact_rational(s, what, source), Fraction(0)
    body = s[:-1]
    cut = max((t for t in range(1, len(body)) if body[t] in "+-" and body[t - 1] not in "eE"),
              default=0)
    re_s, im_s = (body[:cut], body[cut:]) if cut else ("0", body)
    if im_s in ("", "+", "-"):
        im_s += "1"
    try:
        return Fraction(re_s), Fraction(im_s)
    except (ValueError, ZeroDivisionError):
        raise CertificateError(f"{source}: {what} = {value!r} is not a Gaussian rational "
                               "(a, bi, a+bi or a-bi with exact rationals a, b)") from None


@dataclass(frozen=True)
class ComplexPolytopeCertificate(PolytopeRates, JSONFile):
    """An exactly checkable balanced complex polytope (extremal complex polytope norm).

    Attributes
    ----------
    graph_set : GraphSet
    h : Fraction
    lam : Fraction
        ``lambda < 1`` (``"lambda"`` in the file): every DT map has norm ``<= lambda``.
    vertices : tuple of tuple of (Fraction, Fraction)
        ``M`` vertices in ``Q[i]^N`` (real and imaginary parts).
    coefficients : tuple of (graph, rows)
        Per graph, one row per vertex: the pairs ``(k, c_k)`` (``k`` 0-based) with
        ``(I - h F_s) v_j = sum_k c_k v_k``.
    cycle : tuple of steps
        The candidate cycle the polytope was grown from (provenance only).
    method, created : str

    Examples
    --------
    A directed ring on 4 agents at ``h = 1/2``: ``A = I - F / 2`` has the eigenvalues
    ``(1 +- i) / 2`` and 0, with the eigenvectors ``v = (1, 1 - i, -i)``, ``conj(v)`` and
    ``u = (1, 0, 1)`` (basis ``y_i = x_i - x_4``). So ``A v = ((1 + i) / 2) v``: the
    coefficient has modulus ``sqrt(2) / 2``, and ``absco(v, conj(v), u)`` is invariant with
    any ``lambda >= 0.70710678...``.

    >>> from fractions import Fraction as F
    >>> ring = GraphSet.from_adjacency([[[0, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0],
    ...                                  [0, 0, 1, 0]]], names=["R"], name="ring-4")
    >>> one, zero, i = (F(1), F(0)), (F(0), F(0)), (F(0), F(1))
    >>> V = ((one, (F(1), F(-1)), (F(0), F(-1))), (one, (F(1), F(1)), i), (one, zero, one))
    >>> rows = (((0, (F(1, 2), F(1, 2))),), ((1, (F(1, 2), F(-1, 2))),), ())
    >>> cert = ComplexPolytopeCertificate(ring, F(1, 2), F(7072, 10000), V, (("R", rows),))
    >>> cert.check().valid, cert.rho_c
    (True, Fraction(366, 625))
    >>> bad = ComplexPolytopeCertificate(ring, F(1, 2), F(7071, 10000), V, (("R", rows),))
    >>> bad.check().reason[:44]
    'DT R: the coefficients of vertex 1 sum to 0.'
    """

    graph_set: GraphSet
    h: Fraction
    lam: Fraction
    vertices: tuple[tuple[Gauss, ...], ...] = field(repr=False)
    coefficients: tuple[tuple[str, tuple[Row, ...]], ...] = field(repr=False)
    cycle: tuple[tuple, ...] = ()
    method: str = ""
    created: str = ""

    @property
    def n_vertices(self) -> int:
        """Number of vertices ``M`` (the polytope is the balanced hull of ``e^(i t) v_j``)."""
        return len(self.vertices)

    @property
    def claim(self) -> str:
        """The statement this certificate proves, in words."""
        gs = self.graph_set
        h = fraction_str(self.h)
        return (f"The switched system on graph set {gs.name!r} ({gs.m} graph(s), {gs.n} agents) "
                f"reaches consensus under arbitrary switching between the CT modes and the DT "
                f"modes at every h' in (0, {h}]: every DT map at h = {h} has norm <= lambda = "
                f"{fraction_str(self.lam)} < 1 in the norm of the balanced complex polytope "
                f"of the {self.n_vertices} vertices below (restricted to the real "
                f"disagreement subspace), so the DT family's joint spectral radius is <= "
                f"lambda; the convex norm also contracts every DT map at h' <= h and every CT "
                f"flow, at the rate (1 - lambda)/h = {float(self.rho_c):.10g} "
                f"(proofs/README.md).")

    def check(self) -> CheckResult:
        """Re-prove the certificate exactly (no solver):
        :func:`lmicons.proofs.absco.verify_absco` over ``Q[i]``."""
        re = [[z[0] for z in v] for v in self.vertices]
        im = [[z[1] for z in v] for v in self.vertices]
        rows = {g: [[(k, c[0], c[1]) for k, c in row] for row in R]
                for g, R in self.coefficients}
        return verify_absco(self.graph_set, self.h, self.lam, re, rows, imag=im)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; every number needed for the check is an exact string."""
        return {
            "format": COMPLEX_POLYTOPE_FORMAT,
            "claim": self.claim,
            "h": fraction_str(self.h),
            "lambda": fraction_str(self.lam),
            "approximately": {"h": float(self.h), "lambda": float(self.lam),
                              "rho_c": float(self.rho_c), "kappa": float(self.kappa)},
            "field": "Q[i]: entries are exact Gaussian rationals a, bi or a+bi",
            "basis": "y_i = x_i - x_n (graph_set.nodes order; for agents with dynamics the "
                     "reduced coordinates of lmicons.model.subspace.rational_reduced); the "
                     "polytope is absco(V) = {sum_k c_k v_k : c_k complex, sum_k |c_k| <= 1}",
            "conditions": [f"DT {g}: (I - h F_{g}) v_j = sum over the pairs [k, c] of "
                           f"coefficients[{g}][j] of c v_k (k 1-based), and the sum of |c| "
                           "is <= lambda, for every vertex j" for g in self.graph_set.graph_names],
            "vertices": [[gauss_str(z) for z in v] for v in self.vertices],
            "coefficients": {g: [[[k + 1, gauss_str(c)] for k, c in row] for row in R]
                             for g, R in self.coefficients},
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"method": self.method,
                           "cycle": [step_to_list(s) for s in self.cycle],
                           "cycle_text": cycle_str(self.cycle) if self.cycle else "",
                           "note": "the cycle is informative only: the check does not use it",
                           "lmicons": VERSION, "created": self.created},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "certificate"
                  ) -> ComplexPolytopeCertificate:
        """Read a certificate from its JSON dictionary (numbers must be exact strings).

        Shapes are checked by :meth:`check`, so a malformed file still loads when its entries
        are Gaussian rationals and its rows are lists of ``[k, c]`` pairs.
        """
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        need = ("h", "lambda", "vertices", "coefficients", "graph_set")
        missing = [k for k in need if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != COMPLEX_POLYTOPE_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {COMPLEX_POLYTOPE_FORMAT!r})")
        try:
            gs = GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
        except GraphSetError as exc:
            raise CertificateError(str(exc)) from None
        X = data["vertices"]
        if not isinstance(X, list) or any(not isinstance(r, list) for r in X):
            raise CertificateError(f"{source}: vertices must be a list of lists")
        verts = tuple(tuple(parse_gauss(v, f"vertices[{i + 1}][{j + 1}]", source)
                            for j, v in enumerate(r)) for i, r in enumerate(X))
        raw = data["coefficients"]
        if not isinstance(raw, dict):
            raise CertificateError(f"{source}: coefficients must map graph names to lists of "
                                   "rows of [k, c] pairs")
        coeffs = []
        for g, R in raw.items():
            if not isinstance(R, list) or any(not isinstance(r, list) for r in R):
                raise CertificateError(f"{source}: coefficients[{g}] must be a list of rows")
            rows = []
            for j, r in enumerate(R):
                pairs = []
                for t, pair in enumerate(r):
                    where = f"coefficients[{g}][{j + 1}][{t + 1}]"
                    if (not isinstance(pair, list) or len(pair) != 2 or isinstance(pair[0], bool)
                            or not isinstance(pair[0], int)):
                        raise CertificateError(f"{source}: {where} must be a pair [k, c] "
                                               "with an integer vertex index k")
                    pairs.append((pair[0] - 1, parse_gauss(pair[1], where, source)))
                rows.append(tuple(pairs))
            coeffs.append((str(g), tuple(rows)))
        prov = data.get("provenance") or {}
        cycle: tuple[tuple, ...] = ()
        if prov.get("cycle"):
            try:
                cycle = parse_cycle(gs, [tuple(s) if isinstance(s, list) else s
                                         for s in prov["cycle"]])
            except ArgumentError:
                cycle = ()   # provenance only
        return cls(gs, exact_rational(data["h"], "h", source),
                   exact_rational(data["lambda"], "lambda", source), verts, tuple(coeffs),
                   cycle=cycle, method=str(prov.get("method", "")),
                   created=str(prov.get("created", "")))

    def __str__(self) -> str:
        return (f"Complex polytope certificate for {self.graph_set.name!r}: h = "
                f"{fraction_str(self.h)}, lambda = {float(self.lam):.12g}, {self.n_vertices} "
                f"complex vertices ({self.method})")
