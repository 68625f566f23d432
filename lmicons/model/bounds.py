"""The paper's analytic bounds, the necessary limit ``h_nec`` and the closed-form rates.

Everything here is a formula evaluated in floating point: these numbers are oracles and
context, not certificates. Certificates come from :mod:`lmicons.search.maxh` and are proved by
:mod:`lmicons.proofs.verify`.

Facts used (docs/DESIGN.md sections 4-5):

* ``h_nec = min_s min_i 2 Re(lambda_i) / |lambda_i|^2`` over the eigenvalues of the reduced
  ``Lbar_s``: at ``h >= h_nec`` some DT mode alone does not converge.
* Undirected sets (paper Theorems 1, 3): ``h* = h_nec = min_s 2 / lambda_n(L_s)``, ``P = I``
  is optimal, best rates ``rho_c = min_s lambda_2(L_s)`` and
  ``kappa = max_s max_i (1 - h lambda_i(L_s))^2``.
* One digraph with a spanning tree (Theorem 2): a CQLF exists for every ``h < h_nec``; the
  best rates are ``min Re(lambda)`` and ``max |1 - h lambda|^2`` (suprema).
* Remark 1 (Gershgorin): ``h < 1 / max_s max_i d_ii`` suffices for undirected sets.
* The paper's printed rates (Theorem 1: ``k = (1 - h lambda_2)^2``; Theorem 3: a min where a
  max is needed) are too optimistic; they are reported, labelled as the paper's.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import ArgumentError
from ..proofs.exact import h_nec_of_roots, to_level
from ..solvers.work import past_deadline, time_left
from ..stages import stage
from .graphs import GraphSet
from .subspace import eigenvalue_enclosures, orthonormal_reduced

__all__ = [
    "AnalyticBounds",
    "GraphBounds",
    "PaperRates",
    "analytic_bounds",
    "necessary_h",
    "mode_rate_limits",
    "nonlinear_protocol_bound",
]


@dataclass(frozen=True)
class GraphBounds:
    """Spectral facts of one graph of the set.

    Attributes
    ----------
    graph : str
    has_spanning_tree : bool
    eigenvalues : tuple of complex
        Eigenvalues of ``L`` without one zero eigenvalue (those of ``Lbar``), sorted by real
        part; for agents with dynamics those of the reduced generator ``F``.
    h_nec : float
        ``min 2 Re(lambda) / |lambda|^2`` (0 when the CT mode does not converge): the DT mode
        alone converges iff ``h < h_nec``.
    max_degree : float
        ``max_i d_ii``.
    converges : bool
        Whether the CT mode alone converges (single integrator: a spanning tree; agents: every
        eigenvalue of ``F`` has a positive real part, floating point).

    Examples
    --------
    >>> g = analytic_bounds(GraphSet.example("path-3")).graphs[0]
    >>> g.graph, [round(z.real, 6) for z in g.eigenvalues], round(g.h_nec, 6), g.max_degree
    ('P3', [1.0, 3.0], 0.666667, 2.0)
    """

    graph: str
    has_spanning_tree: bool
    eigenvalues: tuple[complex, ...]
    h_nec: float
    max_degree: float
    converges: bool | None = None

    def __post_init__(self) -> None:
        if self.converges is None:      # the single integrator: a spanning tree
            object.__setattr__(self, "converges", self.has_spanning_tree)

    def to_dict(self) -> dict[str, Any]:
        return {"graph": self.graph, "has_spanning_tree": self.has_spanning_tree,
                "ct_mode_converges": self.converges,
                "eigenvalues": [[z.real, z.imag] for z in self.eigenvalues],
                "h_nec": self.h_nec, "max_degree": self.max_degree}


@dataclass(frozen=True)
class PaperRates:
    """The decay-rate formulas as printed in the paper, evaluated (for comparison only).

    Attributes
    ----------
    theorem : str
    rho_c : float
        The paper's CT rate (``lambda_2`` or ``k1``).
    kappa : float
        The paper's DT factor (``k`` or ``k2 + 1``).
    alpha : float
        The paper's combined rate ``min(rho_c, ln(1/kappa)/2)``.
    formula : str

    Examples
    --------
    >>> p = analytic_bounds(GraphSet.example("path-3"), h=0.6).paper_rates
    >>> p.theorem, round(p.kappa, 6)              # the true DT factor is 0.64
    ('Theorem 1', 0.16)
    """

    theorem: str
    rho_c: float
    kappa: float
    alpha: float
    formula: str

    def to_dict(self) -> dict[str, Any]:
        return dict(theorem=self.theorem, rho_c=self.rho_c, kappa=self.kappa, alpha=self.alpha,
                    formula=self.formula)


@dataclass(frozen=True)
class AnalyticBounds:
    """Analytic bounds of a graph set (and, when ``h`` is given, rate limits at ``h``).

    Attributes
    ----------
    graph_set : str
    n, m : int
    undirected : bool
    graphs : tuple of GraphBounds
    h_nec : float
        Necessary limit: consensus under arbitrary switching fails for every ``h >= h_nec``
        (0.0 when a graph has no spanning tree: then it fails for every ``h``).
    h_nec_graph : str or None
        The graph whose DT mode sets ``h_nec``.
    paper_theorem : str or None
        ``"Theorem 1"``, ``"Theorem 2"``, ``"Theorem 3"``, or None when no theorem of the paper
        applies.
    paper_bound : float or None
        The paper's sufficient bound ``h < paper_bound``.
    paper_note : str
    gershgorin_bound : float
        ``1 / max_s max_i d_ii`` (Remark 1).
    gershgorin_note : str
    h : float or None
        The sampling period the rate fields refer to.
    rho_c_limit, kappa_limit, alpha_limit : float or None
        Mode-wise limits at ``h``: no common quadratic Lyapunov function certifies a CT rate
        above ``rho_c_limit = min_s min Re(lambda)``, a DT factor below
        ``kappa_limit = max_s max |1 - h lambda|^2``, or a combined rate above
        ``alpha_limit``.
    rates_closed_form : bool
        True when these limits are the best certifiable rates (undirected sets, one digraph).
    paper_rates : PaperRates or None
        The paper's printed rate formulas at ``h`` (undirected sets only).

    Examples
    --------
    >>> b = analytic_bounds(GraphSet.example("path-3"), h=0.6)
    >>> b.paper_theorem, round(b.h_nec, 6), b.h_nec_graph, b.consensus_possible
    ('Theorem 1', 0.666667, 'P3', True)
    >>> round(b.rho_c_limit, 6), round(b.kappa_limit, 6), b.rates_closed_form
    (1.0, 0.64, True)
    """

    graph_set: str
    n: int
    m: int
    undirected: bool
    graphs: tuple[GraphBounds, ...]
    h_nec: float
    h_nec_graph: str | None
    paper_theorem: str | None
    paper_bound: float | None
    paper_note: str
    gershgorin_bound: float
    gershgorin_note: str
    h: float | None = None
    rho_c_limit: float | None = None
    kappa_limit: float | None = None
    alpha_limit: float | None = None
    rates_closed_form: bool = False
    paper_rates: PaperRates | None = None
    model: str = "single integrator"

    @property
    def consensus_possible(self) -> bool:
        """False when some graph's CT mode alone does not converge (single integrators: no
        directed spanning tree)."""
        return all(g.converges for g in self.graphs)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "graph_set": self.graph_set, "model": self.model, "n": self.n, "m": self.m,
            "undirected": self.undirected,
            "graphs": [g.to_dict() for g in self.graphs], "h_nec": self.h_nec,
            "h_nec_graph": self.h_nec_graph, "paper_theorem": self.paper_theorem,
            "paper_bound": self.paper_bound, "paper_note": self.paper_note,
            "gershgorin_bound": self.gershgorin_bound, "gershgorin_note": self.gershgorin_note,
        }
        if self.h is not None:
            d.update(h=self.h, rho_c_limit=self.rho_c_limit, kappa_limit=self.kappa_limit,
                     alpha_limit=self.alpha_limit, rates_closed_form=self.rates_closed_form,
                     paper_rates=None if self.paper_rates is None else self.paper_rates.to_dict())
        return d

    def __str__(self) -> str:
        kind = "undirected" if self.undirected else "directed"
        lines = [f"{self.graph_set}: {self.m} {kind} graph(s) on {self.n} agents"
                 + ("" if self.model == "single integrator" else f", agents: {self.model}"), ""]
        ev = "lambda" if self.model == "single integrator" else "nu"
        lines.append(f"  {'graph':<12} {'spanning tree':<14} {'min Re(' + ev + ')':>15} "
                     f"{'max |' + ev + '|':>13} {'h_nec (mode)':>13} {'max d_ii':>9}")
        for g in self.graphs:
            if not g.eigenvalues:     # a large input whose time limit ran out first
                lines.append(f"  {g.graph:<12} {'yes' if g.has_spanning_tree else 'NO':<14} "
                             f"{'not computed (time limit)':>43} {g.max_degree:>9.6g}")
                continue
            re = min(z.real for z in g.eigenvalues)
            mx = max(abs(z) for z in g.eigenvalues)
            lines.append(f"  {g.graph:<12} {'yes' if g.has_spanning_tree else 'NO':<14} "
                         f"{re:>15.6g} {mx:>13.6g} {g.h_nec:>13.7g} {g.max_degree:>9.6g}")
        lines.append("")
        lines.append(f"  h_nec (necessary; fails for h >= h_nec)  {self.h_nec:.7g}"
                     + (f"   [graph {self.h_nec_graph}]" if self.h_nec_graph else ""))
        if self.paper_bound is not None:
            label = f"paper bound ({self.paper_theorem}, sufficient)"
            lines.append(f"  {label:<41}{self.paper_bound:.7g}")
        else:
            lines.append(f"  paper bound: none. {self.paper_note}")
        if self.model == "single integrator":
            lines.append(f"  Gershgorin 1/max d_ii (Remark 1)         "
                         f"{self.gershgorin_bound:.7g}   {self.gershgorin_note}")
        if self.h is not None:
            lines.append("")
            lines.append(f"  at h = {self.h:g}: mode-wise rate limits"
                         + (" (= best certifiable rates)" if self.rates_closed_form else ""))
            lines.append(f"    rho_c <= {self.rho_c_limit:.7g}   kappa >= {self.kappa_limit:.7g}"
                         f"   alpha <= {_fmt(self.alpha_limit)}")
            if self.paper_rates is not None:
                p = self.paper_rates
                lines.append(f"    paper's printed rates ({p.theorem}): rho_c = {p.rho_c:.7g}, "
                             f"kappa = {p.kappa:.7g}, alpha = {_fmt(p.alpha)}   [{p.formula}]")
        return "\n".join(lines)


# Up to this size h_nec comes from the exact characteristic polynomial and certified root
# isolation (0.05 s at n = 50); above it, from floating-point eigenvalues.
_EXACT_SPECTRUM_UP_TO = 60


def _fmt(x: float | None) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.7g}"


def _eigs(Lbar: np.ndarray) -> tuple[complex, ...]:
    ev = np.linalg.eigvals(Lbar)
    return tuple(complex(z) for z in sorted(ev, key=lambda z: (z.real, z.imag)))


# From this size an explicit time limit can cut the (dense) eigendecompositions: each runs in
# a helper thread (LAPACK releases the interpreter) that is given the time left, and a graph
# whose eigenvalues are not ready by then is reported as "not computed" (h_nec inf)
_LIMITED_FROM = 300


def _eigs_limited(Lbar: np.ndarray) -> tuple[complex, ...]:
    """:func:`_eigs`, given only the time left of the ambient time limit (see
    :func:`lmicons.solvers.work.past_deadline`); () when it runs out first (the helper
    thread is left to finish on its own)."""
    left = time_left()
    if left is None:
        return _eigs(Lbar)
    box: list[tuple[complex, ...]] = []
    t = threading.Thread(target=lambda: box.append(_eigs(Lbar)), daemon=True,
                         name="lmicons-eigenvalues")
    t.start()
    t.join(timeout=left)
    if not box:
        past_deadline()         # records the cut: the result says time_limited
        return ()
    return box[0]


def _h_nec_mode(eigs: tuple[complex, ...]) -> float:
    vals = [2.0 * z.real / abs(z) ** 2 for z in eigs if abs(z) > 0]
    return max(0.0, min(vals)) if vals else 0.0


def necessary_h(gs: GraphSet) -> tuple[float, str | None]:
    """The necessary limit ``h_nec`` and the graph that sets it.

    Parameters
    ----------
    gs : GraphSet

    Returns
    -------
    (float, str or None)
        ``h_nec`` (0.0 when some graph has no spanning tree) and the graph's name.

    Examples
    --------
    >>> round(necessary_h(GraphSet.example("paper-example-1"))[0], 6)
    0.811171
    """
    b = analytic_bounds(gs)
    return b.h_nec, b.h_nec_graph


def mode_rate_limits(gs: GraphSet, h: float) -> tuple[float, float]:
    """Mode-wise rate limits at ``h``: ``(min_s min Re(lambda), max_s max |1 - h lambda|^2)``.

    Parameters
    ----------
    gs : GraphSet
    h : float, str or Fraction
        Sampling period (read as in :func:`analytic_bounds`).

    Returns
    -------
    (float, float)
        ``(rho_c_limit, kappa_limit)`` of :class:`AnalyticBounds`: no common quadratic
        Lyapunov function certifies a larger CT rate or a smaller DT factor. When some graph
        has no spanning tree they are ``0.0`` and at least ``1.0``.

    Raises
    ------
    ArgumentError
        If ``h`` is not a positive finite number.

    Examples
    --------
    >>> rho, kappa = mode_rate_limits(GraphSet.example("path-3"), 0.6)
    >>> round(rho, 12), round(kappa, 12)
    (1.0, 0.64)
    """
    b = analytic_bounds(gs, h)
    assert b.rho_c_limit is not None and b.kappa_limit is not None
    return b.rho_c_limit, b.kappa_limit


def analytic_bounds(gs: GraphSet, h: float | str | Fraction | None = None) -> AnalyticBounds:
    """The paper's analytic bounds for a graph set, and rate limits at ``h`` if given.

    Parameters
    ----------
    gs : GraphSet
    h : float, str or Fraction, optional
        Sampling period at which to evaluate the rate formulas.

    Returns
    -------
    AnalyticBounds

    Raises
    ------
    ArgumentError
        If ``h`` is given and is not a positive finite number.

    Examples
    --------
    >>> b = analytic_bounds(GraphSet.example("paper-example-2"))
    >>> b.paper_theorem, round(b.paper_bound, 4), round(b.h_nec, 4)
    ('Theorem 3', 0.4155, 0.4155)
    >>> b = analytic_bounds(GraphSet.example("path-3"), h=0.6)
    >>> round(b.kappa_limit, 6), round(b.paper_rates.kappa, 6)   # true 0.64, paper 0.16
    (0.64, 0.16)

    Notes
    -----
    One eigendecomposition per graph: O(m n^3). Eigenvalues of defective matrices are
    computed in floating point and may be inaccurate; lmicons' disproofs at ``h >= h_nec``
    do not rely on them (they are exact, see :func:`lmicons.certify`).
    """
    if gs.pointwise:            # its maps depend on h: they are taken at the h asked for
        if h is None and gs.bound_h is None:
            raise ArgumentError(f"{gs.model}: the DT maps depend on h (sampled data or a DT "
                                "delay): give h (--h) to evaluate the bounds at")
        gs = gs.at(h if h is not None else gs.bound_h)
    hf: float | None = None
    if h is not None:
        hf = float(to_level(h, "h"))
    reports = gs.spanning_trees()
    lbars = orthonormal_reduced(gs)
    graphs = []
    exact_small = gs.dim <= _EXACT_SPECTRUM_UP_TO and not gs.enclosed
    agents = gs.agent is not None
    for s, (rep, Lb) in enumerate(zip(reports, lbars, strict=True)):
        with stage(f"eigenvalues of graph {gs.graph_names[s]} ({s + 1} of {gs.m}, "
                   f"dimension {gs.dim})"):
            # exact characteristic polynomial + certified roots: right for Jordan blocks too
            roots = eigenvalue_enclosures(gs, s) if exact_small else None
            if roots is not None:
                eigs = tuple(sorted((complex(float(z.real.mid()), float(z.imag.mid()))
                                     for z in roots), key=lambda z: (z.real, z.imag)))
                conv = rep.has_spanning_tree if not agents else all(z.real > 0 for z in roots)
                enc = h_nec_of_roots(roots) if conv else None
                hn = float((enc[0] + enc[1]) / 2) if enc is not None else 0.0
            else:
                eigs = _eigs(Lb) if gs.dim <= _LIMITED_FROM else _eigs_limited(Lb)
                if not eigs:    # a large input and a spent time limit: not computed
                    conv, hn = rep.has_spanning_tree, math.inf
                else:
                    conv = (rep.has_spanning_tree if not agents else
                            min(z.real for z in eigs) > 0)
                    hn = _h_nec_mode(eigs) if conv else 0.0
        graphs.append(GraphBounds(gs.graph_names[s], rep.has_spanning_tree, eigs, hn,
                                  float(np.max(gs.out_degrees[s])), conv))
    graphs_t = tuple(graphs)
    if not all(g.eigenvalues for g in graphs_t):
        return _partial(gs, graphs_t, hf)
    all_trees = all(g.converges for g in graphs_t)
    s_min = min(range(gs.m), key=lambda s: graphs_t[s].h_nec)
    h_nec = graphs_t[s_min].h_nec
    h_nec_graph = graphs_t[s_min].graph
    undirected = gs.undirected
    dmax = max(g.max_degree for g in graphs_t)
    gersh = 1.0 / dmax if dmax > 0 else math.inf
    if undirected:
        gnote = "sufficient for undirected sets (paper Remark 1)"
    else:
        gnote = ("directed set: guarantees only that each DT mode alone converges "
                 "(Remark 1 is stated for undirected graphs)")

    theorem: str | None
    bound: float | None
    if agents:
        gnote = "does not apply to agents with dynamics"
    if not all_trees:
        missing = [g.graph for g in graphs_t if not g.converges]
        theorem, bound = None, None
        note = (f"graph(s) {', '.join(missing)} have no directed spanning tree: consensus fails "
                "for every h (the paper's theorems assume connected graphs / spanning trees)"
                if not agents else
                f"the CT mode of graph(s) {', '.join(missing)} does not converge (F has an "
                "eigenvalue with real part <= 0): consensus fails for every h")
    elif agents and gs.m == 1:
        theorem = "Thm 2 with nu"
        bound = h_nec
        note = ("min 2 Re(nu) / |nu|^2 over the eigenvalues nu of F: tight for one graph (its "
                "CT and DT modes commute)")
    elif agents:
        theorem, bound = None, None
        note = ("the paper's theorems are for single integrators; for switching agents with "
                "dynamics lmicons' certified bracket is the answer here")
    elif undirected:
        theorem = "Theorem 1" if gs.m == 1 else "Theorem 3"
        bound = min(2.0 / max(abs(z) for z in g.eigenvalues) for g in graphs_t)
        note = "min_s 2 / lambda_n(L_s); for undirected sets it equals h_nec and is tight"
    elif gs.m == 1:
        theorem = "Theorem 2"
        bound = h_nec
        note = "min 2 Re(lambda) / |lambda|^2; tight for one digraph"
    else:
        theorem, bound = None, None
        note = ("the paper's theorems do not cover directed switching topologies; "
                "lmicons' certified bracket is the answer here")

    rho_lim = kappa_lim = alpha_lim = None
    paper_rates = None
    closed = False
    if hf is not None:
        rho_lim = (min(min(z.real for z in g.eigenvalues) for g in graphs_t)
                   if all_trees else 0.0)
        kappa_lim = max(max(abs(1.0 - hf * z) ** 2 for z in g.eigenvalues) for g in graphs_t)
        if not all_trees:
            kappa_lim = max(kappa_lim, 1.0)
        alpha_lim = (min(rho_lim, -0.5 * math.log(kappa_lim))
                     if 0 < kappa_lim < 1 and rho_lim > 0 else
                     (rho_lim if kappa_lim == 0 else None))
        closed = all_trees and (undirected or gs.m == 1) and not agents
        if undirected and all_trees and not agents:
            lam2 = [min(z.real for z in g.eigenvalues) for g in graphs_t]
            if gs.m == 1:
                k = (1.0 - hf * lam2[0]) ** 2
                a = min(lam2[0], 0.5 * math.log(1.0 / k)) if 0 < k < 1 else float("nan")
                paper_rates = PaperRates("Theorem 1", lam2[0], k, a,
                                         "k = (1 - h lambda_2)^2, alpha = min(lambda_2, ln(1/k)/2)")
            else:
                k1 = min(lam2)
                k2 = min(-2 * hf * l2 + hf ** 2 * l2 ** 2 for l2 in lam2)
                kk = k2 + 1.0
                b = min(k1, 0.5 * math.log(1.0 / kk)) if 0 < kk < 1 else float("nan")
                paper_rates = PaperRates(
                    "Theorem 3", k1, kk, b,
                    "k1 = min_s lambda_2, k2 = min_s (-2h lambda_2 + h^2 lambda_2^2), "
                    "beta = min(k1, ln(1/(k2+1))/2)")
    return AnalyticBounds(
        graph_set=gs.name, n=gs.n, m=gs.m, undirected=undirected, graphs=graphs_t,
        h_nec=h_nec, h_nec_graph=h_nec_graph, paper_theorem=theorem, paper_bound=bound,
        paper_note=note, gershgorin_bound=gersh, gershgorin_note=gnote, h=hf,
        rho_c_limit=rho_lim, kappa_limit=kappa_lim, alpha_limit=alpha_lim,
        rates_closed_form=closed, paper_rates=paper_rates, model=gs.model)


def _partial(gs: GraphSet, graphs: tuple[GraphBounds, ...], hf: float | None
             ) -> AnalyticBounds:
    """The bounds when an explicit time limit left some graphs' eigenvalues not computed:
    ``h_nec`` over the graphs computed (still a necessary bound: each graph's DT mode fails
    from its own ``h_nec`` on), no paper bound, rate limits over the graphs computed (the
    trivial ones, ``rho_c <= inf`` and ``kappa >= 0``, without any)."""
    done = [g for g in graphs if g.eigenvalues]
    g_min = min(done, key=lambda g: g.h_nec) if done else None
    dmax = max(g.max_degree for g in graphs)
    missing = ", ".join(g.graph for g in graphs if not g.eigenvalues)
    rho = kap = None
    if hf is not None:
        rho = min((min(z.real for z in g.eigenvalues) for g in done), default=math.inf)
        kap = max((max(abs(1.0 - hf * z) ** 2 for z in g.eigenvalues) for g in done),
                  default=0.0)
    return AnalyticBounds(
        graph_set=gs.name, n=gs.n, m=gs.m, undirected=gs.undirected, graphs=graphs,
        h_nec=g_min.h_nec if g_min is not None else math.inf,
        h_nec_graph=g_min.graph if g_min is not None else None, paper_theorem=None,
        paper_bound=None, paper_note=f"the eigenvalues of graph(s) {missing} were not "
        "computed before the time limit (time_limited)",
        gershgorin_bound=1.0 / dmax if dmax > 0 else math.inf,
        gershgorin_note="sufficient for undirected sets (paper Remark 1)" if gs.undirected
        else "directed set: guarantees only that each DT mode alone converges", h=hf,
        rho_c_limit=rho, kappa_limit=kap, alpha_limit=None, model=gs.model)


def nonlinear_protocol_bound(gs: GraphSet, gamma1: float, gamma2: float) -> float:
    """Paper Corollary 1: ``h < (gamma1 / gamma2^2) min_s 2 / lambda_n(L_s)`` suffices for the
    nonlinear protocol ``u_i = sum_j a_ij f(x_j - x_i)`` with ``gamma1 x <= f(x) <= gamma2 x``.

    Parameters
    ----------
    gs : GraphSet
        Undirected, every graph connected.
    gamma1, gamma2 : float
        Sector bounds, ``0 < gamma1 <= gamma2``.

    Returns
    -------
    float

    Raises
    ------
    ArgumentError
        Bad sector bounds, a directed set, or a disconnected graph.

    Examples
    --------
    >>> round(nonlinear_protocol_bound(GraphSet.example("path-3"), 0.5, 1.0), 6)
    0.333333
    """
    try:
        g1, g2 = float(gamma1), float(gamma2)
    except (TypeError, ValueError):
        raise ArgumentError(f"gamma1 and gamma2 must be numbers, got {gamma1!r}, {gamma2!r}"
                            ) from None
    if not (math.isfinite(g1) and math.isfinite(g2) and 0 < g1 <= g2):
        raise ArgumentError(f"need 0 < gamma1 <= gamma2, got gamma1={gamma1!r}, gamma2={gamma2!r}")
    b = analytic_bounds(gs)
    if not b.undirected:
        raise ArgumentError("Corollary 1 is stated for undirected graph sets")
    if b.paper_bound is None:
        raise ArgumentError(b.paper_note)
    return g1 / g2 ** 2 * b.paper_bound
