"""The exact and rigorous check of a dwell certificate (no solver, no floating-point decision).

:func:`verify_dwell` rebuilds the switch graph the model requires
(:func:`lmicons.model.dwell.dwell_graph`) and proves, in the basis ``y_i = x_i - x_n``:

* every piece positive definite and every edge with a DT map ``A_r^k = (I - h Lrat_r)^k``
  or the identity, ``P_u - M^T P_v M > 0``, exactly over the rationals
  (:func:`lmicons.proofs.pathcomplete.verify_edges`);
* every flow ``Lrat_g^T P_u + P_u Lrat_g > 0``, exactly;
* every edge with a CT map ``E = expm(-Lrat_r tau)`` in ball arithmetic: ``E`` is enclosed by
  arb's matrix exponential, ``X = P_u - E^T P_v E`` is a ball matrix holding the true
  (symmetric) matrix, and :func:`ball_positive_definite` proves it positive definite from a
  rational centre ``C`` and a rigorous bound ``rho >= ||X - C||_F``: ``C - rho I > 0``
  exactly;
* on every interval ``[b_(j+1), b_j]`` of the certificate's breakpoints (``b_0 = h``), every
  edge with a ``K``-step map at every ``h'`` of the interval (:func:`interval_positive`: a
  Taylor expansion at ``b_j`` with exact Frobenius bounds of its coefficients).

The decay edges ``P_r - A_r^T P_r A_r = h (F - h G)`` (``G >= 0``) are positive at every
``h' in (0, h]`` once they are at ``h``, and the CT, identity and flow conditions do not
depend on ``h``: so a valid check with breakpoints proves every condition at every ``h'`` in
``[h_from, h]``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from fractions import Fraction

import flint

from ..model.dwell import Dwell, DwellGraph, dwell_graph, map_name
from ..model.graphs import GraphSet
from ..model.subspace import rational_reduced
from .exact import fmpq_matrix, identity, is_positive_definite
from .exact_linalg import _sqrt_up, ball_positive_definite
from .pathcomplete import verify_edges
from .scope import exact_problem, level_problem
from .verify import CheckResult, LMICheck

__all__ = ["ball_positive_definite", "exact_maps", "interval_positive", "taylor_terms",
           "verify_dwell",
           "CT_PREC", "MAX_BREAKPOINTS"]

#: Working precision (bits) of the ball-arithmetic exponentials of the CT edges.
CT_PREC = 192
#: Most breakpoints a certificate may list (each costs one Taylor check per K-step edge).
MAX_BREAKPOINTS = 400
# CT edges with tau ||Lrat||_inf above this are not checked (the ball exponential's scaling
# and squaring grows with the norm; such a flow is numerically the projection onto consensus)
_MAX_CT_NORM = 1e4


def _q(x: Fraction) -> flint.fmpq:
    return flint.fmpq(x.numerator, x.denominator)


def _frac(x: flint.fmpq) -> Fraction:
    return Fraction(int(x.p), int(x.q))


def exact_maps(gs: GraphSet, h: Fraction, graph: DwellGraph) -> dict[tuple, flint.fmpq_mat]:
    """The exact DT and identity maps of a switch graph's edges (CT maps are not exact)."""
    lrats = dict(zip(gs.graph_names, rational_reduced(gs), strict=True))
    k = gs.dim
    eye, hq = identity(k), _q(h)
    out: dict[tuple, flint.fmpq_mat] = {}
    for _, _, M in graph.edges:
        if M in out or M[0] == "E":
            continue
        if M[0] == "I":
            out[M] = eye
        else:
            A = eye - hq * lrats[M[1]]
            P = eye
            for _ in range(M[2]):
                P = A * P
            out[M] = P
    return out


