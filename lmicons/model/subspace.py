"""The disagreement subspace: the two bases of docs/DESIGN.md section 2 and the reduced matrices.

Consensus is stability of the quotient of R^n by span{1}. lmicons uses two coordinates on it:

* **orthonormal** ``y = Q x`` with ``Q`` the (n-1) x n Helmert matrix (orthonormal rows,
  ``Q 1 = 0``); reduced generator ``Lbar = Q L Q^T``. Well conditioned: the SDPs and all
  floating-point work use it.
* **rational** ``y_i = x_i - x_n`` (``E = [I, -1]``, ``R = [I; 0]``); reduced generator
  ``Lrat = E L R``, rational when the weights are. The exact checks use it.

With ``M = Q R`` (the first n-1 columns of ``Q``) ``y_orth = M y_rat``, so a quadratic form
``y_orth^T P y_orth`` equals ``y_rat^T (M^T P M) y_rat``: a certificate moves between the
bases by congruence.
"""

from __future__ import annotations

import math
from fractions import Fraction

import flint
import numpy as np

from ..errors import ArgumentError
from ..proofs.exact import ROOT_ISOLATION_MAX_DIM, charpoly, root_enclosures
from ..solvers.work import long_c_call, past_deadline
from ..stages import stage
from .graphs import GraphSet
from .lifting import lifted_exact, lifted_float

__all__ = [
    "ball_dt_maps",
    "basis_change",
    "basis_matrix",
    "orthonormal_basis",
    "ct_modes_converge",
    "eigenvalue_enclosures",
    "BALL_ENCLOSURE_MAX_DIM",
    "CHEAP_ENCLOSURE_DIM",
    "FAST_ENCLOSURE_SIZE",
    "helmert_basis",
    "orthonormal_reduced",
    "rational_reduced",
    "orth_to_rational",
    "rational_to_orth",
    "identity_rational",
]


def helmert_basis(n: int) -> np.ndarray:
    """The (n-1) x n Helmert matrix: orthonormal rows, each orthogonal to ``1``.

    Row ``k`` (1-based) is ``(1, ..., 1, -k, 0, ..., 0) / sqrt(k (k + 1))`` with ``k`` ones.

    Parameters
    ----------
    n : int
        Number of agents.

    Returns
    -------
    numpy.ndarray
        Shape ``(n - 1, n)``, ``Q Q^T = I`` and ``Q 1 = 0``.

    Examples
    --------
    >>> Q = helmert_basis(4)
    >>> bool(np.allclose(Q @ Q.T, np.eye(3))), bool(np.allclose(Q @ np.ones(4), 0))
    (True, True)
    """
    Q = np.zeros((n - 1, n))
    for k in range(1, n):
        Q[k - 1, :k] = 1.0
        Q[k - 1, k] = -float(k)
        Q[k - 1] /= np.sqrt(k * (k + 1.0))
    return Q


def orthonormal_reduced(gs: GraphSet) -> tuple[np.ndarray, ...]:
    """Reduced generators ``Lbar_s = Q L_s Q^T`` in the orthonormal basis.

    Their eigenvalues are those of ``L_s`` without one zero eigenvalue.

    Parameters
    ----------
    gs : GraphSet

    Returns
    -------
    tuple of numpy.ndarray
        One read-only ``(n - 1) x (n - 1)`` float matrix per graph, in ``gs.graph_names``
        order; computed once and cached on ``gs``.

    Examples
    --------
    >>> gs = GraphSet.example("path-3")
    >>> np.round(np.linalg.eigvalsh(orthonormal_reduced(gs)[0]), 12).tolist()
    [1.0, 3.0]
    """
    if "orthonormal_reduced" not in gs._cache:
        if gs.n >= _HELMERT_FAST_FROM:     # O(n^2) by cumulative sums, not O(n^3) products
            mats = tuple(_helmert_apply(_helmert_apply(L.T).T) for L in gs.laplacians)
        else:
            Q = helmert_basis(gs.n)
            mats = tuple(Q @ L @ Q.T for L in gs.laplacians)
        if gs.lag:                     # a DT delay: the lifted history (model/lifting.py)
            mats = lifted_float(gs, mats, float(_bound(gs)), helmert_basis)
        elif gs.agent is not None:     # the agents' reduction: Lbar (x) B K - I (x) A
            mats = tuple(gs.agent.generator(Lb, gs.bound_h) for Lb in mats)
        for M in mats:
            M.setflags(write=False)
        gs._cache["orthonormal_reduced"] = mats
    return gs._cache["orthonormal_reduced"]


