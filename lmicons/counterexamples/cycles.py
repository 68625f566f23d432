"""Switching cycles and their rigorous check: does a periodic schedule fail to converge?

A *switching cycle* is a finite word of modes, applied in order and then repeated forever:
``("DT", g)`` is one step ``y+ = (I - h Lbar_g) y``, ``("CT", g, tau)`` is the flow
``y+ = expm(-Lbar_g tau) y`` for ``tau > 0`` time units. On the disagreement subspace the
cycle's *transition matrix* is ``T = A_k ... A_2 A_1`` (first step rightmost). If the
spectral radius ``rho(T) >= 1``, the periodic schedule keeps an eigenvector's disagreement
from decaying, so consensus under arbitrary switching is **false** at that ``h``.

The check never trusts floating point for its decision:

* DT-only cycles with rational ``h``: ``T`` is formed exactly over the rationals in the
  basis ``y_i = x_i - x_n``; ``rho(T) >= 1`` is decided by Schur-Cohn on its exact
  characteristic polynomial (roots on the unit circle count), and the root enclosures give a
  rigorous lower bound of ``rho(T)``.
* cycles with CT flows (rational ``tau``): ``expm(-Lrat tau)`` is enclosed in arb ball
  arithmetic, ``T`` is a ball matrix, and ``rho(T) > 1`` is proved by an eigenvalue
  enclosure whose modulus is above 1 for every point of the ball (arb's isolating
  eigenvalue enclosures), or else by the trace bound ``|tr T^p| > (n - 1)`` (which forces
  ``rho(T)^p > 1``). Only strict growth can be proved this way.

A cycle that only floating point says is unstable is *not* a disproof.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import flint
import numpy as np
import scipy.linalg

from ..model.graphs import GraphSet
from ..model.subspace import (
    ball_dt_maps,
    eigenvalue_enclosures,
    orthonormal_reduced,
    rational_reduced,
)
from ..proofs.exact import (
    SCHUR_COHN_MAX_DIM,
    arb_lower,
    charpoly,
    float_below,
    fraction_str,
    identity,
    is_schur_stable,
    root_enclosures,
)
from ..proofs.exact import to_level as _to_level
from ..proofs.scope import level_problem
from ..simulation.schedule import Schedule
from ..solvers.work import long_c_call

__all__ = ["Step", "parse_cycle", "cycle_str", "step_to_list", "transition_matrix", "CycleCheck",
           "check_cycle"]

Step = tuple  # ("DT", graph) or ("CT", graph, tau: Fraction)

# CT steps with tau * ||Lrat||_inf above this are not checked (the ball exponential's
# scaling-and-squaring cost grows with the norm; such a flow is numerically the projection)
_MAX_CT_NORM = 1e4
#: Largest dimension for the ball-arithmetic check of a multi-step cycle (products of ball
#: matrices, traces of powers; measured: 0.3 s for the products at k = 99)
CYCLE_BALL_MAX_DIM = 100
#: Largest dimension for arb's eigenvalue enclosures of a cycle's transition matrix (one C
#: call: 0.1 s at k = 29, 1.9 s at k = 59, 12 s at k = 99)
CYCLE_EIG_MAX_DIM = 60


def parse_cycle(gs: GraphSet, cycle: Iterable[Any]) -> tuple[Step, ...]:
    """Validate a switching cycle against a graph set and normalise it.

    A cycle is a schedule (:class:`lmicons.Schedule`) that is repeated forever, and is parsed
    by the same code.

    Parameters
    ----------
    gs : GraphSet
    cycle : iterable
        Steps ``("DT", graph)`` or ``("CT", graph, tau)``; lists, :class:`lmicons.Segment`
        objects and dicts ``{"mode": "CT", "graph": g, "tau": "1/2"}`` are accepted too.
        ``tau`` is read exactly (``0.1`` is 1/10).

    Returns
    -------
    tuple of tuple
        ``("DT", g)`` and ``("CT", g, Fraction)`` steps.

    Raises
    ------
    ArgumentError
        Empty cycle, unknown mode or graph (the valid names are listed), missing or
        non-positive ``tau``; the message names the step (counted from 0).

    Examples
    --------
    >>> gs = GraphSet.example("path-3")
    >>> parse_cycle(gs, [["DT", "P3"], ("CT", "P3", "0.5")])
    (('DT', 'P3'), ('CT', 'P3', Fraction(1, 2)))
    >>> parse_cycle(gs, [("DT", "G9")])
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: cycle[0] ['DT', 'G9']: unknown graph 'G9'; graphs of 'path-3': P3
    """
    items = list(cycle) if not isinstance(cycle, (Schedule, str, bytes)) else cycle
    sched = Schedule.from_list(items, label="cycle").validate(gs, label="cycle")
    return tuple(("DT", s.graph) if s.kind == "DT" else ("CT", s.graph, s.duration)
                 for s in sched)


def cycle_str(cycle: Sequence[Step]) -> str:
    """A short human-readable form, first step first; a run of one step repeated ``k`` times
    is written once with ``^k``.

    Examples
    --------
    >>> cycle_str([("DT", "G1"), ("CT", "G2", Fraction(1, 2)), ("DT", "G1")])
    'DT(G1) -> CT(G2, 1/2) -> DT(G1)'
    >>> cycle_str([("DT", "G1")] * 8 + [("DT", "G2")] * 2 + [("DT", "G1")])
    'DT(G1)^8 -> DT(G2)^2 -> DT(G1)'
    """
    parts: list[str] = []
    last, run = None, 0
    for s in list(cycle) + [None]:
        if s is not None and last is not None and tuple(s) == tuple(last):
            run += 1
            continue
        if last is not None:
            text = f"DT({last[1]})" if last[0] == "DT" else f"CT({last[1]}, {last[2]})"
            parts.append(text + (f"^{run}" if run > 1 else ""))
        last, run = s, 1
    return " -> ".join(parts)


def step_to_list(step: Step) -> list[str]:
    """A step as it is written in files: ``["DT", graph]`` or ``["CT", graph, "tau"]``
    (``tau`` an exact rational string).

    Examples
    --------
    >>> step_to_list(("CT", "G1", Fraction(1, 3))), step_to_list(("DT", "G2"))
    (['CT', 'G1', '1/3'], ['DT', 'G2'])
    """
    return ["DT", step[1]] if step[0] == "DT" else ["CT", step[1], fraction_str(step[2])]


def transition_matrix(gs: GraphSet, h: object, cycle: Iterable[Any]) -> np.ndarray:
    """Floating-point transition matrix of a cycle on the disagreement subspace.

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
        Sampling period (> 0).
    cycle : iterable
        See :func:`parse_cycle`.

    Returns
    -------
    numpy.ndarray
        ``T = A_k ... A_1`` in the orthonormal basis (``n - 1`` square); its eigenvalues are
        those of the cycle's map without the consensus eigenvalue 1.

    Examples
    --------
    >>> gs = GraphSet.example("path-3")
    >>> T = transition_matrix(gs, "0.6", [("DT", "P3")])
    >>> sorted(np.round(np.abs(np.linalg.eigvals(T)), 12).tolist())    # |1 - 0.6 lambda|
    [0.4, 0.8]
    """
    hq = _to_level(h, "h")
    steps = parse_cycle(gs, cycle)
    index = {g: i for i, g in enumerate(gs.graph_names)}
    lbars = orthonormal_reduced(gs)
    k = gs.dim
    T = np.eye(k)
    for s in steps:
        Lb = lbars[index[s[1]]]
        A = np.eye(k) - float(hq) * Lb if s[0] == "DT" else scipy.linalg.expm(-float(s[2]) * Lb)
        T = A @ T
    return T


@dataclass(frozen=True)
class CycleCheck:
    """Outcome of the rigorous check of a switching cycle. Truthy iff it proves divergence.

    Attributes
    ----------
    valid : bool
        True iff ``rho(T) >= 1`` was proved (DT-only: exactly; with CT flows: ``rho(T) > 1``
        in ball arithmetic).
    reason : str
    rho_lower : float
        A rigorous lower bound of ``rho(T)`` (rounded down to a float); 0.0 when none was
        obtained.
    rho : float
        The floating-point spectral radius, for reading.
    method : str
        ``"Schur-Cohn (exact)"``, ``"arb root enclosure"`` (one graph's DT map repeated),
        ``"arb eigenvalue enclosure"``, ``"arb trace bound"`` or ``"none"``.
    seconds : float

    Examples
    --------
    >>> c = check_cycle(GraphSet.example("path-3"), "0.7", [("DT", "P3")])   # h_nec = 2/3
    >>> c.valid, c.method, round(c.rho, 6)
    (True, 'arb root enclosure', 1.1)
    """

    valid: bool
    reason: str
    rho_lower: float
    rho: float
    method: str
    seconds: float = 0.0

    def __bool__(self) -> bool:
        return self.valid

    def to_dict(self) -> dict[str, Any]:
        return {"valid": self.valid, "reason": self.reason, "rho_lower": self.rho_lower,
                "rho": self.rho, "method": self.method, "seconds": self.seconds}

    def __str__(self) -> str:
        head = "PROVED" if self.valid else "NOT PROVED"
        return f"{head}: {self.reason} [{self.method}, {self.seconds:.3f}s]"


def _exact_dt_transition(gs: GraphSet, h: Fraction, steps: Sequence[Step]) -> flint.fmpq_mat:
    index = {g: i for i, g in enumerate(gs.graph_names)}
    lrats = rational_reduced(gs)
    k = gs.dim
    hq = flint.fmpq(h.numerator, h.denominator)
    maps = {g: identity(k) - lrats[index[g]] * hq for g in {s[1] for s in steps}}
    T = identity(k)
    for s in steps:
        T = maps[s[1]] * T
    return T


def _ball_transition(gs: GraphSet, h: Fraction, steps: Sequence[Step]) -> flint.arb_mat:
    index = {g: i for i, g in enumerate(gs.graph_names)}
    lrats = rational_reduced(gs)
    k = gs.dim
    hq = flint.fmpq(h.numerator, h.denominator)
    cache: dict[Step, flint.arb_mat] = {}
    T = flint.arb_mat(identity(k))
    for s in steps:
        if s not in cache:
            Lr = lrats[index[s[1]]]
            if s[0] == "DT":
                cache[s] = flint.arb_mat(identity(k) - Lr * hq)
            else:
                tau = flint.fmpq(s[2].numerator, s[2].denominator)
                cache[s] = flint.arb_mat(Lr * (-tau)).exp()
        T = cache[s] * T
    return T


def _single_graph_dt(gs: GraphSet, h: Fraction, graph: str) -> tuple[bool, Fraction] | None:
    """Decide ``max |1 - h lambda| >= 1`` over the eigenvalues of ``Lrat_graph`` from
    rigorous root enclosures: (True, lower bound of that max), (False, 0), or None if a ball
    straddles the unit circle."""
    roots = eigenvalue_enclosures(gs, gs.graph_names.index(graph))
    if roots is None:            # beyond the enclosures' size gate: not decided here
        return None
    with flint.ctx.workprec(256):      # h may sit within 1e-16 of the boundary
        hb = flint.acb(flint.arb(flint.fmpq(h.numerator, h.denominator)))
        best = Fraction(0)
        undecided = False
        for lam in roots:
            mod = abs(1 - hb * lam)
            if mod >= 1:
                best = max(best, arb_lower(mod))
            elif not mod < 1:
                undecided = True
    if best >= 1:
        return True, best
    return None if undecided else (False, Fraction(0))


def _float_radius(gs: GraphSet, h: Fraction, steps: Sequence[Step]) -> float:
    """Floating-point spectral radius, for reading only (nan when floats overflow)."""
    with np.errstate(all="ignore"):
        try:
            T = transition_matrix(gs, h, steps)
            if not np.all(np.isfinite(T)):
                return math.nan
            return float(max(abs(np.linalg.eigvals(T)))) if T.size else 0.0
        except (np.linalg.LinAlgError, ValueError, OverflowError):
            return math.nan


def _lower_float(x: Fraction) -> float:
    """``float_below`` that saturates at the largest float (still a valid lower bound)."""
    try:
        return float_below(x)
    except OverflowError:
        return sys.float_info.max


def _abs_lower(z: flint.acb) -> Fraction:
    return arb_lower(abs(z))


def _prove_growth(T: flint.arb_mat, k: int) -> tuple[Fraction | None, str]:
    """A rigorous lower bound ``> 1`` of ``rho(T)`` for a ball matrix, or (None, why)."""
    A = flint.acb_mat(T)
    for multiple in (False, True) if k <= CYCLE_EIG_MAX_DIM else ():
        # isolating enclosures (each ball holds one eigenvalue), then, for repeated
        # eigenvalues, cluster enclosures (each ball holds at least one)
        try:
            with long_c_call():
                eigs = A.eig(multiple=multiple)
        except ValueError:
            continue
        finite = [z for z in eigs if z.is_finite()]
        if finite:
            lo = max(_abs_lower(z) for z in finite)
            if lo > 1:
                return lo, "arb eigenvalue enclosure"
    # trace bound: |tr T^p| <= (n-1) rho^p, so |tr T^p| > n-1 proves rho > 1
    P = T
    p = 1
    for _ in range(8):
        tr = abs(flint.acb(P.trace()))
        lo_tr = arb_lower(tr)
        if lo_tr > k:
            # rho >= (|tr|/k)^(1/p) > 1
            bound = flint.arb(flint.fmpq(lo_tr.numerator, lo_tr.denominator) / k) ** (
                flint.fmpq(1, p))
            # (the bound is > 1; its ball's lower end may round to 1: then 1 is reported)
            return max(arb_lower(bound), Fraction(1)), "arb trace bound"
        P = P * P
        p *= 2
    return None, "the ball enclosures do not prove rho(T) > 1"


def check_cycle(gs: GraphSet, h: object, cycle: Iterable[Any], *, prec: int = 128) -> CycleCheck:
    """Prove rigorously that a switching cycle does not converge (``rho(T) >= 1``).

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
        Sampling period (> 0), read exactly.
    cycle : iterable
        See :func:`parse_cycle`; CT durations are read exactly.
    prec : int
        Working precision (bits) of the ball arithmetic used for cycles with CT flows.

    Returns
    -------
    CycleCheck
        ``valid`` iff the periodic schedule repeating ``cycle`` provably keeps some
        disagreement from decaying, so consensus under arbitrary switching fails at ``h``.

    Raises
    ------
    ArgumentError
        Bad ``h`` or a bad cycle (see :func:`parse_cycle`).

    Examples
    --------
    >>> gs = GraphSet.example("path-3")                         # h_nec = 2/3
    >>> check_cycle(gs, "2/3", [("DT", "P3")]).valid            # |1 - (2/3) 3| = 1 exactly
    True
    >>> check_cycle(gs, "0.6", [("DT", "P3"), ("CT", "P3", 1)]).valid
    False

    Notes
    -----
    DT-only cycles: first ``k = n - 1`` ball matrix products and arb's eigenvalue
    enclosures (a ball strictly outside the unit disk proves growth; fast); otherwise
    ``k = n - 1`` rational matrix products, an exact characteristic polynomial and an
    O(k^2) Schur-Cohn recursion (the rationals grow with the cycle length; roots on the
    unit circle count as not converging). With CT flows: one ball matrix exponential
    per distinct step, ``k^3`` ball products, arb's isolating eigenvalue enclosures
    (Rump / van der Hoeven-Mourrain).
    """
    t0 = time.perf_counter()
    hq = _to_level(h, "h")
    steps = parse_cycle(gs, cycle)
    k = gs.dim
    lev = level_problem(gs, hq)
    if lev is None and gs.pointwise and any(s[0] != "DT" for s in steps):
        lev = "a sampled-data (ZOH) model has no CT mode: its cycles are DT steps only"
    if lev is not None:
        return CycleCheck(False, lev, 0.0, 0.0, "model", time.perf_counter() - t0)
    rho = _float_radius(gs, hq, steps)
    if gs.enclosed:
        # sampled data with a non-nilpotent A: the maps are ball enclosures, so growth is
        # proved in ball arithmetic or not at all (no exact Schur-Cohn)
        maps = dict(zip(gs.graph_names, ball_dt_maps(gs, hq), strict=True))
        with flint.ctx.workprec(max(prec, 192)):
            T = flint.arb_mat(identity(k))
            for s in steps:
                T = maps[s[1]] * T
            lo, method = _prove_growth(T, k)
        if lo is not None:
            return CycleCheck(True, f"rho(T) > 1 in ball arithmetic, the sampled-data maps "
                              f"enclosed (rho(T) ~ {rho:.10g}, rigorous lower bound "
                              f"{_lower_float(lo):.10g})", _lower_float(lo), rho,
                              method + " (ball maps)", time.perf_counter() - t0)
        return CycleCheck(False, f"not proved: {method} (the sampled-data maps are ball "
                          f"enclosures; rho(T) ~ {rho:.10g})", 0.0, rho, "none",
                          time.perf_counter() - t0)
    if all(s[0] == "DT" for s in steps) and len({s[1] for s in steps}) == 1:
        # one graph's DT map, repeated: eigenvalues (1 - h lambda)^len, decided from the
        # rigorous eigenvalue enclosures of Lrat (small integers, fast even at n = 100)
        decided = _single_graph_dt(gs, hq, steps[0][1])
        if decided is not None:
            valid, lo = decided
            p = len(steps)
            if valid:
                return CycleCheck(True, f"rigorous: some eigenvalue lambda of Lrat_{steps[0][1]}"
                                  f" has |1 - h lambda| >= 1, so rho(T) >= 1 (rho(T) ~ "
                                  f"{rho:.10g})", _lower_float(lo ** p), rho,
                                  "arb root enclosure", time.perf_counter() - t0)
            return CycleCheck(False, f"rigorous: every eigenvalue lambda of Lrat_{steps[0][1]} "
                              f"has |1 - h lambda| < 1 (rho(T) ~ {rho:.10g}); this cycle "
                              f"converges", 0.0, rho, "arb root enclosure",
                              time.perf_counter() - t0)
    if all(s[0] == "DT" for s in steps):
        # growth is usually proved fast in ball arithmetic (the exact characteristic
        # polynomial of a long product has huge coefficients); the exact Schur-Cohn test
        # decides the rest, including roots on the unit circle
        if k <= CYCLE_BALL_MAX_DIM:
            with flint.ctx.workprec(max(prec, 192)):
                lo, method = _prove_growth(_ball_transition(gs, hq, steps), k)
            if lo is not None:
                return CycleCheck(True, f"rho(T) > 1 in ball arithmetic ({_growth_text(rho, lo)})",
                                  _lower_float(lo), rho, method, time.perf_counter() - t0)
        if k > SCHUR_COHN_MAX_DIM:
            return CycleCheck(False, f"not decided: at dimension {k} the ball enclosures do "
                              f"not prove rho(T) > 1 and the exact test is beyond its size gate "
                              f"({SCHUR_COHN_MAX_DIM}) (rho(T) ~ {rho:.10g})", 0.0, rho,
                              "none", time.perf_counter() - t0)
        T = _exact_dt_transition(gs, hq, steps)
        p = charpoly(T)
        if is_schur_stable(p):
            return CycleCheck(False, f"exact: every eigenvalue of T has modulus < 1 "
                              f"(rho(T) ~ {rho:.10g}); this cycle converges",
                              0.0, rho, "Schur-Cohn (exact)", time.perf_counter() - t0)
        # Schur-Cohn proved some root of modulus >= 1: the lower bound is at least 1
        exact_lo = max(max((_abs_lower(z) for z in root_enclosures(p)), default=Fraction(0)),
                       Fraction(1))
        return CycleCheck(True, f"exact: T has an eigenvalue of modulus >= 1 "
                          f"({_growth_text(rho, exact_lo, strict=False)})",
                          _lower_float(exact_lo), rho, "Schur-Cohn (exact)",
                          time.perf_counter() - t0)
    if k > CYCLE_BALL_MAX_DIM:
        return CycleCheck(False, f"not decided: a cycle with CT steps at dimension {k} is "
                          f"beyond the size gate ({CYCLE_BALL_MAX_DIM}) of the ball-arithmetic "
                          f"exponential (rho(T) ~ {rho:.10g})", 0.0, rho, "none",
                          time.perf_counter() - t0)
    lrats = rational_reduced(gs)
    index = {g: i for i, g in enumerate(gs.graph_names)}
    for s in steps:
        if s[0] == "CT":
            Lr = lrats[index[s[1]]]
            norm = max(sum(abs(Fraction(int(v.p), int(v.q))) for v in row)
                       for row in Lr.tolist())
            if s[2] * norm > _MAX_CT_NORM:
                return CycleCheck(False, f"a CT step ({s[1]}, tau = {float(s[2]):.6g}) is "
                                  f"too long for the ball-arithmetic exponential "
                                  f"(tau ||Lrat||_inf > {_MAX_CT_NORM:g}); not checked",
                                  0.0, rho, "none", time.perf_counter() - t0)
    with flint.ctx.workprec(prec):
        T = _ball_transition(gs, hq, steps)
        lo, method = _prove_growth(T, k)
    secs = time.perf_counter() - t0
    if lo is None:
        return CycleCheck(False, f"{method} (rho(T) ~ {rho:.10g})", 0.0, rho,
                          "none", secs)
    return CycleCheck(True, f"rho(T) > 1 in ball arithmetic ({_growth_text(rho, lo)})",
                      _lower_float(lo), rho, method, secs)


def _growth_text(rho: float, lo: Fraction, strict: bool = True) -> str:
    """``rho(T)`` and its rigorous lower bound in words that agree with the claim (``> 1``
    or ``>= 1``): a bound that rounds to 1 in ten digits is shown as ``1 + 3.2e-11``.

    Examples
    --------
    >>> _growth_text(1.00000000003, Fraction(1) + Fraction(3, 10**11))
    'rho(T) ~ 1 + 3e-11, rigorous lower bound 1 + 3e-11'
    >>> _growth_text(1.5, Fraction(7, 5))
    'rho(T) ~ 1.5, rigorous lower bound 1.4'
    """
    def show(x: float | Fraction) -> str:
        text = f"{float(x):.10g}"
        if text == "1" and x != 1:
            d = float(Fraction(x) - 1) if isinstance(x, Fraction) else x - 1.0
            return f"1 {'+' if d > 0 else '-'} {abs(d):.2g}"
        return text
    if strict and lo <= 1:
        bound = "rigorous lower bound: > 1 (the trace bound)"
    else:
        bound = f"rigorous lower bound {show(lo)}"
    r = show(rho) if math.isfinite(rho) else "not computable in floating point"
    return f"rho(T) ~ {r}, {bound}"
