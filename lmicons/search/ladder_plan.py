"""The ladder's plan: which rungs a graph set gets, in which order, with which budgets.

:func:`plan_ladder` lists the :class:`Rung` objects :func:`lmicons.search.ladder.climb_max_h` climbs
(after the stochastic bound and the CQLF: the invariant polytope, SOS degrees, path-complete
orders), gated by size so that the defaults stay fast: :data:`MAX_LIFTED`,
:data:`PC_MAX_UNKNOWNS`, :data:`PC_MAX_EDGE_WORK`, :data:`POLYTOPE_MAX_N`. Budgets count work,
never seconds (:data:`RUNG_SOLVES`, :data:`LADDER_SOLVES`, :data:`POLYTOPE_BUDGET`,
:func:`rung_budget`). :func:`certificate_rung` names the rung a certificate belongs to. The
climbing itself is :mod:`lmicons.search.ladder`, which re-exports these names.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..proofs.lift import lifted_size
from ..proofs.scope import exact_problem
from ..results import LadderStep
from .polynomial import degree_plan

__all__ = ["LADDER_TARGET", "MAX_LIFTED", "RUNG_SOLVES", "LADDER_SOLVES", "AUTO_MAX_DEGREE",
           "PC_MAX_ORDER", "PC_MAX_UNKNOWNS", "PC_MAX_EDGE_WORK", "POLYTOPE_MAX_N",
           "POLYTOPE_BUDGET", "METHODS", "REFINE_WORK", "Rung", "plan_ladder", "rung_budget",
           "predicted_work", "refine_allowance", "kind_of", "certificate_rung"]


#: ``"auto"`` climbs every rung that fits its gates and budgets while the bracket
#: ``(h_fals - h_lo) / h_fals`` is wider than this; below it, down to the caller's ``rtol``,
#: only the rungs whose :func:`predicted_work` fits :func:`refine_allowance` (the stop rule)
LADDER_TARGET = 5e-3


#: the refinement allowance per agent (reduced dimension + 1), in work units: below
#: :data:`LADDER_TARGET` a rung runs while the predicted work of the rungs run there stays
#: within ``REFINE_WORK (gs.dim + 1)`` (60 units at 10 agents)
REFINE_WORK = 6.0

# the work models of predicted_work (one unit is about a second of one core of the 2-core
# reference machine, measured once: benchmarks/bench_exact_limit.py); formulas of the sizes
# only, so the same input gives the same plan everywhere
_POLY_UNIT, _POLY_BASE = 0.01, 2.2    # a polytope build: 0.01 2.2^N (vertices grow with N)
_SOS_UNIT = 1.1e-6                    # an SOS solve: 1.1e-6 M^4.5 (M the lifted size)
_PC_UNIT = 2e-5                       # a path-complete solve: 2e-5 m^(k+1) N^3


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
#: (about ``m + 1`` per vertex). A failed rung at 10 agents costs about 15 s of CPU per build.
#: A balanced complex polytope (a complex leading pair) gets 600 vertices: its memberships are
#: SOCPs, 10-20 times an LP, and those that close are small (6-160 vertices on the rings of
#: benchmarks/bench_exact_limit.py); a failed complex build at 12 agents costs about 13 s
POLYTOPE_BUDGET = {"max_attempts": 2, "widen": 5000.0, "max_vertices": 3000,
                   "max_generations": 60, "max_lps": 16000, "max_complex_vertices": 600}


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
    not polynomial); both polytope kinds, real and complex, are ``"polytope"``. A linear-sector
    wrapper has its wrapped certificate's.

    Examples
    --------
    >>> import lmicons
    >>> certificate_rung(lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6").certificate)
    ('cqlf', None, 2)
    """
    from ..proofs.complex_polytope import ComplexPolytopeCertificate  # noqa: PLC0415
    from ..proofs.pathcomplete import PathCompleteCertificate  # noqa: PLC0415
    from ..proofs.polynomial import PolynomialCertificate  # noqa: PLC0415
    from ..proofs.polytope import PolytopeCertificate  # noqa: PLC0415
    from ..proofs.sector import SectorCertificate  # noqa: PLC0415
    from ..proofs.stochastic import StochasticCertificate  # noqa: PLC0415

    inner = getattr(cert, "linear", cert)
    if isinstance(inner, PolynomialCertificate):
        return "sos", inner.d, inner.degree
    if isinstance(inner, PathCompleteCertificate):
        return "path-complete", inner.order, 2
    if isinstance(inner, (PolytopeCertificate, ComplexPolytopeCertificate)):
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
        N = gs.dim
        unknowns = gs.m ** rung.order * N * (N + 1) // 2
        if unknowns > 1500:
            return max(3, min(max_solves, round(max_solves * 1500 / unknowns)))
    return max_solves


