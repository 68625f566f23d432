"""Polynomial (SOS) Lyapunov certificates: searches and exact rounding.

At one degree ``2 d`` (:class:`DegreeSetup`):

* :meth:`DegreeSetup.solve` - one SDP of :class:`lmicons.solvers.polylmi.PolynomialProblem`;
* the own level of a solve: the largest ``h`` (or rate) its ``P`` (with its Gram matrices'
  null parts, which stay valid at every level) still makes numerically positive: the jump of
  docs/DESIGN.md section 4, now by a scan, since the conditions are polynomial in ``h``;
* :meth:`DegreeSetup.exact` - the proof: ``P`` and every Gram matrix are moved to the rational
  basis ``y_i = x_i - x_n``, rounded to rationals, each Gram matrix is projected exactly onto
  the identity it must satisfy (:func:`lmicons.proofs.lift.project_gram`, Peyrl and Parrilo), and
  :func:`lmicons.proofs.polynomial.verify_polynomial` decides.

:func:`search_at_degree` (and :func:`max_h_at_degree`) searches the largest certified ``h``
(or rate) at one degree, from a level that
a lower degree already certified (``V^k`` is a degree-``2dk`` certificate, so the ladder never
goes down); :func:`certify_at_degree` decides one claim. Solver statuses other than
``optimal`` never bound the search, but their candidates still go to the exact check: only
the check decides.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import flint
import numpy as np

from ..model.graphs import GraphSet
from ..model.subspace import basis_matrix, orthonormal_reduced, rational_reduced
from ..proofs.exact import dyadic_symmetric_matrix, float_below, fmpq_matrix, identity, round_down
from ..proofs.jsonio import now
from ..proofs.lift import (
    gram_coefficients,
    lift,
    lift_derivation,
    lifted_size,
    monomials,
    project_gram,
)
from ..proofs.polynomial import (
    Condition,
    PolynomialCertificate,
    rational_basis_lift,
    verify_polynomial,
)
from ..proofs.verify import CheckResult
from ..results import SearchStep
from ..solvers.pcterms import largest_ok
from ..solvers.polylmi import PolynomialProblem, PolySolveOutcome
from ..solvers.work import Deadline
from .candidates import Candidate
from .engine import Engine, Family

__all__ = ["DegreeSetup", "DegreeSearch", "Level", "PolyFamily", "search_at_degree",
           "max_h_at_degree", "certify_at_degree", "degree_plan", "sector_degree"]

# a solve with a margin above this is a candidate
_FEASIBLE = 1e-9
# numerical positivity used by the own-level scan (scaled units, trace P = M)
_POSITIVE = 1e-10


def _frac(x: flint.fmpq) -> Fraction:
    return Fraction(int(x.p), int(x.q))


class DegreeSetup:
    """A graph set at one degree ``2 d``: the SDP, the basis change and the exact data.

    Parameters
    ----------
    gs : GraphSet
    d : int
        Half the degree, ``d >= 1``.
    form : {"sos", "plain"}

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> setup = DegreeSetup(GraphSet.example("directed-switching-pair"), 2)
    >>> setup.M, setup.problem.K
    (10, 35)
    """

    def __init__(self, gs: GraphSet, d: int, form: str = "sos") -> None:
        self.gs, self.d, self.form = gs, d, form
        self.N = gs.dim
        self.M = lifted_size(self.N, d)
        self._problem: PolynomialProblem | None = None
        self._T: np.ndarray | None = None
        self._D: list[flint.fmpq_mat] | None = None
        self.solves = 0

    @property
    def problem(self) -> PolynomialProblem:
        if self._problem is None:
            self._problem = PolynomialProblem(orthonormal_reduced(self.gs), self.gs.graph_names,
                                              self.d, ct=True, form=self.form)
        return self._problem

    def solve(self, h: float, rho: float = 0.0, kappa: float = 1.0, max_calls: int = 2
              ) -> PolySolveOutcome:
        out = self.problem.solve(h=h, rho=rho, kappa=kappa, max_calls=max_calls)
        self.solves += out.calls
        return out

    def min_eig(self, out: PolySolveOutcome, h: float, rho: float = 0.0, kappa: float = 1.0
                ) -> float:
        """Smallest eigenvalue over ``P`` and every Gram matrix at the given levels."""
        assert out.P is not None
        vals = [np.linalg.eigvalsh(out.P)[0]]
        for G in self.problem.grams(out, h=h, rho=rho, kappa=kappa).values():
            vals.append(np.linalg.eigvalsh(G)[0])
        return float(min(vals))

    # -- the proof
    @property
    def T(self) -> np.ndarray:
        if self._T is None:
            self._T = rational_basis_lift(basis_matrix(self.gs), self.d)
        return self._T

    def _derivations(self) -> list[flint.fmpq_mat]:
        if self._D is None:
            self._D = [lift_derivation(L, self.d) for L in rational_reduced(self.gs)]
        return self._D

    def exact(self, out: PolySolveOutcome, h: Fraction, rho: Fraction = Fraction(0),
              kappa: Fraction = Fraction(1), method: str = "SOS (Clarabel, cvxpy)"
              ) -> tuple[PolynomialCertificate | None, CheckResult]:
        """Round a solve to an exact certificate at ``(h, rho, kappa)`` and check it.

        ``P`` and the Gram matrices (at these levels) move to the rational basis, are rounded
        to 52-bit dyadic rationals, each Gram matrix is projected exactly onto its identity,
        and :func:`lmicons.proofs.polynomial.verify_polynomial` decides.

        Returns
        -------
        (PolynomialCertificate or None, CheckResult)
        """
        assert out.P is not None
        prob, T, d = self.problem, self.T, self.d
        hf, rf, kf = float(h), float(rho), float(kappa)
        grams = prob.grams(out, h=hf, rho=rf, kappa=kf)
        P_rat = T.T @ out.P @ T
        scale = 1.0 / float(np.max(np.abs(P_rat)))
        Pq = fmpq_matrix(dyadic_symmetric_matrix(scale * P_rat))
        hq = flint.fmpq(h.numerator, h.denominator)
        rq = flint.fmpq(rho.numerator, rho.denominator)
        kq = flint.fmpq(kappa.numerator, kappa.denominator)
        eye = identity(self.N)
        conditions = []
        for s, (name, Lr) in enumerate(zip(self.gs.graph_names, rational_reduced(self.gs),
                                           strict=True)):
            for mode in ("DT", "CT"):
                key = f"{mode} {name}"
                if key not in grams:
                    continue
                if mode == "DT":
                    A = lift(eye - hq * Lr, d)
                    Q = kq ** d * Pq - A.transpose() * Pq * A
                    factor = hf * prob.sigma          # the model's DT condition is / (sigma h)
                else:
                    D = self._derivations()[s]
                    Q = D.transpose() * Pq + Pq * D - (2 * d * rq) * Pq
                    factor = prob.sigma               # ... and its CT condition / sigma
                G = scale * factor * (T.T @ grams[key] @ T)
                Gq = fmpq_matrix(dyadic_symmetric_matrix(G))
                Gq = project_gram(Gq, gram_coefficients(Q, self.N, d), self.N, d)
                conditions.append(Condition(mode, name, tuple(tuple(_frac(v) for v in row)
                                                              for row in Gq.tolist())))
        P_frac = tuple(tuple(_frac(v) for v in row) for row in Pq.tolist())
        res = verify_polynomial(self.gs, h, rho, kappa, 2 * d, monomials(self.N, d), P_frac,
                                conditions)
        if not res.valid:
            return None, res
        return PolynomialCertificate(self.gs, h, rho, kappa, d, P_frac, tuple(conditions),
                                     method=f"{method}, degree {2 * d}, {self.form} form",
                                     created=now()), res


@dataclass(frozen=True)
class DegreeSearch:
    """What :func:`max_h_at_degree` found at one degree.

    Attributes
    ----------
    degree : int
    lifted_size : int
        ``M``, the size of every Gram matrix.
    certificate : PolynomialCertificate or None
        The best exactly checked certificate of this degree (None if none beat ``lo``).
    h_lo : float or None
        Its ``h`` (rounded down).
    h_hi : float or None
        The smallest ``h`` where an accurate solve found no certificate of this degree
        (a solver claim about the method, not about consensus).
    solves : int
    seconds : float
    reason : str
    """

    degree: int
    lifted_size: int
    certificate: PolynomialCertificate | None
    h_lo: float | None
    h_hi: float | None
    solves: int
    seconds: float
    reason: str


class Level:
    """A one-parameter family of claims searched at one degree: ``theta -> (h, rho, kappa)``.

    ``kind`` is ``"h"`` (consensus, rates 0), ``"rho_c"`` (CT rate at fixed ``h``),
    ``"kappa"`` (DT factor at fixed ``h``, searched as ``theta = -ln(kappa) / 2``) or
    ``"alpha"`` (both, ``rho = theta``, ``kappa = exp(-2 theta)``).

    Examples
    --------
    >>> Level("alpha", h=Fraction(1, 2)).floats(0.1)
    (0.5, 0.1, 0.8187307530779818)
    """

    def __init__(self, kind: str, h: Fraction | None = None) -> None:
        if kind not in ("h", "rho_c", "kappa", "alpha") or (kind != "h" and h is None):
            raise ValueError(f"bad level {kind!r}")
        self.kind, self.h = kind, h

    def floats(self, theta: float) -> tuple[float, float, float]:
        if self.kind == "h":
            return theta, 0.0, 1.0
        h = float(self.h)
        if self.kind == "rho_c":
            return h, theta, 1.0
        if self.kind == "kappa":
            return h, 0.0, math.exp(-2 * theta)
        return h, theta, math.exp(-2 * theta)

    def exact(self, theta: float) -> tuple[Fraction, Fraction, Fraction]:
        """Rational levels for ``theta``, rounded in the safe direction (``h`` and ``rho``
        down, ``kappa`` up)."""
        from ..proofs.exact import round_up  # noqa: PLC0415

        if self.kind == "h":
            return round_down(theta), Fraction(0), Fraction(1)
        rho = max(Fraction(0), round_down(theta)) if self.kind in ("rho_c", "alpha") \
            else Fraction(0)
        kap = min(Fraction(1), round_up(math.exp(-2 * theta), 15)) \
            if self.kind in ("kappa", "alpha") else Fraction(1)
        return self.h, rho, kap

    def value(self, h: Fraction, rho: Fraction, kappa: Fraction) -> float:
        """The level a rational claim stands for."""
        if self.kind == "h":
            return float(h)
        if self.kind == "rho_c":
            return float(rho)
        dt = -0.5 * math.log(float(kappa)) if kappa < 1 else 0.0
        return dt if self.kind == "kappa" else min(float(rho), dt)


def _own_level(setup: DegreeSetup, out: PolySolveOutcome, level: Level, start: float,
               hi: float) -> float:
    """The largest ``theta <= hi`` found, scanning up from ``start``, at which the solve's
    ``P`` and null parts stay numerically positive definite (``-inf`` if not at ``start``)."""
    def ok(theta: float) -> bool:
        return setup.min_eig(out, *level.floats(theta)) > _POSITIVE

    if not ok(start):
        return -math.inf
    return largest_ok(ok, start, hi, rtol=1e-10, floor=1e-12, max_halvings=40)


class PolyFamily(Family):
    """The polynomial (SOS) conditions of degree ``2 d`` as a family of the level search.

    Its problem takes no Dinkelbach normalizer, so the engine takes bracket steps (midpoint,
    then the secant of the margins with the Illinois correction), starting between the level a
    lower degree certified (``base``) and the upper end (``limit``) with no probe. A
    candidate is a solve (``P`` and the null parts of its Gram matrices, which stay valid at
    every level); its own level is found by a scan (:func:`_own_level`); it is rounded at the
    claim itself (the Gram matrices depend on the levels) and proved by
    :func:`lmicons.proofs.polynomial.verify_polynomial` (:meth:`DegreeSetup.exact`).
    """

    dinkelbach = False
    probe = False
    limit_basis = "upper"

    def __init__(self, setup: DegreeSetup, level: Level, lo: float, hi: float) -> None:
        super().__init__(setup.gs, [], lambda: setup.problem, limit=hi, base=lo)
        self.setup, self.lev = setup, level
        self.name = f"{level.kind}, degree {2 * setup.d}"
        self.step_name = "sos" if setup.form == "sos" else "plain-lift"

    @property
    def claims_h(self) -> bool:
        return False

    @property
    def label(self) -> str:
        return "SOS (Clarabel, cvxpy)"

    def solve(self, theta: float, *, center: np.ndarray | None = None, coarse: bool = False,
              p_margin: bool = True, max_calls: int = 2) -> PolySolveOutcome:
        h, rho, kap = self.lev.floats(theta)
        return self.setup.problem.solve(h=h, rho=rho, kappa=kap, max_calls=max_calls)

    def candidate(self, out: PolySolveOutcome, theta: float) -> Candidate:
        return Candidate(self.label, out.P, level=theta, data=out)

    def own_level(self, cand: Candidate, near: float | None = None) -> float:
        start = cand.level if near is None else near
        if start is None or cand.data is None:
            return -math.inf
        return _own_level(self.setup, cand.data, self.lev, start, self.limit)

    def prove(self, gs: GraphSet, cand: Candidate, h: Fraction, rho: Fraction,
              kappa: Fraction, method: str) -> tuple[PolynomialCertificate | None, CheckResult]:
        return self.setup.exact(cand.data, h, rho, kappa, method=method)

    def exact_levels(self, theta: float, P: np.ndarray, slack: float
                     ) -> tuple[Fraction, Fraction, Fraction]:
        return self.lev.exact(theta * (1 - slack))

    def level_of(self, h: Fraction, rho: Fraction, kappa: Fraction) -> float:
        return self.lev.value(h, rho, kappa)


def search_at_degree(gs: GraphSet, d: int, level: Level, lo: float, hi: float, *,
                     rtol: float = 1e-4, max_solves: int = 12, form: str = "sos",
                     progress: Callable[[SearchStep], None] | None = None,
                     steps: list[SearchStep] | None = None,
                     deadline: Deadline | None = None) -> DegreeSearch:
    """The largest level in ``(lo, hi)`` with an exact polynomial certificate of degree ``2 d``.

    Parameters
    ----------
    gs : GraphSet
    d : int
        Half the degree (``d >= 2``; ``d = 1`` is the CQLF of :mod:`lmicons.search.maxh`).
    level : Level
        What is searched: ``h``, or a rate at fixed ``h``.
    lo : float
        A level already certified (by a lower degree); the search only looks above it.
    hi : float
        An upper end (``h_fals`` or ``h_nec`` for ``h``; the mode-wise limit for a rate).
    rtol : float
        Stop when the bracket of this degree is narrower than ``rtol / 2`` relative.
    max_solves : int
        SDP budget.
    form : {"sos", "plain"}
    progress : callable, optional
        Called with every :class:`SearchStep`.
    steps : list, optional
        The trace is appended here.
    deadline : Deadline, optional
        An explicit time limit (:class:`lmicons.solvers.work.Deadline`): no new solve starts after
        it (the best candidate so far is still proved). None (default): the budget is
        ``max_solves``.

    Returns
    -------
    DegreeSearch

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> r = search_at_degree(GraphSet.example("directed-switching-pair"), 2, Level("h"),
    ...                      0.7506, 0.8062, rtol=1e-3)
    >>> r.degree, r.certificate.check().valid, 0.79 < r.h_lo < 0.7962
    (4, True, True)

    Notes
    -----
    The level search of :class:`lmicons.search.engine.Engine` over :class:`PolyFamily`: each step
    solves the margin problem at a trial level (midpoint, then the secant of the margins with
    the Illinois correction), jumps to the new ``P``'s own level (a scan: the conditions are
    polynomial in ``h``, and the Gram matrices' null parts stay valid at every level), and
    stops when the bracket is within ``rtol / 2`` or the budget is spent. The best candidates
    are then rounded and proved (:meth:`DegreeSetup.exact`). Cost per solve on 5 agents,
    m = 2: about 0.03 s at degree 4, 0.3-0.5 s at degree 6, 8-20 s at degree 8.
    """
    t0 = time.perf_counter()
    setup = DegreeSetup(gs, d, form)
    fam = PolyFamily(setup, level, lo, hi)
    eng = Engine(fam, rtol, max_solves, steps if steps is not None else [], progress,
                 deadline=deadline)
    eng.run()
    cert, last = eng.certificate(gs)
    claim = eng.hi if eng.hi_basis == "solver" else None
    seconds = time.perf_counter() - t0
    if cert is None:
        why = ("no solve found a certificate above the lower degree's" if not eng.pool else
               f"no candidate survived the exact check ({last.reason if last else 'none'})")
        return DegreeSearch(2 * d, setup.M, None, None, claim, eng.solves, seconds, why)
    got = level.value(cert.h, cert.rho_c, cert.kappa)
    if level.kind == "h":
        got = float_below(cert.h)
    return DegreeSearch(2 * d, setup.M, cert, got, claim, eng.solves, seconds,
                        f"certified {level.kind} = {got:.10g} exactly ({eng.solves} solves)")


def max_h_at_degree(gs: GraphSet, d: int, lo: float, hi: float, **kw) -> DegreeSearch:
    """:func:`search_at_degree` for ``h`` (consensus under arbitrary switching).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> r = max_h_at_degree(GraphSet.example("directed-switching-pair"), 3, 0.7957, 0.8062,
    ...                     rtol=1e-3)
    >>> r.degree, r.lifted_size, 0.801 < r.h_lo < 0.8024
    (6, 20, True)
    """
    return search_at_degree(gs, d, Level("h"), lo, hi, **kw)


def certify_at_degree(gs: GraphSet, d: int, h: Fraction, rho: Fraction = Fraction(0),
                      kappa: Fraction = Fraction(1), form: str = "sos"
                      ) -> tuple[PolynomialCertificate | None, str, int, float | None]:
    """Decide one claim with a polynomial ``V`` of degree ``2 d``: one SDP, then the exact check.

    Returns
    -------
    (PolynomialCertificate or None, str, int, float or None)
        The certificate (None if none was proved), the reason, SDP solver calls, and the
        solve's margin.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> cert, why, calls, t = certify_at_degree(GraphSet.example("directed-switching-pair"),
    ...                                         2, Fraction(79, 100))
    >>> cert.degree, cert.check().valid
    (4, True)
    """
    setup = DegreeSetup(gs, d, form)
    out = setup.solve(float(h), float(rho), float(kappa))
    if out.P is None or out.margin is None:
        return None, f"the SDP solver returned {out.status!r} (degree {2 * d})", \
            setup.solves, None
    if out.margin <= _FEASIBLE:
        return None, (f"no polynomial Lyapunov function of degree {2 * d} found: the best "
                      f"margin is t = {out.margin:.3e} ({out.status})"), setup.solves, out.margin
    cert, res = setup.exact(out, h, rho, kappa)
    if cert is None:
        return None, (f"the solver's degree-{2 * d} candidate (margin {out.margin:.3e}, "
                      f"{out.status}) failed the exact check: {res.reason}"), \
            setup.solves, out.margin
    return cert, f"{cert.method} proved exactly: {res.reason}", setup.solves, out.margin


# ---------------------------------------------------------------------------- degrees
def degree_plan(degree: int | str) -> tuple[int, bool]:
    """``(highest half-degree, auto)`` for a ``degree`` argument (``"auto"``, 2, 4, 6, 8, ...).

    Raises
    ------
    ArgumentError
        Not ``"auto"`` or an even integer >= 2.

    Examples
    --------
    >>> degree_plan("auto"), degree_plan(6)
    ((4, True), (3, False))
    """
    from ..errors import ArgumentError  # noqa: PLC0415 - keep the module's imports minimal

    if isinstance(degree, str) and degree.strip().lower() == "auto":
        return 4, True     # "auto": up to degree 8 (lmicons.search.ladder.AUTO_MAX_DEGREE)
    if isinstance(degree, str) and degree.strip().isdigit():
        degree = int(degree.strip())
    if isinstance(degree, bool) or not isinstance(degree, int) or degree < 2 or degree % 2:
        raise ArgumentError(f"degree must be 'auto' or an even integer >= 2, got {degree!r}")
    return degree // 2, False


def sector_degree(degree: int | str, sector: object = None) -> None:
    """Validate ``degree`` for ``sector=``: the S-procedure certificate is quadratic.

    A linear sector ``[gamma, gamma]`` is the linear protocol (any degree); for
    ``gamma1 < gamma2`` only ``"auto"`` and 2 are accepted.

    Raises
    ------
    ArgumentError
        ``degree`` is an even integer above 2 and the sector is not linear.

    Examples
    --------
    >>> sector_degree("auto"), sector_degree(2), sector_degree(6, (1, 1))
    (None, None, None)
    """
    from ..errors import ArgumentError  # noqa: PLC0415
    from ..model.sector import as_sector  # noqa: PLC0415

    dmax, auto = degree_plan(degree)
    if sector is not None and as_sector(sector).is_linear:
        return
    if not auto and dmax > 1:
        raise ArgumentError(f"sector= certifies with a quadratic V (the S-procedure) only: "
                            f"degree must be 2 or 'auto', got {degree!r}")
