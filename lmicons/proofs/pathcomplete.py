"""Path-complete (multiple quadratic) Lyapunov certificates: one quadratic piece per node.

A :class:`PathCompleteCertificate` (file format ``lmicons-pathcomplete-certificate/1``) holds
the graph set, ``h``, a DT factor ``kappa``, a labelled directed graph (:class:`LabelledGraph`:
nodes, edges ``(u, v, s)`` labelled by a graph name ``s``, its De Bruijn order when it is one)
and, as exact rationals in the basis ``y_i = x_i - x_n``, one piece ``P_u`` per node. It claims,
for every edge (``A_s = I - h Lrat_s``)::

    P_u > 0,        kappa P_u - A_s^T P_v A_s > 0,

i.e. ``V_v(A_s y) < kappa V_u(y)`` with ``V_u(y) = y^T P_u y``. :func:`verify_path_complete`
re-proves it with no solver: the graph's structure first (labels are graph names of the set,
node indices valid, the graph path-complete by :func:`path_completeness`, the declared De
Bruijn order consistent with the edges), then every matrix by
:func:`lmicons.proofs.exact.is_positive_definite` (:func:`verify_edges`, which takes any list of
``(u, v, A)`` edges with exact matrices ``A``, so that other maps, e.g. a held mode's K-step
map, reuse it).

What a valid check proves (Ahmadi, Jungers, Parrilo, Roozbehani, "Joint spectral radius and
path-complete graph Lyapunov functions", SIAM J. Control Optim. 52(1), 687-717, 2014, Thm 2.4):
every word ``s_1 ... s_t`` is the label sequence of a path ``i_0 -> ... -> i_t``, so
``V_{i_t}(A_{s_t} ... A_{s_1} y) <= kappa^t V_{i_0}(y)`` and ``|A_w y| <= C kappa'^(t/2) |y|``
for some ``kappa' < 1`` (``kappa' = kappa`` when ``kappa < 1``): the DT maps at ``h`` switch
uniformly exponentially stably, and the extremal-norm argument of proofs/README.md gives
consensus under arbitrary CT/DT switching at every ``h' in (0, h]``. ``kappa`` is a DT factor
only; no CT rate is claimed (``rho_c = 0``).

:func:`de_bruijn` builds the De Bruijn graph of order ``k`` (order 0: one node with a self-loop
per mode, a common quadratic Lyapunov function); :func:`lift_certificate` lifts a certificate
of order ``j`` (or a CQLF :class:`lmicons.Certificate`) to order ``k >= j`` by copying pieces.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..errors import CertificateError, GraphSetError
from ..model.graphs import GraphSet
from ..model.subspace import ball_dt_maps, rational_reduced, rational_to_orth
from .exact import fmpq_matrix, fraction_str, identity, is_positive_definite
from .exact_linalg import ball_positive_definite
from .jsonio import VERSION, JSONFile, exact_rational, matrix_strings, rational_matrix
from .pcgraph import LabelledGraph, de_bruijn, de_bruijn_error, path_completeness
from .quadratic import Certificate, RatedProof
from .scope import extension_words, interval_words
from .verify import CheckResult, LMICheck, level_error

__all__ = ["PATHCOMPLETE_FORMAT", "LabelledGraph", "PathCompleteCertificate", "de_bruijn",
           "lift_certificate", "path_completeness", "verify_edges", "verify_path_complete"]

PATHCOMPLETE_FORMAT = "lmicons-pathcomplete-certificate/1"

Matrix = tuple[tuple[Fraction, ...], ...]

# ---------------------------------------------------------------------------- exact check
def _q(x: Fraction) -> flint.fmpq:
    return flint.fmpq(x.numerator, x.denominator)


def verify_edges(pieces: Sequence[flint.fmpq_mat],
                 edges: Sequence[tuple[int, int, flint.fmpq_mat, str]],
                 kappa: Fraction = Fraction(1),
                 piece_names: Sequence[str] | None = None) -> CheckResult:
    """Prove exactly that every piece is positive definite and every edge condition holds.

    For each edge ``(u, v, A, name)``: ``kappa P_u - A^T P_v A > 0``. Nothing is assumed
    about where the matrices ``A`` come from (one DT step ``I - h Lrat_s``, a held mode's
    K-step map, ...); the caller checks the graph.

    Parameters
    ----------
    pieces : sequence of flint.fmpq_mat
        ``P_u``, square, all of one size.
    edges : sequence of (int, int, flint.fmpq_mat, str)
        ``(u, v, A, name)`` with exact ``A`` of the pieces' size; ``name`` is used in the
        reason.
    kappa : Fraction
        ``0 < kappa <= 1``.
    piece_names : sequence of str, optional
        Names of the pieces in the reasons (default ``#0, #1, ...``).

    Returns
    -------
    CheckResult
        Valid iff every piece is symmetric and positive definite and every edge matrix is
        positive definite (``checks``: one per piece, then one per edge).

    Examples
    --------
    >>> from lmicons.proofs.exact import fmpq_matrix
    >>> P = [fmpq_matrix([[1, 0], [0, 1]]), fmpq_matrix([[2, 0], [0, 1]])]
    >>> A = fmpq_matrix([[Fraction(1, 2), 0], [0, Fraction(1, 2)]])
    >>> verify_edges(P, [(0, 1, A, "e0"), (1, 0, A, "e1")]).valid
    True
    >>> r = verify_edges(P, [(0, 1, fmpq_matrix([[1, 0], [0, 0]]), "e0")])
    >>> r.valid, r.reason
    (False, 'edge e0: kappa P_u - A^T P_v A is not positive definite (negative-direction)')

    Notes
    -----
    ``V + E`` exact positive-definiteness tests of the pieces' size (O(N^3) each in FLINT);
    the products ``A^T P_v A`` are shared by edges with the same ``(v, A)``.
    """
    t0 = time.perf_counter()
    names = list(piece_names) if piece_names is not None else [f"#{i}" for i in
                                                                range(len(pieces))]

    def bad(reason: str, checks: Sequence[LMICheck] = ()) -> CheckResult:
        return CheckResult(False, reason, tuple(checks), time.perf_counter() - t0)

    if not (0 < kappa <= 1):
        return bad(f"kappa = {kappa} is not in (0, 1]")
    if not pieces:
        return bad("no pieces")
    k = pieces[0].nrows()
    checks: list[LMICheck] = []
    for name, P in zip(names, pieces, strict=True):
        if P.nrows() != k or P.ncols() != k:
            return bad(f"piece {name} is {P.nrows()} x {P.ncols()}, expected {k} x {k}")
        if P.transpose() != P:
            return bad(f"piece {name} is not symmetric")
    for name, P in zip(names, pieces, strict=True):
        r = is_positive_definite(P)
        checks.append(LMICheck(f"P[{name}] > 0", r.positive_definite, r.method))
    kq = _q(Fraction(kappa))
    cache: dict[tuple[int, int], flint.fmpq_mat] = {}
    for u, v, A, ename in edges:
        if not (0 <= u < len(pieces) and 0 <= v < len(pieces)):
            return bad(f"edge {ename}: node index out of range", checks)
        if A.nrows() != k or A.ncols() != k:
            return bad(f"edge {ename}: its map is {A.nrows()} x {A.ncols()}, expected "
                       f"{k} x {k}", checks)
        key = (v, id(A))
        if isinstance(A, flint.arb_mat):
            # a map known as a ball (sampled data with a non-nilpotent A): every map in the
            # ball satisfies the edge when the ball matrix is positive definite
            with flint.ctx.workprec(192):
                if key not in cache:
                    cache[key] = A.transpose() * flint.arb_mat(pieces[v]) * A
                ok, how = ball_positive_definite(flint.arb_mat(kq * pieces[u]) - cache[key])
            checks.append(LMICheck(f"edge {ename}", ok, how))
            continue
        if key not in cache:
            cache[key] = A.transpose() * pieces[v] * A
        X = kq * pieces[u] - cache[key] if kq != 1 else pieces[u] - cache[key]
        r = is_positive_definite(X)
        checks.append(LMICheck(f"edge {ename}", r.positive_definite, r.method))
    failed = [c for c in checks if not c.positive_definite]
    if failed:
        c = failed[0]
        more = f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""
        what = (c.name.replace(" > 0", "") + " is not positive definite"
                if c.name.startswith("P[") else
                c.name + ": kappa P_u - A^T P_v A is not positive definite")
        return bad(f"{what} ({c.method}){more}", checks)
    balls = any(c.method.startswith("ball") for c in checks)
    where = ("over the rationals" if not balls else
             "(the pieces over the rationals, the edges of enclosed maps in ball arithmetic)")
    return CheckResult(True, f"all {len(checks)} matrix inequalities ({len(pieces)} pieces, "
                             f"{len(edges)} edges) proved positive definite {where}",
                       tuple(checks), time.perf_counter() - t0)


def verify_path_complete(gs: GraphSet, h: Fraction, kappa: Fraction, graph: LabelledGraph,
                         pieces: Sequence[Sequence[Sequence[Fraction]]] | Sequence[flint.fmpq_mat]
                         ) -> CheckResult:
    """Prove (or refute) exactly that the pieces are a path-complete certificate at ``h``.

    Parameters
    ----------
    gs : GraphSet
        Exact weights are used.
    h : Fraction
        ``h > 0``.
    kappa : Fraction
        ``0 < kappa <= 1``: the claimed DT factor per step (1: consensus only).
    graph : LabelledGraph
        Checked here: labels graph names of ``gs``, node indices valid, path-complete
        (:func:`path_completeness`), and the De Bruijn graph of its order if one is declared.
    pieces : sequence of (n-1) x (n-1) rationals (or fmpq_mat)
        One per node, in the basis ``y_i = x_i - x_n``.

    Returns
    -------
    CheckResult
        Valid iff the graph is path-complete (and consistent) and every piece and every edge
        condition ``kappa P_u - A_s^T P_v A_s`` (``A_s = I - h Lrat_s``) is positive definite.

    Examples
    --------
    ``P = I`` (orthonormal basis) on the one-node graph proves path-3 at ``h = 0.6``:

    >>> from lmicons.model.subspace import identity_rational
    >>> gs = GraphSet.example("path-3")
    >>> g = de_bruijn(gs.graph_names, 0)
    >>> verify_path_complete(gs, Fraction(3, 5), Fraction(1), g, [identity_rational(3)]).valid
    True
    >>> r = verify_path_complete(gs, Fraction(3, 5), Fraction(1, 2), g, [identity_rational(3)])
    >>> r.valid, r.reason.split(":")[0]
    (False, 'edge () -> () [P3]')

    Notes
    -----
    The structural checks are combinatorial (no arithmetic); then ``V + E`` exact
    positive-definiteness tests of size ``n - 1`` (:func:`verify_edges`).
    """
    t0 = time.perf_counter()
    h, kappa = Fraction(h), Fraction(kappa)

    def bad(reason: str) -> CheckResult:
        return CheckResult(False, reason, (), time.perf_counter() - t0)

    lev = level_error(h, Fraction(0), kappa, gs)
    if lev:
        return bad(lev)
    names = list(gs.graph_names)
    if len(pieces) != len(graph.nodes):
        return bad(f"{len(pieces)} pieces for {len(graph.nodes)} nodes")
    complete, why = path_completeness(graph, names)
    if not complete:
        return bad(why)
    err = de_bruijn_error(graph, names)
    if err:
        return bad(err)
    k = gs.dim
    mats = []
    for u, P in enumerate(pieces):
        Pm = P if isinstance(P, flint.fmpq_mat) else fmpq_matrix(P)
        if Pm.nrows() != k or Pm.ncols() != k:
            return bad(f"piece {graph.node_name(u)} is {Pm.nrows()} x {Pm.ncols()}, expected "
                       f"{k} x {k} for {gs.n} agents")
        mats.append(Pm)
    eye, hq = identity(k), _q(h)
    if gs.enclosed:           # ball maps: sampled data with a non-nilpotent A
        maps = dict(zip(names, ball_dt_maps(gs, h), strict=True))
    else:
        maps = {s: eye - hq * Lr for s, Lr in zip(names, rational_reduced(gs), strict=True)}
    edges = [(u, v, maps[s], graph.edge_name((u, v, s))) for u, v, s in graph.edges]
    res = verify_edges(mats, edges, kappa, [graph.node_name(u) for u in range(len(mats))])
    if not res.valid:
        return CheckResult(False, res.reason, res.checks, time.perf_counter() - t0)
    return CheckResult(True, f"{why}; {res.reason}", res.checks, time.perf_counter() - t0)


# ---------------------------------------------------------------------------- the file
@dataclass(frozen=True)
class PathCompleteCertificate(JSONFile, RatedProof):
    """An exactly checkable path-complete (multiple quadratic) Lyapunov certificate.

    Attributes
    ----------
    graph_set : GraphSet
    h : Fraction
        Sampling period.
    kappa : Fraction
        DT factor per DT step: ``V_v(A_s y) <= kappa V_u(y)`` on every edge (1: consensus
        only).
    graph : LabelledGraph
        Nodes, labelled edges, De Bruijn order.
    pieces : tuple of matrices
        ``P_u`` per node, exact rationals in the basis ``y_i = x_i - x_n``.
    method : str
        Provenance.
    created : str
        ISO timestamp.

    Examples
    --------
    >>> from lmicons.model.subspace import identity_rational
    >>> gs = GraphSet.example("path-3")
    >>> I3 = tuple(tuple(r) for r in identity_rational(3))
    >>> cert = PathCompleteCertificate(gs, Fraction(3, 5), Fraction(1),
    ...                                de_bruijn(gs.graph_names, 1), (I3,))
    >>> cert.order, cert.check().valid
    (1, True)
    """

    graph_set: GraphSet
    h: Fraction
    kappa: Fraction
    graph: LabelledGraph
    pieces: tuple[Matrix, ...] = field(repr=False)
    method: str = ""
    created: str = ""

    @property
    def rho_c(self) -> Fraction:
        """No CT rate is claimed by this kind: 0."""
        return Fraction(0)

    @property
    def order(self) -> int | None:
        """The De Bruijn order of the graph (None for another graph)."""
        return self.graph.order

    @property
    def claim(self) -> str:
        """The statement this certificate proves, in words."""
        g = self.graph
        shape = (f"the De Bruijn graph of order {g.order}" if g.order is not None
                 else "a path-complete graph")
        gs = self.graph_set
        base = (self._consensus_at_h() + interval_words(gs, self.h) + ", "
                f"proved by a path-complete graph Lyapunov function with {len(g.nodes)} "
                f"quadratic piece(s) on {shape} ({len(g.edges)} edges): the DT maps at h have "
                "joint spectral radius < 1 (Ahmadi-Jungers-Parrilo-Roozbehani 2014, Thm 2.4), "
                f"and {extension_words(gs)}")
        if self.kappa == 1:
            return base + "."
        return (base + f"; at h = {fraction_str(self.h)}, along every product of t DT steps "
                f"the piece of the node reached decays by kappa = {fraction_str(self.kappa)} "
                "per step (V_v(A_s y) <= kappa V_u(y) on every edge), so |y| decays like "
                "C kappa^(t_d/2) under DT-only switching; no CT rate is claimed.")

    def check(self) -> CheckResult:
        """Re-prove the certificate exactly (no solver): :func:`verify_path_complete`."""
        return verify_path_complete(self.graph_set, self.h, self.kappa, self.graph,
                                    self.pieces)

    def pieces_orthonormal(self) -> np.ndarray:
        """The pieces in the orthonormal (Helmert) basis, stacked ``(nodes, n-1, n-1)``."""
        return np.stack([rational_to_orth(np.array([[float(v) for v in r] for r in P]),
                                         self.graph_set)
                         for P in self.pieces])

    def lmis(self) -> list[str]:
        """The matrix inequalities the certificate proves, in words (one per line)."""
        out = [f"P[{self.graph.node_name(u)}] > 0" for u in range(len(self.graph.nodes))]
        out += [f"edge {self.graph.edge_name(e)}: kappa P_u - (I - h Lrat_s)^T P_v "
                "(I - h Lrat_s) > 0" for e in self.graph.edges]
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; every number needed for the check is an exact string."""
        return {
            "format": PATHCOMPLETE_FORMAT,
            "claim": self.claim,
            "h": fraction_str(self.h),
            "kappa": fraction_str(self.kappa),
            "approximately": {"h": float(self.h), "kappa": float(self.kappa)},
            "basis": "y_i = x_i - x_n for i = 1..n-1 (agents in graph_set.nodes order); "
                     "V_u(y) = y^T P_u y for node u; an edge [u, v, s] claims "
                     "kappa P_u - A_s^T P_v A_s > 0 with A_s = I - h Lrat_s and "
                     "(Lrat_s)_ij = (L_s)_ij - (L_s)_nj",
            "graph": self.graph.to_dict(),
            "lmis": self.lmis(),
            "pieces": [matrix_strings(P) for P in self.pieces],
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"method": self.method, "lmicons": VERSION, "created": self.created},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "certificate"
                  ) -> PathCompleteCertificate:
        """Read a certificate from its JSON dictionary (numbers must be exact strings)."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("h", "kappa", "graph", "pieces", "graph_set") if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != PATHCOMPLETE_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {PATHCOMPLETE_FORMAT!r})")
        try:
            gs = GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
        except GraphSetError as exc:
            raise CertificateError(str(exc)) from None
        graph = LabelledGraph.from_dict(data["graph"], source)
        raw = data["pieces"]
        if not isinstance(raw, list):
            raise CertificateError(f"{source}: pieces must be a list of matrices")
        k = gs.dim
        pieces = tuple(rational_matrix(P, k, k, f"pieces[{u}]", source)
                       for u, P in enumerate(raw))
        prov = data.get("provenance") or {}
        return cls(gs, exact_rational(data["h"], "h", source),
                   exact_rational(data["kappa"], "kappa", source), graph, pieces,
                   method=str(prov.get("method", "")), created=str(prov.get("created", "")))

    def __str__(self) -> str:
        g = self.graph
        what = f"order {g.order}" if g.order is not None else f"{len(g.nodes)} nodes"
        return (f"Path-complete certificate ({what}, {len(g.edges)} edges) for "
                f"{self.graph_set.name!r}: h = {fraction_str(self.h)}, "
                f"kappa = {fraction_str(self.kappa)} ({self.method})")


def lift_certificate(cert: Certificate | PathCompleteCertificate, order: int
                     ) -> PathCompleteCertificate:
    """A certificate on the De Bruijn graph of a higher order, by copying pieces.

    The piece of a word ``(w_1, ..., w_k)`` is the lower certificate's piece of its suffix of
    length ``j`` (``P'_(w_1..w_k) = P_(w_(k-j+1)..w_k)``); every edge condition of order ``k``
    is then an edge condition of order ``j``, so the lifted certificate is valid at the same
    ``h`` and ``kappa`` whenever the lower one is. A CQLF is order 0 (every piece ``P``; its
    ``kappa`` is kept, its CT rate dropped).

    Parameters
    ----------
    cert : Certificate or PathCompleteCertificate
        A De Bruijn certificate of order ``j <= order`` (a CQLF: ``j = 0``).
    order : int

    Returns
    -------
    PathCompleteCertificate

    Raises
    ------
    ValueError
        A certificate on a graph that is not a De Bruijn graph, or of a higher order.

    Examples
    --------
    >>> import lmicons
    >>> c = lmicons.certify(lmicons.GraphSet.example("paper-example-1"), "0.4").certificate
    >>> up = lift_certificate(c, 2)
    >>> len(up.pieces), up.h == c.h, up.check().valid
    (1, True, True)
    """
    if isinstance(cert, Certificate):
        gs, h, kappa, j = cert.graph_set, cert.h, cert.kappa, 0
        lower_nodes: tuple[tuple[str, ...], ...] = ((),)
        lower_pieces: tuple[Matrix, ...] = (cert.P,)
    else:
        gs, h, kappa, j = cert.graph_set, cert.h, cert.kappa, cert.graph.order
        if j is None:
            raise ValueError("only certificates on De Bruijn graphs can be lifted")
        lower_nodes, lower_pieces = cert.graph.nodes, cert.pieces
    if j > order:
        raise ValueError(f"cannot lift a certificate of order {j} to order {order}")
    graph = de_bruijn(gs.graph_names, order)
    where = {w: P for w, P in zip(lower_nodes, lower_pieces, strict=True)}
    pieces = tuple(where[w[len(w) - j:] if j else ()] for w in graph.nodes)
    method = getattr(cert, "method", "")
    return PathCompleteCertificate(gs, h, kappa, graph, pieces,
                                   method=f"lifted from order {j}: {method}".strip(),
                                   created=getattr(cert, "created", ""))