def taylor_terms(Pu: flint.fmpq_mat, Pv: flint.fmpq_mat, L: flint.fmpq_mat, k: int,
                 hi: Fraction) -> list[flint.fmpq_mat]:
    """``C_0, ..., C_2k`` with ``(A^k)^T Pv A^k = sum_d u^d C_d`` at ``h' = hi - u``
    (``A = I - h' L``): ``A = A_hi + u L`` and ``A_hi`` commutes with ``L``, so
    ``A^k = sum_j C(k, j) u^j L^j A_hi^(k-j)``. Exact."""
    n = Pu.nrows()
    eye = identity(n)
    A = eye - _q(hi) * L
    Apow = [eye]
    Lpow = [eye]
    for _ in range(k):
        Apow.append(A * Apow[-1])
        Lpow.append(L * Lpow[-1])
    B = [Lpow[j] * Apow[k - j] * flint.fmpq(math.comb(k, j)) for j in range(k + 1)]
    Bt = [X.transpose() * Pv for X in B]
    C = [flint.fmpq_mat(n, n) for _ in range(2 * k + 1)]
    for i in range(k + 1):
        for j in range(k + 1):
            C[i + j] = C[i + j] + Bt[i] * B[j]
    return C


def interval_positive(Pu: flint.fmpq_mat, Pv: flint.fmpq_mat, L: flint.fmpq_mat, k: int,
                      lo: Fraction, hi: Fraction) -> bool:
    """Prove ``Pu - (A^k)^T Pv A^k > 0`` for every ``A = I - h' L``, ``h'`` in ``[lo, hi]``.

    With ``u = hi - h'`` in ``[0, w]`` (``w = hi - lo``) the edge matrix is
    ``M(u) = M_0 - u C_1 - sum_(d >= 2) u^d C_d`` (:func:`taylor_terms`, exact). Let
    ``S = sum_(d >= 2) w^d f_d`` with rationals ``f_d >= ||C_d||_F`` (``f_d^2 >= ||C_d||_F^2``
    checked exactly), so ``||sum_(d >= 2) u^d C_d||_2 <= S``. If ``M_0 - S I > 0`` and
    ``M_0 - w C_1 - S I > 0`` (exactly), then for every ``u``, ``M_0 - u C_1`` is the convex
    combination ``(1 - u/w) M_0 + (u/w)(M_0 - w C_1)``, so ``M(u) > 0``. The first-order
    term keeps its sign: near a certificate's own ``h``, where ``M_0`` is nearly singular,
    the interval is still about ``sqrt(lambda_min / ||C_2||)`` wide.

    Examples
    --------
    >>> L = fmpq_matrix([[1]])
    >>> P = fmpq_matrix([[1]])                         # 1 - (1 - h)^4 > 0 on (0, 2)
    >>> interval_positive(P, P, L, 2, Fraction(1, 2), Fraction(1)), \\
    ...     interval_positive(P, P, L, 2, Fraction(0), Fraction(1))
    (True, False)
    """
    w = hi - lo
    if w < 0 or lo <= 0:
        return False
    C = taylor_terms(Pu, Pv, L, k, hi)
    n = Pu.nrows()
    S = Fraction(0)
    for d in range(2, 2 * k + 1):
        fro2 = sum((_frac(v) ** 2 for v in C[d].entries()), Fraction(0))
        S += w ** d * _sqrt_up(fro2)
    shift = identity(n) * _q(S)
    M0 = Pu - C[0]
    if not is_positive_definite(M0 - shift).positive_definite:
        return False
    return is_positive_definite(M0 - C[1] * _q(w) - shift).positive_definite


def _ct_edge(Pu: flint.fmpq_mat, Pv: flint.fmpq_mat, L: flint.fmpq_mat, tau: Fraction,
             cache: dict) -> tuple[bool, str]:
    norm = max(sum(abs(_frac(v)) for v in row) for row in L.tolist()) if L.nrows() else 0
    if tau * norm > _MAX_CT_NORM:
        return False, (f"tau ||Lrat||_inf = {float(tau * norm):.3g} > {_MAX_CT_NORM:g}: too "
                       "long for the ball exponential (not checked)")
    with flint.ctx.workprec(CT_PREC):
        key = (id(L), tau)
        if key not in cache:
            cache[key] = flint.arb_mat(L * _q(-tau)).exp()
        E = cache[key]
        X = flint.arb_mat(Pu) - E.transpose() * flint.arb_mat(Pv) * E
        return ball_positive_definite(X)


