"""The model keys of a study file (``agent``, ``delay``) and what each task can answer.

:func:`read_agents` and :func:`read_delays` read the keys; :func:`check_models` refuses, at
load, every combination the task cannot answer, with the API's own reasons (one line, naming
the file and the key), so that no row of a study is an error for a reason known in advance:

* ``max-h``, ``certify``, ``rate``, ``falsify``: a delay with CT modes (``tau=...``, or
  ``ct=true``) asks for mixed CT/DT switching with a delay, which lmicons does not cover
  (:func:`lmicons.model.network.mixed_delay_problem`): CT switching with a CT delay is the task
  ``max-delay``; combinations the model cannot take (a sector or a dwell time with agents or a
  delay, the neighbours structure with agents with dynamics, a DT delay with sampled-data
  agents) are refused by :func:`lmicons.model.network.with_model` on a two-agent probe;
* ``max-delay`` searches the delay, so it takes no ``delay`` key (its structure is the option
  ``structure``); without ``h`` it answers CT delays (single integrators only, the options of
  :func:`lmicons.max_delay`), with ``h`` the largest DT delay ``d`` (the options ``structure``
  and ``max_steps``; agents with Euler dynamics are covered, relative structure).

:func:`call_task` is how the option probe and the workers call a task's API function.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from decimal import Decimal
from fractions import Fraction
from typing import Any

from ..errors import LmiconsError, StudyError
from ..model.agent import as_agent
from ..model.delay import Delay, as_delay
from ..model.graphs import GraphSet
from ..model.network import mixed_delay_problem, with_model
from ..proofs.exact import fraction_str

__all__ = ["DT_DELAY_OPTIONS", "call_task", "check_file_model", "check_models", "json_value",
           "read_agents", "read_delays", "show", "unused_option"]

#: The options of ``max-delay`` with ``h`` (the largest DT delay ``d`` at ``h``); the others
#: are the CT search's (without ``h``), and ``max_steps`` is the DT search's alone.
DT_DELAY_OPTIONS = ("structure", "max_steps")


def show(value: Any) -> str:
    """A value as an error message quotes it (60 characters at most)."""
    if isinstance(value, Decimal):
        return str(value)
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def json_value(value: Any, where: str) -> Any:
    """A JSON-ready copy of an option value; decimals become floats when exact."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise StudyError(f"{where}: {value!r} is not finite")
        return value
    if isinstance(value, Decimal):
        if not value.is_finite():
            raise StudyError(f"{where}: {value} is not finite")
        f = float(value)
        if Fraction(repr(f)) != Fraction(value):
            raise StudyError(f"{where}: {value} has more digits than a float holds; write "
                             f"it as a string (\"{value}\") to keep it exact")
        return f
    if isinstance(value, list):
        return [json_value(v, f"{where}[{k}]") for k, v in enumerate(value)]
    if isinstance(value, Mapping):
        return {str(k): json_value(v, f"{where}.{k}") for k, v in value.items()}
    raise StudyError(f"{where}: {show(value)} is not a number, string, list or mapping")


def call_task(fn: Callable[..., Any], task: str, gs: GraphSet, h: str | None,
              options: Mapping[str, Any]) -> Any:
    """Call a task's API function on ``gs``: ``h`` positional (``certify``, ``rate``,
    ``falsify``), the keyword ``h=`` of :func:`lmicons.max_delay`, or none (``max-h``).

    Examples
    --------
    >>> import lmicons
    >>> r = call_task(lmicons.max_delay, "max-delay", GraphSet.example("path-3"), "1/4", {})
    >>> r.d_lo, r.d_fals
    (1, 2)
    """
    if h is None:
        return fn(gs, **options)
    if task == "max-delay":
        return fn(gs, h=h, **options)
    return fn(gs, h, **options)


def unused_option(task: str, key: str, h: Fraction | None) -> str | None:
    """Why option ``key`` does nothing in this study, or None (only ``max-delay`` has options
    that apply with or without ``h`` alone).

    Examples
    --------
    >>> unused_option("max-delay", "rtol", Fraction(1, 4))[:40]
    'not used by task max-delay with h (the l'
    >>> unused_option("max-delay", "rtol", None) is None
    True
    """
    if task != "max-delay":
        return None
    if h is not None and key not in DT_DELAY_OPTIONS:
        return (f"not used by task max-delay with h (the largest DT delay d at h takes the "
                f"options {', '.join(DT_DELAY_OPTIONS)})")
    if h is None and key == "max_steps":
        return ("not used by task max-delay without h (the largest CT delay tau); it bounds "
                "the DT delay d searched with h")
    return None


def _read_models(raw: Any, source: str, key: str, parse: Callable[..., Any],
                 what: str) -> tuple[Any, ...]:
    """One model entry (``agent``, ``delay``): one value or a non-empty list without repeats,
    each parsed by ``parse`` (a string as the CLI form, else a mapping)."""
    items = raw if isinstance(raw, list) else [raw]
    if not items:
        raise StudyError(f"{source}: {key}: empty list")
    out = []
    for k, item in enumerate(items):
        where = _where(source, key, k, isinstance(raw, list))
        try:
            out.append(parse(json_value(item, where) if not isinstance(item, str) else item,
                             source=where))
        except LmiconsError as exc:
            raise StudyError(" ".join(str(exc).split())) from None
    if len(set(out)) != len(out):
        raise StudyError(f"{source}: {key}: {show(raw)} repeats {what}")
    return tuple(out)


