"""Exact re-check of a certificate: every LMI proved positive definite over the rationals.

This module uses no solver and no floating point for its decisions. Given a graph set (exact
weights), rationals ``h > 0``, ``rho_c >= 0``, ``0 < kappa <= 1`` and a rational symmetric
``P`` in the basis ``y_i = x_i - x_n`` it forms, exactly,

* ``P``,
* for every graph ``s``: ``Lrat_s^T P + P Lrat_s - 2 rho_c P`` (CT),
* for every graph ``s``: ``kappa P - A_s^T P A_s`` with ``A_s = I - h Lrat_s`` (DT),

and proves each positive definite with :func:`lmicons.exact.is_positive_definite`.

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

from .exact import fmpq_matrix, identity, is_positive_definite
from .graphs import GraphSet
from .subspace import rational_reduced

__all__ = ["CheckResult", "LMICheck", "verify_lmis"]


@dataclass(frozen=True)
class LMICheck:
    """One exactly checked matrix inequality.

    Attributes
    ----------
    name : str
        ``"P > 0"``, ``"CT <graph>"`` or ``"DT <graph>"``.
    positive_definite : bool
    method : str
        How it was decided (see :class:`lmicons.exact.PDCheck`).

    Examples
    --------
    >>> from lmicons.subspace import identity_rational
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
    >>> from lmicons.subspace import identity_rational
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
    >>> from lmicons.subspace import identity_rational
    >>> gs = GraphSet.example("path-3")
    >>> P = identity_rational(3)
    >>> verify_lmis(gs, Fraction(6, 10), Fraction(0), Fraction(65, 100), P).valid
    True
    >>> r = verify_lmis(gs, Fraction(6, 10), Fraction(0), Fraction(16, 100), P)
    >>> r.valid, r.reason
    (False, 'DT P3: kappa P - A^T P A is not positive definite (leading-minors)')

    Notes
    -----
    ``2m + 1`` exact positive-definiteness tests of size ``n - 1``, each O(n^3) in FLINT.
    """
    t0 = time.perf_counter()
    h, rho_c, kappa = Fraction(h), Fraction(rho_c), Fraction(kappa)
    k = gs.n - 1
    if h <= 0:
        return CheckResult(False, f"h = {h} is not > 0")
    if rho_c < 0:
        return CheckResult(False, f"rho_c = {rho_c} is negative")
    if not (0 < kappa <= 1):
        return CheckResult(False, f"kappa = {kappa} is not in (0, 1]")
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
    for name, Lr in zip(gs.graph_names, rational_reduced(gs), strict=True):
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
    return CheckResult(True, f"all {len(checks)} matrix inequalities proved positive definite "
                             "over the rationals", tuple(checks), seconds)
