"""Polynomial certificates: a common Lyapunov function ``V(y) = m_d(y)^T P m_d(y)`` of degree 2d.

A :class:`PolynomialCertificate` (file format ``lmicons-polynomial-certificate/1``) holds the
graph set, ``h``, ``rho_c``, ``kappa``, the degree ``2 d``, the monomial order and, as exact
rationals in the basis ``y_i = x_i - x_n``:

* ``P``, the Gram matrix of ``V`` (``P > 0``, so ``V(y) > 0`` for ``y != 0``);
* per graph ``s``, the Gram matrix ``G`` of the DT condition
  ``kappa^d V(y) - V((I - h Lrat_s) y) = m_d^T G m_d`` with ``G > 0``;
* per graph ``s``, when ``rho_c > 0`` (optional otherwise), the Gram matrix of the CT
  condition ``-dV/dt - 2 d rho_c V = m_d^T G m_d`` along ``y' = -Lrat_s y``, ``G > 0``.

:func:`verify_polynomial` re-proves it with no solver: it builds every polynomial over the
rationals with python-flint's ``fmpq_mpoly`` (composition with the exact DT map, derivative
along the exact CT field: independent of the lifts the search uses), checks each identity
coefficient by coefficient, and proves every Gram matrix positive definite with
:func:`lmicons.proofs.exact.is_positive_definite`.

What a valid check proves (docs/DESIGN.md section 10): ``c |y|^{2d} <= V(y) <= C |y|^{2d}``
and ``V`` decreases by a factor ``< kappa^d`` along every DT step (and as ``exp(-2 d rho_c t)``
along every CT flow when those conditions are present). So the DT steps at ``h`` switch
uniformly exponentially stably; the extremal norm of that switched system contracts along
every ``I - h' L_s`` with ``h' in (0, h]`` and every CT flow, so the agents reach consensus under
arbitrary CT/DT switching at every ``h' in (0, h]``. With rates, ``V(t) <= V(0)
exp(-2 d rho_c t_c) kappa^(d t_d)``: ``|y|`` decays like ``exp(-rho_c t_c) kappa^(t_d / 2)``, the
units of a quadratic certificate.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..errors import CertificateError, GraphSetError
from ..model.graphs import GraphSet
from ..model.subspace import helmert_basis, rational_reduced
from .exact import fmpq_matrix, fraction_str, is_positive_definite
from .jsonio import VERSION, JSONFile, exact_rational, matrix_strings, rational_matrix
from .lift import lift, monomial_scales, monomials
from .quadratic import RatedProof
from .scope import exact_problem, extension_words
from .verify import CheckResult, LMICheck, level_error

__all__ = ["POLYNOMIAL_FORMAT", "PolynomialCertificate", "Condition", "verify_polynomial"]

POLYNOMIAL_FORMAT = "lmicons-polynomial-certificate/1"

Matrix = tuple[tuple[Fraction, ...], ...]


@dataclass(frozen=True)
class Condition:
    """One polynomial condition of a certificate and its Gram matrix.

    Attributes
    ----------
    mode : str
        ``"DT"`` (``kappa^d V(y) - V((I - h Lrat) y)``) or ``"CT"`` (``-dV/dt - 2 d rho_c V``
        along ``y' = -Lrat y``).
    graph : str
    gram : tuple of tuple of Fraction
        ``G`` with the condition ``= m_d(y)^T G m_d(y)``; the check proves ``G > 0``.
    """

    mode: str
    graph: str
    gram: Matrix = field(repr=False)

    @property
    def name(self) -> str:
        return f"{self.mode} {self.graph}"


def _q(x: Fraction) -> flint.fmpq:
    return flint.fmpq(x.numerator, x.denominator)


def _context(N: int) -> flint.fmpq_mpoly_ctx:
    return flint.fmpq_mpoly_ctx.get((("y", N)), "lex")


def _form(ctx: flint.fmpq_mpoly_ctx, G: flint.fmpq_mat, mons: Sequence[tuple[int, ...]]
          ) -> flint.fmpq_mpoly:
    """The polynomial ``m^T G m`` (summed entry by entry, no lift involved)."""
    coeffs: dict[tuple[int, ...], flint.fmpq] = {}
    for a, al in enumerate(mons):
        for b, be in enumerate(mons):
            v = G[a, b]
            if v != 0:
                g = tuple(x + y for x, y in zip(al, be, strict=True))
                coeffs[g] = coeffs.get(g, flint.fmpq(0)) + v
    return ctx.from_dict({g: c for g, c in coeffs.items() if c != 0})


def _first_difference(p: flint.fmpq_mpoly, q: flint.fmpq_mpoly) -> str:
    diff = (p - q).to_dict()
    mono = sorted(diff)[0]
    text = " ".join(f"y{i + 1}^{e}" for i, e in enumerate(mono) if e) or "1"
    return f"the coefficient of {text} differs by {diff[mono]}"


def verify_polynomial(
    gs: GraphSet,
    h: Fraction,
    rho_c: Fraction,
    kappa: Fraction,
    degree: int,
    monomial_list: Sequence[Sequence[int]],
    P: Sequence[Sequence[Fraction]] | flint.fmpq_mat,
    conditions: Sequence[Condition],
) -> CheckResult:
    """Prove (or refute) exactly that ``V = m_d^T P m_d`` is a polynomial certificate.

    Parameters
    ----------
    gs : GraphSet
        Exact weights are used.
    h, rho_c, kappa : Fraction
        ``h > 0``, ``rho_c >= 0``, ``0 < kappa <= 1``.
    degree : int
        ``2 d`` (even, >= 2).
    monomial_list : sequence of exponent sequences
        Must be exactly ``lmicons.proofs.lift.monomials(n - 1, d)`` (the order the matrices use).
    P : M x M rationals or fmpq_mat
        Gram matrix of ``V`` in the basis ``y_i = x_i - x_n``.
    conditions : sequence of Condition
        One ``"DT"`` condition per graph; one ``"CT"`` condition per graph when ``rho_c > 0``
        (optional when ``rho_c = 0``).

    Returns
    -------
    CheckResult
        Valid iff every identity holds exactly and ``P`` and every Gram matrix are positive
        definite.

    Examples
    --------
    ``V = |y|^4`` (in the orthonormal basis) for path-3 at ``h = 0.6``: with ``A`` symmetric
    and ``||A|| = 0.8``, ``kappa^2 V - V(A y)`` is a sum of squares for ``kappa = 0.65``.

    >>> from lmicons import GraphSet, certify
    >>> cert = certify(GraphSet.example("path-3"), "0.6", kappa="0.65", degree=4).certificate
    >>> cert.degree, cert.check().valid
    (4, True)
    """
    t0 = time.perf_counter()
    h, rho_c, kappa = Fraction(h), Fraction(rho_c), Fraction(kappa)
    N = gs.dim

    def bad(reason: str, checks: Sequence[LMICheck] = ()) -> CheckResult:
        return CheckResult(False, reason, tuple(checks), time.perf_counter() - t0)

    if isinstance(degree, bool) or not isinstance(degree, int) or degree < 2 or degree % 2:
        return bad(f"degree = {degree!r} is not an even integer >= 2")
    d = degree // 2
    bad_level = level_error(h, rho_c, kappa, gs) or exact_problem(gs, "polynomial")
    if bad_level:
        return bad(bad_level)
    mons = monomials(N, d)
    given = [tuple(int(e) for e in m) for m in monomial_list]
    if given != list(mons):
        return bad(f"the monomials are not lmicons' {len(mons)} monomials of degree {d} in "
                   f"{N} variables, in order (lmicons.proofs.lift.monomials({N}, {d}))")
    M = len(mons)
    Pm = P if isinstance(P, flint.fmpq_mat) else fmpq_matrix(P)
    if Pm.nrows() != M or Pm.ncols() != M:
        return bad(f"P is {Pm.nrows()} x {Pm.ncols()}, expected {M} x {M}")
    if Pm != Pm.transpose():
        return bad("P is not symmetric")
    names = list(gs.graph_names)
    seen: dict[tuple[str, str], Condition] = {}
    for c in conditions:
        if c.mode not in ("CT", "DT") or c.graph not in names:
            return bad(f"condition {c.mode} {c.graph}: unknown mode or graph")
        if (c.mode, c.graph) in seen:
            return bad(f"condition {c.mode} {c.graph} appears twice")
        seen[(c.mode, c.graph)] = c
    missing = [f"DT {g}" for g in names if ("DT", g) not in seen]
    if rho_c > 0 or kappa < 1:
        # a rate claim needs V itself non-increasing along CT flows (for consensus alone
        # the DT conditions imply the CT ones: step 4 of the interval argument)
        missing += [f"CT {g}" for g in names if ("CT", g) not in seen]
    if missing:
        return bad(f"missing condition(s): {', '.join(missing)}")

    ctx = _context(N)
    ys = ctx.gens()
    V = _form(ctx, Pm, mons)
    checks: list[LMICheck] = []
    r = is_positive_definite(Pm)
    checks.append(LMICheck("V: P > 0", r.positive_definite, r.method))
    hq, rq, kq = _q(h), _q(rho_c), _q(kappa)
    zero = ctx.from_dict({})
    for name, Lr in zip(names, rational_reduced(gs), strict=True):
        Ly = [sum((Lr[i, j] * ys[j] for j in range(N) if Lr[i, j] != 0), zero)
              for i in range(N)]
        for mode in ("CT", "DT"):
            c = seen.get((mode, name))
            if c is None:
                continue
            G = fmpq_matrix(c.gram) if not isinstance(c.gram, flint.fmpq_mat) else c.gram
            label = f"{mode} {name}"
            if G.nrows() != M or G.ncols() != M or G.transpose() != G:
                return bad(f"{label}: the Gram matrix is not a symmetric {M} x {M} matrix",
                           checks)
            if mode == "DT":
                target = kq ** d * V - V.compose(*[ys[i] - hq * Ly[i] for i in range(N)])
            else:  # -dV/dt along y' = -L y is sum_i dV/dy_i (L y)_i
                target = sum((V.derivative(i) * Ly[i] for i in range(N)), zero) \
                    - (2 * d * rq) * V
            form = _form(ctx, G, mons)
            if form != target:
                checks.append(LMICheck(f"{label}: Gram identity", False, "coefficients"))
                return bad(f"{label}: m^T G m is not the condition's polynomial "
                           f"({_first_difference(form, target)})", checks)
            r = is_positive_definite(G)
            checks.append(LMICheck(f"{label}: G > 0", r.positive_definite, r.method))
    failed = [c for c in checks if not c.positive_definite]
    if failed:
        more = f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""
        return bad(f"{failed[0].name.replace(' > 0', '')} is not positive definite "
                   f"({failed[0].method}){more}", checks)
    n_id = len(checks) - 1
    return CheckResult(True, f"{n_id} polynomial identities hold exactly and all "
                             f"{len(checks)} Gram matrices are positive definite over the "
                             "rationals", tuple(checks), time.perf_counter() - t0)


@dataclass(frozen=True)
class PolynomialCertificate(JSONFile, RatedProof):
    """An exactly checkable polynomial common Lyapunov function of degree ``2 d``.

    Attributes
    ----------
    graph_set : GraphSet
    h, rho_c, kappa : Fraction
        The claim (as for :class:`lmicons.Certificate`: ``|y|`` decays like
        ``exp(-rho_c t_c) kappa^(t_d / 2)``).
    d : int
        Half the degree: ``V`` has degree ``2 d``.
    P : tuple of tuple of Fraction
        Gram matrix of ``V`` over ``lmicons.proofs.lift.monomials(n - 1, d)`` of
        ``y_i = x_i - x_n``.
    conditions : tuple of Condition
        The DT (and CT) conditions with their Gram matrices.
    method : str
        Provenance (``"SOS (Clarabel, cvxpy)"``, ...).
    created : str

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("path-3")
    >>> cert = lmicons.certify(gs, "0.6", kappa="0.65", degree=4).certificate
    >>> cert.degree, [c.name for c in cert.conditions], cert.check().valid
    (4, ['DT P3', 'CT P3'], True)
    """

    graph_set: GraphSet
    h: Fraction
    rho_c: Fraction
    kappa: Fraction
    d: int
    P: Matrix = field(repr=False)
    conditions: tuple[Condition, ...] = field(repr=False)
    method: str = ""
    created: str = ""

    @property
    def degree(self) -> int:
        """The degree ``2 d`` of ``V``."""
        return 2 * self.d

    @property
    def monomials(self) -> tuple[tuple[int, ...], ...]:
        """The monomial order of ``P`` and of every Gram matrix."""
        return monomials(self.graph_set.dim, self.d)

    @property
    def claim(self) -> str:
        """The statement this certificate proves, in words."""
        also = (f"(consensus also at every h in (0, {fraction_str(self.h)}], by the "
                "extremal-norm argument of proofs/README.md)" if not self.graph_set.pointwise
                else f"({extension_words(self.graph_set)})")
        base = (self._consensus_at_h() + ", proved by a polynomial Lyapunov function V of "
                f"degree {self.degree} {also}")
        if self.rho_c == 0 and self.kappa == 1:
            return base + "."
        return (base + f"; at h = {fraction_str(self.h)}, V(x+) <= kappa^{self.d} V(x) (kappa = "
                f"{fraction_str(self.kappa)}) in DT modes"
                + (f" and dV/dt <= -{self.degree} rho_c V (rho_c = "
                   f"{fraction_str(self.rho_c)}) in CT modes" if self.rho_c > 0 else "")
                + f", so |y| decays like exp(-rho_c t_c) kappa^(t_d/2) up to a constant "
                f"(alpha >= {self.alpha:.9g}, t = t_c + t_d).")

    def check(self) -> CheckResult:
        """Re-prove the certificate exactly (no solver): :func:`verify_polynomial`."""
        return verify_polynomial(self.graph_set, self.h, self.rho_c, self.kappa, self.degree,
                                 self.monomials, self.P, self.conditions)

    def V(self, x: np.ndarray) -> np.ndarray:
        """``V`` at states ``x`` (rows: agents' values, any shape ``(..., n)``; ``(..., n p)``
        agent-major for agents with ``p`` states), floats.

        Examples
        --------
        >>> import lmicons
        >>> cert = lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6", kappa="0.65",
        ...                        degree=4).certificate
        >>> bool(cert.V(np.array([1.0, 1.0, 1.0])) == 0.0)       # consensus: V = 0
        True
        """
        x = np.asarray(x, dtype=float)
        p = self.graph_set.p
        if p == 1:
            y = x[..., :-1] - x[..., -1:]
        else:                     # agents with p states: y = (E (x) I_p) x, agent-major
            X = x.reshape(x.shape[:-1] + (-1, p))
            y = (X[..., :-1, :] - X[..., -1:, :]).reshape(x.shape[:-1] + (-1,))
        mons = np.array(self.monomials)
        m = np.prod(y[..., None, :] ** mons, axis=-1)
        Pf = np.array([[float(v) for v in row] for row in self.P])
        return np.einsum("...i,ij,...j->...", m, Pf, m)

    def lmis(self) -> list[str]:
        """The conditions the certificate proves, in words (one per line)."""
        out = [f"V(y) = m_{self.d}(y)^T P m_{self.d}(y), P > 0"]
        for c in self.conditions:
            if c.mode == "DT":
                out.append(f"DT {c.graph}: kappa^{self.d} V(y) - V((I - h Lrat) y) = "
                           f"m^T G m, G > 0")
            else:
                out.append(f"CT {c.graph}: -dV/dt - {self.degree} rho_c V = m^T G m, G > 0 "
                           "(y' = -Lrat y)")
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; every number needed for the check is an exact string."""
        mat = matrix_strings
        return {
            "format": POLYNOMIAL_FORMAT,
            "claim": self.claim,
            "h": fraction_str(self.h),
            "rho_c": fraction_str(self.rho_c),
            "kappa": fraction_str(self.kappa),
            "degree": self.degree,
            "alpha_lower_bound": self.alpha,
            "approximately": {"h": float(self.h), "rho_c": float(self.rho_c),
                              "kappa": float(self.kappa)},
            "basis": "y_i = x_i - x_n for i = 1..n-1 (agents in graph_set.nodes order); "
                     f"m_{self.d}(y) = the monomials below (exponents of y_1..y_n-1), "
                     f"V(y) = m^T P m; Lrat_s = E L_s R with (Lrat_s)_ij = (L_s)_ij - (L_s)_nj",
            "lmis": self.lmis(),
            "monomials": [list(m) for m in self.monomials],
            "P": mat(self.P),
            "conditions": [{"mode": c.mode, "graph": c.graph, "gram": mat(c.gram)}
                           for c in self.conditions],
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"method": self.method, "lmicons": VERSION, "created": self.created},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "certificate"
                  ) -> PolynomialCertificate:
        """Read a certificate from its JSON dictionary (numbers must be exact strings).

        The monomials are read from the file and must be lmicons' order; the check fails
        otherwise (it is not corrected silently).
        """
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        need = ("h", "rho_c", "kappa", "degree", "monomials", "P", "conditions", "graph_set")
        missing = [k for k in need if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != POLYNOMIAL_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {POLYNOMIAL_FORMAT!r})")
        try:
            gs = GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
        except GraphSetError as exc:
            raise CertificateError(str(exc)) from None
        deg = data["degree"]
        if isinstance(deg, bool) or not isinstance(deg, int) or deg < 2 or deg % 2:
            raise CertificateError(f"{source}: degree must be an even integer >= 2, got {deg!r}")
        d = deg // 2
        mons = data["monomials"]
        want = monomials(gs.dim, d)
        if (not isinstance(mons, list) or len(mons) != len(want)
                or any(not isinstance(m, list) or [int(e) for e in m if isinstance(e, int)]
                       != list(w) or len(m) != len(w) for m, w in zip(mons, want, strict=False))):
            raise CertificateError(f"{source}: monomials must be lmicons' {len(want)} monomials "
                                   f"of degree {d} in {gs.dim} variables, in order "
                                   f"(lmicons.proofs.lift.monomials({gs.dim}, {d}))")
        M = len(want)

        def mat(X: Any, what: str) -> Matrix:
            return rational_matrix(X, M, M, what, source)

        conds = []
        raw = data["conditions"]
        if not isinstance(raw, list):
            raise CertificateError(f"{source}: conditions must be a list")
        for k, c in enumerate(raw):
            if not isinstance(c, dict) or not {"mode", "graph", "gram"} <= set(c):
                raise CertificateError(f"{source}: conditions[{k}] needs mode, graph and gram")
            conds.append(Condition(str(c["mode"]), str(c["graph"]),
                                   mat(c["gram"], f"conditions[{k}].gram")))
        prov = data.get("provenance") or {}
        return cls(gs, exact_rational(data["h"], "h", source),
                   exact_rational(data["rho_c"], "rho_c", source),
                   exact_rational(data["kappa"], "kappa", source), d, mat(data["P"], "P"),
                   tuple(conds), method=str(prov.get("method", "")),
                   created=str(prov.get("created", "")))

    def __str__(self) -> str:
        return (f"Polynomial certificate (degree {self.degree}) for {self.graph_set.name!r}: "
                f"h = {fraction_str(self.h)}, rho_c = {fraction_str(self.rho_c)}, "
                f"kappa = {fraction_str(self.kappa)} ({self.method})")


def rational_basis_lift(n: int | np.ndarray, d: int, p: int = 1) -> np.ndarray:
    """``S M^[d]`` with ``y_orth = M y_rat``: maps ``m_d(y_rat)`` to the scaled monomials of
    the orthonormal basis, so a scaled Gram ``G~`` becomes ``(S M^[d])^T G~ (S M^[d])`` in the
    rational basis (floats).

    Examples
    --------
    >>> T = rational_basis_lift(3, 1)                    # d = 1: the Helmert block M
    >>> bool(np.allclose(T, helmert_basis(3)[:, :2]))
    True
    """
    if isinstance(n, np.ndarray):              # the family's own basis change (basis_matrix)
        M = n
    else:
        M = helmert_basis(n)[:, : n - 1]
        if p > 1:                              # agents with p states: (Q R) (x) I_p
            M = np.kron(M, np.eye(p))
    return monomial_scales(M.shape[0], d)[:, None] * lift(M, d)
