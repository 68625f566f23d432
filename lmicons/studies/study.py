"""Study files: one task of the API over many graph sets, validated before anything runs.

A study (YAML or JSON) names a task, its ``h`` and options, and the graph sets::

    name: conservatism-vs-n
    task: max-h              # max-h | certify | rate | falsify | max-delay
    h: 0.5                   # for certify, rate and falsify (exact: 0.5 is 1/2); max-delay:
                             # without h the largest CT delay tau, with h the largest DT d
    options: {rtol: 1.0e-4}  # keyword arguments of the API call
    agent: double-integrator:kp=1,kv=2   # optional: the agents' model (a preset, a mapping
                                         # with A, B, K, or a list of them: one row each)
    delay: [d=1, d=2]        # optional: a DT delay (d=STEPS[,structure=S], or a mapping
                             # with d, structure, ct), or a list: one row each (not for
                             # max-delay, which searches the delay)
    graphs:
      family: random-directed   # random-directed | random-undirected | relabelled-copies
      n: [5, 10, 20]
      m: [2, 3]
      p: 0.3                    # edge probability (exact); sets without spanning tree redrawn
      weights: [1, 2]           # weights drawn from these values (exact)
      seeds: 20                 # seeds 0..19 for every (n, m); or a list of seeds
    # or  graphs: {files: "recorded/*.json"}   (graph-set files, each one row; globs are
    #     relative to the study file; a list of globs is allowed)

:func:`load_study` reads and validates it and raises :class:`~lmicons.errors.StudyError`
with a one-line message naming the file, the key and the value. Options are checked against
the signature of the API function the task calls (so options added to the API later work
unchanged), by the annotated type where it is ``bool``, ``int``, ``float`` or ``str``, and
by one call of the function on a two-agent graph set, which runs the function's own argument
checks; agents and delays the task cannot answer are refused the same way
(:mod:`lmicons.studies.keys`: a CT delay with max-h, certify, rate or falsify is mixed CT/DT
switching with a delay, not covered; CT delays are the task max-delay). Each row of
:attr:`Study.rows` is one graph set with a stable id: the SHA-256 of the graph set's canonical
dictionary (:meth:`GraphSet.to_dict`), the task, ``h`` and the options.
"""

from __future__ import annotations

import glob
import hashlib
import inspect
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import yaml

from ..counterexamples.falsify import find_counterexample
from ..errors import LmiconsError, StudyError
from ..model.families import FAMILIES, random_graph_set
from ..model.graphinput import _ExactLoader
from ..model.graphs import GraphSet
from ..proofs.exact import fraction_str, to_fraction, to_level
from ..search.certify import certify
from ..search.delay import max_delay
from ..search.maxh import max_certified_h
from ..search.rates import max_decay_rate
from .keys import (
    call_task,
    check_file_model,
    check_models,
    read_agents,
    read_delays,
    unused_option,
)
from .keys import json_value as _json_value
from .keys import show as _show

__all__ = ["TASKS", "TASK_ALIASES", "Study", "StudyRow", "load_study", "row_id", "task_function"]

#: Study tasks and the API functions they call.
TASKS: dict[str, Callable[..., Any]] = {
    "max-h": max_certified_h,
    "certify": certify,
    "rate": max_decay_rate,
    "falsify": find_counterexample,
    "max-delay": max_delay,
}
#: Other names of the tasks: the API function's (and the command's alias), kebab-case
TASK_ALIASES = {"max-certified-h": "max-h", "max-decay-rate": "rate",
                "find-counterexample": "falsify"}
#: Parameters the runner fills in itself (never options).
_RESERVED = ("gs", "h", "progress")
_KEYS = ("name", "description", "task", "h", "options", "graphs", "agent", "delay")
_FAMILY_KEYS = ("family", "n", "m", "p", "weights", "seeds")


def task_function(task: str) -> Callable[..., Any]:
    """The API function behind a study task (``"max-h"`` -> :func:`max_certified_h`, ...).

    Examples
    --------
    >>> task_function("certify").__name__
    'certify'
    """
    return TASKS[task]