def predicted_work(rung: Rung, gs: GraphSet, solves: int = RUNG_SOLVES, builds: int = 1
                   ) -> float:
    """The work a rung is predicted to cost, in work units (about a second of one core of
    the reference machine), from the sizes alone: a polytope build ``0.01 * 2.2^N`` (the
    vertices grow about geometrically with the dimension ``N = gs.dim``: 0.01-0.2 at 4-6
    agents, 1-4 at 8, 20-50 at 10, measured), an SOS solve ``1.1e-6 M^4.5`` (0.03 at
    ``M = 10``, 0.5-1 at 20, 8-20 at 35), a path-complete solve ``2e-5 m^(k+1) N^3`` (4 at
    order 3 with 15 agents and ``m = 3``), times the rung's solves (or builds).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> pair = GraphSet.example("directed-switching-pair")            # N = 4
    >>> round(predicted_work(Rung("polytope", 0, 4), pair), 3)
    0.234
    >>> round(predicted_work(Rung("sos", 2, 10), pair), 2)              # 12 solves at M = 10
    0.42
    """
    N = gs.dim
    if rung.kind == "polytope":
        return builds * _POLY_UNIT * _POLY_BASE ** N
    if rung.kind == "sos":
        return solves * _SOS_UNIT * float(rung.size) ** 4.5
    if rung.kind == "path-complete":
        return solves * _PC_UNIT * gs.m ** (rung.order + 1) * float(N) ** 3
    return 0.0


def refine_allowance(gs: GraphSet) -> float:
    """The work the ladder may spend below :data:`LADDER_TARGET`: ``REFINE_WORK (N + 1)``.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> refine_allowance(GraphSet.example("directed-switching-pair"))
    30.0
    """
    return REFINE_WORK * (gs.dim + 1)


def _pc_gate(gs: GraphSet, k: int, solver: str) -> str | None:
    """Why the path-complete rung of order ``k`` does not fit (None if it does). The solver is
    :func:`lmicons.solvers.pclmi.make_pc_problem`'s choice: Clarabel below 36 agents while
    ``edges (n - 1)^2`` stays within :data:`lmicons.solvers.pclmi.CLARABEL_MAX_EDGE_WORK`, first
    order from 36 agents."""
    from ..solvers.firstorder import FO_CROSSOVER  # noqa: PLC0415
    from ..solvers.pclmi import CLARABEL_MAX_EDGE_WORK  # noqa: PLC0415

    N, m = gs.dim, gs.m
    edges = m ** (k + 1)
    size = N + 1                 # the solvers' size: agents, or N + 1 for agents with dynamics
    clarabel = solver == "clarabel" or (solver == "auto" and size < FO_CROSSOVER
                                        and edges * N * N <= CLARABEL_MAX_EDGE_WORK)
    if clarabel:
        unknowns = m ** k * N * (N + 1) // 2
        if unknowns > PC_MAX_UNKNOWNS:
            return f"m^k N (N + 1) / 2 = {unknowns} unknowns > {PC_MAX_UNKNOWNS} (Clarabel)"
        return None
    if solver == "auto" and size < FO_CROSSOVER:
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
    N = gs.dim
    rungs: list[Rung] = []
    if method == "cqlf":
        return rungs, False
    auto = method == "auto"
    if method in ("auto", "polytope"):
        skip = exact_problem(gs, "polytope") or (
            (f"{gs.n} agents > {POLYTOPE_MAX_N}" if gs.n - 1 == N else
             f"dimension {N} > {POLYTOPE_MAX_N - 1}") if auto and N + 1 > POLYTOPE_MAX_N
                else None)
        rungs.append(Rung("polytope", 0, N, skip))
    if method in ("auto", "sos"):
        top = dmax if method == "sos" else AUTO_MAX_DEGREE // 2
        for d in range(2, top + 1):
            M = lifted_size(N, d)
            if exact_problem(gs, "polynomial"):
                rungs.append(Rung("sos", d, M, exact_problem(gs, "polynomial")))
                break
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
