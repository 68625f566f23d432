"""Exact re-check of a certificate: every LMI proved positive definite over the rationals.

This module uses no solver and no floating point for its decisions. Given a graph set (exact
weights), rationals ``h > 0``, ``rho_c >= 0``, ``0 < kappa <= 1`` and a rational symmetric
``P`` in the basis ``y_i = x_i - x_n`` it forms, exactly,

* ``P``,
* for every graph ``s``: ``Lrat_s^T P + P Lrat_s - 2 rho_c P`` (CT),
* for every graph ``s``: ``kappa P - A_s^T P A_s`` with ``A_s = I - h Lrat_s`` (DT),

and proves each positive definite with :func:`lmicons.proofs.exact.is_positive_definite`.

What a valid check proves: along every switching signal, ``V = y^T P y`` decays at least like
``exp(-2 rho_c t_c) kappa^{t_d}``, so the agents reach consensus under arbitrary switching at
``h``; with ``rho_c = 0, kappa = 1`` the same ``P`` also proves it for every ``h' in (0, h]``
(since ``P - A^T P A = h (F - h G)`` with ``G = Lrat^T P Lrat >= 0``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import flint

from ..model.graphs import GraphSet
from ..model.subspace import ball_dt_maps, rational_reduced
from .exact import fmpq_matrix, identity, is_positive_definite
from .exact_linalg import ball_positive_definite
from .scope import level_problem

__all__ = ["CheckResult", "LMICheck", "level_error", "verify_lmis", "verify_no_cqlf"]


@dataclass(frozen=True)
class LMICheck:
    """One exactly checked matrix inequality.

    Attributes
    ----------
    name : str
        ``"P > 0"``, ``"CT <graph>"`` or ``"DT <graph>"``.
    positive_definite : bool
    method : str
        How it was decided (see :class:`lmicons.proofs.exact.PDCheck`).

    Examples
    --------
    >>> from lmicons.model.subspace import identity_rational
    >>> r = verify_lmis(GraphSet.example("path-3"), Fraction(3, 5), Fraction(0), Fraction(1),
    ...                 identity_rational(3))
    >>> [(c.name, c.positive_definite) for c in r.checks]
    [('P > 0', True), ('CT P3', True), ('DT P3', True)]
    """

    name: str
    positive_definite: bool
    method: str

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "positive_definite": self.positive_definite,
                "method": self.method}


@dataclass(frozen=True)
class CheckResult:
    """Outcome of an exact check. Truthy iff valid.

    Attributes
    ----------
    valid : bool
    reason : str
        Which inequality failed, or what was proved.
    checks : tuple of LMICheck
    seconds : float

    Examples
    --------
    >>> from lmicons.model.subspace import identity_rational
    >>> r = verify_lmis(GraphSet.example("path-3"), Fraction(3, 5), Fraction(0), Fraction(1),
    ...                 identity_rational(3))
    >>> bool(r), len(r.checks)
    (True, 3)
    >>> print(r.reason)
    all 3 matrix inequalities proved positive definite over the rationals
    """

    valid: bool
    reason: str
    checks: tuple[LMICheck, ...] = ()
    seconds: float = 0.0

    def __bool__(self) -> bool:
        return self.valid

    def to_dict(self) -> dict[str, Any]:
        return {"valid": self.valid, "reason": self.reason,
                "checks": [c.to_dict() for c in self.checks], "seconds": self.seconds}

    def __str__(self) -> str:
        head = "VALID" if self.valid else "INVALID"
        lines = [f"{head}: {self.reason}"]
        for c in self.checks:
            mark = "ok " if c.positive_definite else "FAIL"
            lines.append(f"  [{mark}] {c.name:<24} ({c.method})")
        return "\n".join(lines)


def level_error(h: Fraction, rho_c: Fraction, kappa: Fraction,
                gs: GraphSet | None = None) -> str | None:
    """Why ``(h, rho_c, kappa)`` is not a level any certificate can claim, or None.

    Shared by every exact verifier: ``h > 0``, ``rho_c >= 0``, ``0 < kappa <= 1``; with the
    graph set, also the model's own rule (:func:`lmicons.proofs.scope.level_problem`: a
    pointwise family is bound to one ``h``, and has no CT mode to carry a rate).

    Examples
    --------
    >>> level_error(Fraction(1, 2), Fraction(0), Fraction(1)) is None
    True
    >>> level_error(Fraction(1, 2), Fraction(0), Fraction(3, 2))
    'kappa = 3/2 is not in (0, 1]'
    """
    if h <= 0:
        return f"h = {h} is not > 0"
    if rho_c < 0:
        return f"rho_c = {rho_c} is negative"
    if not (0 < kappa <= 1):
        return f"kappa = {kappa} is not in (0, 1]"
    if gs is not None:
        if gs.pointwise and rho_c > 0:
            return "a sampled-data (ZOH) model has no CT mode: it claims no CT rate"
        return level_problem(gs, h)
    return None


def _q(x: Fraction) -> flint.fmpq:
    return flint.fmpq(x.numerator, x.denominator)


def verify_lmis(
    gs: GraphSet,
    h: Fraction,
    rho_c: Fraction,
    kappa: Fraction,
    P: Sequence[Sequence[Fraction]] | flint.fmpq_mat,
) -> CheckResult:
    """Prove (or refute) exactly that ``P`` is a CQLF certificate for ``gs`` at ``h``.

    Parameters
    ----------
    gs : GraphSet
        Exact weights are used.
    h, rho_c, kappa : Fraction
        ``h > 0``, ``rho_c >= 0``, ``0 < kappa <= 1``.
    P : (n-1) x (n-1) rationals or fmpq_mat
        In the basis ``y_i = x_i - x_n``.

    Returns
    -------
    CheckResult
        Valid iff ``P`` is symmetric and every LMI is positive definite.

    Examples
    --------
    >>> from lmicons.model.subspace import identity_rational
    >>> gs = GraphSet.example("path-3")
    >>> P = identity_rational(3)
    >>> verify_lmis(gs, Fraction(6, 10), Fraction(0), Fraction(65, 100), P).valid
    True
    >>> r = verify_lmis(gs, Fraction(6, 10), Fraction(0), Fraction(16, 100), P)
    >>> r.valid, r.reason
    (False, 'DT P3: kappa P - A^T P A is not positive definite (negative-direction)')

    Notes
    -----
    ``2m + 1`` exact positive-definiteness tests of size ``n - 1``, each O(n^3) in FLINT.
    """
    t0 = time.perf_counter()
    h, rho_c, kappa = Fraction(h), Fraction(rho_c), Fraction(kappa)
    k = gs.dim
    bad_level = level_error(h, rho_c, kappa, gs)
    if bad_level:
        return CheckResult(False, bad_level)
    Pm = P if isinstance(P, flint.fmpq_mat) else fmpq_matrix(P)
    if Pm.nrows() != k or Pm.ncols() != k:
        return CheckResult(False, f"P is {Pm.nrows()} x {Pm.ncols()}, expected {k} x {k} "
                                  f"for {gs.n} agents")
    if Pm != Pm.transpose():
        return CheckResult(False, "P is not symmetric")
    checks: list[LMICheck] = []
    r = is_positive_definite(Pm)
    checks.append(LMICheck("P > 0", r.positive_definite, r.method))
    eye = identity(k)
    hq, rq, kq = _q(h), _q(rho_c), _q(kappa)
    if gs.enclosed:
        # sampled-data maps enclosed in balls (no CT mode): every map in the ball decreases V
        for name, A in zip(gs.graph_names, ball_dt_maps(gs, h), strict=True):
            with flint.ctx.workprec(192):
                Pb = flint.arb_mat(Pm)
                ok, how = ball_positive_definite(flint.arb_mat(kq * Pm) - A.transpose() * Pb * A)
            checks.append(LMICheck(f"DT {name}", ok, how))
    exact = () if gs.enclosed else tuple(zip(gs.graph_names, rational_reduced(gs), strict=True))
    for name, Lr in exact:
        ct = Lr.transpose() * Pm + Pm * Lr - (2 * rq) * Pm
        r = is_positive_definite(ct)
        checks.append(LMICheck(f"CT {name}", r.positive_definite, r.method))
        A = eye - hq * Lr
        dt = kq * Pm - A.transpose() * Pm * A
        r = is_positive_definite(dt)
        checks.append(LMICheck(f"DT {name}", r.positive_definite, r.method))
    seconds = time.perf_counter() - t0
    failed = [c for c in checks if not c.positive_definite]
    if failed:
        c = failed[0]
        what = {"P": "P", "CT": "Lrat^T P + P Lrat - 2 rho_c P",
                "DT": "kappa P - A^T P A"}[c.name.split()[0]]
        more = f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""
        label = "P" if c.name == "P > 0" else c.name
        return CheckResult(False, f"{label}: {what} is not positive definite ({c.method}){more}",
                           tuple(checks), seconds)
    where = ("over the rationals" if not gs.enclosed else
             "(P over the rationals; every sampled-data map in its ball, in ball arithmetic)")
    return CheckResult(True, f"all {len(checks)} matrix inequalities proved positive definite "
                             f"{where}", tuple(checks), seconds)


def verify_no_cqlf(
    gs: GraphSet,
    h: Fraction,
    Z: Sequence[Sequence[Sequence[Fraction]]],
) -> CheckResult:
    """Prove exactly that no common quadratic Lyapunov function exists at any ``h' >= h``.

    The certificate is a family of positive semidefinite ``Z_s = V_s V_s^T`` (one per graph,
    in the rational basis, given by the rational factors ``V_s``) with

        C(h) = sum_s (Lrat_s Z_s + Z_s Lrat_s^T) - h sum_s Lrat_s Z_s Lrat_s^T  <  0.

    Then for every ``P >= 0, P != 0``: ``sum_s <Z_s, F_s(P) - h G_s(P)> = <C(h), P> < 0``
    (``F_s(P) = Lrat_s^T P + P Lrat_s``, ``G_s(P) = Lrat_s^T P Lrat_s``), so some DT LMI
    ``F_s(P) - h G_s(P) >= 0`` fails; and ``C(h') <= C(h)`` for ``h' >= h``. This is the
    dual (Farkas) side of the CQLF problem: it bounds what the CQLF method can certify, not
    consensus itself. (The strict ``C(h) < 0`` asked for here is sufficient; near ``h_nec``
    of a single graph only a singular ``Z`` with ``C(h) <= 0`` exists, and this check then
    fails: the bound there is ``h_nec`` itself.)

    Parameters
    ----------
    gs : GraphSet
    h : Fraction
        ``h > 0``.
    Z : sequence of (n-1) x r rational matrices
        The factors ``V_s``, one per graph (``Z_s = V_s V_s^T`` is PSD by construction).

    Returns
    -------
    CheckResult
        Valid iff ``-C(h)`` is positive definite (exact test).

    Examples
    --------
    >>> gs = GraphSet.example("path-3")
    >>> V = [[[Fraction(1), Fraction(0)], [Fraction(0), Fraction(1)]]]   # Z = I
    >>> verify_no_cqlf(gs, Fraction(21, 10), V).valid     # C(h) < 0 from h = 2.0787 on
    True
    >>> verify_no_cqlf(gs, Fraction(1), V).valid          # (h_nec = 2/3 needs a singular Z)
    False

    Notes
    -----
    One exact positive-definiteness test of size ``n - 1`` after O(m n^3) exact products.
    """
    t0 = time.perf_counter()
    h = Fraction(h)
    k = gs.dim
    if h <= 0:
        return CheckResult(False, f"h = {h} is not > 0")
    if len(Z) != gs.m:
        return CheckResult(False, f"{len(Z)} dual factors for {gs.m} graphs")
    hq = _q(h)
    C = flint.fmpq_mat(k, k)
    for name, Lr, V in zip(gs.graph_names, rational_reduced(gs), Z, strict=True):
        if len(V) != k or any(len(r) != len(V[0]) for r in V):
            return CheckResult(False, f"dual factor of graph {name} is not {k} x r")
        Vm = fmpq_matrix(V) if len(V[0]) else flint.fmpq_mat(k, 0)
        Zs = Vm * Vm.transpose()
        LZ = Lr * Zs
        C = C + LZ + LZ.transpose() - hq * (LZ * Lr.transpose())
    r = is_positive_definite(-C)
    check = LMICheck("-C(h) > 0", r.positive_definite, r.method)
    seconds = time.perf_counter() - t0
    if not r.positive_definite:
        return CheckResult(False, f"-C(h) is not positive definite ({r.method})", (check,),
                           seconds)
    return CheckResult(True, f"no CQLF exists for h >= {h}: -C(h) proved positive definite "
                             "over the rationals", (check,), seconds)
