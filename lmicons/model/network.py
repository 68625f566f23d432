"""The network as verified, at the API's edge: the graphs with the agents' model.

Every public question (``certify``, ``max_certified_h``, ``max_decay_rate``,
``find_counterexample``, ``simulate``, the dwell questions, studies) takes ``agent=`` and
calls :func:`with_model` once, before anything else: the agent (an :class:`lmicons.Agent`,
a preset string or a mapping) is attached to the graph set, a sampled-data agent is bound to
the ``h`` of the question, and combinations lmicons does not cover are refused with one line.
From there on the searches and proofs see one graph set whose reduced family
(:func:`lmicons.model.subspace.rational_reduced`) is the agents'.
"""

from __future__ import annotations

from typing import Any

from ..errors import ArgumentError
from .graphs import GraphSet

__all__ = ["mixed_delay_problem", "with_model"]


def with_model(gs: GraphSet, agent: Any = None, *, h: Any = None, sector: Any = None,
               dwell: Any = None, delay: Any = None,
               question: str = "this question") -> GraphSet:
    """The graph set with the agents' model and a delay attached (and bound to ``h``).

    Parameters
    ----------
    gs : GraphSet
    agent : Agent, str, mapping or None
        None keeps ``gs``'s own agent (the single integrator when it has none).
    h : rational-like, optional
        The sampling period of the question: binds a pointwise family (sampled-data agents,
        a DT delay; :meth:`GraphSet.at`).
    sector, dwell : optional
        The question's other model options, for the combinations that are not covered.
    delay : Delay, str or mapping, optional
        A communication delay (:class:`lmicons.Delay`; ``"d=2"``); None keeps ``gs``'s own.
    question : str
        Its name, for messages.

    Returns
    -------
    GraphSet

    Raises
    ------
    ArgumentError
        A sector with agents with dynamics or a delay (the nonlinear protocol is the single
        integrator's, undelayed), a dwell-time model with a pointwise family, a delay that
        cannot be lifted (:func:`lmicons.model.lifting.lifting_problem`).
    AgentError
        A malformed agent.

    Examples
    --------
    >>> from lmicons import Agent
    >>> gs = with_model(GraphSet.example("path-3"), "double-integrator:kp=1,kv=2")
    >>> gs.dim, gs.model
    (4, 'double integrator (kp=1, kv=2), euler')
    >>> with_model(gs, sector=(1, 2))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: sector= (the nonlinear protocol) is for single integrators ...
    >>> with_model(GraphSet.example("path-3"), delay="d=2", h="1/5").bound_h
    Fraction(1, 5)
    """
    if agent is not None:
        gs = gs.with_agent(agent)
    if delay is not None:
        gs = gs.with_delay(delay)
    if gs.agent is None and gs.delay is None:
        return gs
    if sector is not None:
        raise ArgumentError("sector= (the nonlinear protocol) is for single integrators "
                            "without delays: agents with dynamics or a delay with a sector "
                            "are not covered")
    if gs.pointwise and dwell is not None:
        raise ArgumentError("dwell= with a pointwise family (sampled-data agents, a DT delay) "
                            "is not covered: its maps depend on h pointwise")
    if gs.lag:
        from .lifting import lifting_problem  # noqa: PLC0415

        why = lifting_problem(gs)
        if why:
            raise ArgumentError(why)
    if h is not None:
        gs = gs.at(h)
    return gs


def mixed_delay_problem(gs: GraphSet) -> str | None:
    """Why the question's switching with this delay is not covered, or None.

    lmicons covers DT-only switching with a DT delay (``Delay(d=..)``: the lifted family) and
    CT switching alone with a CT delay (:func:`lmicons.max_delay`, :func:`lmicons.certify_delay`);
    switching between CT and DT modes with a delay needs a model of the history across the
    switches (which samples a DT mode reads after a CT segment), which is not stated, so no
    claim is made about it.

    Examples
    --------
    >>> mixed_delay_problem(GraphSet.example("path-3").with_delay("d=2")) is None
    True
    >>> mixed_delay_problem(GraphSet.example("path-3").with_delay("d=2,ct=true"))[:40]
    'mixed CT/DT switching with a delay is no'
    """
    d = gs.delay
    if d is None or not d.ct:
        return None
    return ("mixed CT/DT switching with a delay is not covered (no sound model of the history "
            "across CT and DT segments is stated): DT-only switching with a DT delay is "
            "(Delay(d=...), ct false), and CT switching alone with a CT delay is "
            "(lmicons.max_delay, lmicons.certify_delay)")
