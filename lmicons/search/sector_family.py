"""The S-procedure families of the level search: ``h``, ``rho_c``, the DT exponent, ``alpha``.

Each is a :class:`lmicons.search.engine.Family` over the S-procedure margin problem of
:mod:`lmicons.solvers.sector_lmi` (declared once, solved through
:func:`lmicons.solvers.lmi.solve_sdp`) for a sector ``[gamma1, gamma2]`` with ``gamma1 < gamma2``. A
candidate is ``P`` with its CT and DT multipliers (``Candidate.data = (lams, mus)``); its own level
comes from
:func:`lmicons.solvers.sector_lmi.own_h` / :func:`lmicons.solvers.sector_lmi.own_rates`; it is
rounded to 52-bit dyadic rationals at the claim (the DT multipliers scale with ``h``) and proved by
:func:`lmicons.proofs.sector.verify_sector_lmis` (``SectorCertificate.check``).

The problem takes no Dinkelbach normalizer and its margin says little about the distance to
the limit, so the engine takes plain midpoint bracket steps after a probe near the limit (the
feasible set of each level is an interval).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np

from ..model.bounds import analytic_bounds
from ..model.graphs import GraphSet
from ..model.sector import Sector
from ..model.subspace import orth_to_rational
from ..proofs.exact import dyadic_symmetric_matrix, round_down
from ..proofs.jsonio import now
from ..proofs.sector import SectorCertificate
from ..proofs.verify import CheckResult
from ..solvers.sector_lmi import SectorOutcome, SectorProblem, own_h
from .candidates import Candidate
from .engine import Family

__all__ = ["SDP_LABEL", "SectorFamily", "h_family", "sdp_candidate", "rational_certificate"]

SDP_LABEL = "S-procedure SDP (Clarabel, cvxpy)"


def sdp_candidate(out: SectorOutcome, level: float | None = None) -> Candidate:
    """The candidate of an S-procedure solve: ``P`` and its multipliers."""
    return Candidate(SDP_LABEL, out.P, level=level,
                     data=(out.ct_multipliers, out.dt_multipliers))


def _dyadic(v: np.ndarray, bits: int = 52) -> tuple[Fraction, ...]:
    """Nonnegative rationals ``k / 2^e`` (one exponent per vector, ``bits`` bits for the
    largest entry)."""
    v = np.clip(np.asarray(v, dtype=float), 0.0, None)
    big = float(np.max(v)) if v.size else 0.0
    if big == 0.0 or not math.isfinite(big):
        return tuple(Fraction(0) for _ in v)
    e = bits - 1 - math.frexp(big)[1]
    d = Fraction(2) ** e
    return tuple(Fraction(round(math.ldexp(float(x), e))) / d for x in v)


def rational_certificate(gs: GraphSet, sector: Sector, cand: Candidate, h: Fraction,
                         rho_c: Fraction, kappa: Fraction) -> SectorCertificate:
    """Round a candidate to an exact certificate at ``(h, rho_c, kappa)`` (not checked)."""
    lams, mus = cand.data
    P = tuple(tuple(r) for r in dyadic_symmetric_matrix(orth_to_rational(cand.P), bits=52))
    assert mus is not None
    mq = tuple(_dyadic(m) for m in mus)
    dt = tuple(tuple(h * v for v in m) for m in mq)
    ct = mq if lams is None else tuple(_dyadic(m) for m in lams)
    return SectorCertificate(gs, sector, h, rho_c, kappa, P, ct, dt, method=cand.label,
                             created=now())


class SectorFamily(Family):
    """One level of the S-procedure conditions for a sector.

    Parameters
    ----------
    gs : GraphSet
    sector : Sector
        ``gamma1 < gamma2``.
    problem : SectorProblem
        The margin problem (with CT blocks for a CT rate).
    name : str
        ``"h"``, ``"rho_c"``, ``"kappa"`` (the DT exponent ``-ln(kappa)/2``) or ``"alpha"``.
    levels : callable
        ``theta -> keyword levels`` of :meth:`SectorProblem.solve` (``h``, ``rho``,
        ``kappa``).
    own : callable
        ``candidate -> the level it certifies``.
    claim : callable
        ``(candidate, theta, slack) -> (h, rho_c, kappa)``: the rational claim of a candidate
        at level ``theta`` backed off by ``slack``.
    level_of : callable
        ``(h, rho_c, kappa) -> level``.
    limit : float
        The upper end (``h_nec / gamma2`` or a mode-wise rate limit).
    """

    dinkelbach = False
    secant = False

    def __init__(self, gs: GraphSet, sector: Sector, problem: SectorProblem, name: str,
                 levels: Callable[[float], dict[str, float]],
                 own: Callable[[Candidate], float],
                 claim: Callable[[Candidate, float, float], tuple[Fraction, Fraction, Fraction]],
                 level_of: Callable[[Fraction, Fraction, Fraction], float],
                 limit: float, limit_basis: str = "limit") -> None:
        super().__init__(gs, [], lambda: problem, limit=limit, base=0.0)
        self.sector, self.name, self.limit_basis = sector, name, limit_basis
        self._levels, self._own, self._claim, self._level_of = levels, own, claim, level_of

    @property
    def claims_h(self) -> bool:
        return False

    @property
    def label(self) -> str:
        return SDP_LABEL

    def solve(self, theta: float, *, center: np.ndarray | None = None, coarse: bool = False,
              p_margin: bool = True, max_calls: int = 2) -> SectorOutcome:
        return self.problem.solve(self.sector, max_calls=max_calls, **self._levels(theta))

    def candidate(self, out: SectorOutcome, theta: float) -> Candidate:
        return sdp_candidate(out, theta)

    def own_level(self, cand: Candidate, near: float | None = None) -> float:
        return self._own(cand)

    def claim_at(self, theta: float, cand: Candidate, slack: float
                 ) -> tuple[Fraction, Fraction, Fraction]:
        return self._claim(cand, theta, slack)

    def level_of(self, h: Fraction, rho: Fraction, kappa: Fraction) -> float:
        return self._level_of(h, rho, kappa)

    def prove(self, gs: GraphSet, cand: Candidate, h: Fraction, rho: Fraction,
              kappa: Fraction, method: str) -> tuple[Any, CheckResult]:
        cert = rational_certificate(gs, self.sector, cand, h, rho, kappa)
        res = cert.check()
        return (cert if res.valid else None), res


def h_family(gs: GraphSet, sector: Sector, problem: SectorProblem) -> SectorFamily:
    """The ``h`` family (consensus, rates 0) up to ``h_nec / gamma2``."""
    limit = analytic_bounds(gs).h_nec / float(sector.gamma2)
    return SectorFamily(
        gs, sector, problem, "h", lambda th: {"h": th},
        lambda c: own_h(c.P, c.data[1], problem.orth, sector),
        lambda c, th, s: (round_down(th * (1 - s)), Fraction(0), Fraction(1)),
        lambda h, rho, kappa: float(h), limit, "h_nec/gamma2")
