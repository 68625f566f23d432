"""The CQLF families of the level search: ``h``, ``rho_c``, ``kappa``, ``alpha`` and a claim.

Each is a :class:`lmicons.search.engine.Family` over the common quadratic Lyapunov conditions of
:mod:`lmicons.solvers.lmi` (Clarabel) or :mod:`lmicons.solvers.firstorder` (the same ``solve()``
seam at large ``n``): a candidate is one matrix ``P``, its own level comes from generalized
eigenvalues (:func:`lmicons.search.candidates.own_h`, :func:`lmicons.search.candidates.own_rates`),
its problem takes the scaled Dinkelbach normalizers, it is rounded to 52 bits in the rational basis
and proved by
:func:`lmicons.proofs.verify.verify_lmis`, and the ``h`` family's infeasible solves give dual bounds
(:func:`lmicons.search.dualproof.dual_h_bound`).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np

from ..model.graphs import GraphSet
from ..proofs.exact import round_down
from ..proofs.jsonio import now
from ..proofs.quadratic import Certificate
from ..proofs.verify import CheckResult, verify_lmis
from .candidates import own_h, own_rates
from .dualproof import dual_h_bound
from .engine import Family, dt_exponent, kappa_up
from .family import kappa_shown

__all__ = ["CQLFFamily", "HFamily", "RateFamily", "RhoFamily", "KappaFamily", "AlphaFamily",
           "ClaimFamily"]


class CQLFFamily(Family):
    """A family of CQLF conditions: one matrix ``P``, proved by
    :func:`lmicons.proofs.verify.verify_lmis` as a :class:`lmicons.Certificate`."""

    def verify(self, gs: GraphSet, h: Fraction, rho: Fraction, kappa: Fraction,
               exact: Any) -> CheckResult:
        return verify_lmis(gs, h, rho, kappa, exact)

    def make_certificate(self, gs: GraphSet, h: Fraction, rho: Fraction, kappa: Fraction,
                         exact: Any, method: str) -> Certificate:
        return Certificate(gs, h, rho, kappa, tuple(tuple(r) for r in exact), method=method,
                           created=now())


class HFamily(CQLFFamily):
    """The largest ``h`` (consensus, rates 0); the upper end ``h_nec``."""

    name = "h"
    limit_basis = "h_nec"

    def value(self, P: np.ndarray) -> float:
        return own_h(P, self.lbars)

    def levels(self, theta: float) -> dict[str, float]:
        return {"h": theta, "rho": 0.0, "kappa": 1.0}

    def dlevels(self, theta: float) -> dict[str, float]:
        return {"h": 1.0}

    def exact_levels(self, theta, P, slack):
        return round_down(theta * (1 - slack)), Fraction(0), Fraction(1)

    def dual_bound(self, out: Any) -> float | None:
        """The dual bound of a solve: no CQLF at any ``h > h_D`` (see :func:`dual_h_bound`)."""
        return None if out.dt_duals is None else dual_h_bound(out.dt_duals, self.lbars)


class RateFamily(CQLFFamily):
    def __init__(self, *args, h: Fraction, **kw) -> None:
        super().__init__(*args, **kw)
        self.h_exact = h
        self.h = float(h)

    def rates(self, P: np.ndarray) -> tuple[float, float]:
        return own_rates(P, self.lbars, self.h)


class RhoFamily(RateFamily):
    """Best CT rate with consensus (kappa = 1) at fixed h."""

    name = "rho_c"
    limit_basis = "mode-wise limit"

    def value(self, P):
        if not own_h(P, self.lbars) > self.h:
            return -math.inf
        return self.rates(P)[0]

    def levels(self, theta):
        return {"h": self.h, "rho": theta, "kappa": 1.0}

    def dlevels(self, theta):
        return {"rho": 1.0}

    def exact_levels(self, theta, P, slack):
        return self.h_exact, max(Fraction(0), round_down(theta * (1 - slack))), Fraction(1)

    def level_of(self, h, rho, kappa):
        return float(rho)


class KappaFamily(RateFamily):
    """Best (smallest) DT factor at fixed h, searched as the DT decay exponent
    ``theta = -ln(kappa) / 2`` so that ``rtol`` is relative to the contraction, not to
    ``kappa`` (which is close to 1 for small h)."""

    name = "kappa"
    limit_basis = "mode-wise limit"

    def value(self, P):
        rho, kap = self.rates(P)
        return dt_exponent(kap)

    def levels(self, theta):
        return {"h": self.h, "rho": 0.0, "kappa": math.exp(-2 * theta)}

    def dlevels(self, theta):
        return {"c": -2.0 * math.exp(-2 * theta) / self.h}

    def exact_levels(self, theta, P, slack):
        return self.h_exact, Fraction(0), kappa_up(math.exp(-2 * theta), slack)

    def level_of(self, h, rho, kappa):
        return dt_exponent(float(kappa))

    decreasing = True

    def show(self, theta):
        return kappa_shown(theta)


class AlphaFamily(RateFamily):
    """Best combined rate alpha = min(rho_c, -ln(kappa)/2) of one P at fixed h."""

    name = "alpha"
    limit_basis = "mode-wise limit"

    def value(self, P):
        rho, kap = self.rates(P)
        if not rho > 0:
            return -math.inf
        return min(rho, dt_exponent(kap))

    def levels(self, theta):
        return {"h": self.h, "rho": theta, "kappa": math.exp(-2 * theta)}

    def dlevels(self, theta):
        return {"rho": 1.0, "c": -2.0 * math.exp(-2 * theta) / self.h}

    def exact_levels(self, theta, P, slack):
        rho, kap = self.rates(P)
        return (self.h_exact, max(Fraction(0), round_down(rho * (1 - slack))),
                kappa_up(kap, slack))

    def level_of(self, h, rho, kappa):
        return min(float(rho), dt_exponent(float(kappa)))


class ClaimFamily(CQLFFamily):
    """The claim ``(h, rho_c, kappa)`` as a level: ``theta = 1`` is the claim, ``theta`` scales
    it (``rho = theta rho_c``, ``kappa^theta``) at fixed ``h``. A ``P``'s own level is the
    largest ``theta`` it certifies."""

    name = "claim"
    limit_basis = "claim"

    def __init__(self, *args, h: float, rho: float, kappa: float, **kw) -> None:
        super().__init__(*args, **kw)
        self.h, self.rho, self.kappa = h, rho, kappa

    def value(self, P: np.ndarray) -> float:
        if not own_h(P, self.lbars) > self.h:
            return -math.inf
        rho_P, kap_P = own_rates(P, self.lbars, self.h)
        out = math.inf
        if self.rho > 0:
            out = min(out, rho_P / self.rho)
        if self.kappa < 1:
            out = min(out, math.log(kap_P) / math.log(self.kappa) if 0 < kap_P < 1
                      else (math.inf if kap_P <= 0 else -math.inf))
        return out

    def levels(self, theta: float) -> dict[str, float]:
        return {"h": self.h, "rho": theta * self.rho, "kappa": self.kappa ** theta}

    def dlevels(self, theta: float) -> dict[str, float]:
        return {"rho": self.rho,
                "c": self.kappa ** theta * math.log(self.kappa) / self.h if self.kappa < 1
                else 0.0}
