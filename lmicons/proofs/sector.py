"""Proof files for sector-bounded couplings: S-procedure certificates and linear-gain
counterexamples.

* :class:`SectorCertificate` (format ``lmicons-sector-certificate/1``): the graph set, the
  sector, ``h``, ``rho_c``, ``kappa``, ``P`` and every multiplier ``lambda_e`` (per edge, per
  graph, for the CT and the DT inequality) as exact rationals. :func:`verify_sector_lmis`
  forms every S-procedure matrix over the rationals in the basis ``y_i = x_i - x_n`` and
  proves it positive definite with :func:`lmicons.proofs.exact.is_positive_definite`; the
  multipliers are checked ``>= 0`` exactly.
* :class:`SectorCounterexample` (format ``lmicons-sector-counterexample/1``): a gain
  ``gamma`` in the sector and a switching cycle of the linear protocol with that gain that does
  not converge; ``f(z) = gamma z`` is in the class, so the claim "for every f" is false. It is
  re-proved by :func:`lmicons.counterexamples.cycles.check_cycle` on the linear system at
  ``gamma h`` with CT durations ``gamma tau`` (the same transition matrices).

What a valid :class:`SectorCertificate` proves (docs/DESIGN.md section 10): write
``Phi(y, w) = (y, w)^T N (y, w)`` for each checked matrix ``N > 0``. Along the protocol,
``w = f(C x)`` satisfies every sector constraint, so the S-procedure terms are ``>= 0`` and

* CT: ``dV/dt + 2 rho_c V <= -eps |y|^2``,
* DT: ``V(x+) - kappa V(x) <= -eps |y|^2``,

for every ``f`` in the sector and every switching signal: ``V`` decays at least like
``exp(-2 rho_c t_c) kappa^{t_d}`` and strictly, so the agents reach consensus. For a smaller
``h' in (0, h]`` the DT step ``s -> V(y + s QH w)`` is a convex quadratic with value ``V(y)``
at ``s = 0``, so ``V(x+_{h'}) - V(x) <= (h'/h) (V(x+_h) - V(x)) < 0``: the certificate proves
consensus at every ``h' in (0, h]`` (with the DT factor ``1 - (h'/h)(1 - kappa)`` there; the
factor ``kappa`` itself is proved at ``h``).

For ``gamma1 = gamma2 = gamma`` the class is the one linear coupling: ``w = gamma z`` is
substituted and the certificate holds no multipliers; its check is
:func:`lmicons.proofs.verify.verify_lmis` at ``gamma h`` with CT rate ``rho_c / gamma``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..counterexamples.cycles import CycleCheck, check_cycle, cycle_str, parse_cycle, step_to_list
from ..errors import ArgumentError, CertificateError, GraphSetError
from ..model.graphs import GraphSet
from ..model.sector import Sector, edge_forms, linear_text
from ..model.subspace import rational_to_orth
from .exact import fmpq_matrix, fraction_str, is_positive_definite
from .jsonio import VERSION, JSONFile, exact_rational, now
from .quadratic import RatedProof
from .scope import single_integrator_problem
from .verify import CheckResult, LMICheck, level_error, verify_lmis

__all__ = ["SECTOR_FORMAT", "SECTOR_COUNTEREXAMPLE_FORMAT", "SectorCertificate",
           "SectorCounterexample", "verify_sector_lmis", "scale_cycle"]

SECTOR_FORMAT = "lmicons-sector-certificate/1"
SECTOR_COUNTEREXAMPLE_FORMAT = "lmicons-sector-counterexample/1"

Multipliers = tuple[tuple[Fraction, ...], ...]


def _q(x: Fraction) -> flint.fmpq:
    return flint.fmpq(x.numerator, x.denominator)


def _embed(k: int, E: int) -> tuple[flint.fmpq_mat, flint.fmpq_mat]:
    """``Ky = [I_k; 0]`` and ``Kw = [0; I_E]`` ((k + E) x k and (k + E) x E)."""
    Ky = flint.fmpq_mat(k + E, k, [1 if i == j else 0 for i in range(k + E) for j in range(k)])
    Kw = flint.fmpq_mat(k + E, E, [1 if i == k + j else 0 for i in range(k + E)
                                   for j in range(E)])
    return Ky, Kw


def _blocks(k: int, E: int, X: flint.fmpq_mat, Y: flint.fmpq_mat, Z: flint.fmpq_mat
            ) -> flint.fmpq_mat:
    """The symmetric block matrix ``[[X, Y], [Y^T, Z]]``."""
    Ky, Kw = _embed(k, E)
    KyY = Ky * Y * Kw.transpose()
    return Ky * X * Ky.transpose() + KyY + KyY.transpose() + Kw * Z * Kw.transpose()


def _diag(v: Sequence[Fraction]) -> flint.fmpq_mat:
    E = len(v)
    return flint.fmpq_mat(E, E, [_q(v[i]) if i == j else 0 for i in range(E) for j in range(E)])


def sector_matrices(gs: GraphSet, sector: Sector, h: Fraction, rho_c: Fraction, kappa: Fraction,
                    P: flint.fmpq_mat, ct: Multipliers, dt: Multipliers
                    ) -> list[tuple[str, flint.fmpq_mat]]:
    """The matrices a sector certificate must make positive definite, exactly (no checks).

    For every graph ``s`` (``Cr``, ``Hr`` its exact edge form in the basis ``y_i = x_i - x_n``,
    ``S(L) = [[-g1 g2 Cr^T L Cr, (g1 + g2)/2 Cr^T L], [., -L]]``):

    * ``"CT s"``: ``-([[2 rho_c P, P Hr], [Hr^T P, 0]] + S(Lambda_s))``,
    * ``"DT s"``: ``-([[(1 - kappa) P, h P Hr], [h Hr^T P, h^2 Hr^T P Hr]] + S(Lambda'_s))``.
    """
    a, b = _q(sector.product), _q(sector.mean)
    hq, rq, kq = _q(h), _q(rho_c), _q(kappa)
    k = gs.dim
    out = []
    for ef, lam, lam_dt in zip(edge_forms(gs), ct, dt, strict=True):
        Cr, Hr = ef.rational()
        E = ef.E
        PH = P * Hr
        for kind, mult in (("CT", lam), ("DT", lam_dt)):
            D = _diag(mult)
            CD = Cr.transpose() * D
            Sx, Sy, Sz = -(a * (CD * Cr)), b * CD, -D
            if kind == "CT":
                X, Y, Z = (2 * rq) * P, PH, flint.fmpq_mat(E, E)
            else:
                X, Y, Z = (1 - kq) * P, hq * PH, (hq * hq) * (Hr.transpose() * PH)
            out.append((f"{kind} {ef.graph}", -_blocks(k, E, X + Sx, Y + Sy, Z + Sz)))
    return out


def verify_sector_lmis(
    gs: GraphSet,
    sector: Sector,
    h: Fraction,
    rho_c: Fraction,
    kappa: Fraction,
    P: Sequence[Sequence[Fraction]] | flint.fmpq_mat,
    ct: Multipliers | None,
    dt: Multipliers | None,
) -> CheckResult:
    """Prove (or refute) exactly that ``(P, multipliers)`` is an S-procedure certificate.

    Parameters
    ----------
    gs : GraphSet
        Exact weights are used.
    sector : Sector
    h, rho_c, kappa : Fraction
        ``h > 0``, ``rho_c >= 0``, ``0 < kappa <= 1``.
    P : (n-1) x (n-1) rationals or fmpq_mat
        In the basis ``y_i = x_i - x_n``.
    ct, dt : tuple of tuple of Fraction, or None
        Per graph (``gs.graph_names`` order), one multiplier per edge of its edge form
        (:func:`lmicons.model.sector.edge_forms`), for the CT and the DT inequality. None (both)
        for a linear sector (``gamma1 = gamma2``), which is checked with the linear LMIs at
        ``gamma h``.

    Returns
    -------
    CheckResult
        Valid iff ``P`` is symmetric positive definite, every multiplier is ``>= 0`` and
        every matrix of :func:`sector_matrices` is positive definite.

    Examples
    --------
    >>> from lmicons.model.subspace import identity_rational
    >>> gs = GraphSet.example("path-3")                    # lambda_n = 3, limit 2/3 at g2 = 1
    >>> s = Sector("1/2", 1)
    >>> P = identity_rational(3)
    >>> ct = ((Fraction(4, 3), Fraction(4, 3)),)           # 2/(g1 + g2) per unit weight
    >>> dt = ((Fraction(3), Fraction(3)),)
    >>> verify_sector_lmis(gs, s, Fraction(1, 2), Fraction(0), Fraction(1), P, ct, dt).valid
    True
    >>> r = verify_sector_lmis(gs, s, Fraction(7, 10), Fraction(0), Fraction(1), P, ct, dt)
    >>> r.valid, r.reason[:6]
    (False, 'DT P3:')
    """
    t0 = time.perf_counter()
    h, rho_c, kappa = Fraction(h), Fraction(rho_c), Fraction(kappa)
    k = gs.dim
    bad_level = level_error(h, rho_c, kappa) or single_integrator_problem(gs, "sector")
    if bad_level:
        return CheckResult(False, bad_level)
    if sector.is_linear:
        if ct is not None or dt is not None:
            return CheckResult(False, "a linear sector (gamma1 = gamma2) takes no multipliers")
        g = sector.gamma1
        r = verify_lmis(gs, g * h, rho_c / g, kappa, P)
        note = (f" (the linear protocol with gain {fraction_str(g)}: the CQLF LMIs at "
                f"gamma h = {fraction_str(g * h)}, CT rate rho_c / gamma)")
        return CheckResult(r.valid, r.reason + note, r.checks, time.perf_counter() - t0)
    if ct is None or dt is None:
        return CheckResult(False, "the sector certificate lacks its CT or DT multipliers")
    Pm = P if isinstance(P, flint.fmpq_mat) else fmpq_matrix(P)
    if Pm.nrows() != k or Pm.ncols() != k:
        return CheckResult(False, f"P is {Pm.nrows()} x {Pm.ncols()}, expected {k} x {k} "
                                  f"for {gs.n} agents")
    if Pm != Pm.transpose():
        return CheckResult(False, "P is not symmetric")
    forms = edge_forms(gs)
    for kind, mults in (("CT", ct), ("DT", dt)):
        if len(mults) != gs.m:
            return CheckResult(False, f"{len(mults)} lists of {kind} multipliers for "
                                      f"{gs.m} graphs")
        for ef, lam in zip(forms, mults, strict=True):
            if len(lam) != ef.E:
                return CheckResult(False, f"graph {ef.graph}: {len(lam)} {kind} multipliers "
                                          f"for {ef.E} edges")
    checks: list[LMICheck] = []
    r = is_positive_definite(Pm)
    checks.append(LMICheck("P > 0", r.positive_definite, r.method))
    neg = [(kind, ef, e) for kind, mults in (("CT", ct), ("DT", dt))
           for ef, lam in zip(forms, mults, strict=True) for e, v in enumerate(lam) if v < 0]
    checks.append(LMICheck("multipliers >= 0", not neg, "exact comparison"))
    for name, N in sector_matrices(gs, sector, h, rho_c, kappa, Pm, ct, dt):
        r = is_positive_definite(N)
        checks.append(LMICheck(name, r.positive_definite, r.method))
    seconds = time.perf_counter() - t0
    failed = [c for c in checks if not c.positive_definite]
    if failed:
        c = failed[0]
        more = f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""
        if c.name == "P > 0":
            why = "P: P is not positive definite"
        elif c.name.startswith("multipliers"):
            kind, ef, e = neg[0]
            u, v = ef.pair_labels(gs.nodes)[e]
            why = (f"graph {ef.graph}: the {kind} multiplier of edge ({u}, {v}) is negative "
                   f"({fraction_str((ct if kind == 'CT' else dt)[forms.index(ef)][e])})")
        else:
            kind = c.name.split()[0]
            what = ("-(dV/dt + 2 rho_c V + S-procedure terms)" if kind == "CT" else
                    "-(V(x+) - kappa V(x) + S-procedure terms)")
            why = f"{c.name}: {what} is not positive definite"
        return CheckResult(False, f"{why} ({c.method}){more}", tuple(checks), seconds)
    return CheckResult(True, f"all {len(checks)} conditions proved over the rationals (P > 0, "
                             f"multipliers >= 0, {len(checks) - 2} S-procedure matrices "
                             "positive definite)", tuple(checks), seconds)


def _rat_list(v: Any, what: str, source: str) -> tuple[Fraction, ...]:
    if not isinstance(v, list):
        raise CertificateError(f"{source}: {what} must be a list of exact rational strings")
    return tuple(exact_rational(x, f"{what}[{i}]", source) for i, x in enumerate(v))


def _graph_set(data: dict[str, Any], source: str) -> GraphSet:
    try:
        return GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
    except GraphSetError as exc:
        raise CertificateError(str(exc)) from None


def _sector(data: Any, source: str) -> Sector:
    if not isinstance(data, dict) or set(data) != {"gamma1", "gamma2"}:
        raise CertificateError(f"{source}: sector must be {{\"gamma1\": ..., \"gamma2\": ...}}")
    g1 = exact_rational(data["gamma1"], "sector.gamma1", source)
    g2 = exact_rational(data["gamma2"], "sector.gamma2", source)
    try:
        return Sector(g1, g2)
    except ArgumentError as exc:
        raise CertificateError(f"{source}: {exc}") from None


@dataclass(frozen=True)
class SectorCertificate(JSONFile, RatedProof):
    """An exactly checkable certificate for every coupling in a sector.

    Attributes
    ----------
    graph_set : GraphSet
    sector : Sector
    h : Fraction
    rho_c : Fraction
        ``dV/dt <= -2 rho_c V`` in every CT mode, for every ``f`` in the sector.
    kappa : Fraction
        ``V(x+) <= kappa V(x)`` in every DT mode at ``h``.
    P : tuple of tuple of Fraction
        ``V = y^T P y`` with ``y_i = x_i - x_n``.
    ct_multipliers, dt_multipliers : tuple of tuple of Fraction, or None
        Per graph, one ``lambda_e >= 0`` per edge of its edge form (pairs ``i < j`` in
        ``nodes`` order); None for a linear sector.
    method : str
    created : str

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("paper-example-2")
    >>> cert = lmicons.certify(gs, "0.4", sector=lmicons.Sector("1/2", 1)).certificate
    >>> cert.method, cert.check().valid
    ('closed form: V = |y|^2, lambda_e proportional to a_ij (no SDP)', True)
    """

    graph_set: GraphSet
    sector: Sector
    h: Fraction
    rho_c: Fraction
    kappa: Fraction
    P: tuple[tuple[Fraction, ...], ...] = field(repr=False)
    ct_multipliers: Multipliers | None = field(default=None, repr=False)
    dt_multipliers: Multipliers | None = field(default=None, repr=False)
    method: str = ""
    created: str = ""

    @property
    def claim(self) -> str:
        """The statement this certificate proves, in words."""
        gs = self.graph_set
        h = fraction_str(self.h)
        base = (f"For {self.sector.describe()}, the protocol on graph set {gs.name!r} "
                f"({gs.m} graph(s), {gs.n} agents), switching arbitrarily between the CT modes "
                f"x_i' = sum_j a_ij f(x_j - x_i) and the DT modes x_i+ = x_i + h sum_j a_ij "
                f"f(x_j - x_i), reaches consensus at h = {h} and at every h' in (0, {h}]")
        if self.rho_c == 0 and self.kappa == 1:
            return base + "."
        return (base + f"; at h = {h}, V(y) = y^T P y decays as dV/dt <= -2 rho_c V "
                f"(rho_c = {fraction_str(self.rho_c)}) in CT modes and V+ <= kappa V "
                f"(kappa = {fraction_str(self.kappa)}) in DT modes, so V(t) <= exp(-2 alpha t) "
                f"V(0) with alpha >= {self.alpha:.9g} (t = t_c + t_d).")

    def P_orthonormal(self) -> np.ndarray:
        """``P`` in the orthonormal (Helmert) basis, as floats."""
        return rational_to_orth(np.array([[float(v) for v in row] for row in self.P]))

    def check(self) -> CheckResult:
        """Re-prove the certificate exactly (no solver); see :func:`verify_sector_lmis`."""
        return verify_sector_lmis(self.graph_set, self.sector, self.h, self.rho_c, self.kappa,
                                  self.P, self.ct_multipliers, self.dt_multipliers)

    def lmis(self) -> list[str]:
        """The conditions the certificate proves, in words."""
        if self.sector.is_linear:
            g = fraction_str(self.sector.gamma1)
            out = ["P > 0"]
            for name in self.graph_set.graph_names:
                out.append(f"CT {name}: Lrat^T P + P Lrat - 2 (rho_c / {g}) P > 0")
                out.append(f"DT {name}: kappa P - (I - {g} h Lrat)^T P (I - {g} h Lrat) > 0")
            return out
        out = ["P > 0", "every multiplier lambda_e >= 0"]
        for name in self.graph_set.graph_names:
            out.append(f"CT {name}: -([[2 rho_c P, P Hr], [Hr^T P, 0]] + S(Lambda_CT)) > 0")
            out.append(f"DT {name}: -([[(1 - kappa) P, h P Hr], [h Hr^T P, h^2 Hr^T P Hr]] "
                       "+ S(Lambda_DT)) > 0")
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; every number needed for the check is an exact string."""
        gs = self.graph_set
        mults: Any = None
        if self.ct_multipliers is not None and self.dt_multipliers is not None:
            mults = {}
            for ef, ct, dt in zip(edge_forms(gs), self.ct_multipliers, self.dt_multipliers,
                                  strict=True):
                mults[ef.graph] = {"edges": [list(p) for p in ef.pair_labels(gs.nodes)],
                                   "CT": [fraction_str(v) for v in ct],
                                   "DT": [fraction_str(v) for v in dt]}
        return {
            "format": SECTOR_FORMAT,
            "claim": self.claim,
            "sector": self.sector.to_dict(),
            "h": fraction_str(self.h),
            "rho_c": fraction_str(self.rho_c),
            "kappa": fraction_str(self.kappa),
            "alpha_lower_bound": self.alpha,
            "approximately": {"h": float(self.h), "rho_c": float(self.rho_c),
                              "kappa": float(self.kappa),
                              "gamma1": float(self.sector.gamma1),
                              "gamma2": float(self.sector.gamma2)},
            "basis": "y_i = x_i - x_n for i = 1..n-1 (agents in graph_set.nodes order); "
                     "V(y) = y^T P y",
            "edge_form": "per graph, one edge e per pair of agents (u, v) (u before v in "
                         "graph_set.nodes) with a_uv + a_vu > 0: z_e = x_v - x_u, w_e = f(z_e); "
                         "agent u receives a_uv w_e and agent v receives -a_vu w_e (f is odd); "
                         "z = Cr y, y' = Hr w; S(L) = [[-g1 g2 Cr^T L Cr, (g1 + g2)/2 Cr^T L], "
                         "[(g1 + g2)/2 L Cr, -L]] with L = diag(lambda_e)",
            "lmis": self.lmis(),
            "P": [[fraction_str(v) for v in row] for row in self.P],
            "multipliers": mults,
            "graph_set": gs.to_dict(),
            "provenance": {"method": self.method, "lmicons": VERSION, "created": self.created},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "sector certificate"
                  ) -> SectorCertificate:
        """Read a sector certificate from its JSON dictionary (numbers as exact strings).

        Raises
        ------
        CertificateError
            Missing keys, malformed numbers, edges that do not match the graph set.
        """
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("sector", "h", "rho_c", "kappa", "P", "multipliers",
                               "graph_set") if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != SECTOR_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {SECTOR_FORMAT!r})")
        gs = _graph_set(data, source)
        sector = _sector(data["sector"], source)
        k = gs.dim
        P = data["P"]
        if not isinstance(P, list) or len(P) != k or any(
                not isinstance(r, list) or len(r) != k for r in P):
            raise CertificateError(f"{source}: P must be a {k} x {k} list of lists for "
                                   f"{gs.n} agents")
        Pq = tuple(tuple(exact_rational(v, f"P[{i + 1}][{j + 1}]", source)
                         for j, v in enumerate(row)) for i, row in enumerate(P))
        mults = data["multipliers"]
        ct = dt = None
        if mults is not None:
            if not isinstance(mults, dict):
                raise CertificateError(f"{source}: multipliers must be an object per graph")
            unknown = sorted(set(mults) - set(gs.graph_names))
            if unknown:
                raise CertificateError(f"{source}: multipliers for unknown graph(s) "
                                       f"{', '.join(unknown)}")
            cts, dts = [], []
            for ef in edge_forms(gs):
                entry = mults.get(ef.graph)
                if not isinstance(entry, dict):
                    raise CertificateError(f"{source}: no multipliers for graph {ef.graph!r}")
                edges = [tuple(e) if isinstance(e, list) else e for e in entry.get("edges", [])]
                expected = ef.pair_labels(gs.nodes)
                if edges != expected:
                    raise CertificateError(
                        f"{source}: graph {ef.graph!r}: the multipliers' edges "
                        f"{edges} do not match the graph's edge pairs {expected}")
                where = f"multipliers[{ef.graph!r}]"
                cts.append(_rat_list(entry.get("CT"), f"{where}.CT", source))
                dts.append(_rat_list(entry.get("DT"), f"{where}.DT", source))
            ct, dt = tuple(cts), tuple(dts)
        prov = data.get("provenance") or {}
        rat = exact_rational
        return cls(gs, sector, rat(data["h"], "h", source), rat(data["rho_c"], "rho_c", source),
                   rat(data["kappa"], "kappa", source), Pq, ct, dt,
                   method=str(prov.get("method", "")), created=str(prov.get("created", "")))

    def __str__(self) -> str:
        return (f"Sector certificate for {self.graph_set.name!r}, sector {self.sector}: "
                f"h = {fraction_str(self.h)}, rho_c = {fraction_str(self.rho_c)}, "
                f"kappa = {fraction_str(self.kappa)} ({self.method})")


# ---------------------------------------------------------------------------- counterexamples
def scale_cycle(cycle: Sequence[tuple], factor: Fraction) -> tuple[tuple, ...]:
    """The cycle with every CT duration multiplied by ``factor`` (DT steps unchanged).

    A CT step of the gain-``gamma`` protocol, ``expm(-gamma L tau)``, is the linear step of
    duration ``gamma tau``: ``scale_cycle(cycle, gamma)`` maps the one to the other.

    Examples
    --------
    >>> scale_cycle([("DT", "G1"), ("CT", "G2", Fraction(1, 2))], Fraction(2))
    (('DT', 'G1'), ('CT', 'G2', Fraction(1, 1)))
    """
    return tuple(s if s[0] == "DT" else ("CT", s[1], Fraction(s[2]) * factor) for s in cycle)


@dataclass(frozen=True)
class SectorCounterexample(JSONFile):
    """A linear coupling in the sector and a switching cycle along which it does not converge:
    the claim "consensus for every f in the sector at h" is false.

    Attributes
    ----------
    graph_set : GraphSet
    sector : Sector
    gain : Fraction
        ``gamma`` with ``gamma1 <= gamma <= gamma2``: ``f(z) = gamma z`` is in the class.
    h : Fraction
    cycle : tuple of tuple
        Steps of the gain-``gamma`` protocol: ``("DT", g)`` is ``x+ = (I - gamma h L_g) x``,
        ``("CT", g, tau)`` is ``expm(-gamma L_g tau)``.
    evidence : CycleCheck
        The rigorous check of the linear cycle at ``gamma h`` (durations ``gamma tau``).

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("paper-example-2")
    >>> r = lmicons.max_certified_h(gs, sector=lmicons.Sector("1/2", 1))
    >>> cex = r.counterexample
    >>> cex.gain, cex.check().valid, float(cex.h) > r.h_lo
    (Fraction(1, 1), True, True)
    """

    graph_set: GraphSet
    sector: Sector
    gain: Fraction
    h: Fraction
    cycle: tuple[tuple, ...]
    evidence: CycleCheck = field(repr=False)

    @property
    def linear_h(self) -> Fraction:
        """``gamma h``: the linear protocol's sampling period with the same DT maps."""
        return self.gain * self.h

    def linear_cycle(self) -> tuple[tuple, ...]:
        """The cycle of the linear protocol (CT durations ``gamma tau``)."""
        return scale_cycle(self.cycle, self.gain)

    def check(self) -> CycleCheck:
        """Re-prove it: the gain lies in the sector, and the linear cycle at ``gamma h`` does
        not converge (:func:`lmicons.counterexamples.cycles.check_cycle`, exact / ball
        arithmetic)."""
        why = single_integrator_problem(self.graph_set, "sector counterexample")
        if why:
            return CycleCheck(False, why, 0.0, 0.0, "none")
        if not self.sector.gamma1 <= self.gain <= self.sector.gamma2:
            return CycleCheck(False, f"the gain {fraction_str(self.gain)} is outside the sector "
                              f"{self.sector}: f(z) = gain z is not in the class", 0.0, 0.0,
                              "none")
        c = check_cycle(self.graph_set, self.linear_h, self.linear_cycle())
        return CycleCheck(c.valid, f"with f(z) = {linear_text(self.gain)} (in the sector): "
                          + c.reason, c.rho_lower, c.rho, c.method, c.seconds)

    @property
    def claim(self) -> str:
        """The statement this counterexample proves, in words."""
        gs = self.graph_set
        g = fraction_str(self.gain)
        return (f"The protocol on graph set {gs.name!r} does NOT reach consensus under arbitrary "
                f"switching at h = {fraction_str(self.h)} for every f in the sector "
                f"{self.sector}: f(z) = {linear_text(self.gain)} is in the class, and with it "
                f"the cycle {cycle_str(self.cycle)} repeated forever has a transition matrix with "
                f"spectral radius >= 1 (the linear protocol's cycle at h = "
                f"{fraction_str(self.linear_h)}, CT durations times {g}).")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (exact strings)."""
        return {
            "format": SECTOR_COUNTEREXAMPLE_FORMAT, "claim": self.claim,
            "sector": self.sector.to_dict(), "gain": fraction_str(self.gain),
            "h": fraction_str(self.h), "cycle": [step_to_list(s) for s in self.cycle],
            "cycle_text": cycle_str(self.cycle),
            "basis": "f(z) = gain z; DT step x+ = (I - gain h L_g) x, CT step "
                     "x(t + tau) = expm(-gain L_g tau) x; checked as the linear cycle at "
                     "gain h with durations gain tau (T = A_k ... A_1 on y_i = x_i - x_n)",
            "evidence": self.evidence.to_dict(),
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"lmicons": VERSION, "created": now()},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "sector counterexample"
                  ) -> SectorCounterexample:
        """Read it from its JSON dictionary; the evidence is recomputed by checking it."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("sector", "gain", "h", "cycle", "graph_set") if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != SECTOR_COUNTEREXAMPLE_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {SECTOR_COUNTEREXAMPLE_FORMAT!r})")
        gs = _graph_set(data, source)
        sector = _sector(data["sector"], source)
        gain = exact_rational(data["gain"], "gain", source)
        h = exact_rational(data["h"], "h", source)
        if h <= 0 or gain <= 0:
            raise CertificateError(f"{source}: h and gain must be > 0")
        if not isinstance(data["cycle"], list):
            raise CertificateError(f"{source}: cycle must be a list of steps such as "
                                   f"[\"DT\", \"G1\"]")
        try:
            cycle = parse_cycle(gs, [tuple(s) if isinstance(s, list) else s
                                     for s in data["cycle"]])
        except ArgumentError as exc:
            raise CertificateError(f"{source}: {exc}") from None
        obj = cls(gs, sector, gain, h, cycle, CycleCheck(False, "not checked", 0.0, 0.0, "none"))
        return cls(gs, sector, gain, h, cycle, obj.check())

    def __str__(self) -> str:
        return (f"Sector counterexample for {self.graph_set.name!r}, sector {self.sector}, at "
                f"h = {fraction_str(self.h)}: f(z) = {linear_text(self.gain)} along "
                f"{cycle_str(self.cycle)} ({self.evidence.method})")
