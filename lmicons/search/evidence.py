"""The evidence a certificate shows in tables and ``--json``: the margins of its own kind.

A result that is CERTIFIED shows the slack of the certificate that proved it, never the
negative margin of a candidate that failed (``certify`` tries a quadratic candidate first; when
another kind proves the claim, the candidate's LMI eigenvalues are not the evidence).
:func:`evidence` gives, per kind, named floating-point margins (positive: the room left), for
reading only - the proof is the certificate's exact check:

* quadratic (``Certificate``, ``SectorCertificate``): the smallest eigenvalue of each LMI block
  (computed by the caller, :func:`lmicons.solvers.lmi.block_margins`);
* polytope, real or complex: ``1 - lambda``, the contraction of every DT map in the polytope norm;
* path-complete: the smallest eigenvalue of the pieces and of the edge conditions
  ``kappa P_u - A_s^T P_v A_s``;
* polynomial (SOS): the smallest eigenvalue of ``P`` and of each condition's Gram matrix;
* stochastic: ``1 - h d_max`` (every DT map row-stochastic with a positive diagonal);
* a linear-sector wrapper: the wrapped certificate's.

Examples
--------
>>> import lmicons
>>> pair = lmicons.GraphSet.example("directed-switching-pair")
>>> r = lmicons.certify(pair, "0.79")             # the polytope proves it, not a CQLF
>>> [(k, v > 0) for k, v in r.margins.items()]
[('polytope: 1 - lambda', True)]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ArgumentError
from ..model.subspace import ball_dt_maps, rational_reduced

__all__ = ["evidence", "is_quadratic"]


def is_quadratic(cert: Any) -> bool:
    """Whether a certificate is a common quadratic Lyapunov function (its margins are the
    LMI blocks of one ``P``)."""
    return type(cert).__name__ in ("Certificate", "SectorCertificate")


def _floats(X: Any) -> np.ndarray:
    return np.array([[float(x) for x in row] for row in X], dtype=float)


def _lmin(X: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(0.5 * (X + X.T))[0]) if X.size else float("inf")


def _dt_maps(gs: Any, h: Any) -> dict[str, np.ndarray]:
    """The DT maps at ``h`` in the rational basis, in floats (for a family known only in ball
    arithmetic, the balls' midpoints)."""
    try:
        return {g: np.eye(gs.dim) - float(h) * _floats(F.tolist())
                for g, F in zip(gs.graph_names, rational_reduced(gs), strict=True)}
    except ArgumentError:
        balls = ball_dt_maps(gs, h)
        return {g: np.array([[float(B[i, j].mid()) for j in range(B.ncols())]
                             for i in range(B.nrows())])
                for g, B in zip(gs.graph_names, balls, strict=True)}


def evidence(cert: Any) -> dict[str, float]:
    """Named margins of a certificate's own kind (see the module docstring); empty for a
    quadratic one (its margins are the caller's) or an unknown kind.

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> from lmicons.proofs.stochastic import stochastic_certificate
    >>> cert, _ = stochastic_certificate(GraphSet.example("chain-and-ring-6"), "1/2")
    >>> evidence(cert)
    {'stochastic: 1 - h d_max': 0.5}
    """
    name = type(cert).__name__
    if name == "LinearSectorCertificate":
        return evidence(cert.linear)
    if name in ("PolytopeCertificate", "ComplexPolytopeCertificate"):
        return {"polytope: 1 - lambda": float(1 - cert.lam)}
    if name == "StochasticCertificate":
        d_max = max(max((sum(row) for row in A), default=0) for A in cert.graph_set.adjacency)
        return {"stochastic: 1 - h d_max": float(1 - cert.h * d_max)}
    gs = getattr(cert, "graph_set", None)
    if gs is None:
        return {}
    if name == "PathCompleteCertificate":
        kappa = float(cert.kappa)
        P = [_floats(p) for p in cert.pieces]
        A = _dt_maps(gs, cert.h)
        edges = min((_lmin(kappa * P[u] - A[s].T @ P[v] @ A[s]) for u, v, s in
                     cert.graph.edges), default=float("inf"))
        return {"path-complete: pieces P_u": min(_lmin(p) for p in P),
                "path-complete: edges kappa P_u - A^T P_v A": edges}
    if name == "PolynomialCertificate":
        out = {"SOS: P (Gram matrix of V)": _lmin(_floats(cert.P))}
        for c in cert.conditions:
            out[f"SOS: {c.mode} {c.graph} Gram matrix"] = _lmin(_floats(c.gram))
        return out
    return {}