def row_id(graph_set: Mapping[str, Any], task: str, h: str | None,
           options: Mapping[str, Any]) -> str:
    """Stable id of a row: 16 hex digits of SHA-256 over the canonical JSON of the graph
    set's dictionary, the task, ``h`` (exact string or None) and the options.

    Examples
    --------
    >>> gs = GraphSet.example("path-3").to_dict()
    >>> row_id(gs, "max-h", None, {}) == row_id(dict(gs), "max-h", None, {})
    True
    >>> row_id(gs, "max-h", None, {}) != row_id(gs, "max-h", None, {"rtol": 1e-4})
    True
    """
    text = json.dumps({"graph_set": graph_set, "task": task, "h": h, "options": options},
                      sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class StudyRow:
    """One row of a study: a graph set and where it came from.

    Attributes
    ----------
    id : str
        Stable id (:func:`row_id`).
    graph_set : GraphSet
    family : str
        A generated family, or ``"files"``.
    p : Fraction or None
    weights : tuple of Fraction
    seed : int or None
    source : str or None
        The graph-set file (``files`` rows), relative to the study file's directory when
        the glob is.

    Examples
    --------
    >>> study = Study.from_dict({"task": "max-h", "graphs": {
    ...     "family": "random-directed", "n": [4, 5], "m": 2, "p": "1/2", "seeds": 2}})
    >>> row = study.rows[3]
    >>> row.n, row.m, row.seed, row.family, row.graph_set.name
    (5, 2, 1, 'random-directed', 'random-directed-n5-m2-s1')
    >>> row.meta()["p_exact"], len(row.id)
    ('1/2', 16)
    """

    id: str
    graph_set: GraphSet = field(repr=False)
    family: str
    p: Fraction | None = None
    weights: tuple[Fraction, ...] = ()
    seed: int | None = None
    source: str | None = None

    @property
    def n(self) -> int:
        return self.graph_set.n

    @property
    def m(self) -> int:
        return self.graph_set.m

    def meta(self) -> dict[str, Any]:
        """The row's identifying columns (JSON-ready)."""
        return {"id": self.id, "name": self.graph_set.name, "model": self.graph_set.model,
                "family": self.family,
                "p": None if self.p is None else float(self.p),
                "p_exact": None if self.p is None else fraction_str(self.p),
                "weights": ",".join(fraction_str(w) for w in self.weights) or None,
                "seed": self.seed, "source": self.source, "n": self.n, "m": self.m}


@dataclass(frozen=True)
class Study:
    """A validated study: the task, its ``h`` and options, and one row per graph set.

    Build one with :func:`load_study` (a file) or :meth:`from_dict`.

    Attributes
    ----------
    name : str
    task : str
        ``"max-h"``, ``"certify"``, ``"rate"``, ``"falsify"`` or ``"max-delay"``.
    h : Fraction or None
        The sampling period (not for ``max-h``; optional for ``max-delay``: with it the
        largest DT delay ``d`` at ``h``, without it the largest CT delay ``tau``).
    options : dict
        Keyword arguments of the API call (JSON values).
    graphs : dict
        The ``graphs`` entry, normalised.
    rows : tuple of StudyRow
    source : str
    description : str

    Examples
    --------
    >>> s = Study.from_dict({"task": "certify", "h": 0.5, "graphs": {
    ...     "family": "random-undirected", "n": [3, 4], "m": 2, "p": 0.5, "seeds": 3}})
    >>> s.task, s.h, len(s.rows), s.rows[0].graph_set.name
    ('certify', Fraction(1, 2), 6, 'random-undirected-n3-m2-s0')
    >>> Study.from_dict({"task": "max-h", "options": {"rtl": 1e-4},
    ...     "graphs": {"files": "*.json"}}, source="s.yaml")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.StudyError: s.yaml: options.rtl: unknown option of max_certified_h ...
    """

    name: str
    task: str
    h: Fraction | None
    options: dict[str, Any]
    graphs: dict[str, Any]
    rows: tuple[StudyRow, ...]
    source: str = "study"
    description: str = ""
    agents: tuple[Any, ...] = ()
    delays: tuple[Any, ...] = ()

    @property
    def function(self) -> Callable[..., Any]:
        """The API function each row calls."""
        return TASKS[self.task]

    def spec(self, row: StudyRow) -> dict[str, Any]:
        """What a worker needs to compute ``row`` (plain JSON data)."""
        return {"id": row.id, "task": self.task,
                "h": None if self.h is None else fraction_str(self.h),
                "options": self.options, "graph_set": row.graph_set.to_dict()}

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "description": self.description, "task": self.task,
                "h": None if self.h is None else fraction_str(self.h),
                "options": self.options, "graphs": self.graphs, "rows": len(self.rows),
                "source": self.source,
                "agent": [None if a is None else a.to_dict() for a in self.agents] or None,
                "delay": [d.to_dict() for d in self.delays] or None}

    def __str__(self) -> str:
        h = "" if self.h is None else f" at h = {fraction_str(self.h)}"
        return (f"Study {self.name!r}: task {self.task}{h}, {len(self.rows)} graph sets"
                + (f", options {json.dumps(self.options)}" if self.options else ""))

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "study",
                  base_dir: str | Path | None = None) -> Study:
        """Validate a parsed study file.

        Parameters
        ----------
        data : mapping
            The parsed file (decimals may be :class:`decimal.Decimal`, read exactly).
        source : str
            The file, for error messages.
        base_dir : path, optional
            Where ``files`` globs are resolved (default: the current directory).

        Returns
        -------
        Study

        Raises
        ------
        StudyError
            One line: the file, the key, the value and what is wrong.
        """
        return _parse(data, source, Path(base_dir) if base_dir is not None else Path("."))


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (YAML or JSON; see the module docstring).

    Numbers are read exactly (``0.3`` is 3/10). ``files`` globs are relative to the study
    file's directory.

    Parameters
    ----------
    path : str or Path
        ``*.yaml``, ``*.yml`` or ``*.json``.

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        Not valid YAML/JSON, unknown or missing keys, bad values, unknown options, a
        graph-set file that does not load, a glob that matches nothing (one line each).
    OSError
        The file cannot be read.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> with open(os.path.join(d, "s.yaml"), "w") as f:
    ...     _ = f.write("task: max-h\\ngraphs: {family: random-directed, n: 3, m: 2, "
    ...                 "p: 0.5, weights: [1, 2], seeds: 4}\\n")
    >>> s = load_study(os.path.join(d, "s.yaml"))
    >>> s.name, len(s.rows), s.rows[3].seed
    ('s', 4, 3)
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise StudyError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
    suffix = path.suffix.lower()
    try:
        if suffix == ".json":
            data = json.loads(text, parse_float=Decimal)
        else:
            data = yaml.load(text, Loader=_ExactLoader)  # noqa: S506 - a safe loader
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        kind = "JSON" if suffix == ".json" else "YAML"
        first = " ".join(str(exc).split())
        raise StudyError(f"{path}: not valid {kind}: {first}") from None
    if isinstance(data, Mapping) and "name" not in data:
        data = {"name": path.stem, **data}
    return _parse(data, str(path), path.parent)


