"""What a proof file is about, in words, and the level it may claim: one place for every kind.

A proof file holds a graph set, which may carry the agents' model (:class:`lmicons.Agent`).
Its claim names the system (the graphs and the agents), the modes (the paper's ``-L_s``;
for agents the generators ``M_s = I (x) A - L_s (x) B K``; for sampled-data agents the ZOH
maps at one ``h``, DT-only switching) and the range of ``h`` it covers (every ``h' <= h``
for Euler-form families, by the extremal-norm argument of proofs/README.md; the ``h`` of the
file alone for a pointwise family). :func:`level_problem` is the check every kind runs
first: a pointwise family is bound to one ``h``, and a file at another ``h`` proves nothing
about the system.
"""

from __future__ import annotations

from fractions import Fraction

from ..model.graphs import GraphSet
from .exact import fraction_str

__all__ = ["exact_problem", "extension_words", "in_notation", "interval_words", "level_problem",
           "modes_words", "single_integrator_problem", "system_words"]


def system_words(gs: GraphSet) -> str:
    """``"The switched system on graph set 'x' (m graph(s), n agents)"``, with the agents'
    model when there is one.

    Examples
    --------
    >>> system_words(GraphSet.example("path-3"))
    "The switched system on graph set 'path-3' (1 graph(s), 3 agents)"
    """
    base = f"The switched system on graph set {gs.name!r} ({gs.m} graph(s), {gs.n} agents)"
    if gs.agent is None:
        return base
    return (base + f" of agents with dynamics ({gs.agent}: x_i' = A x_i + B u_i, "
            "u_i = K sum_j a_ij (x_j - x_i), A, B, K in the file)")


def modes_words(gs: GraphSet, hsym: str = "h") -> str:
    """The modes the claim switches between (``hsym``: the symbol of the sampling period).

    Examples
    --------
    >>> modes_words(GraphSet.example("path-3"), "h'")
    "the CT modes dx/dt = -L_s x and the DT modes x+ = (I - h' L_s) x"
    """
    if gs.lag:
        d = gs.lag
        if gs.delay.structure == "neighbours":
            step = f"x(k+1) = (I - h D_s) x(k) + h A_s x(k-{d})"
        elif gs.agent is None:
            step = f"x(k+1) = x(k) - h L_s x(k-{d})"
        else:
            step = f"x(k+1) = (I + h I (x) A) x(k) - h (L_s (x) B K) x(k-{d})"
        return (f"the DT modes {step} (a communication delay of {d} step(s), "
                f"{gs.delay.structure} structure; DT-only switching, every initial history "
                f"x(-1), ..., x(-{d}))")
    if gs.agent is None:
        return f"the CT modes dx/dt = -L_s x and the DT modes x+ = (I - {hsym} L_s) x"
    if gs.pointwise:
        return ("the sampled-data DT modes x+ = (I (x) e^(hA) - L_s (x) Gamma(h) K) x (zero-"
                "order hold, Gamma(h) = int_0^h e^(tA) dt B; DT-only switching"
                + ("; e^(hA) and Gamma(h) K enclosed in ball arithmetic, every map in the balls"
                   if gs.enclosed else "") + ")")
    return (f"the CT modes dx/dt = M_s x and the DT modes x+ = (I + {hsym} M_s) x "
            "(M_s = I (x) A - L_s (x) B K)")


def interval_words(gs: GraphSet, h: Fraction) -> str:
    """``" and at every h' in (0, h]"``, or nothing for a pointwise family.

    Examples
    --------
    >>> interval_words(GraphSet.example("path-3"), Fraction(1, 2))
    " and at every h' in (0, 1/2]"
    """
    if gs.pointwise:
        return ""
    return f" and at every h' in (0, {fraction_str(h)}]"


def extension_words(gs: GraphSet) -> str:
    """How the claim extends beyond the DT maps at ``h`` (the extremal-norm argument), or why
    it does not (a pointwise family)."""
    if gs.pointwise:
        what = "the lifted delay maps" if gs.lag else "the ZOH maps"
        return (f"{what} at this h alone: they are not of the Euler form I - h F, so no "
                "other h and no CT mode is claimed")
    return "the extremal-norm argument of proofs/README.md covers every h' <= h and the CT flows"


def in_notation(gs: GraphSet, text: str) -> str:
    """A claim written in the single integrator's notation (``dx/dt = -L_s x``,
    ``x+ = (I - h L_s) x``), rewritten for the agents' generators ``M_s`` when there are
    agents with dynamics.

    Examples
    --------
    >>> in_notation(GraphSet.example("path-3"), "dx/dt = -L_s x")
    'dx/dt = -L_s x'
    """
    if gs.agent is None:
        return text
    out = text.replace("dx/dt = -L_s x", "dx/dt = M_s x").replace("(I - h L_s) x",
                                                                  "(I + h M_s) x")
    return out if out == text else out + " (M_s = I (x) A - L_s (x) B K)"


def exact_problem(gs: GraphSet, kind: str) -> str | None:
    """Why a kind checked over the rationals says nothing here (its maps are ball
    enclosures: ZOH with a non-nilpotent ``A``), or None.

    Examples
    --------
    >>> exact_problem(GraphSet.example("path-3"), "polytope") is None
    True
    """
    if not gs.enclosed:
        return None
    return (f"the {kind} kind needs exact maps, and the sampled-data maps of a non-nilpotent A "
            "are only enclosed in ball arithmetic (the quadratic and path-complete kinds and "
            "the switching cycles are checked that way)")


def single_integrator_problem(gs: GraphSet, kind: str) -> str | None:
    """Why a kind that is the single integrator's, undelayed, says nothing here, or None (the
    sector kinds: their gain scaling ``gamma h`` and edge form are about Laplacian steps).

    Examples
    --------
    >>> single_integrator_problem(GraphSet.example("path-3"), "sector") is None
    True
    """
    if gs.agent is None and gs.delay is None:
        return None
    return (f"the {kind} kind is for single integrators without delays (the nonlinear "
            f"protocol); this graph set has {gs.model}")


def level_problem(gs: GraphSet, h: Fraction) -> str | None:
    """Why a proof file at ``h`` says nothing about its system, or None: a pointwise family
    (a ZOH agent) is bound to one sampling period, and a file must be at exactly that ``h``.

    Examples
    --------
    >>> level_problem(GraphSet.example("path-3"), Fraction(1, 2)) is None
    True
    """
    if not gs.pointwise:
        return None
    if gs.bound_h is None:
        return ("the family's maps depend on h (sampled data or a DT delay), and the graph set "
                "is not bound to a sampling period (its 'h' is missing)")
    if Fraction(h) != gs.bound_h:
        return (f"the family's maps are those at h = {fraction_str(gs.bound_h)} (the graph "
                f"set's 'h'), but the file claims h = {fraction_str(Fraction(h))}")
    return None
