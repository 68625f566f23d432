"""Searches over path-complete certificates, through the common engine
(:mod:`lmicons.search.engine`).

A candidate is a tuple of pieces (one per node of the De Bruijn graph of order ``k``, stacked
``(nodes, N, N)`` in the orthonormal basis). Its own level is the upper end of the interval of
``h`` it certifies (:func:`lmicons.solvers.pclmi.own_h_pieces`; at fixed ``h``, its DT factor
:func:`lmicons.solvers.pclmi.own_kappa_pieces`), so the engine's jumps, scaled Dinkelbach steps,
extrapolation, bracket and exact rounding carry over; the families below supply what differs
from a CQLF (conditioning of a tuple, rounding piece by piece in the rational basis, the exact
verifier :func:`lmicons.proofs.pathcomplete.verify_path_complete`).

* :func:`max_h_path_complete` - the largest ``h`` with a certificate of order ``k`` (a rung of
  a ladder: started from a lower rung's certificate, lifted by copying pieces, so it never
  certifies less than the rung below);
* :func:`certify_path_complete` - a certificate at a given ``h`` (and DT factor ``kappa``);
* :func:`min_kappa_path_complete` - the smallest DT factor of order ``k`` at a given ``h``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from ..counterexamples.disproof import ct_mode_disproof
from ..errors import ArgumentError
from ..model.bounds import analytic_bounds
from ..model.graphs import GraphSet
from ..model.subspace import (
    identity_rational,
    orth_to_rational,
    orthonormal_reduced,
    rational_to_orth,
)
from ..proofs.exact import dyadic_symmetric_matrix, float_below, round_down, to_level
from ..proofs.jsonio import now
from ..proofs.pathcomplete import (
    LabelledGraph,
    PathCompleteCertificate,
    de_bruijn,
    lift_certificate,
    verify_path_complete,
)
from ..proofs.quadratic import Certificate
from ..proofs.verify import CheckResult
from ..results import SearchStep
from ..solvers.pclmi import make_pc_problem, own_h_pieces, own_kappa_pieces, pieces_condition
from ..solvers.work import Deadline
from .candidates import Candidate
from .engine import Engine, Family, check_budget, check_rtol, dt_exponent, kappa_up
from .family import kappa_shown

__all__ = ["PathCompleteHFamily", "PathCompleteKappaFamily", "PathCompleteResult",
           "certify_path_complete", "max_h_path_complete", "min_kappa_path_complete"]

Progress = Callable[[SearchStep], None]
Start = Certificate | PathCompleteCertificate


# ---------------------------------------------------------------------------- families
class _Pieces:
    """What a family of tuples of pieces changes in the engine (a mixin of the families)."""

    gs: GraphSet
    graph: LabelledGraph
    order: int

    def _setup(self, graph: LabelledGraph) -> None:
        self.graph = graph
        index = {s: i for i, s in enumerate(self.gs.graph_names)}
        self.num_edges = [(u, v, index[s]) for u, v, s in graph.edges]

    def condition(self, P: np.ndarray) -> float:
        return pieces_condition(P)

    def rational(self, cand: Candidate) -> Any:
        if cand.exact is not None:
            return [[list(r) for r in Pu] for Pu in cand.exact]
        return [dyadic_symmetric_matrix(orth_to_rational(Pu, self.gs), bits=52)
                for Pu in cand.P]

    def verify(self, gs: GraphSet, h: Fraction, rho: Fraction, kappa: Fraction,
               exact: Any) -> CheckResult:
        if rho != 0:
            return CheckResult(False, "a path-complete certificate claims no CT rate")
        return verify_path_complete(gs, h, kappa, self.graph, exact)

    def make_certificate(self, gs: GraphSet, h: Fraction, rho: Fraction, kappa: Fraction,
                         exact: Any, method: str) -> PathCompleteCertificate:
        pieces = tuple(tuple(tuple(r) for r in Pu) for Pu in exact)
        return PathCompleteCertificate(gs, h, kappa, self.graph, pieces, method=method,
                                       created=now())


class PathCompleteHFamily(_Pieces, Family):
    """The largest ``h`` of a path-complete certificate on a given graph (kappa = 1).

    The probe at the upper end is made only when the start is within 2% of it (a rung
    started from the one below gains 0.05-4% on the sets measured; the probe closed the
    bracket in one solve when the start was within 0.5%, and was wasted from 7% below)."""

    limit_basis = "upper"
    probe_gap = 0.02

    def __init__(self, gs: GraphSet, lbars: list[np.ndarray], make_problem: Callable[[], Any],
                 limit: float, base: float, *, graph: LabelledGraph) -> None:
        super().__init__(gs, lbars, make_problem, limit, base)
        self._setup(graph)
        self.name = f"order {graph.order}" if graph.order is not None else "path-complete"

    @property
    def claims_h(self) -> bool:
        return True

    def own_level(self, cand: Candidate, near: float | None = None) -> float:
        return self.value(cand.P, near)

    def value(self, P: np.ndarray, near: float | None = None) -> float:
        return own_h_pieces(P, self.lbars, self.num_edges, near=near, hi=2.0 * self.limit)

    def levels(self, theta: float) -> dict[str, float]:
        return {"h": theta, "rho": 0.0, "kappa": 1.0}

    def dlevels(self, theta: float) -> dict[str, float]:
        return {"h": 1.0}

    def exact_levels(self, theta, P, slack):
        return round_down(theta * (1 - slack)), Fraction(0), Fraction(1)


class PathCompleteKappaFamily(_Pieces, Family):
    """The smallest DT factor of a path-complete certificate at fixed ``h``, searched as the
    DT exponent ``theta = -ln(kappa) / 2`` (as :class:`lmicons.search.engine.KappaFamily`)."""

    limit_basis = "mode-wise limit"

    def __init__(self, gs: GraphSet, lbars: list[np.ndarray], make_problem: Callable[[], Any],
                 limit: float, base: float, *, graph: LabelledGraph, h: Fraction) -> None:
        super().__init__(gs, lbars, make_problem, limit, base)
        self._setup(graph)
        self.h_exact, self.h = h, float(h)
        self.name = (f"kappa, order {graph.order}" if graph.order is not None
                     else "kappa, path-complete")

    def value(self, P: np.ndarray) -> float:
        return dt_exponent(own_kappa_pieces(P, self.lbars, self.num_edges, self.h))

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


# ---------------------------------------------------------------------------- results
@dataclass(frozen=True)
class PathCompleteResult:
    """One path-complete search (a rung of a ladder).

    Attributes
    ----------
    order : int
        De Bruijn order ``k``.
    nodes, edges : int
        ``m^k`` pieces and ``m^(k+1)`` edge conditions.
    certificate : PathCompleteCertificate or None
        Exactly checked (it proves every ``h' <= certificate.h``).
    h_lo : float
        The certified ``h`` (rounded down to a float), 0 without a certificate.
    h_hi : float or None
        A solver claim (None if no solve made one): an accurate solve posed at ``h_hi``
        found no certificate of this order there. It bounds the search; unlike the CQLF's
        (order 0), the set of ``h`` with an order-``k`` certificate is not known to be an
        interval, so it is no claim about every larger ``h`` (each tuple of pieces does
        certify an interval of ``h``).
    kappa : float
        The certified DT factor (1: consensus only).
    solves : int
        Solver calls (Clarabel) or first-order solves.
    iterations : int
        First-order iterations (0 with Clarabel).
    seconds : float
    reason : str
    trace : tuple of SearchStep

    Examples
    --------
    >>> r = PathCompleteResult(1, 2, 4, None, 0.0, None, 1.0, 0, 0, 0.0, "budget 0")
    >>> r.certified
    False
    """

    order: int
    nodes: int
    edges: int
    certificate: PathCompleteCertificate | None = field(repr=False)
    h_lo: float
    h_hi: float | None
    kappa: float
    solves: int
    iterations: int
    seconds: float
    reason: str
    trace: tuple[SearchStep, ...] = field(default=(), repr=False)

    @property
    def certified(self) -> bool:
        """Whether an exactly checked certificate was found."""
        return self.certificate is not None


def _check_order(order: int) -> int:
    if isinstance(order, bool) or not isinstance(order, int) or not 0 <= order <= 8:
        raise ArgumentError(f"order must be an integer in 0..8, got {order!r}")
    return order


def _check_solver(solver: str) -> None:
    if solver not in ("auto", "clarabel", "first-order"):
        raise ArgumentError(f"solver must be 'auto', 'clarabel' or 'first-order', got {solver!r}")


def _lifted(start: Start | None, gs: GraphSet, order: int) -> PathCompleteCertificate | None:
    if start is None:
        return None
    if not isinstance(start, (Certificate, PathCompleteCertificate)):
        raise ArgumentError(f"start: a {type(start).__name__} cannot start a path-complete "
                            "search (a CQLF Certificate or a PathCompleteCertificate can)")
    if start.graph_set != gs:
        raise ArgumentError("start: a certificate for another graph set")
    j = 0 if isinstance(start, Certificate) else start.order
    if j is None or j > order:
        raise ArgumentError(f"start: a certificate of order {j} cannot start order {order}")
    return lift_certificate(start, order)


def _candidate(cert: PathCompleteCertificate) -> Candidate:
    """A lifted certificate as a candidate: exact pieces, its level as floating point sees
    it (no ``claim_h``: the engine does not re-prove it on entry; a rung that finds nothing
    better returns the lifted certificate itself, checked once)."""
    Ps = np.stack([rational_to_orth(np.array([[float(v) for v in r] for r in P]),
                                    cert.graph_set)
                   for P in cert.pieces])
    Ps = Ps * (Ps.shape[0] * Ps.shape[1] / float(sum(np.trace(P) for P in Ps)))
    j = cert.method.split(":")[0] if cert.method.startswith("lifted from order") else "lifted"
    return Candidate(f"{j} (start)", Ps, cert.pieces)


def _identity(gs: GraphSet, nodes: int) -> Candidate:
    I = tuple(tuple(r) for r in identity_rational(gs))
    return Candidate("P_u = I", np.stack([np.eye(gs.dim)] * nodes), (I,) * nodes)


def _iterations(eng: Engine) -> int:
    return int(getattr(eng.fam._problem, "iterations", 0) or 0)


def _engine(gs: GraphSet, fam: Family, rtol: float, max_solves: int,
            steps: list[SearchStep] | None, progress: Progress | None,
            deadline: Deadline | None = None) -> Engine:
    return Engine(fam, rtol, max_solves, steps if steps is not None else [], progress,
                  deadline=deadline)


# ---------------------------------------------------------------------------- max h
def max_h_path_complete(gs: GraphSet, order: int, lo: float, hi: float, *,
                        rtol: float = 1e-4, max_solves: int = 16, solver: str = "auto",
                        start: Start | None = None, progress: Progress | None = None,
                        steps: list[SearchStep] | None = None,
                        deadline: Deadline | None = None) -> PathCompleteResult:
    """The largest ``h`` with an exact path-complete certificate on the De Bruijn graph of
    order ``k``.

    Parameters
    ----------
    gs : GraphSet
    order : int
        De Bruijn order ``k`` (``m^k`` pieces, ``m^(k+1)`` edges; 0 is the CQLF).
    lo : float
        A level already certified (by a lower rung; 0 if none): candidates must certify above
        ``(1 - rtol) lo`` to count.
    hi : float
        An upper end (``h_fals`` or ``h_nec``): the search stops when it gets within
        ``rtol`` of it.
    rtol : float
        Relative tolerance of the level.
    max_solves : int
        Budget of solver calls.
    solver : {"auto", "clarabel", "first-order"}
        See :func:`lmicons.solvers.pclmi.make_pc_problem`.
    start : Certificate or PathCompleteCertificate, optional
        A lower rung's certificate (a CQLF, or order ``j <= k``): lifted to order ``k`` by
        copying pieces, it starts the search, and the result certifies at least its ``h``.
    progress : callable, optional
        Called with every :class:`SearchStep`.
    steps : list, optional
        The trace is appended here.
    deadline : Deadline, optional
        The caller's explicit time limit (:class:`lmicons.solvers.work.Deadline`): no solve starts
        after it (``deadline.hit`` then records the cut). Default None: ``max_solves`` alone.

    Returns
    -------
    PathCompleteResult

    Raises
    ------
    ArgumentError
        Bad ``order``, ``rtol``, ``max_solves``, ``solver`` or ``start``.

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("directed-switching-pair")
    >>> cqlf = lmicons.max_certified_h(gs, degree=2, falsify=False)
    >>> r = max_h_path_complete(gs, 1, cqlf.h_lo, cqlf.h_nec, start=cqlf.certificate)
    >>> r.h_lo > cqlf.h_lo * 1.03, r.certificate.check().valid
    (True, True)

    Notes
    -----
    Per solve (Clarabel) one SDP with ``m^k`` variables and ``m^(k+1) + m^k`` PSD blocks of
    size ``n - 1``; 6-12 solves per rung, ending with the exact check (``m^(k+1) + m^k``
    exact positive-definiteness tests).
    """
    t0 = time.perf_counter()
    order = _check_order(order)
    rtol = check_rtol(rtol)
    check_budget(max_solves)
    _check_solver(solver)
    lifted = _lifted(start, gs, order)
    graph = de_bruijn(gs.graph_names, order)
    nodes, edges = len(graph.nodes), len(graph.edges)
    trace = steps if steps is not None else []

    def done(cert: PathCompleteCertificate | None, h_hi: float | None, solves: int, its: int,
             reason: str) -> PathCompleteResult:
        h_lo = float_below(cert.h) if cert is not None else 0.0
        return PathCompleteResult(order, nodes, edges, cert, h_lo, h_hi, 1.0, solves, its,
                                  time.perf_counter() - t0, reason, tuple(trace))

    nod = ct_mode_disproof(gs)
    if nod is not None:
        return done(None, 0.0, 0, 0, f"no h > 0 works: {nod}")
    if not (math.isfinite(hi) and hi > 0):
        raise ArgumentError(f"hi must be a positive number, got {hi!r}")
    lbars = list(orthonormal_reduced(gs))
    fam = PathCompleteHFamily(
        gs, lbars, lambda: make_pc_problem(lbars, nodes, fam.num_edges, solver=solver),
        limit=float(hi), base=max(0.0, float(lo)) * (1 - rtol), graph=graph)
    eng = _engine(gs, fam, rtol, max_solves, trace, progress, deadline)
    if lifted is not None:
        eng.add(_candidate(lifted), kind="start")
    else:
        eng.add(_identity(gs, nodes))
    eng.run()
    cert, res = eng.certificate(gs, method_prefix=f"De Bruijn order {order}: ")
    if lifted is not None and (cert is None or cert.h < lifted.h):
        chk = lifted.check()
        if chk.valid:   # the rung below, lifted: never less than it
            cert = lifted
    h_hi = eng.hi if eng.hi_basis == "solver" else None
    if cert is None:
        why = res.reason if res is not None else "no candidate certifies any h here"
        return done(None, h_hi, eng.solves, _iterations(eng),
                    f"order {order}: no certificate ({why}; {eng.solves} solves)")
    what = f"order {order}: h = {float_below(cert.h):.10g} proved exactly"
    if cert is lifted:
        what += " (the lifted start: no better certificate of this order found)"
    if h_hi is not None:
        what += (f"; a solve at h = {h_hi:.10g} finds no certificate of this order "
                 "(a solver claim)")
    return done(cert, h_hi, eng.solves, _iterations(eng), f"{what}; {eng.solves} solves")


# ---------------------------------------------------------------------------- fixed h
def certify_path_complete(gs: GraphSet, h: float | str | Fraction, order: int,
                          kappa: float | str | Fraction = 1, *, max_solves: int = 16,
                          solver: str = "auto", start: Start | None = None,
                          progress: Progress | None = None,
                          steps: list[SearchStep] | None = None,
                          deadline: Deadline | None = None) -> PathCompleteResult:
    """A path-complete certificate of order ``k`` at a given ``h`` (and DT factor ``kappa``).

    First the lifted ``start`` (if given) and one well-centred solve at the claim; then the
    engine (consensus: the ``h`` search stopped once a candidate passes ``h``; ``kappa < 1``:
    the DT-exponent search stopped once a candidate passes ``kappa``), each candidate proved
    exactly at the claim itself.

    Parameters
    ----------
    gs : GraphSet
    h : float, str or Fraction
        The claim (read exactly: ``"0.7"`` is 7/10).
    order : int
        De Bruijn order.
    kappa : float, str or Fraction
        Claimed DT factor per step, ``0 < kappa <= 1``.
    max_solves : int
    solver : {"auto", "clarabel", "first-order"}
    start : Certificate or PathCompleteCertificate, optional
        A lower-order certificate to lift first.
    progress, steps, deadline
        As for :func:`max_h_path_complete`.

    Returns
    -------
    PathCompleteResult
        ``certificate`` proves exactly ``(h, kappa)``, or is None with the reason.

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("directed-switching-pair")
    >>> r = certify_path_complete(gs, "0.78", 2)       # above the CQLF limit 0.7507
    >>> r.certified, r.certificate.h
    (True, Fraction(39, 50))
    """
    t0 = time.perf_counter()
    order = _check_order(order)
    check_budget(max_solves)
    _check_solver(solver)
    hq = to_level(h, "h")
    kq = to_level(kappa, "kappa")
    if kq > 1:
        raise ArgumentError(f"kappa must be in (0, 1], got {kappa!r}")
    lifted = _lifted(start, gs, order)
    graph = de_bruijn(gs.graph_names, order)
    nodes, edges = len(graph.nodes), len(graph.edges)
    trace = steps if steps is not None else []
    solves, its = 0, 0

    def done(cert: PathCompleteCertificate | None, reason: str,
             h_hi: float | None = None) -> PathCompleteResult:
        return PathCompleteResult(order, nodes, edges, cert,
                                  float_below(hq) if cert is not None else 0.0, h_hi,
                                  float(kq), solves, its, time.perf_counter() - t0, reason,
                                  tuple(trace))

    nod = ct_mode_disproof(gs)
    if nod is not None:
        return done(None, f"no h > 0 works: {nod}")
    if lifted is not None:
        chk = verify_path_complete(gs, hq, kq, lifted.graph, lifted.pieces)
        if chk.valid:
            return done(PathCompleteCertificate(gs, hq, kq, lifted.graph, lifted.pieces,
                                                method=lifted.method, created=now()),
                        f"the lifted start proves the claim: {chk.reason}")
    lbars = list(orthonormal_reduced(gs))
    hf, kf = float(hq), float(kq)
    b = analytic_bounds(gs, hq)
    if hf >= b.h_nec * (1 + 1e-12):
        return done(None, f"h >= h_nec = {b.h_nec:.10g}: a DT mode alone does not converge, "
                          "so no certificate exists")
    if b.kappa_limit is not None and kf < b.kappa_limit * (1 - 1e-12):
        return done(None, f"kappa is below the mode-wise limit {b.kappa_limit:.10g} (the "
                          "spectral radius of a DT mode, squared): no certificate exists")
    if kq == 1:
        fam: Family = PathCompleteHFamily(
            gs, lbars, lambda: problem, limit=max(b.h_nec, hf * (1 + 1e-6)), base=0.0,
            graph=graph)
        target = hf
    else:
        lim = dt_exponent(b.kappa_limit) if b.kappa_limit is not None else 50.0
        fam = PathCompleteKappaFamily(gs, lbars, lambda: problem, limit=max(lim, 1e-300),
                                      base=0.0, graph=graph, h=hq)
        target = dt_exponent(kf)
    problem = make_pc_problem(lbars, nodes, fam.num_edges, solver=solver)
    eng = _engine(gs, fam, 1e-6 if kq == 1 else 2e-6, max_solves, trace, progress, deadline)
    last: CheckResult | None = None

    def prove(cand: Candidate) -> PathCompleteCertificate | None:
        nonlocal last
        exact = fam.rational(cand)
        res = verify_path_complete(gs, hq, kq, graph, exact)
        last = res
        eng.log("exact-check", target, "valid" if res.valid else "invalid", None, None,
                res.seconds, res.reason if not res.valid else cand.label)
        if res.valid:
            return fam.make_certificate(gs, hq, Fraction(0), kq, exact,
                                        f"De Bruijn order {order}: {cand.label}")
        return None

    # one well-centred solve at the claim
    out = problem.solve(h=hf, kappa=kf) if max_solves > 0 else None
    eng.solves += out.calls if out is not None else 0
    if out is not None and out.accurate and out.margin is not None and out.margin > 0:
        cert = prove(Candidate(getattr(problem, "label", "SDP"), out.P))
        if cert is not None:
            solves, its = eng.solves, _iterations(eng)
            return done(cert, f"one solve at the claim, proved exactly: {last.reason}")
        eng.add(Candidate(getattr(problem, "label", "SDP"), out.P))
    if lifted is not None:
        eng.add(_candidate(lifted), kind="start")
    eng.stop_at = target
    eng.run()
    for pooled in sorted(eng.pool, key=lambda p: -p.theta)[:6]:
        if not pooled.theta >= target * (1 - 1e-9):
            break
        cert = prove(pooled.cand)
        if cert is not None:
            solves, its = eng.solves, _iterations(eng)
            return done(cert, f"{pooled.cand.label}, proved exactly: {last.reason}")
    solves, its = eng.solves, _iterations(eng)
    best = eng.best
    if last is not None and best is not None and best.theta >= target * (1 - 1e-9):
        why = f"the best candidate reaches the claim numerically but failed the exact check: " \
              f"{last.reason}"
    elif best is not None:
        why = (f"no certificate of order {order} found: the best reaches "
               f"{fam.show(best.theta):.8g} ({'h' if kq == 1 else 'kappa'}; {solves} solves)")
    else:
        why = f"no certificate of order {order} found ({solves} solves)"
    h_hi = eng.hi if eng.hi_basis == "solver" and kq == 1 else None
    return done(None, why, h_hi)


def min_kappa_path_complete(gs: GraphSet, h: float | str | Fraction, order: int, *,
                            rtol: float = 1e-4, max_solves: int = 16, solver: str = "auto",
                            start: Start | None = None, progress: Progress | None = None,
                            steps: list[SearchStep] | None = None,
                            deadline: Deadline | None = None) -> PathCompleteResult:
    """The smallest DT factor ``kappa`` of a path-complete certificate of order ``k`` at ``h``.

    The engine searches the DT exponent ``-ln(kappa)/2`` (relative ``rtol``); a tuple's own
    rate is ``max_e lambda_max(A_s^T P_v A_s, P_u)``, and the Dinkelbach normalizers are
    ``P_u`` (positive semidefinite, as for a CQLF).

    Parameters
    ----------
    gs : GraphSet
    h : float, str or Fraction
    order : int
    rtol, max_solves, solver, start, progress, steps, deadline
        As for :func:`max_h_path_complete` (``start`` is lifted and kept if nothing better
        is proved).

    Returns
    -------
    PathCompleteResult
        ``kappa`` the certified DT factor (``h_lo`` the certificate's ``h``).

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("path-3")
    >>> r = min_kappa_path_complete(gs, "0.6", 1)
    >>> abs(r.kappa - 0.64) < 1e-3, r.certificate.check().valid      # true factor 0.64
    (True, True)
    """
    t0 = time.perf_counter()
    order = _check_order(order)
    rtol = check_rtol(rtol)
    check_budget(max_solves)
    _check_solver(solver)
    hq = to_level(h, "h")
    lifted = _lifted(start, gs, order)
    graph = de_bruijn(gs.graph_names, order)
    nodes, edges = len(graph.nodes), len(graph.edges)
    trace = steps if steps is not None else []

    def done(cert: PathCompleteCertificate | None, solves: int, its: int, reason: str
             ) -> PathCompleteResult:
        return PathCompleteResult(order, nodes, edges, cert,
                                  float_below(hq) if cert is not None else 0.0, None,
                                  float(cert.kappa) if cert is not None else 1.0, solves, its,
                                  time.perf_counter() - t0, reason, tuple(trace))

    nod = ct_mode_disproof(gs)
    if nod is not None:
        return done(None, 0, 0, f"no h > 0 works: {nod}")
    lbars = list(orthonormal_reduced(gs))
    b = analytic_bounds(gs, hq)
    lim = dt_exponent(b.kappa_limit) if b.kappa_limit is not None else 50.0
    if not lim > 0:
        return done(None, 0, 0, f"a DT mode alone does not contract at h = {hq}")
    fam = PathCompleteKappaFamily(
        gs, lbars, lambda: make_pc_problem(lbars, nodes, fam.num_edges, solver=solver),
        limit=lim, base=0.0, graph=graph, h=hq)
    eng = _engine(gs, fam, rtol, max_solves, trace, progress, deadline)
    if lifted is not None:
        eng.add(_candidate(lifted))
    eng.add(_identity(gs, nodes))
    eng.run()
    cert, res = eng.certificate(gs, method_prefix=f"De Bruijn order {order}: ")
    if lifted is not None and lifted.h == hq and lifted.kappa < 1 and (
            cert is None or cert.kappa > lifted.kappa) and lifted.check().valid:
        cert = lifted
    if cert is None:
        why = res.reason if res is not None else "no candidate contracts at this h"
        return done(None, eng.solves, _iterations(eng), f"order {order}: no DT factor < 1 "
                    f"proved ({why}; {eng.solves} solves)")
    return done(cert, eng.solves, _iterations(eng),
                f"order {order}: kappa = {float(cert.kappa):.10g} at h = {float(hq):.10g} "
                f"proved exactly; {eng.solves} solves")
