"""The ladder: one driver over a list of rungs, each a certificate kind.

:func:`lmicons.max_certified_h` searches the common quadratic Lyapunov function (CQLF) and the
counterexample search's ``h_fals`` (the crossing of the best switching cycle found); where the
bracket ``[h_lo, h_fals]`` is still wide, :func:`climb_max_h` climbs the rungs
:func:`plan_ladder` lists, in order, each started from the best level certified so far (a rung
counts only when it certifies more, so the ladder never goes down). The kinds:

* ``"stochastic"`` - ``h d_max < 1`` with a spanning tree in every graph
  (:mod:`lmicons.stochastic`, ``O(m n^2)``): the first rung of every search, before the CQLF;
* ``"cqlf"`` - the CQLF (:mod:`lmicons.search`);
* ``"polytope"`` - an invariant polytope built on the cycle behind ``h_fals``
  (:mod:`lmicons.polytope_search`): when that cycle is the spectrum-maximizing product (real,
  simple and dominant leading eigenvalue), the bracket closes on the exact limit; where
  other products come close, a second build half the ladder target below the crossing
  still closes it to the target. First above the CQLF up to :data:`POLYTOPE_MAX_N` agents,
  because it is the cheapest where it applies (0.01-0.2 s on 4-6 agents, 30-60 s at 10
  agents with 900-1600 vertices, benchmarks/bench_polytope_scale.py) and its budget bounds
  what it costs where it does not (the measured rule at :data:`POLYTOPE_BUDGET`);
* ``"sos"`` - polynomial Lyapunov functions of degree ``2d`` (:mod:`lmicons.polysearch`)
  while the lifted size ``M = C(n - 2 + d, d)`` stays within :data:`MAX_LIFTED`;
* ``"path-complete"`` - quadratic pieces on De Bruijn graphs of order 1, 2, 3, 4
  (:mod:`lmicons.pcsearch`), where they fit :data:`PC_MAX_UNKNOWNS` (Clarabel) or
  :data:`PC_MAX_EDGE_WORK` (first order); order 4 where it fits.

Budgets count work, never seconds: every SDP rung has :data:`RUNG_SOLVES` solves and the whole
``"auto"`` ladder :data:`LADDER_SOLVES`; the polytope rung has an LP and vertex budget
(:data:`POLYTOPE_BUDGET`); the size gates keep the defaults fast. A wall-clock limit is only
the caller's explicit ``time_limit`` (a :class:`lmicons.work.Deadline`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any

from .cycles import cycle_str
from .errors import ArgumentError
from .exact import decimal_str, float_above, float_below
from .graphs import GraphSet
from .lift import lifted_size
from .polysearch import Level, degree_plan, max_h_at_degree, search_at_degree
from .results import LadderStep, MaxHResult, SearchStep, Verdict
from .work import Deadline

__all__ = ["LADDER_TARGET", "MAX_LIFTED", "RUNG_SOLVES", "LADDER_SOLVES", "AUTO_MAX_DEGREE",
           "PC_MAX_ORDER", "PC_MAX_UNKNOWNS", "PC_MAX_EDGE_WORK", "POLYTOPE_MAX_N",
           "POLYTOPE_BUDGET", "METHODS", "Rung", "plan_ladder", "rung_budget", "climb_max_h",
           "climb_rates", "kind_of", "certificate_rung"]

#: ``"auto"`` climbs while the bracket ``(h_fals - h_lo) / h_fals`` is wider than this
LADDER_TARGET = 5e-3
#: SOS rungs only while the lifted size ``M = C(n - 2 + d, d)`` stays within this (M = 35:
#: degree 8 at 5 agents, 6 at 6 agents, 4 up to 8 agents)
MAX_LIFTED = 35
#: the highest SOS degree ``"auto"`` climbs to
AUTO_MAX_DEGREE = 8
#: the highest De Bruijn order ``"auto"`` climbs to (within the gates below; order 4 fits up to
#: about 10 agents with m = 3)
PC_MAX_ORDER = 4
#: Clarabel path-complete rungs while ``m^k N (N + 1) / 2`` (the unknowns of the pieces) stays
#: within this
PC_MAX_UNKNOWNS = 6000
#: first-order path-complete rungs (n >= FO_CROSSOVER) while ``m^(k+1) N^3`` stays within this
#: (one iteration costs about that many flops; measured on relabelled-ring-100, m = 3: each rung
#: costs about the CQLF search's time, order 1 raising h_lo from 0.623 to 0.652; so order 1 at
#: n = 100, orders 1-3 at n = 50, none at n = 300)
PC_MAX_EDGE_WORK = 1e7
#: the polytope rung only up to this many agents. Its vertices grow with the dimension; the
#: measured rule (benchmarks/bench_polytope_scale.py, the cycle behind h_fals): at n = 10 the
#: polytope closes (rings with chords: 2114 vertices grown, 1574 kept, bracket 5e-7;
#: relabelled digraph copies: 885 kept at 2.5e-3), at n = 15 and 20 (rings with chords,
#: |mu_2/mu| = 0.26 and 0.59) it had more than 6000 vertices after 8-13 generations even
#: 0.25% below the crossing - there the rung would only spend its budget
POLYTOPE_MAX_N = 12
#: the polytope rung's work budget (no seconds): two builds - at ``h_cross (1 - 5e-7)`` (the
#: exact limit where the cycle is a dominant s.m.p.), then, if that one failed, ``widen``
#: times further below, i.e. at half :data:`LADDER_TARGET` (the maps' margin closes
#: polytopes there that the exact scaling cannot) - and per build at most 3000 vertices held
#: (the certificate's exact check is quadratic in them: 27 s of CPU at 1574 vertices, the
#: growth and rounding 10 s), 60 generations (22 used at n = 10) and 16000 membership tests
#: (about ``m + 1`` per vertex). A failed rung at 10 agents costs about 15 s of CPU per build
POLYTOPE_BUDGET = {"max_attempts": 2, "widen": 5000.0, "max_vertices": 3000,
                   "max_generations": 60, "max_lps": 16000}
#: SDP solves of one rung (its own search: midpoint, secant steps, jumps) while its solves
#: are cheap; see :func:`rung_budget` for the large ones
RUNG_SOLVES = 12
#: SDP solves of the whole ``"auto"`` ladder above the CQLF
LADDER_SOLVES = 48
#: ``method=`` values of :func:`lmicons.max_certified_h`
METHODS = ("auto", "cqlf", "sos", "path-complete", "polytope")


def certificate_rung(cert: Any) -> tuple[str, int | None, int | None]:
    """``(kind, order, degree)`` of a certificate: its ladder kind (``"cqlf"``, ``"sos"``,
    ``"path-complete"``, ``"polytope"``, ``"stochastic"``, ``"s-procedure"`` for a sector
    certificate), its order (SOS half-degree or De Bruijn order; None where it has none) and
    the degree of its Lyapunov function (None for the polytope and stochastic kinds, which are
    not polynomial). A linear-sector wrapper has its wrapped certificate's.

    Examples
    --------
    >>> import lmicons
    >>> certificate_rung(lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6").certificate)
    ('cqlf', None, 2)
    """
    from .pathcomplete import PathCompleteCertificate  # noqa: PLC0415
    from .polynomial import PolynomialCertificate  # noqa: PLC0415
    from .polytope import PolytopeCertificate  # noqa: PLC0415
    from .sector_certificate import SectorCertificate  # noqa: PLC0415
    from .stochastic import StochasticCertificate  # noqa: PLC0415

    inner = getattr(cert, "linear", cert)
    if isinstance(inner, PolynomialCertificate):
        return "sos", inner.d, inner.degree
    if isinstance(inner, PathCompleteCertificate):
        return "path-complete", inner.order, 2
    if isinstance(inner, PolytopeCertificate):
        return "polytope", None, None
    if isinstance(inner, StochasticCertificate):
        return "stochastic", None, None
    if isinstance(inner, SectorCertificate) and not inner.sector.is_linear:
        return "s-procedure", None, 2
    return "cqlf", None, 2


def kind_of(cert: Any) -> str:
    """The ladder kind of a certificate (see :func:`certificate_rung`).

    Examples
    --------
    >>> import lmicons
    >>> kind_of(lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6").certificate)
    'cqlf'
    """
    return certificate_rung(cert)[0]


@dataclass(frozen=True)
class Rung:
    """One rung of the ladder: a certificate kind at one order.

    Attributes
    ----------
    kind : str
        ``"sos"``, ``"path-complete"`` or ``"polytope"``.
    order : int
        The SOS half-degree ``d``, the De Bruijn order ``k``; 0 for the polytope.
    size : int
        What the rung's cost grows with: the lifted size ``M`` (SOS), the number of pieces
        ``m^k`` (path-complete), the dimension ``n - 1`` (polytope).
    skip : str or None
        Why the rung is not run (a size gate), or None.

    Examples
    --------
    >>> Rung("sos", 3, 20).label, Rung("path-complete", 2, 4).label
    ('SOS degree 6', 'path-complete order 2')
    """

    kind: str
    order: int
    size: int
    skip: str | None = None

    @property
    def label(self) -> str:
        return LadderStep(self.kind, self.order, self.size, None, None, None, None, 0, 0.0).name

    @property
    def degree(self) -> int | None:
        return LadderStep(self.kind, self.order, self.size, None, None, None, None, 0,
                          0.0).degree


def rung_budget(rung: Rung, gs: GraphSet, max_solves: int = RUNG_SOLVES) -> int:
    """SDP solves an ``"auto"`` rung may spend: ``max_solves`` while one solve is cheap, fewer
    as it grows (one SOS solve costs about ``M^4``: 0.03 s at M = 10, 0.5 s at 20, 8-20 s at
    35 on 5 agents): ``max_solves (20 / M)^2`` above a lifted size ``M = 20``, and
    ``max_solves (1500 / U)`` above ``U = 1500`` unknowns of path-complete pieces; at least 3.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> pair = GraphSet.example("directed-switching-pair")
    >>> [rung_budget(Rung("sos", d, M), pair) for d, M in ((2, 10), (3, 20), (4, 35))]
    [12, 12, 4]
    """
    if rung.kind == "sos" and rung.size > 20:
        return max(3, min(max_solves, round(max_solves * (20 / rung.size) ** 2)))
    if rung.kind == "path-complete":
        N = gs.n - 1
        unknowns = gs.m ** rung.order * N * (N + 1) // 2
        if unknowns > 1500:
            return max(3, min(max_solves, round(max_solves * 1500 / unknowns)))
    return max_solves


def _pc_gate(gs: GraphSet, k: int, solver: str) -> str | None:
    """Why the path-complete rung of order ``k`` does not fit (None if it does). The solver is
    :func:`lmicons.pclmi.make_pc_problem`'s choice: Clarabel below 36 agents while
    ``edges (n - 1)^2`` stays within :data:`lmicons.pclmi.CLARABEL_MAX_EDGE_WORK`, first
    order from 36 agents."""
    from .firstorder import FO_CROSSOVER  # noqa: PLC0415
    from .pclmi import CLARABEL_MAX_EDGE_WORK  # noqa: PLC0415

    N, m = gs.n - 1, gs.m
    edges = m ** (k + 1)
    clarabel = solver == "clarabel" or (solver == "auto" and gs.n < FO_CROSSOVER
                                        and edges * N * N <= CLARABEL_MAX_EDGE_WORK)
    if clarabel:
        unknowns = m ** k * N * (N + 1) // 2
        if unknowns > PC_MAX_UNKNOWNS:
            return f"m^k N (N + 1) / 2 = {unknowns} unknowns > {PC_MAX_UNKNOWNS} (Clarabel)"
        return None
    if solver == "auto" and gs.n < FO_CROSSOVER:
        return (f"edges (n - 1)^2 = {edges * N * N} > {CLARABEL_MAX_EDGE_WORK}: too large for "
                f"Clarabel, and below "
                f"{FO_CROSSOVER} agents the first-order solver does not pay")
    work = edges * N ** 3
    if work > PC_MAX_EDGE_WORK:
        return f"m^(k+1) N^3 = {work:.2g} > {PC_MAX_EDGE_WORK:.2g} (first order)"
    return None


def plan_ladder(gs: GraphSet, degree: int | str = "auto", *, method: str = "auto",
                order: int | None = None, max_lifted_size: int = MAX_LIFTED,
                solver: str = "auto") -> tuple[list[Rung], bool]:
    """The rungs above the CQLF, and whether the plan is ``"auto"`` (size gates and work
    budget apply).

    Parameters
    ----------
    gs : GraphSet
    degree : "auto" or even int
        With ``method="auto"``: ``2`` is the CQLF alone (no rung), an even ``D > 2`` every
        SOS degree up to ``D`` whatever the size (as ``method="sos"``).
    method : {"auto", "cqlf", "sos", "path-complete", "polytope"}
        ``"auto"``: the polytope (up to :data:`POLYTOPE_MAX_N` agents), SOS degrees 4, 6, 8
        while the lifted size fits, path-complete orders 1 to 4 while they fit. One method:
        that kind alone (SOS up to ``degree``, path-complete up to ``order``).
    order : int, optional
        The highest De Bruijn order (default :data:`PC_MAX_ORDER`).
    max_lifted_size : int
    solver : {"auto", "clarabel", "first-order"}
        Decides the path-complete size gate.

    Returns
    -------
    (list of Rung, bool)
        A gated rung is listed with its ``skip`` reason (and, for SOS, none after it).

    Raises
    ------
    ArgumentError
        Unknown ``method``, bad ``degree`` or ``order``.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> rungs, auto = plan_ladder(GraphSet.example("directed-switching-pair"))
    >>> [r.label for r in rungs if r.skip is None]      # doctest: +NORMALIZE_WHITESPACE
    ['polytope', 'SOS degree 4', 'SOS degree 6', 'SOS degree 8', 'path-complete order 1',
     'path-complete order 2', 'path-complete order 3', 'path-complete order 4']
    >>> [r.label for r in plan_ladder(GraphSet.example("directed-switching-pair"), 6)[0]]
    ['SOS degree 4', 'SOS degree 6']
    """
    if method not in METHODS:
        raise ArgumentError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    dmax, dauto = degree_plan(degree)
    if order is not None and (isinstance(order, bool) or not isinstance(order, int)
                              or not 1 <= order <= 8):
        raise ArgumentError(f"order must be an integer in 1..8 (a De Bruijn order), got "
                            f"{order!r}")
    if method == "auto" and not dauto:
        method = "cqlf" if dmax == 1 else "sos"
    N = gs.n - 1
    rungs: list[Rung] = []
    if method == "cqlf":
        return rungs, False
    auto = method == "auto"
    if method in ("auto", "polytope"):
        skip = (f"{gs.n} agents > {POLYTOPE_MAX_N}" if auto and gs.n > POLYTOPE_MAX_N
                else None)
        rungs.append(Rung("polytope", 0, N, skip))
    if method in ("auto", "sos"):
        top = dmax if method == "sos" else AUTO_MAX_DEGREE // 2
        for d in range(2, top + 1):
            M = lifted_size(N, d)
            if (auto or dauto) and max_lifted_size < M:
                rungs.append(Rung("sos", d, M, f"lifted size {M} > {max_lifted_size}"))
                break
            rungs.append(Rung("sos", d, M))
    if method in ("auto", "path-complete"):
        kmax = order if order is not None else PC_MAX_ORDER
        for k in range(1, kmax + 1):
            gate = _pc_gate(gs, k, solver) if auto or order is None else None
            rungs.append(Rung("path-complete", k, gs.m ** k, gate))
            if gate is not None:
                break
    return rungs, auto or dauto


@dataclass
class _Best:
    """The best certificate so far, by kind."""

    h: float
    cert: Any
    kind: str
    order: int
    claim: float | None = None     # the solver's "no certificate of this kind above"


def climb_max_h(gs: GraphSet, r: MaxHResult, *, degree: int | str = "auto",
                method: str = "auto", order: int | None = None, upper: float, nec_up: float,
                stochastic: Any = None, target: float = LADDER_TARGET,
                max_lifted_size: int = MAX_LIFTED, rtol: float = 1e-4,
                max_solves: int = RUNG_SOLVES, ladder_solves: int = LADDER_SOLVES,
                form: str = "sos", solver: str = "auto", deadline: Deadline | None = None,
                progress: Callable[[SearchStep], None] | None = None) -> MaxHResult:
    """Climb the ladder above a quadratic :class:`lmicons.MaxHResult`.

    Parameters
    ----------
    gs : GraphSet
    r : MaxHResult
        The CQLF result (with ``h_fals`` when the counterexample search ran).
    degree, method, order
        The plan (:func:`plan_ladder`). ``"auto"``: while the bracket ``(upper - h_lo) /
        upper`` is wider than ``target`` and the ladder's solves stay within
        ``ladder_solves``; without ``h_fals`` (``upper = h_nec``) SOS and path-complete
        rungs go on only while the last one raised ``h_lo`` by more than ``target``
        (relative). Otherwise every rung of the plan, stopping early only when the bracket is
        closed to ``rtol``.
    upper : float
        Where consensus provably fails: ``h_fals``, or ``h_nec`` (rounded up).
    nec_up : float
        ``h_nec`` rounded up (proved).
    stochastic : StochasticCertificate, optional
        The stochastic rung's certificate (computed before the CQLF), if any.
    target, max_lifted_size, rtol, form
        See :func:`plan_ladder` and :func:`lmicons.polysearch.max_h_at_degree`.
    max_solves : int
        SDP solves per rung.
    ladder_solves : int
        SDP solves of the whole ``"auto"`` ladder: a rung starts only while some are left.
    solver : {"auto", "clarabel", "first-order"}
        For the path-complete rungs.
    deadline : Deadline, optional
        The caller's explicit time limit; none by default.
    progress : callable, optional

    Returns
    -------
    MaxHResult
        With ``ladder`` (a rung per kind and order, the stochastic rung and the CQLF first),
        ``h_lo``, ``certificate``, ``kind`` and ``degree`` of the best rung; ``h_hi`` is that
        rung's upper end; ``h_fals`` lowered when the polytope rung's cycle check is lower.

    Raises
    ------
    RuntimeError
        A certificate at or above a checked counterexample (impossible unless a check is
        wrong; never reported as a result).
    """
    from .pcsearch import max_h_path_complete  # noqa: PLC0415
    from .polytope_search import max_h_polytope  # noqa: PLC0415

    rungs, auto = plan_ladder(gs, degree, method=method, order=order,
                              max_lifted_size=max_lifted_size, solver=solver)
    N = gs.n - 1
    steps = list(r.trace)
    best = _Best(r.h_lo if r.certificate is not None else 0.0, r.certificate, "cqlf", 1)
    pc_start = r.certificate                # the path-complete rungs start from this

    def width(h: float) -> float:
        return (upper - h) / upper if upper > 0 else 0.0

    ladder: list[LadderStep] = []
    if stochastic is not None:
        hs = float_below(stochastic.h)
        ladder.append(LadderStep("stochastic", 0, gs.m, hs, None, None, width(hs), 0, 0.0,
                                 "h d_max < 1, a spanning tree in every graph"))
        if hs > best.h * (1 + r.rtol):    # a tie goes to the CQLF (it also certifies rates)
            best = _Best(hs, stochastic, "stochastic", 0)
    proved2 = r.h_hi_proved if r.h_hi_proved_basis == "no-cqlf" else None
    ladder.append(LadderStep("cqlf", 1, N, r.h_lo if r.certificate is not None else None,
                             r.h_hi, proved2, width(best.h), r.sdp_solves,
                             r.seconds - r.falsify_seconds,
                             "CQLF" if r.certificate is not None else r.reason))
    if not (math.isfinite(upper) and upper > 0) or r.verdict is Verdict.DISPROVED:
        return r
    t0 = time.perf_counter()
    solves = 0
    cex = r.counterexample
    prev = best.h
    sdp_rungs = 0
    ran = 0                                 # rungs run (a method asked for runs at least one)
    for rung in rungs:
        if width(best.h) <= (target if auto else rtol) and (ran or method == "auto"):
            break
        if (auto and rung.kind != "polytope" and sdp_rungs and r.h_fals is None
                and best.h - prev <= target * best.h):
            break  # no h_fals to aim at, and the last rung gained little
        skip = rung.skip
        if skip is None and rung.kind != "polytope" and (
                (auto and solves >= ladder_solves) or max_solves == 0):
            skip = f"the ladder's work budget of {ladder_solves} SDP solves is spent"
        if skip is None and deadline is not None and deadline.expired():
            skip = "the time limit is spent"
        if skip is None and rung.kind == "polytope":
            skip = _polytope_skip(cex)
        if skip is not None:
            ladder.append(LadderStep(rung.kind, rung.order, rung.size, None, None, None,
                                     width(best.h), 0, 0.0, f"skipped: {skip}"))
            if rung.skip is None and rung.kind != "polytope":
                break      # the work budget or the time limit is spent: nothing more runs
            continue       # a size gate or an unsuitable cycle: the next kind may still run
        ran += 1
        budget = (max_solves if not auto else
                  min(rung_budget(rung, gs, max_solves), ladder_solves - solves))
        if rung.kind == "polytope":
            t1 = time.perf_counter()
            res = max_h_polytope(gs, cex.cycle, None, rtol=min(rtol, 1e-6),
                                 **POLYTOPE_BUDGET)
            lps = sum(getattr(a, "lps", 0) for a in res.attempts)
            got = None if res.certificate is None else float_below(res.certificate.h)
            if res.counterexample is not None and res.counterexample.h < cex.h:
                cex = res.counterexample      # the candidate's own crossing, checked exactly
            if got is not None and got > best.h:
                best = _Best(got, res.certificate, "polytope", 0)
            upper = min(upper, float_above(cex.h))
            ladder.append(LadderStep("polytope", len(cex.cycle),
                                     0 if res.certificate is None else
                                     len(res.certificate.vertices), got, None, None,
                                     width(best.h), lps, time.perf_counter() - t1,
                                     "certified" if got is not None else res.reason))
            continue
        prev = best.h
        sdp_rungs += 1
        if rung.kind == "sos":
            res = max_h_at_degree(gs, rung.order, best.h, upper, rtol=rtol, max_solves=budget,
                                  form=form, progress=progress, steps=steps, deadline=deadline)
            solves += res.solves
            if res.certificate is not None and float(res.certificate.h) > best.h:
                best = _Best(res.h_lo, res.certificate, "sos", rung.order, res.h_hi)
            ladder.append(LadderStep("sos", rung.order, rung.size, res.h_lo, res.h_hi, None,
                                     width(best.h), res.solves, res.seconds,
                                     "certified" if res.certificate is not None else res.reason))
        else:
            pres = max_h_path_complete(gs, rung.order, best.h, upper, rtol=rtol,
                                       max_solves=budget, solver=solver, start=pc_start,
                                       progress=progress, steps=steps, deadline=deadline)
            solves += pres.solves
            h_pc = pres.h_lo if pres.certificate is not None else None
            if pres.certificate is not None:
                pc_start = pres.certificate
                if h_pc > best.h:
                    best = _Best(h_pc, pres.certificate, "path-complete", rung.order,
                                 pres.h_hi)
            ladder.append(LadderStep("path-complete", rung.order, pres.nodes, h_pc, pres.h_hi,
                                     None, width(best.h), pres.solves, pres.seconds,
                                     "certified" if pres.certificate is not None
                                     else pres.reason))
    if cex is not None and best.cert is not None and Fraction(best.cert.h) >= cex.h:
        raise RuntimeError(f"internal contradiction: a checked certificate at h = "
                           f"{best.cert.h} and a checked counterexample at h = "
                           f"{cex.h} (please report this graph set)")
    seconds = r.seconds + (time.perf_counter() - t0)
    timed = bool(deadline is not None and deadline.hit)
    common = dict(ladder=tuple(ladder), trace=tuple(steps), sdp_solves=r.sdp_solves + solves,
                  seconds=seconds, time_limited=r.time_limited or timed)
    if cex is not r.counterexample:
        h_fals = float_above(cex.h)
        common.update(counterexample=cex, h_fals=h_fals)
    if best.kind == "cqlf":
        if cex is not r.counterexample:
            common["reason"] = r.reason + (f"; the polytope rung's cycle {cycle_str(cex.cycle)} "
                                           f"diverges from h = {decimal_str(cex.h, up=True)}: "
                                           f"h_fals lowered")
        return replace(r, **common)
    if best.claim is not None:
        hi, basis = best.claim, "solver"
    else:
        hi, basis = upper, "h_fals" if cex is not None and upper == float_above(cex.h) \
            else "h_nec"
    return replace(r, verdict=Verdict.CERTIFIED, h_lo=best.h, certificate=best.cert,
                   degree=_degree(best), kind=best.kind, h_hi=hi, h_hi_basis=basis,
                   h_hi_proved=nec_up, h_hi_proved_basis="h_nec", no_cqlf_check=None,
                   reason=_reason(r, best, cex, width(best.h)), **common)


def _polytope_skip(cex: Any) -> str | None:
    """Why the polytope rung cannot run on the counterexample search's cycle (or None)."""
    if cex is None:
        return "no cycle named the candidate (no h_fals)"
    if any(step[0] != "DT" for step in cex.cycle):
        return "the cycle behind h_fals has CT steps (the polytope is built on DT maps)"
    return None


def _degree(best: _Best) -> int | None:
    return {"sos": 2 * best.order, "path-complete": 2, "cqlf": 2}.get(best.kind)


def _what(best: _Best) -> str:
    c = best.cert
    if best.kind == "sos":
        return (f"a polynomial Lyapunov function of degree {2 * best.order} (exact SOS "
                "certificate)")
    if best.kind == "path-complete":
        return (f"a path-complete Lyapunov function ({len(c.pieces)} quadratic pieces on the "
                f"De Bruijn graph of order {best.order})")
    if best.kind == "polytope":
        return (f"an invariant polytope ({len(c.vertices)} vertices; its norm contracts every "
                f"DT map by lambda = {decimal_str(c.lam, up=True)})")
    return "the stochastic bound (h d_max < 1, a spanning tree in every graph)"


def _reason(r: MaxHResult, best: _Best, cex: Any, width: float) -> str:
    """The reason of a max-h result whose best certificate is not the CQLF."""
    lo_text = decimal_str(best.cert.h, up=False)
    parts = [f"h_lo proved exactly by {_what(best)}; every h in (0, h_lo]"]
    if r.certificate is not None:
        q = f"CQLF: certified up to {decimal_str(r.certificate.h, up=False)}"
        if r.h_hi_proved_basis == "no-cqlf":
            q += f", no CQLF for h >= {decimal_str(r.h_hi_proved, up=True)} (proved)"
        parts.append(q)
    if best.claim is not None:
        parts.append("h_hi: Clarabel finds no certificate of this kind and order there (a "
                     "solver claim about the method, not about consensus)")
    if cex is not None:
        parts.append(f"h_fals = {decimal_str(cex.h, up=True)}: the cycle "
                     f"{cycle_str(cex.cycle)} does not converge there "
                     f"({cex.evidence.method}), so the true limit lies in "
                     f"[{lo_text}, {decimal_str(cex.h, up=True)}] (relative width "
                     f"{width:.1e})")
    else:
        parts.append(f"consensus itself may hold up to h_nec = {r.h_nec:.10g}")
    for mark in ("the counterexample search stopped", "the counterexample search's work"):
        stop = r.reason.find(mark)
        if stop >= 0:   # keep what the counterexample search said of its budget
            end = r.reason.find(";", stop)
            parts.append(r.reason[stop:] if end < 0 else r.reason[stop:end])
    return "; ".join(parts)


def climb_rates(gs: GraphSet, r: Any, *, degree: int | str, target: float = LADDER_TARGET,
                max_lifted_size: int = MAX_LIFTED, rtol: float = 1e-4,
                max_solves: int = RUNG_SOLVES, ladder_solves: int = LADDER_SOLVES,
                form: str = "sos", deadline: Deadline | None = None,
                progress: Callable[[SearchStep], None] | None = None) -> Any:
    """Improve the rates of a quadratic :class:`lmicons.DecayRateResult` with polynomial ``V``.

    For each of ``rho_c``, ``kappa`` and ``alpha``: degrees 4, 6, ... (``"auto"``: while the
    rate is more than ``target`` (relative) below its mode-wise limit and the lifted size is
    within ``max_lifted_size``, within ``ladder_solves`` SDP solves in all; an integer: every
    degree up to it). Rates keep the quadratic
    units (``|y| ~ exp(-rho_c t_c) kappa^(t_d / 2)``), so the rungs compare directly.

    Returns
    -------
    DecayRateResult
    """
    if r.verdict is Verdict.DISPROVED:
        return r
    dmax, auto = degree_plan(degree)
    h = Fraction(r.certificate.h) if r.certificate is not None else None
    if h is None:
        return r
    N = gs.n - 1
    steps = list(r.trace)
    solves = 0
    t0 = time.perf_counter()
    kap_lim = -0.5 * math.log(r.kappa_limit) if 0 < r.kappa_limit < 1 else 50.0
    got = {"rho_c": (r.rho_c, r.rho_c_certificate, r.rho_c_limit),
           "kappa": (-0.5 * math.log(r.kappa) if 0 < r.kappa < 1 else 0.0,
                     r.kappa_certificate, kap_lim),
           "alpha": (r.alpha, r.certificate,
                     r.alpha_limit if r.alpha_limit is not None else r.rho_c_limit)}
    notes = []
    for kind, (lo, cert, lim) in list(got.items()):
        if not (lim > 0 and math.isfinite(lim)):
            continue
        for d in range(2, dmax + 1):
            size = lifted_size(N, d)
            if auto and ((lim - lo) <= target * lim or size > max_lifted_size
                         or solves >= ladder_solves):
                break
            if not auto and (lim - lo) <= rtol * lim:
                break
            if deadline is not None and deadline.expired():
                break
            budget = min(max_solves, ladder_solves - solves) if auto else max_solves
            res = search_at_degree(gs, d, Level(kind, h), lo, lim, rtol=rtol,
                                   max_solves=budget, form=form, progress=progress,
                                   steps=steps, deadline=deadline)
            solves += res.solves
            if res.certificate is not None and res.h_lo is not None and res.h_lo > lo:
                lo, cert = res.h_lo, res.certificate
                notes.append(f"{kind} raised by a degree-{res.degree} V")
        got[kind] = (lo, cert, lim)
    rho, rcert, _ = got["rho_c"]
    kexp, kcert, _ = got["kappa"]
    alpha, acert, _ = got["alpha"]
    rho_f = float_below(rcert.rho_c) if rcert is not None else r.rho_c
    kap_f = float_above(kcert.kappa) if kcert is not None else r.kappa
    alpha_f = acert.alpha if acert is not None else r.alpha
    reason = r.reason + ("; " + ", ".join(notes) if notes else
                         "; higher degrees did not improve the rates")
    return replace(r, rho_c=rho_f, kappa=kap_f, alpha=alpha_f, certificate=acert,
                   rho_c_certificate=rcert, kappa_certificate=kcert,
                   sdp_solves=r.sdp_solves + solves, trace=tuple(steps),
                   seconds=r.seconds + time.perf_counter() - t0, reason=reason)
