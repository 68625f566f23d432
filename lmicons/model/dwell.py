"""Switching with a dwell time: the model, its switch graphs, and dwell-respecting signals.

:class:`Dwell` is the model (docs/guide/dwell.md states the claim): every DT graph is held for
at least ``K`` consecutive DT steps, every CT graph for at least ``tau`` time units (``0``:
any positive duration); otherwise the signal moves between any modes, CT and DT mixed, as
under arbitrary switching (``ct=False``: DT modes only). A *run* is a maximal stretch of one
mode (``("DT", g)`` for ``k`` steps, or ``("CT", g)`` for a total time ``t``); the model
asks ``k >= K`` and ``t >= tau`` of every run except the first (a signal may start in the
middle of a run) and the last (which may last forever).

:func:`dwell_graph` builds the *switch graph* of a dwell certificate: one node per piece
``P_u`` (the quadratic piece of the mode last held), edges ``(u, v, map)`` standing for
``P_u - M^T P_v M > 0`` (``V_v(M y) < V_u(y)``) and *flows* ``(u, g)`` standing for
``Lrat_g^T P_u + P_u Lrat_g > 0`` (``V_u`` decreases along the CT flow of ``g``). Three
variants:

* ``"dt"`` - DT nodes only (``K = 1``, or ``ct=False``): decay ``A_r`` on each DT node,
  ``A_r^K`` into DT node ``r`` from every other node. At ``K = 1`` it is the De Bruijn graph
  of order 1 of :mod:`lmicons.proofs.pathcomplete` (the same pieces, the same edges).
* ``"runs"`` (``ct``, ``K >= 2``, ``tau > 0``) - also one node per CT mode: ``expm(-Lrat_r
  tau)`` into CT node ``r`` from every other node, ``A_r^K`` into DT node ``r`` from every
  other node, each CT node decaying along its own flow.
* ``"memory"`` (``ct``, ``K >= 2``, any ``tau``) - one CT-block node per DT mode ``u``
  (the piece while CT modes run after a DT run of ``u``): ``I`` from DT node ``u`` into it,
  ``A_r^K`` from it into every DT node ``r``, decaying along every CT flow. It does not use
  ``tau``: it covers arbitrarily short CT segments.

:func:`runs_of` and :func:`cycle_dwell_violation` read a finite signal or a cycle (repeated
forever, so its runs wrap around) as runs and check them against a model.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from ..errors import ArgumentError, CertificateError
from ..proofs.exact import fraction_str, to_level

__all__ = ["Dwell", "DwellGraph", "VARIANTS", "as_dwell", "cycle_dwell_violation",
           "dwell_graph", "map_name", "runs_of", "schedule_dwell_violation", "variants_for"]

#: The switch-graph variants (see the module docstring).
VARIANTS = ("dt", "runs", "memory")

Map = tuple  # ("A", graph, k) | ("E", graph, tau: Fraction) | ("I",)
Edge = tuple[int, int, Map]
Flow = tuple[int, str]


# ---------------------------------------------------------------------------- the model
@dataclass(frozen=True)
class Dwell:
    """The dwell-time model: DT graphs held ``>= K`` steps, CT graphs ``>= tau`` time units.

    Parameters
    ----------
    K : int
        Smallest number of consecutive DT steps of one graph (``>= 1``; 1: arbitrary).
    tau : Fraction
        Smallest duration of a CT run of one graph, read exactly (``>= 0``; 0: any positive
        duration, arbitrarily short).
    ct : bool
        Whether CT modes are part of the signals at all (False: DT-only switching, the
        sampled network alone).

    Raises
    ------
    ArgumentError
        ``K`` not an integer ``>= 1``, ``tau`` negative or not a number, ``ct`` not a bool.

    Examples
    --------
    >>> Dwell(2)
    Dwell(K=2, tau=Fraction(0, 1), ct=True)
    >>> str(Dwell(3, "0.1")), str(Dwell(2, ct=False))
    ('DT runs >= 3 steps, CT runs >= 1/10', 'DT runs >= 2 steps, DT only')
    >>> Dwell(3, "1/10").covers(Dwell(2)), Dwell(2).covers(Dwell(3))
    (True, False)
    """

    K: int = 1
    tau: Fraction = Fraction(0)
    ct: bool = True

    def __post_init__(self) -> None:
        K = self.K
        if isinstance(K, bool) or not isinstance(K, int) or K < 1:
            try:
                ok = not isinstance(K, bool) and int(K) == K and int(K) >= 1
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ArgumentError(f"dwell K must be an integer >= 1 (DT steps), got {K!r}")
            object.__setattr__(self, "K", int(K))
        object.__setattr__(self, "tau", to_level(self.tau, "dwell tau", positive=False))
        if not isinstance(self.ct, bool):
            raise ArgumentError(f"dwell ct must be True or False, got {self.ct!r}")

    def covers(self, other: Dwell) -> bool:
        """Whether every signal of ``self`` is a signal of ``other``: then a proof for
        ``other`` proves ``self`` (longer dwell times, or no CT modes, are fewer signals)."""
        return (self.K >= other.K and (not self.ct or (other.ct and self.tau >= other.tau)))

    def to_dict(self) -> dict[str, Any]:
        """``{"K": int, "tau": "p/q", "ct": bool}`` (the file layout)."""
        return {"K": self.K, "tau": fraction_str(self.tau), "ct": self.ct}

    def __str__(self) -> str:
        dt = f"DT runs >= {self.K} step{'s' if self.K > 1 else ''}"
        if not self.ct:
            return dt + ", DT only"
        return dt + (f", CT runs >= {fraction_str(self.tau)}" if self.tau > 0
                     else ", CT runs of any length")


def as_dwell(value: Any, *, source: str = "dwell") -> Dwell:
    """A :class:`Dwell` from what the API accepts: a Dwell, an int ``K``, a string ``"K"``,
    ``"K,tau"`` or ``"K,dt"`` (DT modes only), or a mapping ``{"K": .., "tau": .., "ct": ..}``.

    Raises
    ------
    ArgumentError
        Anything else, or out-of-range values (the message names ``source``).

    Examples
    --------
    >>> as_dwell(2), as_dwell({"K": 3, "tau": "1/10"}).tau, as_dwell("2,0.5").tau
    (Dwell(K=2, tau=Fraction(0, 1), ct=True), Fraction(1, 10), Fraction(1, 2))
    >>> as_dwell("3,dt")
    Dwell(K=3, tau=Fraction(0, 1), ct=False)
    >>> as_dwell({"k": 2})
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: dwell: unknown key(s) k (expected K, tau, ct)
    """
    if isinstance(value, Dwell):
        return value
    try:
        if isinstance(value, bool):
            raise ArgumentError("a bool is not a dwell")
        if isinstance(value, int):
            return Dwell(value)
        if isinstance(value, str):
            parts = [p.strip() for p in value.split(",")]
            if len(parts) not in (1, 2) or not parts[0].isdigit():
                raise ArgumentError(f"expected 'K', 'K,tau' or 'K,dt', got {value!r}")
            if len(parts) == 2 and parts[1].lower() == "dt":
                return Dwell(int(parts[0]), 0, False)
            return Dwell(int(parts[0]), parts[1] if len(parts) == 2 else 0)
        if isinstance(value, Mapping):
            unknown = sorted(str(k) for k in value if k not in ("K", "tau", "ct"))
            if unknown:
                raise ArgumentError(f"unknown key(s) {', '.join(unknown)} (expected K, tau, ct)")
            return Dwell(value.get("K", 1), value.get("tau", 0), value.get("ct", True))
    except ArgumentError as exc:
        raise ArgumentError(f"{source}: {exc}") from None
    raise ArgumentError(f"{source}: expected a Dwell, an integer K or a mapping with K, tau, "
                        f"ct, got {value!r}")


def variants_for(dwell: Dwell) -> tuple[str, ...]:
    """The switch-graph variants that fit a model, preferred first.

    Examples
    --------
    >>> variants_for(Dwell(1)), variants_for(Dwell(2)), variants_for(Dwell(2, "0.1"))
    (('dt',), ('memory',), ('runs', 'memory'))
    """
    if dwell.K == 1 or not dwell.ct:
        return ("dt",)
    return ("runs", "memory") if dwell.tau > 0 else ("memory",)


# ---------------------------------------------------------------------------- the graph
def map_name(M: Map) -> str:
    """A readable name of an edge map.

    Examples
    --------
    >>> map_name(("A", "G1", 2)), map_name(("E", "G2", Fraction(1, 10))), map_name(("I",))
    ('A_G1^2', 'expm(-Lrat_G2 1/10)', 'I')
    """
    if M[0] == "A":
        return f"A_{M[1]}" + (f"^{M[2]}" if M[2] != 1 else "")
    if M[0] == "E":
        return f"expm(-Lrat_{M[1]} {fraction_str(M[2])})"
    return "I"


@dataclass(frozen=True)
class DwellGraph:
    """The switch graph of a dwell certificate.

    Attributes
    ----------
    nodes : tuple of tuple of str
        ``("DT", g)``: after a DT run of ``g``; ``("CT", g)``: after a CT run of ``g``
        (variant ``"runs"``); ``("CT*", u)``: during and after a block of CT runs that
        follows a DT run of ``u`` (variant ``"memory"``).
    edges : tuple of (int, int, map)
        ``(u, v, M)``: ``P_u - M^T P_v M > 0``. Maps: ``("A", g, k)`` is
        ``(I - h Lrat_g)^k``, ``("E", g, tau)`` is ``expm(-Lrat_g tau)``, ``("I",)`` the
        identity.
    flows : tuple of (int, str)
        ``(u, g)``: ``Lrat_g^T P_u + P_u Lrat_g > 0``.

    Examples
    --------
    >>> g = dwell_graph(["G1", "G2"], Dwell(2), "memory")
    >>> [",".join(w) for w in g.nodes]
    ['DT,G1', 'DT,G2', 'CT*,G1', 'CT*,G2']
    >>> g.edge_name(g.edges[0]), len(g.edges), len(g.flows)
    ('DT,G1 -> DT,G1 [A_G1]', 10, 4)
    """

    nodes: tuple[tuple[str, ...], ...]
    edges: tuple[Edge, ...]
    flows: tuple[Flow, ...]

    def node_name(self, u: int) -> str:
        return ",".join(self.nodes[u]) if 0 <= u < len(self.nodes) else f"#{u}"

    def edge_name(self, e: Edge) -> str:
        u, v, M = e
        return f"{self.node_name(u)} -> {self.node_name(v)} [{map_name(M)}]"

    def to_dict(self) -> dict[str, Any]:
        def m(M: Map) -> list[Any]:
            if M[0] == "A":
                return ["A", M[1], M[2]]
            if M[0] == "E":
                return ["E", M[1], fraction_str(M[2])]
            return ["I"]
        return {"nodes": [list(w) for w in self.nodes],
                "edges": [[u, v, *m(M)] for u, v, M in self.edges],
                "flows": [[u, g] for u, g in self.flows]}

    @classmethod
    def from_dict(cls, data: Any, source: str = "certificate") -> DwellGraph:
        """Read a recorded graph (the check compares it with the one the model requires)."""
        bad = CertificateError(f"{source}: graph must be an object with nodes (lists of "
                               "strings), edges ([u, v, \"A\", g, k], [u, v, \"E\", g, "
                               "\"tau\"] or [u, v, \"I\"]) and flows ([u, g])")
        if not isinstance(data, dict) or not {"nodes", "edges", "flows"} <= set(data):
            raise bad
        try:
            nodes = tuple(tuple(str(x) for x in w) for w in data["nodes"]
                          if isinstance(w, list))
            if len(nodes) != len(data["nodes"]):
                raise bad
            edges = []
            for e in data["edges"]:
                u, v, kind = e[0], e[1], e[2]
                if any(isinstance(x, bool) or not isinstance(x, int) for x in (u, v)):
                    raise bad
                if kind == "A" and len(e) == 5 and isinstance(e[4], int) \
                        and not isinstance(e[4], bool):
                    M: Map = ("A", str(e[3]), e[4])
                elif kind == "E" and len(e) == 5:
                    M = ("E", str(e[3]), Fraction(str(e[4])))
                elif kind == "I" and len(e) == 3:
                    M = ("I",)
                else:
                    raise bad
                edges.append((u, v, M))
            flows = []
            for f in data["flows"]:
                if len(f) != 2 or isinstance(f[0], bool) or not isinstance(f[0], int):
                    raise bad
                flows.append((f[0], str(f[1])))
        except (TypeError, IndexError, KeyError, ValueError, ZeroDivisionError):
            raise bad from None
        return cls(nodes, tuple(edges), tuple(flows))


def dwell_graph(mode_names: Sequence[str], dwell: Dwell, variant: str) -> DwellGraph:
    """The switch graph a dwell certificate of ``variant`` must satisfy (module docstring).

    Parameters
    ----------
    mode_names : sequence of str
        The graph names of the set, distinct.
    dwell : Dwell
    variant : {"dt", "runs", "memory"}
        Must be one of :func:`variants_for` ``(dwell)``.

    Returns
    -------
    DwellGraph

    Raises
    ------
    ArgumentError
        A variant that does not fit the model (e.g. ``"runs"`` with ``tau = 0``, where two
        CT modes would need ``P_a > P_b > P_a``).

    Examples
    --------
    >>> g = dwell_graph(["a", "b"], Dwell(1), "dt")        # the De Bruijn graph of order 1
    >>> [g.edge_name(e) for e in g.edges]
    ['DT,a -> DT,a [A_a]', 'DT,b -> DT,a [A_a]', 'DT,a -> DT,b [A_b]', 'DT,b -> DT,b [A_b]']
    >>> g = dwell_graph(["a", "b"], Dwell(2, 1), "runs")
    >>> len(g.nodes), len(g.edges), g.flows
    (4, 14, ((2, 'a'), (3, 'b')))
    """
    names = [str(s) for s in mode_names]
    if not names or len(set(names)) != len(names):
        raise ArgumentError("the modes must be distinct and at least one")
    if variant not in variants_for(dwell):
        raise ArgumentError(f"switch-graph variant {variant!r} does not fit the model "
                            f"({dwell}); valid: {', '.join(variants_for(dwell))}")
    K = dwell.K
    dt = [("DT", g) for g in names]
    if variant == "dt":
        nodes = dt
    elif variant == "runs":
        nodes = dt + [("CT", g) for g in names]
    else:
        nodes = dt + [("CT*", g) for g in names]
    index = {w: i for i, w in enumerate(nodes)}
    edges: list[Edge] = []
    flows: list[Flow] = []
    for r in names:
        v = index[("DT", r)]
        if K == 1:
            # order 1: A_r into DT r from every DT node, the decay edge included
            edges.extend((index[("DT", u)], v, ("A", r, 1)) for u in names)
            continue
        edges.append((v, v, ("A", r, 1)))                              # decay within a run
        edges.extend((u, v, ("A", r, K)) for u in range(len(nodes)) if u != v)  # entered
    if variant == "runs":
        for r in names:
            c = index[("CT", r)]
            edges.extend((u, c, ("E", r, dwell.tau)) for u in range(len(nodes)) if u != c)
            flows.append((c, r))
    elif variant == "memory":
        for u in names:
            c = index[("CT*", u)]
            edges.append((index[("DT", u)], c, ("I",)))
            flows.extend((c, s) for s in names)
    return DwellGraph(tuple(nodes), tuple(edges), tuple(flows))


# ---------------------------------------------------------------------------- signals
def runs_of(steps: Sequence[tuple], *, cyclic: bool) -> list[tuple[str, str, Fraction]]:
    """The runs of a sequence of steps: ``(kind, graph, length)`` with the number of DT
    steps or the total CT time. ``cyclic``: the sequence repeats forever, so a run that ends
    the sequence continues at its start (one run when every step is the same mode).

    Examples
    --------
    >>> runs_of([("DT", "a"), ("DT", "b"), ("DT", "b"), ("DT", "a")], cyclic=True)
    [('DT', 'b', Fraction(2, 1)), ('DT', 'a', Fraction(2, 1))]
    >>> runs_of([("CT", "a", Fraction(1, 2)), ("CT", "a", Fraction(1, 4))], cyclic=False)
    [('CT', 'a', Fraction(3, 4))]
    """
    out: list[list[Any]] = []
    for s in steps:
        kind, g = s[0], s[1]
        amount = Fraction(1) if kind == "DT" else Fraction(s[2])
        if out and out[-1][0] == kind and out[-1][1] == g:
            out[-1][2] += amount
        else:
            out.append([kind, g, amount])
    if cyclic and len(out) > 1 and out[0][:2] == out[-1][:2]:
        out[0][2] += out[-1][2]
        out.pop()
        out = out[1:] + out[:1]
    return [(k, g, a) for k, g, a in out]


def _run_violation(run: tuple[str, str, Fraction], dwell: Dwell) -> str | None:
    kind, g, a = run
    if kind == "DT" and a < dwell.K:
        return f"a DT run of {g} lasts {a} step(s) < K = {dwell.K}"
    if kind == "CT":
        if not dwell.ct:
            return f"a CT run of {g}: the model has no CT modes (ct=False)"
        if a < dwell.tau:
            return (f"a CT run of {g} lasts {fraction_str(a)} < tau = "
                    f"{fraction_str(dwell.tau)}")
    return None


def cycle_dwell_violation(cycle: Sequence[tuple], dwell: Dwell) -> str | None:
    """Why a cycle (repeated forever) is not a signal of the model, or None.

    Every run of the periodic signal counts, read cyclically; a cycle of one mode only is
    that mode held forever (always allowed).

    Examples
    --------
    >>> d = Dwell(2)
    >>> cycle_dwell_violation([("DT", "a"), ("DT", "b"), ("DT", "b"), ("DT", "a")], d) is None
    True
    >>> cycle_dwell_violation([("DT", "a"), ("DT", "b"), ("DT", "b")], d)
    'a DT run of a lasts 1 step(s) < K = 2'
    """
    runs = runs_of(cycle, cyclic=True)
    if len(runs) == 1:
        return _run_violation(runs[0], Dwell(1, 0, dwell.ct))   # held forever
    for run in runs:
        why = _run_violation(run, dwell)
        if why:
            return why
    return None


def schedule_dwell_violation(steps: Sequence[tuple], dwell: Dwell) -> str | None:
    """Why a finite schedule is not the beginning of a signal of the model, or None: every
    run but the last (which may go on) must respect the dwell times.

    Examples
    --------
    >>> schedule_dwell_violation([("DT", "a"), ("DT", "a"), ("DT", "b")], Dwell(2)) is None
    True
    >>> schedule_dwell_violation([("DT", "a"), ("DT", "b")], Dwell(2))
    'run 0: a DT run of a lasts 1 step(s) < K = 2'
    """
    runs = runs_of(steps, cyclic=False)
    for i, run in enumerate(runs):
        why = _run_violation(run, dwell if i < len(runs) - 1 else Dwell(1, 0, dwell.ct))
        if why:
            return f"run {i}: {why}"
    return None