# From this many agents Q L Q^T is computed from the Helmert rows' structure (cumulative
# sums, O(n^2)) instead of two dense products (O(n^3): 10-30 s at n = 2000 on one thread);
# below it the products, bit for bit as before
_HELMERT_FAST_FROM = 1000


def _helmert_apply(X: np.ndarray) -> np.ndarray:
    """``Q X`` for the Helmert basis ``Q`` of :func:`helmert_basis`: row ``k`` of ``Q``
    (``k = 1..n-1``) is ``(1, ..., 1, -k, 0, ...) / sqrt(k (k + 1))``.

    Examples
    --------
    >>> X = np.arange(12.0).reshape(4, 3)
    >>> bool(np.allclose(_helmert_apply(X), helmert_basis(4) @ X))
    True
    """
    n = X.shape[0]
    k = np.arange(1, n, dtype=float)
    C = np.cumsum(X, axis=0)
    return (C[:-1] - k[:, None] * X[1:]) / np.sqrt(k * (k + 1.0))[:, None]


def rational_reduced(gs: GraphSet) -> tuple[flint.fmpq_mat, ...]:
    """Exact reduced generators ``Lrat_s = E L_s R`` (coordinates ``y_i = x_i - x_n``).

    ``(Lrat)_ij = L_ij - L_nj`` for ``i, j < n``.

    Parameters
    ----------
    gs : GraphSet
        Its exact weights are used.

    Returns
    -------
    tuple of flint.fmpq_mat
        One exact ``(n - 1) x (n - 1)`` matrix per graph, in ``gs.graph_names`` order;
        computed once and cached on ``gs``.

    Examples
    --------
    >>> gs = GraphSet.example("path-3")
    >>> rational_reduced(gs)[0].tolist()       # (L_ij - L_3j), eigenvalues 1 and 3
    [[1, 0], [-1, 3]]
    """
    if "rational_reduced" not in gs._cache:
        if gs.enclosed:
            raise ArgumentError(
                f"graph set {gs.name!r}: the sampled-data maps of this agent (zoh, A not "
                "nilpotent) are not rational; they are enclosed in ball arithmetic "
                "(ball_dt_maps), and only the kinds checked that way apply")
        out = list(_laplacians_rational(gs))
        if gs.lag:                     # a DT delay: the lifted history (model/lifting.py)
            out = list(lifted_exact(gs, tuple(out), _bound(gs)))
        elif gs.agent is not None:     # the agents' reduction: Lrat (x) B K - I (x) A
            out = [gs.agent.exact_generator(Lr, gs.bound_h) for Lr in out]
        gs._cache["rational_reduced"] = tuple(out)
    return gs._cache["rational_reduced"]


def _bound(gs: GraphSet) -> Fraction:
    if gs.bound_h is None:
        raise ArgumentError(f"graph set {gs.name!r}: its DT maps depend on h (sampled data or a "
                            "DT delay): bind it to its sampling period first (GraphSet.at(h)); "
                            "the API does this with the h of the question")
    return gs.bound_h