def verify_dwell(gs: GraphSet, h: Fraction, dwell: Dwell, variant: str,
                 pieces: Sequence[Sequence[Sequence[Fraction]]] | Sequence[flint.fmpq_mat],
                 breakpoints: Sequence[Fraction] = (),
                 graph: DwellGraph | None = None) -> CheckResult:
    """Prove (or refute) a dwell certificate: every condition of the switch graph at ``h``
    (and on the breakpoints' intervals), exactly or in ball arithmetic.

    Parameters
    ----------
    gs : GraphSet
        Exact weights are used.
    h : Fraction
        ``h > 0``.
    dwell : Dwell
    variant : {"dt", "runs", "memory"}
    pieces : sequence of (n-1) x (n-1) rationals (or fmpq_mat)
        One per node of :func:`lmicons.model.dwell.dwell_graph`, basis ``y_i = x_i - x_n``.
    breakpoints : sequence of Fraction
        ``h > b_1 > ... > b_J > 0``: the conditions are also proved at every ``h'`` in
        ``[b_J, h]`` (empty: at ``h`` only).
    graph : DwellGraph, optional
        A recorded graph (from a file): it must be the one the model requires.

    Returns
    -------
    CheckResult
        Valid iff every piece, edge and flow condition is proved.

    Examples
    --------
    ``V = |y|^2`` after DT runs and ``|y|^2 / 2`` in CT blocks prove path-3 at ``h = 0.6``
    with dwell 2 (``I`` below is the identity of the orthonormal basis):

    >>> from lmicons.model.subspace import identity_rational
    >>> gs = GraphSet.example("path-3")
    >>> I = identity_rational(3)
    >>> half = [[x / 2 for x in row] for row in I]
    >>> r = verify_dwell(gs, Fraction(3, 5), Dwell(2), "memory", [I, half])
    >>> r.valid, len(r.checks)
    (True, 6)
    >>> verify_dwell(gs, Fraction(3, 5), Dwell(2), "memory", [I, I]).reason.split(" (")[0]
    'edge DT,P3 -> CT*,P3 [I]: kappa P_u - A^T P_v A is not positive definite'
    >>> verify_dwell(gs, Fraction(1), Dwell(2), "memory", [I, half]).reason.split(":")[0]
    'edge DT,P3 -> DT,P3 [A_P3]'
    """
    t0 = time.perf_counter()
    h = Fraction(h)

    def bad(reason: str, checks: Sequence[LMICheck] = ()) -> CheckResult:
        return CheckResult(False, reason, tuple(checks), time.perf_counter() - t0)

    if h <= 0:
        return bad(f"h = {h} is not > 0")
    if gs.pointwise:
        return bad("dwell certificates are not covered for a pointwise family (sampled-data "
                   "agents, a DT delay): their claims (every h' below, CT modes, intervals) "
                   "are about Euler-form maps")
    lev = level_problem(gs, h) or exact_problem(gs, "dwell")
    if lev:
        return bad(lev)
    try:
        want = dwell_graph(gs.graph_names, dwell, variant)
    except ValueError as exc:
        return bad(str(exc))
    if graph is not None and graph != want:
        return bad("the recorded switch graph is not the one the model requires "
                   f"({len(graph.nodes)} nodes, {len(graph.edges)} edges, {len(graph.flows)} "
                   f"flows recorded; {len(want.nodes)}, {len(want.edges)}, {len(want.flows)} "
                   f"required for {dwell}, variant {variant!r})")
    bps = [Fraction(b) for b in breakpoints]
    if len(bps) > MAX_BREAKPOINTS:
        return bad(f"{len(bps)} breakpoints (at most {MAX_BREAKPOINTS})")
    if any(b <= 0 for b in bps) or any(a <= b for a, b in zip([h, *bps], bps, strict=False)):
        return bad("the breakpoints must decrease strictly from h and stay > 0")
    k = gs.dim
    if len(pieces) != len(want.nodes):
        return bad(f"{len(pieces)} pieces for {len(want.nodes)} nodes")
    mats = []
    for u, P in enumerate(pieces):
        Pm = P if isinstance(P, flint.fmpq_mat) else fmpq_matrix(P)
        if Pm.nrows() != k or Pm.ncols() != k:
            return bad(f"piece {want.node_name(u)} is {Pm.nrows()} x {Pm.ncols()}, expected "
                       f"{k} x {k} for {gs.n} agents")
        mats.append(Pm)
    names = [want.node_name(u) for u in range(len(mats))]
    maps = exact_maps(gs, h, want)
    exact_edges = [(u, v, maps[M], want.edge_name((u, v, M))) for u, v, M in want.edges
                   if M[0] != "E"]
    res = verify_edges(mats, exact_edges, Fraction(1), names)
    checks = list(res.checks)
    if not res.valid:
        return bad(res.reason, checks)
    lrats = dict(zip(gs.graph_names, rational_reduced(gs), strict=True))
    for u, g in want.flows:
        L = lrats[g]
        r = is_positive_definite(L.transpose() * mats[u] + mats[u] * L)
        checks.append(LMICheck(f"flow {names[u]} [{g}]", r.positive_definite, r.method))
        if not r.positive_definite:
            return bad(f"flow {names[u]} [{g}]: Lrat^T P + P Lrat is not positive definite "
                       f"({r.method})", checks)
    cache: dict = {}
    ct = [(u, v, M) for u, v, M in want.edges if M[0] == "E"]
    for u, v, M in ct:
        ok, how = _ct_edge(mats[u], mats[v], lrats[M[1]], M[2], cache)
        name = want.edge_name((u, v, M))
        checks.append(LMICheck(f"edge {name}", ok, how))
        if not ok:
            return bad(f"edge {name}: P_u - E^T P_v E is not proved positive definite ({how})",
                       checks)
    multi = [(u, v, M) for u, v, M in want.edges if M[0] == "A" and M[2] > 1]
    top = h
    for b in bps:
        for u, v, M in multi:
            if not interval_positive(mats[u], mats[v], lrats[M[1]], M[2], b, top):
                name = want.edge_name((u, v, M))
                checks.append(LMICheck(f"edge {name} on [{float(b):.10g}, {float(top):.10g}]",
                                       False, "taylor"))
                return bad(f"edge {name}: not proved on [{float(b):.12g}, {float(top):.12g}] "
                           "(Taylor bound at the upper end)", checks)
        top = b
    if bps:
        checks.append(LMICheck(f"{len(multi)} K-step edges on {len(bps)} intervals down to "
                               f"{float(bps[-1]):.10g}", True, "taylor"))
    what = (f"all {len(checks)} conditions ({len(mats)} pieces, {len(want.edges)} edges, "
            f"{len(want.flows)} flows) proved")
    detail = "exactly over the rationals" + (
        f", {len(ct)} CT edges in ball arithmetic ({CT_PREC} bits)" if ct else "")
    if bps:
        detail += f"; at every h' in [{float(bps[-1]):.12g}, {float(h):.12g}]"
    return CheckResult(True, f"{what} {detail}", tuple(checks), time.perf_counter() - t0)


def maps_summary(graph: DwellGraph) -> list[str]:
    """The conditions of a switch graph in words (one per line)."""
    out = [f"P[{graph.node_name(u)}] > 0" for u in range(len(graph.nodes))]
    out += [f"edge {graph.edge_name(e)}: P_u - M^T P_v M > 0 with M = {map_name(e[2])}"
            for e in graph.edges]
    out += [f"flow {graph.node_name(u)} [{g}]: Lrat_{g}^T P_u + P_u Lrat_{g} > 0"
            for u, g in graph.flows]
    return out
