"""Switching schedules: finite switching signals of CT segments and DT steps.

A :class:`Schedule` is a sequence of :class:`Segment` objects, each a CT mode ``dx/dt = -L_s x``
for an exact duration or one DT step ``x+ = (I - h L_s) x``. It is the input of
:func:`lmicons.simulate` and, repeated forever, the shape of a switching-cycle counterexample
(:mod:`lmicons.counterexamples.cycles` parses cycles with the same code).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..proofs.exact import fraction_str, to_fraction, to_level
from ..proofs.jsonio import dumps

__all__ = ["Segment", "Schedule", "KINDS"]

#: The two kinds of segment.
KINDS = ("CT", "DT")


# ---------------------------------------------------------------------------- segments
@dataclass(frozen=True)
class Segment:
    """One piece of a switching signal: a CT mode for a duration, or one DT step.

    Parameters
    ----------
    kind : str
        ``"CT"`` or ``"DT"`` (case-insensitive; stored upper-case).
    graph : str
        Name of a graph of the set (checked against a set by :meth:`Schedule.validate`).
    duration : Fraction, optional
        CT only: the time spent in the mode, ``> 0`` and finite, read exactly by
        :func:`lmicons.proofs.exact.to_level` (``"1/10"``, ``0.1`` and ``Fraction(1, 10)`` are all
        1/10). ``None`` for a DT step (one step each).

    Raises
    ------
    ArgumentError
        Unknown kind, a graph that is not a name, a CT segment without a positive finite
        duration, or a DT segment with one.

    Examples
    --------
    >>> Segment("ct", "G1", 0.1)
    Segment(kind='CT', graph='G1', duration=Fraction(1, 10))
    >>> Segment("CT", "G1", "1/10").to_list(), Segment("DT", "G2").to_list()
    (['CT', 'G1', '1/10'], ['DT', 'G2'])
    >>> Segment("CT", "G1", 0)
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: duration must be > 0, got 0
    """

    kind: str
    graph: str
    duration: Fraction | None = None

    def __post_init__(self) -> None:
        kind = self.kind
        if not isinstance(kind, str) or kind.strip().upper() not in KINDS:
            raise ArgumentError(f"kind must be 'CT' or 'DT', got {kind!r}")
        kind = kind.strip().upper()
        object.__setattr__(self, "kind", kind)
        g = self.graph
        if isinstance(g, bool) or not isinstance(g, (str, int, np.integer)):
            raise ArgumentError(f"graph must be a graph name, got {g!r}")
        object.__setattr__(self, "graph", str(g))
        if kind == "CT":
            if self.duration is None:
                raise ArgumentError("a CT segment needs a duration > 0")
            object.__setattr__(self, "duration", to_level(self.duration, "duration"))
        elif self.duration is not None:
            raise ArgumentError(f"a DT segment is one step and takes no duration, got "
                                f"{self.duration!r} (repeat the segment for several steps)")

    def to_list(self) -> list[str]:
        """``["CT", graph, "p/q"]`` or ``["DT", graph]`` (the file format).

        Examples
        --------
        >>> Segment("CT", "a", "0.25").to_list()
        ['CT', 'a', '1/4']
        """
        if self.kind == "CT":
            return ["CT", self.graph, fraction_str(self.duration)]
        return ["DT", self.graph]

    def __str__(self) -> str:
        if self.kind == "CT":
            return f"CT {self.graph} for {fraction_str(self.duration)}"
        return f"DT {self.graph}"


def _segment_from(item: Any, index: int, label: str = "schedule") -> Segment:
    """A Segment from a list item; errors name the index and the item."""
    where = f"{label}[{index}] {item!r}"
    if isinstance(item, Segment):
        return item
    try:
        if isinstance(item, Mapping):
            unknown = sorted(str(k) for k in item if k not in ("mode", "kind", "graph",
                                                                "duration", "tau"))
            if unknown:
                raise ArgumentError(f"unknown key(s) {', '.join(unknown)} (expected mode, "
                                    "graph, duration)")
            kind = item.get("mode", item.get("kind"))
            if kind is None:
                raise ArgumentError("missing 'mode' (\"CT\" or \"DT\")")
            if "graph" not in item:
                raise ArgumentError("missing 'graph'")
            return Segment(kind, item["graph"], item.get("duration", item.get("tau")))
        if isinstance(item, (list, tuple)) and len(item) in (2, 3):
            return Segment(*item)
    except ArgumentError as exc:
        raise ArgumentError(f"{where}: {exc}") from None
    raise ArgumentError(f"{where}: a segment is (\"CT\", graph, duration), (\"DT\", graph) or "
                        "{\"mode\": ..., \"graph\": ..., \"duration\": ...}")


def _check_segment(seg: Segment, index: int, gs: GraphSet, label: str = "schedule") -> None:
    where = f"{label}[{index}] {seg.to_list() if isinstance(seg, Segment) else seg!r}"
    if not isinstance(seg, Segment):
        raise ArgumentError(f"{where}: not a Segment (use Schedule.from_list)")
    if seg.kind not in KINDS:
        raise ArgumentError(f"{where}: kind must be 'CT' or 'DT', got {seg.kind!r}")
    if seg.kind == "CT":
        d = seg.duration
        if not isinstance(d, Fraction):
            raise ArgumentError(f"{where}: a CT segment needs a duration > 0, got {d!r}")
        if d <= 0:
            raise ArgumentError(f"{where}: duration must be > 0, got {fraction_str(d)}")
    elif seg.duration is not None:
        raise ArgumentError(f"{where}: a DT segment takes no duration")
    if seg.graph not in gs.graph_names:
        raise ArgumentError(f"{where}: unknown graph {seg.graph!r}; graphs of {gs.name!r}: "
                            f"{', '.join(gs.graph_names)}")


# ---------------------------------------------------------------------------- schedules
@dataclass(frozen=True)
class Schedule:
    """A finite switching signal: CT segments with exact durations and single DT steps.

    Parameters
    ----------
    segments : tuple of Segment
    description : str
        Provenance (how the schedule was made); not compared.

    Raises
    ------
    ArgumentError
        If an element is not a :class:`Segment` (build from plain data with
        :meth:`from_list`).

    Examples
    --------
    >>> s = Schedule.from_list([("CT", "G1", "1/2"), ("DT", "G2"), ("DT", "G1")])
    >>> len(s), s.ct_time, s.dt_steps
    (3, Fraction(1, 2), 2)
    >>> [str(seg) for seg in s]
    ['CT G1 for 1/2', 'DT G2', 'DT G1']
    """

    segments: tuple[Segment, ...]
    description: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        segs = tuple(self.segments)
        for i, seg in enumerate(segs):
            if not isinstance(seg, Segment):
                raise ArgumentError(f"schedule[{i}] {seg!r}: not a Segment "
                                    "(use Schedule.from_list for plain data)")
        object.__setattr__(self, "segments", segs)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_list(cls, items: Sequence[Any], description: str = "", *,
                  label: str = "schedule") -> Schedule:
        """A schedule from plain data.

        Parameters
        ----------
        items : sequence
            Each item is ``("CT", graph, duration)``, ``("DT", graph)`` (tuples or lists),
            a mapping ``{"mode": "CT", "graph": g, "duration": tau}`` (``"kind"`` is accepted
            for ``"mode"``, ``"tau"`` for ``"duration"``; a DT mapping has no duration) or a
            :class:`Segment`. Durations are read exactly (``0.1`` and ``"1/10"`` are 1/10).
        description : str
        label : str
            What the items are called in error messages (``"schedule"``, ``"cycle"``).

        Returns
        -------
        Schedule

        Raises
        ------
        ArgumentError
            Naming the index and the item: bad kind, missing, non-positive or non-finite
            duration, a duration on a DT step, malformed item.

        Examples
        --------
        >>> Schedule.from_list([{"mode": "CT", "graph": "a", "duration": 2}, ["DT", "b"]])[0]
        Segment(kind='CT', graph='a', duration=Fraction(2, 1))
        >>> Schedule.from_list([("CT", "a", "1/2"), ("CT", "a", "-1")])
        Traceback (most recent call last):
        ...
        lmicons.errors.ArgumentError: schedule[1] ('CT', 'a', '-1'): duration must be > 0, got '-1'
        """
        if isinstance(items, Schedule):
            return items
        if isinstance(items, (str, bytes, Mapping)) or not isinstance(items, Sequence):
            raise ArgumentError(f"a schedule is a list of segments, got {type(items).__name__}")
        return cls(tuple(_segment_from(item, i, label) for i, item in enumerate(items)),
                   description=description)

    @classmethod
    def periodic(cls, pattern: Sequence[Any] | Schedule, repeats: int) -> Schedule:
        """A pattern of segments repeated ``repeats`` times.

        Parameters
        ----------
        pattern : Schedule or sequence
            As for :meth:`from_list`.
        repeats : int
            ``>= 1``.

        Returns
        -------
        Schedule

        Raises
        ------
        ArgumentError
            A bad pattern (see :meth:`from_list`) or ``repeats`` not a positive integer.

        Examples
        --------
        >>> s = Schedule.periodic([("CT", "G1", "0.3"), ("DT", "G2")], 3)
        >>> len(s), s.ct_time, s.dt_steps
        (6, Fraction(9, 10), 3)
        """
        base = cls.from_list(pattern)
        if isinstance(repeats, bool) or not isinstance(repeats, (int, np.integer)) \
                or repeats < 1:
            raise ArgumentError(f"repeats must be an integer >= 1, got {repeats!r}")
        return cls(base.segments * int(repeats),
                   description=f"periodic: {len(base)}-segment pattern x {int(repeats)}")

    @classmethod
    def random(
        cls,
        gs: GraphSet,
        seed: int,
        *,
        segments: int = 40,
        p_dt: float = 0.5,
        dwell: tuple[float, float] = (0.05, 1.0),
        max_dt_steps: int = 5,
    ) -> Schedule:
        """A seeded random switching signal over the graphs of ``gs``.

        ``segments`` times, independently: draw DT with probability ``p_dt`` (else CT) and a
        graph uniformly; a CT segment gets a dwell time uniform in ``dwell`` (rounded to 6
        significant digits, kept exact), a DT draw a number of consecutive steps uniform in
        ``1..max_dt_steps``, expanded into single-step segments.

        Parameters
        ----------
        gs : GraphSet
        seed : int
            Seed of :func:`numpy.random.default_rng`; the same seed gives the same schedule.
        segments : int
            Number of draws (``>= 1``); the schedule has at least this many segments.
        p_dt : float
            Probability of a DT draw, in ``[0, 1]``.
        dwell : (float, float)
            Range ``0 < lo <= hi`` of the CT dwell times.
        max_dt_steps : int
            Most consecutive DT steps per DT draw (``>= 1``).

        Returns
        -------
        Schedule

        Raises
        ------
        ArgumentError
            Out-of-range arguments.

        Examples
        --------
        >>> gs = GraphSet.example("paper-example-2")
        >>> Schedule.random(gs, 7) == Schedule.random(gs, 7)
        True
        >>> s = Schedule.random(gs, 7, segments=10, p_dt=0.0)
        >>> len(s), {seg.kind for seg in s}
        (10, {'CT'})
        """
        if not isinstance(gs, GraphSet):
            raise ArgumentError(f"gs must be a GraphSet, got {type(gs).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ArgumentError(f"seed must be an integer >= 0, got {seed!r}")
        count = _count(segments, "segments")
        steps = _count(max_dt_steps, "max_dt_steps")
        p = _finite(p_dt, "p_dt")
        if not 0 <= p <= 1:
            raise ArgumentError(f"p_dt must be in [0, 1], got {p_dt!r}")
        try:
            lo, hi = (_finite(v, "dwell") for v in dwell)
        except (TypeError, ValueError):
            raise ArgumentError(f"dwell must be a pair (lo, hi), got {dwell!r}") from None
        if not 0 < lo <= hi:
            raise ArgumentError(f"dwell must satisfy 0 < lo <= hi, got {dwell!r}")
        rng = np.random.default_rng(int(seed))
        out: list[Segment] = []
        for _ in range(count):
            is_dt = bool(rng.random() < p)
            g = gs.graph_names[int(rng.integers(gs.m))]
            if is_dt:
                out.extend([Segment("DT", g)] * int(rng.integers(1, steps + 1)))
            else:
                tau = to_fraction(f"{float(rng.uniform(lo, hi)):.6g}", "dwell")
                out.append(Segment("CT", g, tau))
        return cls(tuple(out), description=(
            f"random: seed {int(seed)}, {count} draws, p_dt {p:g}, dwell [{lo:g}, {hi:g}], "
            f"up to {steps} DT steps per draw"))

    @classmethod
    def from_dict(cls, data: Any, source: str = "schedule") -> Schedule:
        """A schedule from ``{"schedule": [...], "description": ...}`` or a bare list.

        Parameters
        ----------
        data : dict or list
        source : str
            Where the data came from, for error messages.

        Returns
        -------
        Schedule

        Raises
        ------
        ArgumentError
            Not a list or an object with a ``"schedule"`` list; bad items (see
            :meth:`from_list`).

        Examples
        --------
        >>> Schedule.from_dict({"schedule": [["DT", "G1"]]}).dt_steps
        1
        """
        description = ""
        if isinstance(data, Mapping):
            if "schedule" not in data:
                raise ArgumentError(f"{source}: missing key 'schedule'")
            description = str(data.get("description", ""))
            data = data["schedule"]
        if not isinstance(data, list):
            raise ArgumentError(f"{source}: expected a list of segments or an object with a "
                                "'schedule' list")
        try:
            return cls.from_list(data, description=description)
        except ArgumentError as exc:
            raise ArgumentError(f"{source}: {exc}") from None

    @classmethod
    def load(cls, path: str | Path) -> Schedule:
        """Read a schedule from a JSON file written by :meth:`save` (or a bare list).

        Numbers are read exactly: a duration ``0.1`` in the file is 1/10.

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        Schedule

        Raises
        ------
        ArgumentError
            Not UTF-8 JSON, or not a schedule (the message names the file and the index).
        OSError
            The file cannot be read.

        Examples
        --------
        >>> import os, tempfile
        >>> p = os.path.join(tempfile.mkdtemp(), "s.json")
        >>> s = Schedule.from_list([("CT", "G1", 0.1), ("DT", "G1")])
        >>> Schedule.load(s.save(p)) == s
        True
        """
        path = Path(path)
        try:
            data = json.loads(path.read_bytes().decode("utf-8"), parse_float=str)
        except UnicodeDecodeError as exc:
            raise ArgumentError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
        except json.JSONDecodeError as exc:
            raise ArgumentError(f"{path}: not valid JSON: {exc}") from None
        return cls.from_dict(data, source=str(path))

    # ------------------------------------------------------------------ views
    def __len__(self) -> int:
        return len(self.segments)

    def __iter__(self) -> Iterator[Segment]:
        return iter(self.segments)

    def __getitem__(self, index: int) -> Segment:
        return self.segments[index]

    @property
    def ct_time(self) -> Fraction:
        """Total CT time (exact)."""
        return sum((s.duration for s in self.segments if s.kind == "CT"), Fraction(0))

    @property
    def dt_steps(self) -> int:
        """Number of DT steps."""
        return sum(1 for s in self.segments if s.kind == "DT")

    def validate(self, gs: GraphSet, *, label: str = "schedule") -> Schedule:
        """Check the schedule against a graph set.

        Parameters
        ----------
        gs : GraphSet
        label : str
            What the segments are called in error messages.

        Returns
        -------
        Schedule
            ``self``, for chaining.

        Raises
        ------
        ArgumentError
            Empty schedule, or (naming the index and the segment) an unknown graph name
            (listing the set's graphs), a bad kind, a missing or non-positive duration.

        Examples
        --------
        >>> gs = GraphSet.example("path-3")
        >>> Schedule.from_list([("DT", "P3"), ("CT", "G9", 1)]).validate(gs)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        lmicons.errors.ArgumentError: schedule[1] ['CT', 'G9', '1']: unknown graph 'G9'; ...: P3
        """
        if not isinstance(gs, GraphSet):
            raise ArgumentError(f"gs must be a GraphSet, got {type(gs).__name__}")
        if not self.segments:
            raise ArgumentError(f"the {label} is empty: give at least one segment")
        for i, seg in enumerate(self.segments):
            _check_segment(seg, i, gs, label)
        return self

    def to_dict(self) -> dict[str, Any]:
        """``{"schedule": [[...], ...], "description": ...}`` with exact durations as strings.

        Examples
        --------
        >>> Schedule.from_list([("CT", "G1", 0.5)]).to_dict()
        {'schedule': [['CT', 'G1', '1/2']]}
        """
        out: dict[str, Any] = {}
        if self.description:
            out["description"] = self.description
        out["schedule"] = [s.to_list() for s in self.segments]
        return out

    def save(self, path: str | Path) -> Path:
        """Write the schedule as JSON (one segment a line). Returns the path.

        Examples
        --------
        >>> import os, tempfile
        >>> p = Schedule.from_list([("DT", "G1")]).save(os.path.join(tempfile.mkdtemp(), "s"))
        >>> p.read_text()
        '{\\n "schedule": [\\n  ["DT", "G1"]\\n ]\\n}\\n'
        """
        path = Path(path)

        path.write_text(dumps(self.to_dict()), encoding="utf-8")
        return path

    def __str__(self) -> str:
        n_ct = sum(1 for s in self.segments if s.kind == "CT")
        text = (f"Schedule of {len(self)} segment(s): {n_ct} CT (t_c = {float(self.ct_time):g}), "
                f"{self.dt_steps} DT step(s)")
        return text + (f" [{self.description}]" if self.description else "")


def _count(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ArgumentError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def _finite(value: Any, name: str) -> float:
    if isinstance(value, bool):
        raise ArgumentError(f"{name} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ArgumentError(f"{name} must be finite, got {value!r}")
    return x


def _positive(value: Any, name: str) -> float:
    x = _finite(value, name)
    if x <= 0:
        raise ArgumentError(f"{name} must be > 0, got {value!r}")
    return x