def _laplacians_rational(gs: GraphSet) -> tuple[flint.fmpq_mat, ...]:
    """The single integrator's ``Lrat_s = E L_s R`` (no agent), cached."""
    if "laplacians_rational" not in gs._cache:
        n = gs.n
        out = []
        for edges in gs.edge_lists:
            # L = D - A sparse: (Lrat)_ij = L_ij - L_nj, entry by entry over the nonzeros
            deg: dict[int, Fraction] = {}
            rows: dict[int, dict[int, Fraction]] = {}
            for i, j, w in edges:
                deg[i] = deg.get(i, Fraction(0)) + w
                rows.setdefault(i, {})[j] = -w
            for i, d in deg.items():
                rows.setdefault(i, {})[i] = d
            last = {j: v for j, v in rows.get(n - 1, {}).items() if j < n - 1}
            M = flint.fmpq_mat(n - 1, n - 1)
            for i in range(n - 1):
                entries = {j: v for j, v in rows.get(i, {}).items() if j < n - 1}
                for j, v in last.items():
                    entries[j] = entries.get(j, Fraction(0)) - v
                for j, v in entries.items():
                    if v:
                        M[i, j] = flint.fmpq(v.numerator, v.denominator)
            out.append(M)
        gs._cache["laplacians_rational"] = tuple(out)
    return gs._cache["laplacians_rational"]


def ball_dt_maps(gs: GraphSet, h: Fraction, prec: int = 192) -> tuple[flint.arb_mat, ...]:
    """The DT maps at ``h`` as ball matrices (basis ``y_i = x_i - x_n``), one per graph.

    Exact families give ``I - h Frat_s`` exactly (balls of radius 0). A sampled-data agent with
    a non-nilpotent ``A`` (``gs.enclosed``, bound to ``h``) gives
    ``I (x) e^{hA} - Lrat_s (x) Gamma(h) K`` with arb's enclosures of ``e^{hA}`` and
    ``Gamma(h) K`` (:meth:`lmicons.Agent.ball_dt_blocks`): every true map lies in its ball.

    Parameters
    ----------
    gs : GraphSet
    h : Fraction
        For a pointwise family, its bound ``h`` (a certificate at another ``h`` is refused by
        :func:`lmicons.proofs.scope.level_problem`).
    prec : int
        Working precision in bits.

    Returns
    -------
    tuple of flint.arb_mat

    Examples
    --------
    >>> from lmicons import Agent
    >>> osc = Agent([[0, 1], [-1, 0]], [[0], [1]], [[1, 1]], discretization="zoh")
    >>> gs = GraphSet.example("path-3").with_agent(osc).at("1/2")
    >>> M = ball_dt_maps(gs, Fraction(1, 2))[0]
    >>> M.nrows(), gs.enclosed
    (4, True)
    """
    key = ("ball_dt_maps", Fraction(h), prec)
    if key not in gs._cache:
        hq = flint.fmpq(Fraction(h).numerator, Fraction(h).denominator)
        with flint.ctx.workprec(prec):
            if not gs.enclosed:
                k = gs.dim
                eye = flint.fmpq_mat(k, k)
                for i in range(k):
                    eye[i, i] = 1
                out = tuple(flint.arb_mat(eye - hq * F) for F in rational_reduced(gs))
            else:
                E, GK = gs.agent.ball_dt_blocks(gs.bound_h, prec)
                p = gs.p
                out = []
                for Lr in _laplacians_rational(gs):
                    k = Lr.nrows()
                    M = flint.arb_mat(k * p, k * p)
                    for i in range(k):
                        for j in range(k):
                            lij = flint.arb(Lr[i, j])
                            for a in range(p):
                                for b in range(p):
                                    v = -lij * GK[a, b]
                                    if i == j:
                                        v += E[a, b]
                                    M[i * p + a, j * p + b] = v
                    out.append(M)
                out = tuple(out)
        gs._cache[key] = out
    return gs._cache[key]


def basis_change(n: int, p: int = 1) -> np.ndarray:
    """``M`` with ``y_orth = M y_rat``: the first ``n - 1`` columns of the Helmert matrix,
    ``(Q R) (x) I_p`` for agents with ``p`` states.

    Examples
    --------
    >>> basis_change(3, 2).shape
    (4, 4)
    """
    M = helmert_basis(n)[:, : n - 1]
    return M if p == 1 else np.kron(M, np.eye(p))


