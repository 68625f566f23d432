"""The stochastic certificate: ``h < 1/d_max`` and a directed spanning tree in every graph.

For ``h d_max < 1`` (``d_max`` the largest weighted in-degree, the largest diagonal entry of
any ``L_s``) every DT map ``W_s = I - h L_s`` is entrywise non-negative and row-stochastic
with a positive diagonal. When every graph has a directed spanning tree, every product of
``n - 1`` such maps is *scrambling* (any two agents have a common ancestor; Cao, Morse and
Anderson prove the stronger *strongly rooted*: "Reaching a consensus in a dynamically changing
environment: a graphical approach", SIAM J. Control Optim. 47(2), 575-600, 2008), so it
contracts the disagreement ``max_i x_i - min_i x_i`` by a factor ``<= 1 - delta^(n-1)``
(``delta`` the smallest positive entry of the maps), while every single map is non-expansive
in it. The DT family therefore has joint spectral radius ``< 1`` on the disagreement
subspace, and the extremal-norm argument of proofs/README.md gives consensus under arbitrary
CT/DT switching at every ``h' in (0, h]``.

A :class:`StochasticCertificate` (file format ``lmicons-stochastic-certificate/1``) holds the
graph set and ``h``; :func:`verify_stochastic` re-proves it exactly (Fractions: every entry of
``I - h L_s`` non-negative, every diagonal entry positive, every row summing to 1; a root
reaching every agent in every graph, by breadth-first search). It costs ``O(m n^2)``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from ..errors import CertificateError, GraphSetError
from ..model.graphs import GraphSet
from .exact import fraction_str, to_fraction
from .exact import to_level as _to_level
from .jsonio import VERSION, ConsensusOnly, JSONFile, exact_rational, now
from .verify import CheckResult, LMICheck

__all__ = ["STOCHASTIC_FORMAT", "StochasticCertificate", "max_in_degree",
           "stochastic_certificate", "verify_stochastic"]

STOCHASTIC_FORMAT = "lmicons-stochastic-certificate/1"


#: why the stochastic kind says nothing for agents with dynamics
NOT_FOR_AGENTS = ("the stochastic kind does not apply to agents with dynamics or delays: their "
                  "DT maps are not the single integrator's Laplacian steps I - h L_s, whose "
                  "stochasticity it proves")


def max_in_degree(gs: GraphSet) -> Fraction:
    """``d_max = max_s max_i sum_j a_ij``: the largest diagonal entry of any ``L_s`` (exact).

    Examples
    --------
    >>> max_in_degree(GraphSet.example("directed-switching-pair"))
    Fraction(2, 1)
    """
    best = Fraction(0)
    for edges in gs.edge_lists:
        deg: dict[int, Fraction] = {}
        for i, _, w in edges:
            deg[i] = deg.get(i, Fraction(0)) + w
        best = max(best, max(deg.values(), default=Fraction(0)))
    return best


def _root(edges: tuple[tuple[int, int, Fraction], ...], n: int) -> int | None:
    """An agent that reaches every agent along arrows ``j -> i`` (``a_ij > 0``), or None."""
    out: list[list[int]] = [[] for _ in range(n)]
    for i, j, w in edges:
        if i != j and w > 0:
            out[j].append(i)
    for r in range(n):
        seen = {r}
        stack = [r]
        while stack:
            for i in out[stack.pop()]:
                if i not in seen:
                    seen.add(i)
                    stack.append(i)
        if len(seen) == n:
            return r
    return None


def verify_stochastic(gs: GraphSet, h: Fraction) -> CheckResult:
    """Prove (or refute) exactly that every DT map at ``h`` is row-stochastic with a positive
    diagonal and that every graph has a directed spanning tree.

    Parameters
    ----------
    gs : GraphSet
        Exact weights are used.
    h : Fraction
        ``h > 0``.

    Returns
    -------
    CheckResult
        One entry per graph in ``checks`` (``positive_definite`` means "passed"); the reason
        of a valid result states the contraction factor ``1 - delta^(n-1)`` per ``n - 1`` DT
        steps.

    Examples
    --------
    >>> from fractions import Fraction as F
    >>> gs = GraphSet.example("directed-switching-pair")          # d_max = 2
    >>> verify_stochastic(gs, F(49, 100)).valid, verify_stochastic(gs, F(1, 2)).valid
    (True, False)
    """
    t0 = time.perf_counter()
    h = Fraction(h)
    n = gs.n
    checks: list[LMICheck] = []

    def bad(reason: str) -> CheckResult:
        return CheckResult(False, reason, tuple(checks), time.perf_counter() - t0)

    if h <= 0:
        return bad(f"h = {fraction_str(h)} is not > 0")
    if gs.agent is not None or gs.delay is not None:
        return bad(NOT_FOR_AGENTS)
    delta: Fraction | None = None
    for name, edges in zip(gs.graph_names, gs.edge_lists, strict=True):
        # W = I - h L row by row from the nonzero weights (L = D - A; the zero entries of W
        # are neither negative nor positive, so they change none of the conditions)
        rows: list[dict[int, Fraction]] = [{} for _ in range(n)]
        for i, j, w in edges:
            rows[i][j] = rows[i].get(j, Fraction(0)) + h * w
            rows[i][i] = rows[i].get(i, Fraction(1)) - h * w
        W = [{**r, i: r.get(i, Fraction(1))} for i, r in enumerate(rows)]
        for i in range(n):
            if W[i][i] <= 0:
                checks.append(LMICheck(f"DT {name}: stochastic", False, "exact (Fraction)"))
                return bad(f"DT {name}: the diagonal entry 1 - h d_{i + 1} of I - h L at agent "
                           f"{gs.nodes[i]!r} is {fraction_str(W[i][i])} <= 0 (h d_{i + 1} = "
                           f"{fraction_str(1 - W[i][i])} >= 1)")
            for j, v in W[i].items():
                if v < 0:
                    checks.append(LMICheck(f"DT {name}: stochastic", False, "exact (Fraction)"))
                    return bad(f"DT {name}: entry ({i + 1}, {j + 1}) of I - h L is negative")
            if sum(W[i].values(), Fraction(0)) != 1:
                checks.append(LMICheck(f"DT {name}: stochastic", False, "exact (Fraction)"))
                return bad(f"DT {name}: row {i + 1} of I - h L does not sum to 1")
            pos = [v for v in W[i].values() if v > 0]
            delta = min(pos) if delta is None else min(delta, min(pos))
        r = _root(edges, n)
        if r is None:
            checks.append(LMICheck(f"{name}: spanning tree", False, "breadth-first search"))
            return bad(f"graph {name} has no directed spanning tree (no agent reaches every "
                       "agent along arrows): its CT mode alone never reaches consensus")
        checks.append(LMICheck(f"DT {name}: stochastic, positive diagonal, rooted", True,
                               f"exact (Fraction); root {gs.nodes[r]!r}"))
    assert delta is not None
    bound = 1 - delta ** (n - 1)
    return CheckResult(True, f"every DT map I - h L_s is row-stochastic with a positive "
                             f"diagonal and every graph has a directed spanning tree, exactly: "
                             f"every product of n - 1 = {n - 1} DT steps contracts max_i x_i - "
                             f"min_i x_i by a factor <= 1 - delta^{n - 1} = 1 - "
                             f"{_tiny(1 - bound)} (delta = {float(delta):.6g})", tuple(checks),
                       time.perf_counter() - t0)


def _tiny(x: Fraction) -> str:
    """A positive rational for reading, also below the floats' range (``1e-1999``)."""
    f = float(x)
    if f > 0:
        return f"{f:.6g}"
    return f"1e{math.floor(math.log10(x.numerator) - math.log10(x.denominator))}"


