"""Intervals of ``h`` for dwell certificates: what is proved below a certificate's own ``h``.

A ``K``-step block ``P_u - (A_r^K)^T P_r A_r^K`` is a polynomial of degree ``2K`` in ``h``,
not monotone, so a dwell certificate at ``h`` does not by itself prove smaller ``h``.
:func:`extend_interval` plans breakpoints ``h > b_1 > ... > b_J`` for the same pieces
(floating point) and proves every interval exactly
(:func:`lmicons.proofs.dwellcheck.interval_positive`);
:func:`cover_below` adds certificates at lower levels (one well-centred solve each, each
with its own interval) until they meet the arbitrary-switching certificate, which proves
every ``h' <= `` its ``h`` for every model.
"""

from __future__ import annotations

import math
from dataclasses import replace
from fractions import Fraction

import numpy as np

from ..model.dwell import Dwell, dwell_graph  # noqa: F401 - Dwell: the doctests
from ..model.graphs import GraphSet
from ..model.subspace import orth_to_rational, rational_reduced
from ..proofs.dwell import DwellCertificate
from ..proofs.dwellcheck import interval_positive
from ..proofs.exact import dyadic_symmetric_matrix, fmpq_matrix, round_down
from ..proofs.jsonio import now
from ..solvers.dwelllmi import DwellProblem, numeric_graph
from ..solvers.work import pinned

__all__ = ["MAX_COVER", "MAX_PLANNED", "cover_below", "extend_interval"]

#: Breakpoints :func:`extend_interval` plans at most (each one exact Taylor check per edge).
MAX_PLANNED = 120
#: Further certificates :func:`cover_below` may add below a certificate.
MAX_COVER = 12


def _float_rational_basis(cert: DwellCertificate) -> tuple[list[np.ndarray], dict]:
    Ps = [np.array([[float(v) for v in r] for r in P]) for P in cert.pieces]
    Ls = {g: np.array([[float(x.p) / float(x.q) for x in row] for row in L.tolist()])
          for g, L in zip(cert.graph_set.graph_names, rational_reduced(cert.graph_set),
                          strict=True)}
    return Ps, Ls


def _taylor_width(Pu: np.ndarray, Pv: np.ndarray, L: np.ndarray, k: int, b: float) -> float:
    """The planner of :func:`extend_interval` (floating point; the exact check decides): the
    largest ``w`` found with ``S(w) <= lambda_min(M_0) / 2`` and
    ``S(w) <= lambda_min(M_0 - w C_1) / 2``, ``S(w) = sum_(d >= 2) w^d ||C_d||_F`` (see
    :func:`lmicons.proofs.dwellcheck.interval_positive`)."""
    n = Pu.shape[0]
    A = np.eye(n) - b * L
    B = [math.comb(k, j) * np.linalg.matrix_power(L, j) @ np.linalg.matrix_power(A, k - j)
         for j in range(k + 1)]
    C = [np.zeros((n, n)) for _ in range(2 * k + 1)]
    for i in range(k + 1):
        for j in range(k + 1):
            C[i + j] += B[i].T @ Pv @ B[j]
    M0 = 0.5 * (Pu - C[0] + (Pu - C[0]).T)
    C1 = 0.5 * (C[1] + C[1].T)
    lam0 = float(np.linalg.eigvalsh(M0)[0])
    if not lam0 > 0:
        return 0.0
    f = [float(np.linalg.norm(C[d])) for d in range(2, 2 * k + 1)]

    def ok(w: float) -> bool:
        S = sum(w ** (d + 2) * fd for d, fd in enumerate(f))
        lam1 = float(np.linalg.eigvalsh(M0 - w * C1)[0])
        return min(lam0, lam1) >= 2 * S

    lo, hi = 0.0, b
    for _ in range(50):
        w = 0.5 * (lo + hi)
        if ok(w):
            lo = w
        else:
            hi = w
    return lo