# ---------------------------------------------------------------------------- parsing
def _int(value: Any, where: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise StudyError(f"{where}: {_show(value)} is not an integer >= {low}")
    return int(value)


def _ints(value: Any, where: str, low: int) -> list[int]:
    items = value if isinstance(value, list) else [value]
    if not items:
        raise StudyError(f"{where}: empty list")
    out = [_int(v, where, low) for v in items]
    if len(set(out)) != len(out):
        raise StudyError(f"{where}: {_show(value)} repeats a value")
    return out


def _number(value: Any, where: str) -> Fraction:
    if isinstance(value, bool) or not isinstance(value, (int, Decimal, float, str)):
        raise StudyError(f"{where}: {_show(value)} is not a number")
    try:
        return to_fraction(value, where)
    except LmiconsError:
        raise StudyError(f"{where}: {_show(value)} is not a finite number") from None


def _options(raw: Any, task: str, h: Fraction | None, source: str) -> dict[str, Any]:
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise StudyError(f"{source}: options: {_show(raw)} is not a mapping of option names "
                         "to values")
    fn = TASKS[task]
    params = inspect.signature(fn).parameters
    accepts_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    known = [k for k, p in params.items() if k not in _RESERVED
             and p.kind in (inspect.Parameter.KEYWORD_ONLY,
                            inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    opts: dict[str, Any] = {}
    for key, value in raw.items():
        key = str(key)
        where = f"{source}: options.{key}"
        if key in _RESERVED:
            what = "the study's h" if key == "h" else "set by the runner"
            raise StudyError(f"{where}: not an option ({what})")
        if key not in known and not accepts_any:
            raise StudyError(f"{where}: unknown option of {fn.__name__} (options: "
                             f"{', '.join(known)})")
        unused = unused_option(task, key, h)
        if unused:
            raise StudyError(f"{where}: {unused}")
        value = _json_value(value, where)
        ann = params[key].annotation if key in params else ""
        ann = ann if isinstance(ann, str) else getattr(ann, "__name__", "")
        if ann == "bool" and not isinstance(value, bool):
            raise StudyError(f"{where}: {_show(value)} is not true or false")
        if ann == "int" and (isinstance(value, bool) or not isinstance(value, int)):
            raise StudyError(f"{where}: {_show(value)} is not an integer")
        if ann == "float" and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise StudyError(f"{where}: {_show(value)} is not a number")
        if ann == "str" and not isinstance(value, str):
            raise StudyError(f"{where}: {_show(value)} is not a string")
        opts[key] = value
    # the function's own argument checks, on a two-agent graph set (closed forms, no SDP;
    # max-delay at h: a weight that fails at d = 0 already, so the DT search stops there)
    w = 1 if task != "max-delay" or h is None else math.floor(1 / h) + 1
    probe = GraphSet.from_adjacency([[[0, w], [w, 0]]], name="options-check")
    try:
        call_task(fn, task, probe, None if h is None else fraction_str(h), opts)
    except (LmiconsError, TypeError, ValueError) as exc:
        raise StudyError(f"{source}: options: {' '.join(str(exc).split())}") from None
    return opts


def _weights(raw: Any, where: str) -> tuple[Fraction, ...]:
    items = raw if isinstance(raw, list) else [raw]
    if not items:
        raise StudyError(f"{where}: empty list")
    ws = []
    for v in items:
        w = _number(v, where)
        if w <= 0:
            raise StudyError(f"{where}: {_show(v)} is not > 0")
        ws.append(w)
    return tuple(ws)


def _family_rows(g: Mapping[str, Any], source: str) -> tuple[list[tuple[GraphSet, dict]],
                                                             dict[str, Any]]:
    unknown = [k for k in g if k not in _FAMILY_KEYS]
    if unknown:
        raise StudyError(f"{source}: graphs.{unknown[0]}: unknown key (keys: "
                         f"{', '.join(_FAMILY_KEYS)}, or files)")
    for key in ("family", "n", "m", "p"):
        if key not in g:
            raise StudyError(f"{source}: graphs.{key}: missing")
    family = g["family"]
    if family not in FAMILIES:
        raise StudyError(f"{source}: graphs.family: {_show(family)} is not one of "
                         f"{', '.join(FAMILIES)}")
    ns = _ints(g["n"], f"{source}: graphs.n", 2)
    ms = _ints(g["m"], f"{source}: graphs.m", 1)
    p = _number(g["p"], f"{source}: graphs.p")
    if not 0 < p <= 1:
        raise StudyError(f"{source}: graphs.p: {_show(g['p'])} is not in (0, 1]")
    ws = _weights(g.get("weights", [1]), f"{source}: graphs.weights")
    raw_seeds = g.get("seeds", 1)
    if isinstance(raw_seeds, list):
        seeds = _ints(raw_seeds, f"{source}: graphs.seeds", 0)
    else:
        seeds = list(range(_int(raw_seeds, f"{source}: graphs.seeds", 1)))
    out = []
    for n in ns:
        for m in ms:
            for seed in seeds:
                try:
                    gs = random_graph_set(family, n, m, p=p, weights=ws, seed=seed)
                except LmiconsError as exc:
                    raise StudyError(f"{source}: graphs.p: {exc}") from None
                out.append((gs, {"family": family, "p": p, "weights": ws, "seed": seed}))
    norm = {"family": family, "n": ns, "m": ms, "p": fraction_str(p),
            "weights": [fraction_str(w) for w in ws], "seeds": seeds}
    return out, norm


def _file_rows(g: Mapping[str, Any], source: str, base: Path
               ) -> tuple[list[tuple[GraphSet, dict]], dict[str, Any]]:
    unknown = [k for k in g if k != "files"]
    if unknown:
        raise StudyError(f"{source}: graphs.{unknown[0]}: not allowed with graphs.files")
    raw = g["files"]
    patterns = raw if isinstance(raw, list) else [raw]
    if not patterns or any(not isinstance(x, str) or not x.strip() for x in patterns):
        raise StudyError(f"{source}: graphs.files: {_show(raw)} is not a glob or a list of "
                         "globs")
    out, seen = [], set()
    for pattern in patterns:
        full = pattern if Path(pattern).is_absolute() else str(base / pattern)
        matches = sorted(glob.glob(full, recursive=True))
        files = [m for m in matches if Path(m).is_file()]
        if not files:
            raise StudyError(f"{source}: graphs.files: {pattern!r} matches no file "
                             f"(relative to {base})")
        for f in files:
            if f in seen:
                continue
            seen.add(f)
            shown = f if Path(pattern).is_absolute() else Path(f).relative_to(base).as_posix()
            try:
                gs = GraphSet.load(f)
            except (LmiconsError, OSError) as exc:
                msg = " ".join(str(exc).split())
                msg = msg if f in msg else f"{f}: {msg}"
                raise StudyError(f"{source}: graphs.files: {msg}") from None
            out.append((gs, {"family": "files", "source": shown}))
    return out, {"files": patterns}


def _parse(data: Any, source: str, base: Path) -> Study:
    if not isinstance(data, Mapping):
        raise StudyError(f"{source}: expected a mapping with keys task and graphs, got "
                         f"{type(data).__name__}")
    unknown = [k for k in data if k not in _KEYS]
    if unknown:
        raise StudyError(f"{source}: {unknown[0]}: unknown key (keys: {', '.join(_KEYS)})")
    if "task" not in data:
        raise StudyError(f"{source}: task: missing (one of {', '.join(TASKS)})")
    task = data["task"]
    if isinstance(task, str):
        task = TASK_ALIASES.get(task, task)     # the same task under its API name
    if not isinstance(task, str) or task not in TASKS:
        raise StudyError(f"{source}: task: {_show(task)} is not one of {', '.join(TASKS)} "
                         f"(or {', '.join(TASK_ALIASES)})")
    h: Fraction | None = None
    if task == "max-h":
        if data.get("h") is not None:
            raise StudyError(f"{source}: h: {_show(data['h'])} is not used by task max-h "
                             "(it searches h)")
    elif data.get("h") is not None or task != "max-delay":  # max-delay: tau, or d at h
        if data.get("h") is None:
            raise StudyError(f"{source}: h: missing (task {task} runs at one h)")
        h = _number(data["h"], f"{source}: h")
        if h <= 0:
            raise StudyError(f"{source}: h: {_show(data['h'])} is not > 0")
        try:
            to_level(h, "h")
        except LmiconsError:
            raise StudyError(f"{source}: h: {_show(data['h'])} is out of floating-point "
                             "range") from None
    name = data.get("name", "study")
    if not isinstance(name, str) or not name.strip():
        raise StudyError(f"{source}: name: {_show(name)} is not a non-empty string")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise StudyError(f"{source}: description: {_show(description)} is not a string")
    options = _options(data.get("options"), task, h, source)
    g = data.get("graphs")
    if not isinstance(g, Mapping) or not g:
        raise StudyError(f"{source}: graphs: {_show(g)} is not a mapping with 'family' (a "
                         "generated family) or 'files' (a glob)")
    if "files" in g:
        made, norm = _file_rows(g, source, base)
    else:
        made, norm = _family_rows(g, source)
    agents = read_agents(data.get("agent"), source)
    delays = read_delays(data.get("delay"), source)
    check_models(TASKS[task], task, h, options, agents, delays, source,
                 many_agents=isinstance(data.get("agent"), list),
                 many_delays=isinstance(data.get("delay"), list))
    if agents != (None,):
        made = [(gs.with_agent(a), meta) for gs, meta in made for a in agents]
    if delays:
        made = [(gs.with_delay(d), meta) for gs, meta in made for d in delays]
    for gs, meta in made:            # a graph-set file's own agent or delay
        if meta["family"] == "files" and (gs.agent is not None or gs.delay is not None):
            check_file_model(TASKS[task], task, h, options, gs,
                             f"{source}: graphs.files: {meta['source']}")
    hs = None if h is None else fraction_str(h)
    rows, ids = [], {}
    for gs, meta in made:
        rid = row_id(gs.to_dict(), task, hs, options)
        if rid in ids:
            raise StudyError(f"{source}: graphs: {meta.get('source') or gs.name} and "
                             f"{ids[rid]} are the same graph set (same name and graphs); "
                             "remove one")
        ids[rid] = meta.get("source") or gs.name
        rows.append(StudyRow(rid, gs, meta["family"], p=meta.get("p"),
                             weights=tuple(meta.get("weights", ())), seed=meta.get("seed"),
                             source=meta.get("source")))
    return Study(name.strip(), task, h, options, norm, tuple(rows), source=source,
                 description=description, agents=() if agents == (None,) else agents,
                 delays=delays)