def read_delays(raw: Any, source: str) -> tuple[Delay, ...]:
    """The ``delay`` entry: one delay or a list of them (empty: no delay)."""
    return () if raw is None else _read_models(raw, source, "delay", as_delay, "a delay")


def read_agents(raw: Any, source: str) -> tuple[Any, ...]:
    """The ``agent`` entry: one agents' model or a list of them (None: single integrators)."""
    return (None,) if raw is None else _read_models(raw, source, "agent", as_agent, "a model")


def _where(source: str, key: str, k: int, many: bool) -> str:
    return f"{source}: {key}" + (f"[{k}]" if many else "")


def check_models(fn: Callable[..., Any], task: str, h: Fraction | None,
                 options: Mapping[str, Any], agents: tuple[Any, ...],
                 delays: tuple[Delay, ...], source: str, *, many_agents: bool,
                 many_delays: bool) -> None:
    """Refuse the agents and delays that the task cannot answer (see the module docstring).

    Raises
    ------
    StudyError
        One line: the file, the key (``agent``, ``agent[k]``, ``delay``, ``delay[k]``) and
        the API's reason.

    Examples
    --------
    >>> import lmicons
    >>> check_models(lmicons.certify, "certify", Fraction(1, 5), {}, (None,),
    ...              (as_delay("tau=0.1"),), "s.yaml", many_agents=False,
    ...              many_delays=False)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.StudyError: s.yaml: delay: CT delay tau = 1/10 (relative) is not answered ...
    """
    probe = GraphSet.from_adjacency([[[0, 1], [1, 0]]], name="model-check")
    hs = None if h is None else fraction_str(h)
    if task == "max-delay":
        if delays:
            raise StudyError(f"{source}: delay: not used by task max-delay (it searches the "
                             "delay: tau without h, d with h; its structure is "
                             "options.structure)")
        for k, a in enumerate(agents):
            if a is None:
                continue
            where = _where(source, "agent", k, many_agents)
            try:
                if h is None:    # the CT search's own checks (it refuses agents at once)
                    call_task(fn, task, probe.with_agent(a), None,
                              {**options, "max_solves": 1})
                else:            # what each certify call of the DT search meets
                    with_model(probe.with_agent(a), h=h, delay=Delay(
                        d=1, structure=options.get("structure", "relative"), ct=False))
            except LmiconsError as exc:
                what = "CT delays (without h)" if h is None else f"DT delays at h = {hs}"
                raise StudyError(f"{where}: {a} is not answered by task max-delay for {what}: "
                                 f"{' '.join(str(exc).split())}") from None
        return
    opts = {k: options.get(k) for k in ("sector", "dwell")}
    for i, a in enumerate(agents):
        base = probe.with_agent(a)
        try:
            with_model(base, h=h, **opts)
        except LmiconsError as exc:
            raise StudyError(f"{_where(source, 'agent', i, many_agents)}: {a} is not "
                             f"answered by task {task}: {' '.join(str(exc).split())}") from None
        for k, d in enumerate(delays):
            where = _where(source, "delay", k, many_delays)
            with_agent = "" if a is None else f" with the agent {a}"
            try:
                gs = with_model(base, h=h, delay=d, **opts)
            except LmiconsError as exc:
                raise StudyError(f"{where}: {d}{with_agent} is not answered by task {task}: "
                                 f"{' '.join(str(exc).split())}") from None
            if mixed_delay_problem(gs):
                raise StudyError(f"{where}: {d} is not answered by task {task}: mixed CT/DT "
                                 "switching with a delay is not covered by lmicons; CT "
                                 "switching with a CT delay is the task max-delay (without "
                                 "h: the largest tau)" + ("" if d.tau is not None else
                                 "; DT-only switching with a DT delay is ct: false"))


def check_file_model(fn: Callable[..., Any], task: str, h: Fraction | None,
                     options: Mapping[str, Any], gs: GraphSet, where: str) -> None:
    """Refuse a row whose graph set (a graph-set file with its own ``agent`` or ``delay``
    key) the task cannot answer, as :func:`check_models` does for the study's keys.

    Raises
    ------
    StudyError
        ``where`` (the file), the model and the reason.
    """
    what = f"{where}: {gs.model} is not answered by task {task}"
    if task == "max-delay":
        if gs.delay is not None:
            raise StudyError(f"{what}: the file states a delay, and max-delay searches it "
                             "(remove the file's delay key)")
        check_models(fn, task, h, options, (gs.agent,), (), where, many_agents=False,
                     many_delays=False)
        return
    try:
        full = with_model(gs, h=h, sector=options.get("sector"), dwell=options.get("dwell"))
    except LmiconsError as exc:
        raise StudyError(f"{what}: {' '.join(str(exc).split())}") from None
    if mixed_delay_problem(full):
        raise StudyError(f"{what}: mixed CT/DT switching with a delay is not covered by "
                         "lmicons; CT switching with a CT delay is the task max-delay")