@dataclass(frozen=True)
class StochasticCertificate(ConsensusOnly, JSONFile):
    """An exactly checkable stochastic certificate: ``h < 1/d_max``, spanning trees.

    Attributes
    ----------
    graph_set : GraphSet
    h : Fraction
    method : str
        Provenance.
    created : str

    Examples
    --------
    >>> cert, why = stochastic_certificate(GraphSet.example("directed-ring-6"))
    >>> float(cert.h), cert.check().valid
    (0.999999999, True)
    """

    graph_set: GraphSet
    h: Fraction
    method: str = ""
    created: str = ""

    @property
    def claim(self) -> str:
        """The statement this certificate proves, in words."""
        gs = self.graph_set
        h = fraction_str(self.h)
        return (f"The switched system on graph set {gs.name!r} ({gs.m} graph(s), {gs.n} agents) "
                f"reaches consensus under arbitrary switching between the CT modes "
                f"dx/dt = -L_s x and the DT modes x+ = (I - h' L_s) x at every h' in (0, {h}]: "
                f"every I - h L_s is row-stochastic with a positive diagonal (h d_max < 1) and "
                f"every graph has a directed spanning tree, so every product of n - 1 DT steps "
                f"strictly contracts max_i x_i - min_i x_i (Cao, Morse, Anderson 2008) and the "
                f"DT family's joint spectral radius is < 1 (proofs/README.md).")

    def check(self) -> CheckResult:
        """Re-prove the certificate exactly (no solver): :func:`verify_stochastic`."""
        return verify_stochastic(self.graph_set, self.h)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; ``h`` and the weights are exact strings."""
        d = max_in_degree(self.graph_set)
        return {
            "format": STOCHASTIC_FORMAT,
            "claim": self.claim,
            "h": fraction_str(self.h),
            "approximately": {"h": float(self.h), "d_max": float(d),
                              "h_times_d_max": float(self.h * d)},
            "conditions": ["for every graph s: every entry of I - h L_s is >= 0 and every "
                           "diagonal entry 1 - h d_i is > 0 (h d_max < 1)",
                           "for every graph s: some agent reaches every agent along arrows "
                           "(a directed spanning tree)"],
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"method": self.method, "lmicons": VERSION, "created": self.created},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "certificate"
                  ) -> StochasticCertificate:
        """Read a certificate from its JSON dictionary (``h`` an exact string)."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("h", "graph_set") if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != STOCHASTIC_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {STOCHASTIC_FORMAT!r})")
        try:
            gs = GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
        except GraphSetError as exc:
            raise CertificateError(str(exc)) from None
        prov = data.get("provenance") or {}
        return cls(gs, exact_rational(data["h"], "h", source), method=str(prov.get("method", "")),
                   created=str(prov.get("created", "")))

    def __str__(self) -> str:
        hd = float(self.h * max_in_degree(self.graph_set))
        return (f"Stochastic certificate for {self.graph_set.name!r}: h = "
                f"{fraction_str(self.h)} (h d_max = {hd:.12g})")


