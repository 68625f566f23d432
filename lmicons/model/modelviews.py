"""What a graph set carries besides its graphs: the agents, a delay, the ``h`` it is bound to.

:class:`ModelViews` is the part of :class:`lmicons.GraphSet` that says which system is
verified: the agents' model (:class:`lmicons.Agent`, None for the single integrator), a DT
communication delay (:class:`lmicons.Delay` with ``d >= 1`` steps, lifted into the family), and
for *pointwise* families (sampled-data agents, DT delays: maps that are not of the Euler form
``I - h F``) the sampling period ``bound_h`` the family is taken at. The reduction itself is
:mod:`lmicons.model.subspace`; these are the views every search and proof reads (``p``,
``dim``, ``pointwise``, ``enclosed``, ``model``) and the constructors that attach a model
(``with_agent``, ``with_delay``, ``at``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

from ..errors import GraphSetError
from ..proofs.exact import fraction_str, to_level
from .agent import Agent, as_agent
from .delay import Delay, as_delay

__all__ = ["ModelViews"]


class ModelViews:
    """The model views of a graph set (a mixin of :class:`lmicons.GraphSet`; its fields
    ``agent``, ``delay`` and ``bound_h`` hold the data)."""

    agent: Agent | None
    delay: Delay | None
    bound_h: Fraction | None
    nodes: tuple[str, ...]

    def _check_model(self) -> None:
        """Validate and normalise the model fields (called by ``GraphSet.__post_init__``)."""
        d = self.delay
        if d is not None:
            if not isinstance(d, Delay):
                raise GraphSetError(f"delay must be an lmicons.Delay, got {type(d).__name__}")
            if not d.d and (d.tau is None or d.tau == 0):
                object.__setattr__(self, "delay", None)      # no delay: today's model
        if self.bound_h is not None:
            if not self.pointwise:
                raise GraphSetError("h: only a pointwise family (sampled-data agents, a DT "
                                    "delay) is bound to a sampling period")
            object.__setattr__(self, "bound_h", to_level(self.bound_h, "h"))

    # ------------------------------------------------------------------ views
    @property
    def p(self) -> int:
        """States per agent (1 for the single integrator)."""
        return 1 if self.agent is None else self.agent.p

    @property
    def lag(self) -> int:
        """The DT delay in steps lifted into the family (0: none)."""
        return 0 if self.delay is None or not self.delay.d else self.delay.d

    @property
    def dim(self) -> int:
        """Dimension of the disagreement subspace (the reduced family): ``(n - 1) p``; with a
        DT delay of ``d`` steps ``(n - 1) p (d + 1)`` (relative structure) or
        ``n (d + 1) - 1`` (neighbours: the lifted state modulo the common value)."""
        n, d = len(self.nodes), self.lag
        if d and self.delay.structure == "neighbours":
            return n * (d + 1) - 1
        return (n - 1) * self.p * (d + 1)

    @property
    def model(self) -> str:
        """The agents' model (and delay, and bound ``h``) in words (``"single integrator"``
        for the paper's model)."""
        parts = ["single integrator" if self.agent is None else str(self.agent)]
        if self.delay is not None:
            parts.append(str(self.delay))
        if self.bound_h is not None:
            parts.append(f"at h = {fraction_str(self.bound_h)}")
        return ", ".join(parts) if len(parts) > 1 else parts[0]

    @property
    def pointwise(self) -> bool:
        """True when the DT maps depend on ``h`` other than as ``I - h F`` (sampled-data
        agents, a DT delay): then a certificate at ``h`` claims that ``h`` alone, and the
        family must be bound to its ``h`` (:meth:`at`) before it is searched."""
        return ((self.agent is not None and self.agent.discretization == "zoh")
                or self.lag > 0)

    @property
    def enclosed(self) -> bool:
        """True when the reduced DT maps are not exact rationals but ball enclosures (ZOH with
        a non-nilpotent ``A``): then only the kinds checked in ball arithmetic apply."""
        return self.agent is not None and not self.agent.exact

    # ------------------------------------------------------------------ constructors
    def at(self, h: Any) -> Any:
        """The network at the sampling period ``h``: a pointwise family bound to ``h`` (its
        reduced family is the maps at that ``h``, written ``I - h G(h)``); otherwise the set
        itself.

        Examples
        --------
        >>> from lmicons import Agent, GraphSet
        >>> gs = GraphSet.example("path-3")
        >>> gs.at("0.5") is gs
        True
        >>> zoh = gs.with_agent(Agent.double_integrator(discretization="zoh")).at("0.5")
        >>> zoh.pointwise, zoh.bound_h
        (True, Fraction(1, 2))
        """
        if not self.pointwise:
            return self
        hq = to_level(h, "h")
        return self if hq == self.bound_h else dataclasses.replace(self, bound_h=hq)

    def with_agent(self, agent: Any) -> Any:
        """The same graphs with the agents' model ``agent`` (an :class:`lmicons.Agent`, a
        preset string, a mapping, or None for the single integrator).

        Examples
        --------
        >>> from lmicons import Agent, GraphSet
        >>> gs = GraphSet.example("path-3").with_agent(Agent.double_integrator(1, 2))
        >>> gs.p, gs.dim, gs.model
        (2, 4, 'double integrator (kp=1, kv=2), euler')
        >>> gs.with_agent(None).agent is None
        True
        """
        ag = as_agent(agent)
        if ag is not None and ag.is_single_integrator:
            ag = None                        # the paper's model: the set itself
        if ag == self.agent:
            return self
        out = dataclasses.replace(self, agent=ag, bound_h=None)
        return out.at(self.bound_h) if self.bound_h is not None and out.pointwise else out

    def with_delay(self, delay: Any) -> Any:
        """The same network with a communication delay (a :class:`lmicons.Delay`, its CLI
        text such as ``"d=2"``, a mapping, or None). A DT delay of ``d >= 1`` steps is lifted
        into the family (a pointwise family: bind it with :meth:`at`).

        Examples
        --------
        >>> from lmicons import GraphSet
        >>> gs = GraphSet.example("path-3").with_delay("d=2")
        >>> gs.lag, gs.dim, gs.pointwise
        (2, 6, True)
        """
        if delay is None:
            dl = None
        elif isinstance(delay, str):
            from .delay import parse_delay  # noqa: PLC0415

            dl = parse_delay(delay, source="delay")
        else:
            dl = as_delay(delay)
        if dl is not None and not dl.d and (dl.tau is None or dl.tau == 0):
            dl = None                         # no delay: the set itself
        if dl == self.delay:
            return self
        out = dataclasses.replace(self, delay=dl, bound_h=None)
        return out.at(self.bound_h) if self.bound_h is not None and out.pointwise else out

    # ------------------------------------------------------------------ the file
    def model_dict(self) -> dict[str, Any]:
        """The model's keys of the graph-set file: ``agent``, ``delay``, ``h`` (only those
        that are set, so a single-integrator file has none of them)."""
        out: dict[str, Any] = {}
        if self.agent is not None:
            out["agent"] = self.agent.to_dict()
        if self.delay is not None:
            out["delay"] = self.delay.to_dict()
        if self.bound_h is not None:
            out["h"] = fraction_str(self.bound_h)
        return out

    def with_model_data(self, data: Mapping[str, Any], source: str) -> Any:
        """The set with the model keys of a graph-set file's dictionary applied."""
        gs = self
        if data.get("agent") is not None:
            gs = gs.with_agent(as_agent(data["agent"], source=f"{source}: agent"))
        if data.get("delay") is not None:
            gs = gs.with_delay(as_delay(data["delay"], source=f"{source}: delay"))
        if data.get("h") is not None:
            if not gs.pointwise:
                raise GraphSetError(f"{source}: h: only a pointwise family (sampled-data "
                                    "agents, a DT delay) is bound to a sampling period")
            gs = gs.at(data["h"])
        return gs
