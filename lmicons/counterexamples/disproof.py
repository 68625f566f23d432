"""Mode-wise disproofs: a single mode that, used forever, breaks the claim.

Under arbitrary switching the signal may stay in one mode forever, so

* a graph without a directed spanning tree breaks consensus (CT mode: a second zero
  eigenvalue of ``L_s``); for agents with dynamics, a CT mode whose reduced generator
  ``-F_s`` is not Hurwitz (which for the single integrator is the same thing);
* ``h`` with ``rho(I - h Lbar_s) >= 1`` for some ``s`` breaks it (DT mode ``s``);
* a CT rate ``rho_c > Re(lambda)`` or a DT factor ``kappa < |1 - h lambda|^2`` for some
  eigenvalue of some ``L_s`` cannot hold for that mode (so no certificate of those rates
  exists).

Every disproof here is checked rigorously: spanning trees combinatorially (agents: the
exact Hurwitz test of ``-F_s``, Cayley transform and Schur-Cohn), DT convergence
exactly (Schur-Cohn on the exact characteristic polynomial of ``I - h Lrat_s``), rate
violations with arb root enclosures (proved only when the ball lies strictly on the wrong
side; a rate exactly at the limit is not disproved).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..model.graphs import GraphSet
from ..model.subspace import (
    BALL_ENCLOSURE_MAX_DIM,
    CHEAP_ENCLOSURE_DIM,
    ball_dt_maps,
    eigenvalue_enclosures,
    orthonormal_reduced,
    rational_reduced,
)
from ..proofs.exact import (
    SCHUR_COHN_MAX_DIM,
    charpoly,
    float_above,
    h_nec_of_roots,
    identity,
    is_hurwitz_stable,
    is_schur_stable,
    root_enclosures,
)
from ..results import Disproof
from ..solvers.work import past_deadline
from ..stages import stage

__all__ = ["ct_mode_disproof", "spanning_tree_disproof", "dt_mode_disproof", "dt_mode_status",
           "rate_disproof", "h_nec_upper", "rayleigh_lower"]

# DT modes whose floating-point spectral radius is below 1 - this are not sent to the exact
# test (it could only confirm stability); defective eigenvalues are perturbed by about
# eps^(1/k), so the margin is generous.
_SCREEN = 1e-4


def ct_mode_disproof(gs: GraphSet) -> Disproof | None:
    """Disproof when some CT mode alone does not reach consensus, else None.

    For the single integrator that is a graph without a directed spanning tree; for agents
    with dynamics (``gs.agent``), a reduced generator ``F_s`` with an eigenvalue of real part
    ``<= 0`` (``-F_s`` not Hurwitz: the disagreement along it never decays). A sampled-data
    (``"zoh"``) model has no CT mode: None (its DT modes are decided by
    :func:`dt_mode_disproof`).

    Parameters
    ----------
    gs : GraphSet

    Returns
    -------
    Disproof or None
        For the first such graph: ``kind="no-spanning-tree"`` (the groups that hear no one
        else in ``detail``) or, for agents, ``kind="ct-mode-not-converging"`` with the
        (floating-point) eigenvalue of ``F_s`` of least real part; None when every CT mode
        converges.

    Examples
    --------
    >>> gs = GraphSet.from_adjacency([[[0, 0, 0], [1, 0, 0], [0, 0, 0]]])
    >>> d = ct_mode_disproof(gs)
    >>> d.kind, d.graph, d.detail[:46]
    ('no-spanning-tree', 'G1', 'no directed spanning tree: the groups {1}; {3}')
    >>> from lmicons import Agent
    >>> d = ct_mode_disproof(GraphSet.example("path-3").with_agent(Agent.double_integrator(1, 0)))
    >>> d.kind, d.method                         # kv = 0: undamped oscillation
    ('ct-mode-not-converging', 'Hurwitz test (exact: Cayley transform, Schur-Cohn)')

    Notes
    -----
    Agents: a floating-point screen passes modes whose eigenvalues all have real part above
    ``1e-6`` times their largest modulus (they can only be confirmed); the others are decided
    exactly on the characteristic polynomial of ``-Frat_s``.
    """
    if gs.pointwise:
        return None          # a sampled-data model has no CT mode: its DT modes decide
    if gs.agent is not None:
        return _agent_ct_disproof(gs)
    for rep in gs.spanning_trees():
        if not rep.has_spanning_tree:
            groups = "; ".join("{" + ", ".join(g) + "}" for g in rep.closed_groups)
            return Disproof(
                kind="no-spanning-tree", graph=rep.graph, mode="CT", eigenvalue=0j,
                detail=(f"no directed spanning tree: the groups {groups} hear no one outside "
                        "themselves, so their disagreement never decays (L has a second zero "
                        "eigenvalue)"),
                method="combinatorial")
    return None


#: the former name of :func:`ct_mode_disproof` (single integrators: a spanning tree missing)
spanning_tree_disproof = ct_mode_disproof


def _agent_ct_disproof(gs: GraphSet) -> Disproof | None:
    for name, Fb, Fr in zip(gs.graph_names, orthonormal_reduced(gs), rational_reduced(gs),
                            strict=True):
        ev = np.linalg.eigvals(Fb)
        i = int(np.argmin(ev.real))
        scale = max(1.0, float(np.max(np.abs(ev))))
        if ev[i].real > 1e-6 * scale:
            continue
        if gs.dim > SCHUR_COHN_MAX_DIM:
            # above the exact test's size gate: a ball strictly in the left half-plane
            roots = eigenvalue_enclosures(gs, gs.graph_names.index(name))
            if roots is not None and any(z.real < 0 for z in roots):
                lam = complex(ev[i])
                return Disproof(
                    kind="ct-mode-not-converging", graph=name, mode="CT", eigenvalue=lam,
                    detail=(f"the CT mode y' = -F y of this graph does not converge: F has "
                            f"an eigenvalue with real part < 0 (about {_c(lam)})"),
                    method="arb root enclosure")
            continue
        if not is_hurwitz_stable(charpoly(-Fr)):
            lam = complex(ev[i])
            return Disproof(
                kind="ct-mode-not-converging", graph=name, mode="CT", eigenvalue=lam,
                detail=(f"the CT mode y' = -F y of this graph does not converge: F has an "
                        f"eigenvalue with real part <= 0 (about {_c(lam)}), so the agents' "
                        "disagreement along it never decays"),
                method="Hurwitz test (exact: Cayley transform, Schur-Cohn)")
    return None


def _worst_eig(Lb: np.ndarray, h: float) -> tuple[complex, float]:
    ev = np.linalg.eigvals(Lb)
    mags = np.abs(1.0 - h * ev)
    i = int(np.argmax(mags))
    return complex(ev[i]), float(mags[i])


def dt_mode_disproof(gs: GraphSet, h: Fraction) -> Disproof | None:
    """Disproof when some DT mode ``x+ = (I - h L_s) x`` alone does not converge, else None.

    Parameters
    ----------
    gs : GraphSet
        Every graph should have a spanning tree (check that first).
    h : Fraction
        Sampling period.

    Returns
    -------
    Disproof or None
        For the first graph whose ``I - h Lrat_s`` has an eigenvalue of modulus ``>= 1``:
        ``kind="dt-mode-not-converging"`` with the (floating-point) eigenvalue ``lambda`` of
        ``L_s`` that maximises ``|1 - h lambda|``; None when no DT mode is proved not to
        converge (:func:`dt_mode_status` also says which modes were not decided).

    Examples
    --------
    >>> gs = GraphSet.example("path-3")               # eigenvalues 1, 3: h_nec = 2/3
    >>> dt_mode_disproof(gs, Fraction(2, 3)).eigenvalue
    (3+0j)
    >>> dt_mode_disproof(gs, Fraction(66, 100)) is None
    True

    Notes
    -----
    Every decision is rigorous and its cost is bounded by size gates (counts, so the same
    input is treated the same everywhere): floating point only screens out modes that are
    clearly stable; up to :data:`lmicons.proofs.exact.SCHUR_COHN_MAX_DIM` the exact
    characteristic polynomial of ``I - h Lrat_s`` is tested with Schur-Cohn (roots on the
    unit circle count as not converging); above it ``|1 - h lambda|`` is decided on the
    rigorous eigenvalue enclosures of ``Lrat_s`` (arb balls, up to
    :data:`lmicons.model.subspace.BALL_ENCLOSURE_MAX_DIM`); for undirected graphs of any
    size an exact Rayleigh quotient can prove divergence; otherwise a mode is not tested.
    """
    return dt_mode_status(gs, h)[0]


def _dt_ball_decision(roots: tuple[flint.acb, ...], h: Fraction
                      ) -> tuple[str, complex, flint.arb | None]:
    """From eigenvalue enclosures of ``Lrat``: ``("diverges", lambda, |1 - h lambda|)`` when
    some ball has ``|1 - h lambda| >= 1`` on all of it, ``("converges", ...)`` when every
    ball has it ``< 1``, else ``("undecided", ...)`` (a ball straddles the unit circle)."""
    worst: tuple[float, complex, flint.arb | None] = (-1.0, 0j, None)
    undecided = False
    with flint.ctx.workprec(256):      # h may sit within 1e-16 of the boundary
        hb = flint.acb(flint.arb(flint.fmpq(h.numerator, h.denominator)))
        for lam in roots:
            mod = abs(1 - hb * lam)
            if mod >= 1:
                if float(mod.mid()) > worst[0]:
                    z = complex(float(lam.real.mid()), float(lam.imag.mid()))
                    worst = (float(mod.mid()), z, mod)
            elif not mod < 1:
                undecided = True
    if worst[2] is not None:
        return "diverges", worst[1], worst[2]
    return ("undecided" if undecided else "converges"), 0j, None


def dt_mode_status(gs: GraphSet, h: Fraction) -> tuple[Disproof | None, tuple[str, ...]]:
    """The DT-mode disproof, with what could not be decided.

    Parameters
    ----------
    gs : GraphSet
    h : Fraction

    Returns
    -------
    (Disproof or None, tuple of str)
        The disproof of :func:`dt_mode_disproof`, and one note per DT mode that was not
        decided: its dimension is beyond every size gate of the rigorous tests (then it is
        not tested at all; see :data:`lmicons.model.subspace.BALL_ENCLOSURE_MAX_DIM`), its
        enclosures straddle the unit circle above the exact test's gate, or the explicit
        time limit has passed.

    Examples
    --------
    >>> dt_mode_status(GraphSet.example("path-3"), Fraction(1, 2))
    (None, ())
    """
    hf = float(h)
    if gs.enclosed:
        d = _enclosed_dt_disproof(gs, h, orthonormal_reduced(gs))
        return d, (() if d is not None else
                   ("DT modes: the ball enclosures of the sampled-data maps prove no growth",))
    k = gs.dim
    notes: list[str] = []
    hq = flint.fmpq(h.numerator, h.denominator)
    for s, name in enumerate(gs.graph_names):
        if k > CHEAP_ENCLOSURE_DIM and past_deadline():
            notes.append(f"DT mode {name}: not decided (the time limit is spent)")
            continue
        with stage(f"DT-mode test, graph {name} (dimension {k})"):
            lam, mag = 0j, math.nan
            if k <= BALL_ENCLOSURE_MAX_DIM:
                # floating point only screens out modes that are clearly stable
                lam, mag = _worst_eig(orthonormal_reduced(gs)[s], hf)
                if mag < 1.0 - _SCREEN:
                    continue
            if k <= SCHUR_COHN_MAX_DIM:
                A = identity(k) - hq * rational_reduced(gs)[s]
                if not is_schur_stable(charpoly(A)):
                    return _dt_disproof(gs, name, h, lam, mag, "Schur-Cohn (exact)"), ()
                continue
            roots = eigenvalue_enclosures(gs, s)
            if roots is not None:
                verdict, z, mod = _dt_ball_decision(roots, h)
                if verdict == "diverges":
                    assert mod is not None
                    return _dt_disproof(gs, name, h, z, float(mod.mid()),
                                        "arb root enclosure"), ()
                if verdict == "undecided":
                    notes.append(f"DT mode {name}: |1 - h lambda| is within the eigenvalue "
                                 "enclosures' radius of 1 (not decided)")
                continue
            if gs.undirected and gs.agent is None and gs.delay is None:
                d = _rayleigh_disproof(gs, s, h)
                if d is not None:
                    return d, ()
            why = (f"the dimension {k} is above the size gate {BALL_ENCLOSURE_MAX_DIM} of "
                   "rigorous eigenvalue enclosures" if k > BALL_ENCLOSURE_MAX_DIM else
                   "the time limit is spent" if past_deadline() else
                   "its eigenvalue discs overlap beyond the exact route's size gate")
            notes.append(f"DT mode {name}: not decided ({why})")
    return None, _grouped(notes)


def _enclosed_dt_disproof(gs: GraphSet, h: Fraction, lbars: tuple) -> Disproof | None:
    """:func:`dt_mode_disproof` for ball maps (sampled data, non-nilpotent ``A``): growth of a
    mode's map proved by arb's eigenvalue enclosures of its ball, or no disproof."""
    from .cycles import _prove_growth  # noqa: PLC0415 - the ball growth test of the cycles

    hf = float(h)
    for name, Lb, M in zip(gs.graph_names, lbars, ball_dt_maps(gs, h), strict=True):
        lam, mag = _worst_eig(Lb, hf)
        if mag < 1.0 - _SCREEN:
            continue
        with flint.ctx.workprec(192):
            lo, how = _prove_growth(M, gs.dim)
        if lo is not None:
            return Disproof(
                kind="dt-mode-not-converging", graph=name, mode="DT", eigenvalue=lam,
                detail=(f"the sampled-data map of this graph has an eigenvalue of modulus > 1 "
                        f"at h = {h} (z = {_c(1 - hf * complex(lam))}, |z| = {mag:.10g}; the "
                        "map's ball encloses e^(hA)), so staying in this DT mode never "
                        "reaches consensus"),
                method=f"{how} (ball maps)")
    return None


def _grouped(notes: list[str]) -> tuple[str, ...]:
    """``DT mode G1: not decided (x)``, ``DT mode G2: ...(x)`` as ``DT modes G1, G2: ...``."""
    by: dict[str, list[str]] = {}
    for text in notes:
        name, _, rest = text[len("DT mode "):].partition(": ")
        by.setdefault(rest, []).append(name)
    return tuple((f"DT mode {names[0]}" if len(names) == 1 else
                  f"DT modes {', '.join(names)}") + f": {rest}" for rest, names in by.items())


def _dt_disproof(gs: GraphSet, name: str, h: Fraction, lam: complex, mag: float,
                 method: str) -> Disproof:
    if gs.agent is None and not gs.lag:
        detail = (f"I - h L has an eigenvalue of modulus >= 1 at h = {h}: "
                  f"|1 - h lambda| = {mag:.10g} for lambda = {_c(lam)}, so staying in "
                  f"this DT mode never reaches consensus (h >= h_nec of this graph)")
    else:
        what = (f"the lifted DT map (delay of {gs.lag} step(s))" if gs.lag else
                "the sampled-data map" if gs.pointwise else "the DT map I - h F")
        z = 1 - float(h) * complex(lam)
        detail = (f"{what} of this graph has an eigenvalue of modulus >= 1 at h = {h} "
                  f"(z = {_c(z)}, |z| = {mag:.10g}), so staying in this DT mode never "
                  "reaches consensus")
    return Disproof(kind="dt-mode-not-converging", graph=name, mode="DT", eigenvalue=lam,
                    detail=detail, method=method)


def _rayleigh_disproof(gs: GraphSet, s: int, h: Fraction) -> Disproof | None:
    """Undirected graphs of any size: ``lambda_max(L) >= x^T L x / |x - mean x|^2`` for every
    ``x``, so an exact Rayleigh quotient ``>= 2 / h`` proves ``|1 - h lambda_max| >= 1``."""
    R, lam = rayleigh_lower(gs, s)
    if R is None or not h * R >= 2:
        return None
    return _dt_disproof(gs, gs.graph_names[s], h, complex(lam), abs(1 - float(h) * lam),
                        "exact Rayleigh quotient (undirected graph)")


def rayleigh_lower(gs: GraphSet, s: int) -> tuple[Fraction | None, float]:
    """A proved lower bound of ``lambda_max(L_s)`` for an undirected graph of any size.

    ``x`` is the floating-point top eigenvector (sparse Lanczos above 200 agents), rounded to
    30-bit integers; the Rayleigh quotient ``x^T L x / |x - mean x|^2 <= lambda_max`` is then
    computed exactly, edge by edge (``O(n + edges)``).

    Returns
    -------
    (Fraction or None, float)
        The quotient (None when it is not positive) and the floating-point ``lambda_max``.

    Examples
    --------
    >>> R, lam = rayleigh_lower(GraphSet.example("path-3"), 0)     # eigenvalues 1, 3
    >>> 2.999 < float(R) <= 3, round(lam, 9)
    (True, 3.0)
    """
    import scipy.sparse as sp  # noqa: PLC0415 - only for large undirected graphs
    import scipy.sparse.linalg as spla  # noqa: PLC0415

    edges = gs.edge_lists[s]
    n = gs.n
    A = sp.csr_matrix(([float(w) for _, _, w in edges],
                       ([i for i, _, _ in edges], [j for _, j, _ in edges])), shape=(n, n))
    L = sp.diags(np.asarray(A.sum(axis=1)).ravel()) - A
    if n <= 200:
        w, V = np.linalg.eigh(L.toarray())
        lam, x = float(w[-1]), V[:, -1]
    else:
        w, V = spla.eigsh(L, k=1, which="LA", tol=1e-10, v0=np.linspace(1.0, 2.0, n))
        lam, x = float(w[0]), V[:, 0]
    scale = max(float(np.max(np.abs(x))), 1e-300)
    q = [Fraction(round(v / scale * 2 ** 30)) for v in x]
    # x^T L x = sum over ordered pairs (i, j) of a_ij (x_i - x_j)^2 / 2 (symmetric A)
    num = sum((w * (q[i] - q[j]) ** 2 for i, j, w in edges), Fraction(0)) / 2
    den = sum((v * v for v in q), Fraction(0)) - sum(q, Fraction(0)) ** 2 / n
    if not (den > 0 and num > 0):
        return None, lam
    return num / den, lam


def rate_disproof(gs: GraphSet, h: Fraction, rho_c: Fraction, kappa: Fraction) -> Disproof | None:
    """Disproof when a mode alone decays slower than ``rho_c`` (CT) or ``kappa`` (DT).

    Parameters
    ----------
    gs : GraphSet
    h : Fraction
        Sampling period.
    rho_c : Fraction
        Claimed CT rate; the CT test is skipped when it is 0.
    kappa : Fraction
        Claimed DT factor.

    Returns
    -------
    Disproof or None
        The first violation found, graph by graph (CT before DT): ``"ct-rate-too-high"``
        (an eigenvalue of ``L_s`` with ``Re(lambda) < rho_c``) or ``"dt-factor-too-low"``
        (an eigenvalue ``mu`` of ``I - h Lrat_s`` with ``|mu|^2 > kappa``); None otherwise.

    Examples
    --------
    >>> gs = GraphSet.example("path-3")               # lambda_2 = 1
    >>> rate_disproof(gs, Fraction(6, 10), Fraction(11, 10), Fraction(1)).kind
    'ct-rate-too-high'
    >>> rate_disproof(gs, Fraction(6, 10), Fraction(0), Fraction(16, 100)).kind
    'dt-factor-too-low'
    >>> rate_disproof(gs, Fraction(6, 10), Fraction(1), Fraction(64, 100)) is None  # at the limit
    True

    Notes
    -----
    Roots of the exact characteristic polynomials (up to
    :data:`lmicons.proofs.exact.SCHUR_COHN_MAX_DIM`; above it the eigenvalue enclosures of
    ``Lrat_s``, within their size gate) are enclosed in arb balls; a violation is reported
    only when a ball lies strictly beyond the claimed rate, so claims exactly at the limit
    are not disproved (a non-strict Lyapunov bound may still hold there).
    """
    if gs.enclosed:
        return None             # ball maps: no rate disproof is attempted (sound: none claimed)
    k = gs.dim
    eye = identity(k) if k <= SCHUR_COHN_MAX_DIM else None
    hq = flint.fmpq(h.numerator, h.denominator)
    rq = flint.arb(flint.fmpq(rho_c.numerator, rho_c.denominator))
    kq = flint.arb(flint.fmpq(kappa.numerator, kappa.denominator))
    for s, (name, Lr) in enumerate(zip(gs.graph_names, rational_reduced(gs), strict=True)):
        if rho_c > 0:
            for z in eigenvalue_enclosures(gs, s) or ():
                if z.real < rq:
                    lam = complex(float(z.real.mid()), float(z.imag.mid()))
                    return Disproof(
                        kind="ct-rate-too-high", graph=name, mode="CT", eigenvalue=lam,
                        detail=(f"eigenvalue {_c(lam)} has Re < rho_c = {rho_c}: along it the "
                                f"CT mode decays like exp(-{lam.real:.6g} t), slower than "
                                f"exp(-rho_c t)"),
                        method="arb root enclosure")
        if eye is not None:
            mus: Any = root_enclosures(charpoly(eye - hq * Lr))
        else:
            lams = eigenvalue_enclosures(gs, s)
            mus = () if lams is None else [1 - flint.acb(flint.arb(hq)) * z for z in lams]
        for z in mus:
            a2 = z.real * z.real + z.imag * z.imag
            if a2 > kq:
                mu = complex(float(z.real.mid()), float(z.imag.mid()))
                lam = (1 - mu) / float(h)
                return Disproof(
                    kind="dt-factor-too-low", graph=name, mode="DT", eigenvalue=lam,
                    detail=(f"I - h L has eigenvalue {_c(mu)} with |mu|^2 = "
                            f"{float(a2.mid()):.10g} > kappa = {kappa}: one DT step along it "
                            "shrinks V by less than kappa"),
                    method="arb root enclosure")
    return None


def _c(z: complex) -> str:
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:.10g}"
    return f"{z.real:.10g}{z.imag:+.10g}i"


def h_nec_upper(gs: GraphSet, graph: str | None = None) -> float:
    """A proved upper bound (float) on ``h_nec``: at every ``h >=`` it, consensus fails.

    Parameters
    ----------
    gs : GraphSet
    graph : str, optional
        The graph to use (any graph gives a valid bound; the one that sets ``h_nec`` gives
        the tightest). Default: every graph.

    Returns
    -------
    float
        The smallest ``float_above`` of the enclosures' upper ends over the graphs used;
        0.0 when some used graph has an eigenvalue that may have ``Re(lambda) <= 0`` (e.g.
        no spanning tree); ``inf`` when ``graph`` names no graph of the set.

    Examples
    --------
    >>> h_nec_upper(GraphSet.example("leader-chain-4")) >= 2.0     # Jordan block: exactly 2
    True

    Notes
    -----
    ``inf`` also where no graph used can be enclosed (beyond the size gate of
    :func:`lmicons.model.subspace.eigenvalue_enclosures`; an undirected graph then gets
    ``2 / R`` from an exact Rayleigh quotient ``R <= lambda_max``).
    From the rigorous enclosure of :func:`lmicons.proofs.exact.h_nec_enclosure`: if ``h`` is at
    least ``2 Re(lambda)/|lambda|^2`` for an exact eigenvalue ``lambda`` then
    ``|1 - h lambda| >= 1`` and the DT mode alone does not converge.
    """
    names = gs.graph_names if graph is None else (graph,)
    best = float("inf")
    for s, name in enumerate(gs.graph_names):
        if name not in names:
            continue
        roots = eigenvalue_enclosures(gs, s)
        if roots is None:       # not enclosed at this size: undirected graphs have Rayleigh
            if gs.undirected and gs.agent is None and gs.delay is None and gs.has_spanning_trees:
                R, _ = rayleigh_lower(gs, s)
                if R is not None:
                    best = min(best, float_above(2 / R))
            continue
        enc = h_nec_of_roots(roots)
        best = min(best, 0.0 if enc is None else float_above(enc[1]))
    return best