def basis_matrix(gs: GraphSet) -> np.ndarray:
    """``M`` with ``y_orth = M y_rat`` for the family of ``gs``: :func:`basis_change` of its
    agents, block-diagonal over the lifted history of a DT delay (relative structure), the
    Helmert basis of the whole history for the neighbours structure.

    Examples
    --------
    >>> basis_matrix(GraphSet.example("path-3").with_delay("d=1")).shape
    (4, 4)
    """
    d = gs.lag
    if d and gs.delay.structure == "neighbours":
        return basis_change(gs.n * (d + 1))
    M = basis_change(gs.n, gs.p)
    return M if not d else np.kron(np.eye(d + 1), M)


def orthonormal_basis(gs: GraphSet) -> np.ndarray:
    """``Q`` with ``y_orth = Q x`` from the whole state (the lifted history for a DT delay):
    the Helmert rows, ``(x) I_p`` for agents, per block of the history (relative) or over the
    whole history (neighbours).

    Examples
    --------
    >>> orthonormal_basis(GraphSet.example("path-3")).shape
    (2, 3)
    """
    d = gs.lag
    if d and gs.delay.structure == "neighbours":
        return helmert_basis(gs.n * (d + 1))
    Q = helmert_basis(gs.n)
    Q = Q if gs.p == 1 else np.kron(Q, np.eye(gs.p))
    return Q if not d else np.kron(np.eye(d + 1), Q)