def stochastic_certificate(gs: GraphSet, h: object = None, *, gap: object = "1e-9"
                           ) -> tuple[StochasticCertificate | None, str]:
    """The stochastic certificate at ``h``, or just below ``1/d_max``.

    Parameters
    ----------
    gs : GraphSet
    h : rational-like, optional
        Read exactly. Default: ``h = (1 - gap) / d_max``.
    gap : rational-like
        Relative distance below ``1/d_max`` when ``h`` is omitted (read exactly).

    Returns
    -------
    (StochasticCertificate or None, str)
        The certificate (its exact check passed) and what it proves, or None and why: a
        graph without a spanning tree (then consensus is false), or ``h d_max >= 1``.

    Examples
    --------
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> cert, why = stochastic_certificate(gs)
    >>> cert.h * max_in_degree(gs) < 1, float(cert.h)
    (True, 0.4999999995)
    >>> stochastic_certificate(gs, "0.5")[1][:44]
    'h d_max = 1 >= 1: some DT map I - h L_s has '

    Notes
    -----
    Cost ``O(m n^2)`` exact operations. The bound is tight for some sets (the directed ring:
    ``h_nec = 1 = 1/d_max``) and far from the limit for others (weighted random sets: about
    half of the CQLF's ``h``).
    """
    if gs.agent is not None or gs.delay is not None:
        return None, NOT_FOR_AGENTS
    for rep in gs.spanning_trees():
        if not rep.has_spanning_tree:
            return None, (f"graph {rep.graph} has no directed spanning tree: consensus fails "
                          "in its CT mode, at every h")
    d = max_in_degree(gs)
    if h is None:
        g = to_fraction(gap, "gap")
        if not 0 < g < 1:
            raise ValueError(f"gap must be in (0, 1), got {gap!r}")
        hq = (1 - g) / d
        how = (f"h = (1 - {float(g):g}) / d_max, {float(g):g} relative below 1/d_max = "
               f"{fraction_str(1 / d)} (at 1/d_max the agent of in-degree d_max loses its "
               "self-weight)")
    else:
        hq = _to_level(h, "h")
        how = f"h = {fraction_str(hq)} given"
    if hq * d >= 1:
        return None, (f"h d_max = {float(hq * d):.12g} >= 1: some DT map I - h L_s has a "
                      "non-positive diagonal entry, so the stochastic bound does not apply")
    cert = StochasticCertificate(gs, hq, method=f"stochastic bound: {how}", created=now())
    chk = cert.check()
    if not chk.valid:       # pragma: no cover - the conditions above are the check's
        return None, f"the exact check fails: {chk.reason}"
    return cert, f"certified at {how}: {chk.reason}"