@pinned
def extend_interval(cert: DwellCertificate, floor: Fraction | float = 0, *,
                    max_breakpoints: int = MAX_PLANNED) -> DwellCertificate:
    """The same pieces proved on an interval ``[h_from, h]`` below the certificate's ``h``.

    Breakpoints are planned downward from ``h`` (floating point: the width at which the
    Taylor remainder of every ``K``-step edge stays below half its smallest eigenvalue), each
    interval is proved exactly (:func:`lmicons.proofs.dwellcheck.interval_positive`; a failure
    halves the width), until ``floor`` is passed, the widths become negligible or
    ``max_breakpoints`` are placed. The result is re-checked in full.

    Parameters
    ----------
    cert : DwellCertificate
        Valid; ``K >= 2`` (at ``K = 1`` every ``h' <= h`` is claimed anyway).
    floor : rational-like
        Stop below it (e.g. the arbitrary-switching certificate's ``h``).
    max_breakpoints : int

    Returns
    -------
    DwellCertificate
        With breakpoints (the input itself when none could be proved).

    Examples
    --------
    >>> import lmicons
    >>> from lmicons.search.dwelldecide import certify_dwell
    >>> c = certify_dwell(GraphSet.example("directed-switching-pair"), "0.79",
    ...                   Dwell(2, ct=False)).certificate       # quadratic pieces on K steps
    >>> e = extend_interval(c, "0.7")
    >>> e.h_from < c.h, e.check().valid
    (True, True)

    A certificate of arbitrary switching (any kind: ``certify(..., dwell=)`` returns one where
    it proves the dwell) covers every ``h' <= h`` already and is returned as it is.
    """
    if not isinstance(cert, DwellCertificate) or cert.arbitrary or not cert.pieces:
        return cert
    fl = Fraction(floor) if not isinstance(floor, float) else round_down(floor)
    graph = dwell_graph(cert.graph_set.graph_names, cert.dwell, cert.variant)
    multi = [(u, v, M) for u, v, M in graph.edges if M[0] == "A" and M[2] > 1]
    Pf, Lf = _float_rational_basis(cert)
    Pq = [fmpq_matrix(P) for P in cert.pieces]
    Lq = dict(zip(cert.graph_set.graph_names, rational_reduced(cert.graph_set), strict=True))
    bps: list[Fraction] = []
    top = cert.h
    while len(bps) < max_breakpoints and top > fl:
        w = min(_taylor_width(Pf[u], Pf[v], Lf[M[1]], M[2], float(top)) for u, v, M in multi)
        if not w > 1e-7 * float(top):
            break
        done = False
        for _ in range(4):
            nxt = max(round_down(float(top) - w, 12), Fraction(0))
            if not 0 < nxt < top:
                break
            if all(interval_positive(Pq[u], Pq[v], Lq[M[1]], M[2], nxt, top)
                   for u, v, M in multi):
                bps.append(nxt)
                top = nxt
                done = True
                break
            w /= 2
        if not done:
            break
    if not bps:
        return cert
    out = replace(cert, breakpoints=tuple(bps), graph=None)
    return out if out.check().valid else cert


def cover_below(gs: GraphSet, cert: DwellCertificate, floor: Fraction, lbars: list[np.ndarray],
                max_cover: int) -> tuple[list[DwellCertificate], int]:
    """Certificates below ``cert.h_from`` until their intervals reach ``floor`` or
    ``max_cover`` were added.

    Each one is proved at ``top``, the lower end of the interval above (so that no ``h`` is
    left out), with pieces from a well-centred solve a little below ``top`` (by the width of
    the last interval, halved until the pieces also hold at ``top``; at ``top`` itself if
    none does), then its own interval (:func:`extend_interval`): centring the pieces inside
    the interval they are to cover about doubles it.

    Returns
    -------
    (list of DwellCertificate, int)
        The certificates (highest first) and the solver calls made.
    """
    out: list[DwellCertificate] = []
    solves = 0
    graph = dwell_graph(gs.graph_names, cert.dwell, cert.variant)
    prob = DwellProblem(numeric_graph(graph, gs.graph_names, lbars))
    top = cert.h_from
    width = cert.h - cert.h_from
    while top > floor and len(out) < max_cover:
        found = None
        for f in (Fraction(1), Fraction(1, 2), Fraction(1, 4), Fraction(0)):
            level = top - f * width
            if level <= 0:
                continue
            res = prob.solve(h=float(level))
            solves += res.calls
            if not (res.accurate and res.margin is not None and res.margin > 0):
                continue
            exact = [dyadic_symmetric_matrix(orth_to_rational(P, gs), bits=52)
                     for P in res.P]
            pieces = tuple(tuple(tuple(r) for r in P) for P in exact)
            c = DwellCertificate(gs, top, cert.dwell, cert.variant, pieces,
                                 method="dwell: well-centred solve (cover)", created=now())
            if c.check().valid:       # proved at top: exactly where the interval above ends
                found = c
                break
        if found is None:
            break
        c = extend_interval(found, floor)
        if c.h_from >= top:
            break
        out.append(c)
        width = top - c.h_from
        top = c.h_from
    return out, solves
