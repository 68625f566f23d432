"""Families of certificates for the level search (:class:`lmicons.search.engine.Engine`).

A :class:`Family` maps a level ``theta`` (``h``, ``rho_c``, the DT exponent, ``alpha``, or a
claim) to conditions whose solutions are certificates; subclasses say what is specific to
their certificates (the solver model, the own level of a candidate, its rounding and exact
verifier, a dual bound) and the engine does the rest. :func:`dt_exponent` and
:func:`kappa_up` convert between a DT factor and the level it is searched as.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np

from ..model.graphs import GraphSet
from ..proofs.exact import round_up
from ..proofs.verify import CheckResult
from .candidates import Candidate

__all__ = ["Family", "dt_exponent", "kappa_up", "kappa_shown", "INFEASIBLE", "CONVERGED"]

#: A margin below this (after normalisation) is read as "infeasible at this level";
#: between it and +CONVERGED the solver's answer is treated as "at the boundary".
INFEASIBLE = -1e-8
CONVERGED = 1e-9


# ---------------------------------------------------------------------------- families
class Family:
    """A one-parameter family of conditions: maximise the level ``theta``.

    Subclasses say what is specific to their certificates; the engine does the rest.

    Parameters
    ----------
    gs : GraphSet
    lbars : list of numpy.ndarray
        The reduced generators (orthonormal basis).
    make_problem : callable
        Builds the solver model (declared once, lazily: a search that needs no solve builds
        none).
    limit : float
        An upper end of the level (``h_nec``, ``h_fals``, a mode-wise rate limit).
    base : float
        A level already certified: a candidate counts only above it.
    """

    name = ""
    limit_basis = "limit"
    #: Probe at the limit first only when the best candidate is within this relative gap of
    #: it (None: always). A probe far above every candidate rarely succeeds, and a solve of a
    #: large family (path-complete pieces) is expensive.
    probe_gap: float | None = None
    #: Whether the search opens with that probe at all (a family searched between two known
    #: levels starts at the midpoint instead).
    probe = True
    #: Whether the problem takes a Dinkelbach normalizer (``center=``, ``d_level=``): then the
    #: engine takes scaled Dinkelbach steps, otherwise bracket steps (midpoint, secant).
    dinkelbach = True
    #: Bracket steps: whether they take the secant of the margins (otherwise plain midpoints,
    #: for a margin that says little about the distance to the limit), and the name they are
    #: logged under (None: "bisect" and "secant").
    secant = True
    step_name: str | None = None
    #: Whether :meth:`show` decreases with the level (the DT factor ``kappa = exp(-2
    #: theta)``): the trace then shows the certified end as the upper end of the bracket.
    decreasing = False

    def __init__(self, gs: GraphSet, lbars: list[np.ndarray],
                 make_problem: Callable[[], Any], limit: float, base: float) -> None:
        self.gs, self.lbars = gs, lbars
        self._make = make_problem
        self._problem: Any = None
        self.limit, self.base = limit, base
        self._exact: dict[int, tuple[Candidate, Any]] = {}

    @property
    def problem(self) -> Any:
        if self._problem is None:
            self._problem = self._make()
        return self._problem

    @property
    def claims_h(self) -> bool:
        """Whether the level is ``h`` itself (an exact construction's ``claim_h`` then
        counts: it is proved where it was built)."""
        return self.name == "h"

    # -- solving at a level
    def solve(self, theta: float, *, center: np.ndarray | None = None, coarse: bool = False,
              p_margin: bool = True, max_calls: int = 2) -> Any:
        """One solve at level ``theta`` (an outcome with ``status``, ``margin``, ``P``,
        ``calls``, ``seconds`` and ``accurate``). Default: the problem's ``solve`` with the
        levels of :meth:`levels` and, for a Dinkelbach step, the centre and the derivatives
        :meth:`dlevels`."""
        return self.problem.solve(center=center, d_level=self.dlevels(theta),
                                  max_calls=max_calls, coarse=coarse, p_margin=p_margin,
                                  **self.levels(theta))

    @property
    def label(self) -> str:
        """What the candidates of a solve are called (their certificates' ``method``)."""
        return getattr(self.problem, "label", "SDP (Clarabel, cvxpy)")

    def candidate(self, out: Any, theta: float) -> Candidate:
        """The candidate of a solve at ``theta``."""
        return Candidate(self.label, out.P, level=theta)

    def value(self, P: np.ndarray) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def own_level(self, cand: Candidate, near: float | None = None) -> float:
        """The level a candidate certifies by itself; ``near`` is a level it was solved at (a
        hint for families whose own level is found by a local scan). Default:
        :meth:`value` of its ``P``."""
        return self.value(cand.P)

    def condition(self, P: np.ndarray) -> float:
        """Condition number that decides whether a candidate survives 52-bit rounding."""
        return float(np.linalg.cond(P))

    # -- rounding and the exact check
    def rational(self, cand: Candidate) -> Any:
        """The candidate rounded to exact rationals in the basis ``y_i = x_i - x_n``."""
        return cand.rational(self.gs)

    def verify(self, gs: GraphSet, h: Fraction, rho: Fraction, kappa: Fraction,
               exact: Any) -> CheckResult:  # pragma: no cover - abstract
        """The exact verifier of a rounded candidate at a rational claim."""
        raise NotImplementedError

    def make_certificate(self, gs: GraphSet, h: Fraction, rho: Fraction, kappa: Fraction,
                         exact: Any, method: str) -> Any:  # pragma: no cover - abstract
        """The certificate of a verified candidate."""
        raise NotImplementedError

    def prove(self, gs: GraphSet, cand: Candidate, h: Fraction, rho: Fraction,
              kappa: Fraction, method: str) -> tuple[Any, CheckResult]:
        """Round a candidate at the claim ``(h, rho, kappa)`` and prove it exactly.

        Returns ``(certificate or None, the check)``. Default: :meth:`rational` (once per
        candidate), :meth:`verify`, :meth:`make_certificate`; a family whose rounding depends
        on the claim (the Gram matrices of an SOS certificate) overrides this."""
        key = id(cand)
        if key not in self._exact:
            self._exact[key] = (cand, self.rational(cand))
        exact = self._exact[key][1]
        res = self.verify(gs, h, rho, kappa, exact)
        if not res.valid:
            return None, res
        return self.make_certificate(gs, h, rho, kappa, exact, method), res

    # -- the level
    def levels(self, theta: float) -> dict[str, float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def dlevels(self, theta: float) -> dict[str, float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def exact_levels(self, theta: float, P: np.ndarray, slack: float
                     ) -> tuple[Fraction, Fraction, Fraction]:  # pragma: no cover - abstract
        """The rational ``(h, rho_c, kappa)`` to prove for a candidate at level theta,
        backed off by a fraction ``slack`` in the safe direction."""
        raise NotImplementedError

    def claim_at(self, theta: float, cand: Candidate, slack: float
                 ) -> tuple[Fraction, Fraction, Fraction]:
        """The rational claim to prove for a candidate at level ``theta`` backed off by
        ``slack``. Default: :meth:`exact_levels` of its ``P``."""
        return self.exact_levels(theta, cand.P, slack)

    def level_of(self, h: Fraction, rho: Fraction, kappa: Fraction) -> float:
        """The level a rational claim stands for (for the trace)."""
        return float(h)

    def show(self, theta: float) -> float:
        """How a level is displayed in the trace (the DT factor shows kappa, not theta)."""
        return theta

    # -- bounds
    def upper_bound(self, out: Any, theta: float) -> float | None:
        """An upper bound on the level implied by one accurate solve at ``theta``, or None.

        The sign of the margin: clearly negative means no certificate of this family at
        ``theta`` (a solver claim, not a proof)."""
        return theta if out.margin is not None and out.margin < INFEASIBLE else None

    def dual_bound(self, out: Any) -> float | None:
        """A level above which the solve's dual variables rule out a certificate, or None."""
        return None


_MAX_EXPONENT = 50.0  # kappa = exp(-100): "zero" for a DT factor


def dt_exponent(kappa: float) -> float:
    """``-ln(kappa)/2`` (capped), or -inf when kappa >= 1 (no DT contraction).

    Examples
    --------
    >>> round(dt_exponent(0.64), 6), dt_exponent(1.0)
    (0.223144, -inf)
    """
    if not kappa < 1:
        return -math.inf
    if kappa <= math.exp(-2 * _MAX_EXPONENT):
        return _MAX_EXPONENT
    return -0.5 * math.log(kappa)


def kappa_shown(theta: float) -> float:
    """The DT factor ``exp(-2 theta)`` a DT exponent stands for, as the trace shows it: 1
    for ``-inf`` (no contraction, what :func:`dt_exponent` gives for ``kappa >= 1``), 0 for
    ``+inf``.

    Examples
    --------
    >>> kappa_shown(dt_exponent(0.64)), kappa_shown(-math.inf)
    (0.64, 1.0)
    """
    if math.isnan(theta) or theta == -math.inf:
        return 1.0
    return math.exp(-2 * theta) if theta > -350 else math.inf


def kappa_up(kappa: float, slack: float) -> Fraction:
    """A rational DT factor above ``kappa`` by a fraction ``slack`` of its exponent:
    ``kappa^(1 - slack)``, rounded up to 15 digits and capped at 1.

    Examples
    --------
    >>> kappa_up(0.25, 0.5)
    Fraction(1, 2)
    """
    k = max(kappa, math.exp(-2 * _MAX_EXPONENT)) ** (1 - slack)
    return min(Fraction(1), round_up(k, digits=15))
