"""Runs of DT-only switching with a communication delay of ``d`` steps (issue 26).

The state is the history ``X(k) = (x(k), x(k-1), ..., x(k-d))``; each DT step of graph ``s``
applies the lifted map (:mod:`lmicons.model.lifting`, here on the whole state in floating
point): relative ``x(k+1) = x(k) - h L_s x(k-d)`` (agents: ``+ h (I (x) A) x(k)`` and
``L_s (x) BK``), neighbours ``x(k+1) = (I - h D_s) x(k) + h A_s x(k-d)``. The initial history is
constant, ``x(-j) = x(0)`` for ``j = 1..d``. ``states`` are ``x(k)``; ``V`` of a certificate of
the lifted family is evaluated on the history's disagreement in the certificate's rational
basis (per block ``x_i - x_n`` for the relative structure, ``X_i - X_last`` over the whole
history for neighbours), against its bound ``V(0) kappa^k``.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..proofs.polytope import PolytopeRates
from .schedule import Schedule
from .trajectory import SimulationResult, _bound_rtol, _frozen, polytope_norm

__all__ = ["lifted_maps", "simulate_delayed"]


def lifted_maps(gs: GraphSet, h: float) -> list[np.ndarray]:
    """The lifted DT map of every graph on the whole history (floats, ``n p (d+1)`` square).

    Examples
    --------
    >>> gs = GraphSet.example("path-3").with_delay("d=1")
    >>> M = lifted_maps(gs, 0.5)[0]
    >>> M.shape, bool(np.allclose(M @ np.ones(6), np.ones(6)))
    ((6, 6), True)
    """
    d, n, p = gs.lag, gs.n, gs.p
    N0 = n * p
    out = []
    for L, A in zip(gs.laplacians, gs.adjacency_arrays, strict=True):
        M = np.zeros((N0 * (d + 1), N0 * (d + 1)))
        if gs.delay.structure == "neighbours":
            M[:N0, :N0] = np.eye(n) - h * np.diag(A.sum(axis=1))
            M[:N0, d * N0:] = h * A
        elif gs.agent is None:
            M[:N0, :N0] = np.eye(n)
            M[:N0, d * N0:] = -h * L
        else:
            Af = np.array([[float(v) for v in r] for r in gs.agent.A])
            BK = np.array([[float(v) for v in r] for r in gs.agent.BK])
            M[:N0, :N0] = np.eye(N0) + h * np.kron(np.eye(n), Af)
            M[:N0, d * N0:] = -h * np.kron(L, BK)
        for blk in range(1, d + 1):
            M[blk * N0:(blk + 1) * N0, (blk - 1) * N0:blk * N0] = np.eye(N0)
        out.append(M)
    return out


def _history_coordinates(gs: GraphSet, X: np.ndarray) -> np.ndarray:
    """The rational-basis disagreement of histories (rows of ``X``), as the certificates of the
    lifted family read them."""
    d, n, p = gs.lag, gs.n, gs.p
    if gs.delay.structure == "neighbours":
        return X[:, :-1] - X[:, -1:]
    blocks = X.reshape(X.shape[0], d + 1, n, p)
    Y = blocks[:, :, :-1, :] - blocks[:, :, -1:, :]
    return Y.reshape(X.shape[0], -1)


def simulate_delayed(gs: GraphSet, hq: Fraction, schedule: Schedule, x: np.ndarray,
                     d_dt: float, certificate: Any = None) -> SimulationResult:
    """:func:`lmicons.simulate` for a DT delay (called by it; DT segments only).

    Raises
    ------
    ArgumentError
        A CT segment in the schedule.
    """
    if any(s.kind == "CT" for s in schedule):
        raise ArgumentError("a DT delay: DT-only switching (CT switching with a delay is "
                            "lmicons.max_delay's, mixed CT/DT is not covered): give DT segments "
                            "only")
    d, n, p = gs.lag, gs.n, gs.p
    N0 = n * p
    maps = dict(zip(gs.graph_names, lifted_maps(gs, float(hq)), strict=True))
    X = np.tile(x, d + 1)                            # the constant initial history
    hist = [X.copy()]
    times, modes, tds = [0.0], [0], [0]
    seg_times, seg_states = [0.0], [x.copy()]
    for k, seg in enumerate(schedule):
        Xn = maps[seg.graph] @ X
        t1 = (len(seg_times)) * d_dt
        hist += [X.copy(), Xn.copy()]                # held, then new (as for every run)
        times += [t1, t1]
        modes += [k, k]
        tds += [k, k + 1]
        X = Xn
        seg_times.append(t1)
        seg_states.append(X[:N0].copy())
    H = np.array(hist)
    states = H[:, :N0].T
    Z = H[:, :N0].reshape(H.shape[0], n, p)
    dis = np.linalg.norm((Z - Z.mean(axis=1, keepdims=True)).reshape(H.shape[0], -1), axis=1)
    V = V_bound = None
    rho_c = kappa = None
    t_d = np.array(tds)
    if certificate is not None:
        Y = _history_coordinates(gs, H)
        if isinstance(certificate, PolytopeRates):     # V = ||y||_V^2 (a polytope norm)
            V = polytope_norm(certificate, Y) ** 2
        else:
            P = np.array([[float(v) for v in row] for row in certificate.P], dtype=float)
            V = np.einsum("ki,ij,kj->k", Y, P, Y)
        kappa = certificate.kappa
        rho_c = certificate.rho_c
        V_bound = V[0] * float(kappa) ** t_d
        V, V_bound = _frozen(V), _frozen(V_bound)
    return SimulationResult(
        times=_frozen(np.array(times)), states=_frozen(states), modes=_frozen(np.array(modes)),
        segment_times=_frozen(np.array(seg_times)),
        segment_states=_frozen(np.array(seg_states).T), disagreement=_frozen(dis),
        ct_time=_frozen(np.zeros(len(times))), dt_steps=_frozen(t_d), schedule=schedule,
        graph_set=gs.name, h=hq, nodes=gs.nodes, graph_names=gs.graph_names,
        dt_duration=d_dt, V=V, V_bound=V_bound, rho_c=rho_c, kappa=kappa, p=p,
        model=gs.model + f"; history x(-j) = x(0), j = 1..{d}",
        bound_rtol=_bound_rtol(certificate))