def _basis(P: np.ndarray, spec: int | GraphSet) -> np.ndarray:
    if isinstance(spec, GraphSet):
        return basis_matrix(spec)
    return basis_change(P.shape[0] // spec + 1, spec)


def orth_to_rational(P: np.ndarray, p: int | GraphSet = 1) -> np.ndarray:
    """Express a form ``y_orth^T P y_orth`` in the rational basis: ``M^T P M``.

    Parameters
    ----------
    P : numpy.ndarray
        ``N x N`` symmetric matrix in the orthonormal basis.
    p : int or GraphSet
        The graph set whose family ``P`` belongs to (:func:`basis_matrix`), or the states
        per agent (then ``N = (n - 1) p``).

    Returns
    -------
    numpy.ndarray
        ``M^T P M`` (floating point), symmetrized.

    Examples
    --------
    >>> np.round(orth_to_rational(np.eye(2)) * 3, 12).tolist()   # I - J/3, times 3
    [[2.0, -1.0], [-1.0, 2.0]]
    """
    M = _basis(P, p)
    X = M.T @ P @ M
    return 0.5 * (X + X.T)


def rational_to_orth(P_rat: np.ndarray, p: int | GraphSet = 1) -> np.ndarray:
    """Inverse of :func:`orth_to_rational`: ``M^{-T} P_rat M^{-1}``.

    Parameters
    ----------
    P_rat : numpy.ndarray
        ``N x N`` symmetric matrix in the rational basis.
    p : int or GraphSet
        As in :func:`orth_to_rational`.

    Returns
    -------
    numpy.ndarray
        ``M^{-T} P_rat M^{-1}`` (floating point), symmetrized.

    Examples
    --------
    >>> P = np.array([[2.0, 0.5], [0.5, 1.0]])
    >>> bool(np.allclose(rational_to_orth(orth_to_rational(P)), P))
    True
    """
    Minv = np.linalg.inv(_basis(P_rat, p))
    X = Minv.T @ P_rat @ Minv
    return 0.5 * (X + X.T)


def identity_rational(n: int | GraphSet, p: int = 1) -> list[list[Fraction]]:
    """``P = I`` in the orthonormal basis, written exactly in the rational basis: ``I - J/n``
    (``(I - J/n) (x) I_p`` for agents with ``p`` states).

    Parameters
    ----------
    n : int
        Number of agents.
    p : int
        States per agent.

    Returns
    -------
    list of list of Fraction
        The ``(n - 1) p`` square matrix ``(I - J/n) (x) I_p`` (``J`` all ones).

    Examples
    --------
    >>> identity_rational(3)
    [[Fraction(2, 3), Fraction(-1, 3)], [Fraction(-1, 3), Fraction(2, 3)]]
    """
    if isinstance(n, GraphSet):           # M^T M of basis_matrix, exactly
        gs = n
        d = gs.lag
        if d and gs.delay.structure == "neighbours":
            return identity_rational(gs.n * (d + 1))
        base = identity_rational(gs.n, gs.p)
        if not d:
            return base
        k = len(base)
        return [[base[i % k][j % k] if i // k == j // k else Fraction(0)
                 for j in range(k * (d + 1))] for i in range(k * (d + 1))]
    k = n - 1
    base = [[(Fraction(1) if i == j else Fraction(0)) - Fraction(1, n) for j in range(k)]
            for i in range(k)]
    if p == 1:
        return base
    return [[base[i // p][j // p] if i % p == j % p else Fraction(0) for j in range(k * p)]
            for i in range(k * p)]


def ct_modes_converge(gs: GraphSet) -> bool:
    """Whether every CT mode alone converges: for the single integrator, every graph has a
    directed spanning tree (exact); for agents, every reduced generator's eigenvalues have
    real part ``> 1e-9`` times their largest modulus (floating point: for proposals and
    gates only; :func:`lmicons.counterexamples.disproof.ct_mode_disproof` decides).

    Examples
    --------
    >>> ct_modes_converge(GraphSet.example("path-3"))
    True
    """
    if gs.agent is None:
        return gs.has_spanning_trees
    if "ct_modes_converge" not in gs._cache:
        ok = True
        for F in orthonormal_reduced(gs):
            ev = np.linalg.eigvals(F)
            ok = ok and bool(np.min(ev.real) > 1e-9 * max(1.0, float(np.max(np.abs(ev)))))
        gs._cache["ct_modes_converge"] = ok
    return gs._cache["ct_modes_converge"]


def eigenvalue_enclosures(gs: GraphSet, s: int) -> tuple[flint.acb, ...] | None:
    """Rigorous enclosures of the eigenvalues of ``Lrat_s`` (those of ``L_s`` without one
    zero), with multiplicity; computed once per graph and cached on ``gs``.

    Parameters
    ----------
    gs : GraphSet
    s : int
        Index of the graph in ``gs.graph_names``.

    Returns
    -------
    tuple of flint.acb, or None
        From the exact characteristic polynomial and FLINT's certified root isolation
        (:func:`lmicons.proofs.exact.root_enclosures`) below :data:`FAST_ENCLOSURE_SIZE`:
        exact for Jordan blocks, balls of radius about 1e-150 or smaller; from there on first
        by a ball similarity with isolated Gershgorin discs (radius about 1e-10), the exact
        route only where discs overlap and the size is within
        :data:`lmicons.proofs.exact.ROOT_ISOLATION_MAX_DIM`. None (not cached) when no
        enclosure is made: the size is beyond :data:`BALL_ENCLOSURE_MAX_DIM`, the discs
        overlap beyond the exact route's gate, or the caller's explicit time limit has
        passed and the size is above :data:`CHEAP_ENCLOSURE_DIM` (then the result says
        ``time_limited``). Callers treat None as "not
        decided", never as a proof.

    Examples
    --------
    >>> gs = GraphSet.example("path-3")
    >>> sorted(round(float(z.real.mid()), 12) for z in eigenvalue_enclosures(gs, 0))
    [1.0, 3.0]
    """
    cache = gs._cache.setdefault("eigenvalue_enclosures", {})
    if s in cache:
        return cache[s]
    k = gs.dim
    if k > BALL_ENCLOSURE_MAX_DIM or (k > CHEAP_ENCLOSURE_DIM and past_deadline()):
        return None
    with stage(f"eigenvalue enclosures, graph {gs.graph_names[s]} (dimension {k})"):
        L = rational_reduced(gs)[s]
        fast = _similarity_enclosures(L) if k >= FAST_ENCLOSURE_SIZE else None
        if fast is None and k > ROOT_ISOLATION_MAX_DIM:
            return None
        cache[s] = fast if fast is not None else tuple(root_enclosures(charpoly(L)))
    return cache[s]


#: From this size on the eigenvalues are first enclosed by a ball similarity and Gershgorin
#: discs (O(k^3) ball arithmetic), below it by the exact characteristic polynomial.
FAST_ENCLOSURE_SIZE = 60
_FAST_ENCLOSURE_SIZE = FAST_ENCLOSURE_SIZE
#: Largest size for the ball similarity (measured on the shared 2-core machine, loaded, for
#: a directed ring with chords: 0.26 s at k = 99, 1.9 s at k = 119, 8.5 s at k = 199, 18 s at
#: k = 299, and O(k^3) beyond). Above it no rigorous enclosure is made: the DT-mode
#: disproofs and the proved h_nec that rest on it are not attempted (the results say so).
BALL_ENCLOSURE_MAX_DIM = 300
#: Up to this size the enclosures take a second or two at most and are made even after an
#: explicit time limit has passed (the proved h_nec and the final checks rest on them);
#: above it a spent time limit skips them
CHEAP_ENCLOSURE_DIM = 120


def _similarity_enclosures(L: flint.fmpq_mat) -> tuple[flint.acb, ...] | None:
    """Eigenvalue enclosures of ``L`` from ``M = V^{-1} L V`` in ball arithmetic (``V`` the
    float eigenvectors, taken exactly; ``V^{-1}`` a rigorous ball inverse): the Gershgorin
    discs of ``M`` contain the eigenvalues, and a disc disjoint from all others contains
    exactly one. Returns one box per eigenvalue when every disc is isolated (by a factor 2
    in floating point, far beyond rounding), else None (the caller falls back)."""
    k = L.nrows()
    Lf = np.array([float(v) for v in L.entries()], dtype=float).reshape(k, k)
    try:
        _, V = np.linalg.eig(Lf)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(V)):
        return None
    with flint.ctx.workprec(128):
        Vb = flint.acb_mat(k, k, [flint.acb(complex(v)) for v in V.ravel()])
        try:
            with long_c_call():
                Vi = Vb.inv()
        except (ZeroDivisionError, ValueError):
            return None
        with long_c_call():
            rows = (Vi * (flint.acb_mat(L) * Vb)).tolist()
        centers, radii, balls = [], [], []
        for i in range(k):
            R = flint.arb(0)
            for j in range(k):
                if j != i:
                    R += abs(rows[i][j])
            R += rows[i][i].rad() * 2          # the center ball itself (real and imag parts)
            # a float radius >= the ball's upper end (float() rounds to nearest)
            r = math.nextafter(float(R.upper()), math.inf)
            c = rows[i][i]
            if not (math.isfinite(r) and c.is_finite()):
                return None
            centers.append(complex(float(c.real.mid()), float(c.imag.mid())))
            radii.append(r)
            balls.append(c)
        cz = np.array(centers)
        rz = np.array(radii)
        dist = np.abs(cz[:, None] - cz[None, :])
        need = 2.0 * (rz[:, None] + rz[None, :])
        np.fill_diagonal(dist, np.inf)
        if not np.all(dist > need):      # a floating-point screen only
            return None
        # the decision: every pair of discs disjoint. Disc i is centred somewhere in the ball
        # c_i, whose radius is <= r_i, and the float centres are within 1e-15 |c| of the
        # balls' midpoints; so a float distance above 2 (r_i + r_j) + 1e-12 (|c_i| + |c_j|)
        # proves it outright, and the other pairs are decided in ball arithmetic
        # (|c_i - c_j| > r_i + r_j over both balls)
        slack = 1e-12 * (np.abs(cz)[:, None] + np.abs(cz)[None, :])
        close = np.argwhere(np.triu(dist <= need + slack, 1))
        for i, j in close:
            gap = abs(balls[i] - balls[j]) - (flint.arb(radii[i]) + flint.arb(radii[j]))
            if not gap > 0:
                return None
        out = []
        for i in range(k):
            box = flint.arb(0, radii[i])
            out.append(rows[i][i] + flint.acb(box, box))
    return tuple(out)
