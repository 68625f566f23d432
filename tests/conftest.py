"""Shared oracles, hypothesis strategies and fixtures for the lmicons test suite.

Everything in the "oracles" section is independent of lmicons: it uses numpy, scipy,
networkx and exact :class:`fractions.Fraction` arithmetic only. Tests compare lmicons
against these oracles, never against numbers copied from lmicons' own output.

Conventions (as in lmicons): ``A[i][j]`` is the weight with which agent ``i`` listens to
agent ``j`` (edge ``j -> i``) and ``L = diag(A 1) - A``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

import lmicons

# CI profile: reproducible (derandomized), no deadline, modest sizes. A longer random
# search for rare failures: LMICONS_HYPOTHESIS_PROFILE=thorough python -m pytest tests
_HEALTH = [HealthCheck.too_slow, HealthCheck.data_too_large]
settings.register_profile("lmicons", deadline=None, max_examples=25, derandomize=True,
                          database=None, print_blob=True, suppress_health_check=_HEALTH)
settings.register_profile("thorough", deadline=None, max_examples=400, derandomize=False,
                          database=None, print_blob=True, suppress_health_check=_HEALTH)
PROFILE = os.environ.get("LMICONS_HYPOTHESIS_PROFILE", "lmicons")
settings.load_profile(PROFILE)
#: max_examples for the property tests that solve SDPs (kept small in CI).
SDP_EXAMPLES = 15 if PROFILE == "lmicons" else 150

#: The built-in examples the package documents.
EXAMPLES = (
    "chain-and-ring-6",
    "complex-mode-4",
    "directed-ring-6",
    "directed-switching-pair",
    "leader-chain-4",
    "paper-example-1",
    "paper-example-2",
    "path-3",
    "star-5",
    "switching-chains-3",
    "two-leaders",
)

#: Built-in examples too large for the per-example loops of the tests (first-order solver).
LARGE_EXAMPLES = ("relabelled-ring-100",)

#: Small rational weights for random graphs.
WEIGHTS = (Fraction(1), Fraction(2), Fraction(1, 2), Fraction(3, 2))


# ---------------------------------------------------------------------------- oracles
def as_fractions(M) -> list[list[Fraction]]:
    """A nested list of Fractions from any nested numeric table."""
    return [[Fraction(v) for v in row] for row in M]


def float_matrix(M) -> np.ndarray:
    """A float numpy matrix from a nested table of Fractions (or numbers)."""
    return np.array([[float(v) for v in row] for row in M], dtype=float)


def laplacian_exact(A) -> list[list[Fraction]]:
    """``L = diag(A 1) - A`` over the rationals."""
    n = len(A)
    A = as_fractions(A)
    return [[(sum(A[i], Fraction(0)) if i == j else Fraction(0)) - A[i][j] for j in range(n)]
            for i in range(n)]


def laplacian_float(A) -> np.ndarray:
    """``L = diag(A 1) - A`` in floating point."""
    a = float_matrix(A)
    return np.diag(a.sum(axis=1)) - a


def lrat_exact(L) -> list[list[Fraction]]:
    """Reduced generator in the coordinates ``y_i = x_i - x_n``: ``(L_ij - L_nj)``."""
    n = len(L)
    return [[Fraction(L[i][j]) - Fraction(L[n - 1][j]) for j in range(n - 1)]
            for i in range(n - 1)]


def disagreement_basis(n: int) -> np.ndarray:
    """An n x (n-1) matrix with orthonormal columns orthogonal to ``1`` (QR, not Helmert)."""
    Q, _ = np.linalg.qr(np.column_stack([np.ones(n), np.eye(n)[:, : n - 1]]))
    return Q[:, 1:]


def reduced_eigenvalues(L: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``L`` restricted to the quotient by ``1`` (one zero eigenvalue removed)."""
    L = np.asarray(L, dtype=float)
    Q = disagreement_basis(L.shape[0])
    return np.linalg.eigvals(Q.T @ L @ Q)


def h_nec_oracle(laplacians) -> float:
    """``min_s min_i 2 Re(lambda_i) / |lambda_i|^2`` over the reduced spectra (numpy)."""
    out = math.inf
    for L in laplacians:
        ev = reduced_eigenvalues(L)
        out = min(out, float(np.min(2 * ev.real / np.abs(ev) ** 2)))
    return out


def undirected_h_star(laplacians) -> float:
    """Undirected oracle: ``min_s 2 / lambda_max(L_s)`` (symmetric eigensolver)."""
    return min(2.0 / float(np.linalg.eigvalsh(np.asarray(L, dtype=float))[-1])
               for L in laplacians)


def rate_limits_oracle(laplacians, h: float) -> tuple[float, float]:
    """Mode-wise rate limits ``(min Re(lambda), max |1 - h lambda|^2)`` over all modes."""
    rho, kap = math.inf, 0.0
    for L in laplacians:
        ev = reduced_eigenvalues(L)
        rho = min(rho, float(np.min(ev.real)))
        kap = max(kap, float(np.max(np.abs(1 - h * ev) ** 2)))
    return rho, kap


def has_spanning_tree_oracle(A) -> bool:
    """Directed spanning tree test by brute-force reachability in networkx.

    Information flows ``j -> i`` when ``A[i][j] > 0``; a spanning tree exists iff some
    agent reaches every other agent.
    """
    n = len(A)
    g = nx.DiGraph()
    g.add_nodes_from(range(n))
    g.add_edges_from((j, i) for i in range(n) for j in range(n) if i != j and A[i][j] > 0)
    return any(len(nx.descendants(g, r)) == n - 1 for r in range(n))


def fraction_det(M) -> Fraction:
    """Determinant by Gaussian elimination over the rationals (with row swaps)."""
    a = as_fractions(M)
    n = len(a)
    det = Fraction(1)
    for c in range(n):
        p = next((r for r in range(c, n) if a[r][c] != 0), None)
        if p is None:
            return Fraction(0)
        if p != c:
            a[c], a[p] = a[p], a[c]
            det = -det
        det *= a[c][c]
        for r in range(c + 1, n):
            f = a[r][c] / a[c][c]
            if f:
                for k in range(c, n):
                    a[r][k] -= f * a[c][k]
    return det


def is_pd_sylvester(M) -> bool:
    """Exact positive definiteness of a symmetric rational matrix: every leading principal
    minor, computed as a separate determinant, is positive (Sylvester's criterion)."""
    a = as_fractions(M)
    n = len(a)
    if any(a[i][j] != a[j][i] for i in range(n) for j in range(n)):
        return False
    return all(fraction_det([row[:k] for row in a[:k]]) > 0 for k in range(1, n + 1))


def mat_mul(A, B) -> list[list[Fraction]]:
    n, m, p = len(A), len(B), len(B[0])
    return [[sum((A[i][k] * B[k][j] for k in range(m)), Fraction(0)) for j in range(p)]
            for i in range(n)]


def transpose(A) -> list[list[Fraction]]:
    return [list(r) for r in zip(*A, strict=True)]


def independent_check(graph_adjacency, h, rho_c, kappa, P) -> bool:
    """Re-prove a CQLF certificate from scratch with Fractions only (no lmicons, no FLINT).

    ``P`` is in the basis ``y_i = x_i - x_n``; the claim is ``P > 0`` and, for every graph,
    ``Lrat^T P + P Lrat - 2 rho_c P > 0`` and ``kappa P - A^T P A > 0`` with
    ``A = I - h Lrat``.
    """
    h, rho_c, kappa = Fraction(h), Fraction(rho_c), Fraction(kappa)
    P = as_fractions(P)
    k = len(P)
    if not is_pd_sylvester(P):
        return False
    for A in graph_adjacency:
        Lr = lrat_exact(laplacian_exact(A))
        LtP = mat_mul(transpose(Lr), P)
        PL = mat_mul(P, Lr)
        ct = [[LtP[i][j] + PL[i][j] - 2 * rho_c * P[i][j] for j in range(k)] for i in range(k)]
        if not is_pd_sylvester(ct):
            return False
        Ad = [[(Fraction(1) if i == j else Fraction(0)) - h * Lr[i][j] for j in range(k)]
              for i in range(k)]
        AtPA = mat_mul(mat_mul(transpose(Ad), P), Ad)
        dt = [[kappa * P[i][j] - AtPA[i][j] for j in range(k)] for i in range(k)]
        if not is_pd_sylvester(dt):
            return False
    return True


def is_pd_elimination(M) -> bool:
    """Exact positive definiteness by symmetric Gaussian elimination without pivoting over
    the rationals: a symmetric matrix is positive definite iff every pivot is positive."""
    a = as_fractions(M)
    n = len(a)
    if any(a[i][j] != a[j][i] for i in range(n) for j in range(n)):
        return False
    for c in range(n):
        if a[c][c] <= 0:
            return False
        for r in range(c + 1, n):
            f = a[r][c] / a[c][c]
            if f:
                for k in range(c, n):
                    a[r][k] -= f * a[c][k]
    return True


def _poly_mul(p: dict, q: dict) -> dict:
    out: dict = {}
    for e1, c1 in p.items():
        for e2, c2 in q.items():
            e = tuple(a + b for a, b in zip(e1, e2, strict=True))
            out[e] = out.get(e, Fraction(0)) + c1 * c2
    return {e: c for e, c in out.items() if c != 0}


def _poly_add(p: dict, q: dict, s: Fraction = Fraction(1)) -> dict:
    out = dict(p)
    for e, c in q.items():
        out[e] = out.get(e, Fraction(0)) + s * c
    return {e: c for e, c in out.items() if c != 0}


def _gram_poly(G, mons) -> dict:
    out: dict = {}
    for a, al in enumerate(mons):
        for b, be in enumerate(mons):
            if G[a][b]:
                e = tuple(x + y for x, y in zip(al, be, strict=True))
                out[e] = out.get(e, Fraction(0)) + Fraction(G[a][b])
    return {e: c for e, c in out.items() if c != 0}


def independent_check_polynomial(cert) -> bool:
    """Re-prove a polynomial certificate from scratch (dict polynomials over Fractions; no
    lmicons code, no FLINT): the monomials are every monomial of degree d exactly once,
    ``P > 0``, and for every condition the form ``m^T G m`` equals ``kappa^d V(y) -
    V((I - h Lrat) y)`` (DT) or ``sum_i dV/dy_i (Lrat y)_i - 2 d rho_c V`` (CT), ``G > 0``;
    a DT condition for every graph, and a CT one when a rate is claimed (``rho_c > 0`` or
    ``kappa < 1``); levels ``h > 0``, ``rho_c >= 0``, ``0 < kappa <= 1``; no condition twice
    and none for an unknown graph."""
    import itertools

    d = cert.degree // 2
    N = cert.graph_set.n - 1
    mons = [tuple(m) for m in cert.monomials]
    every = {tuple(sum(1 for i in c if i == j) for j in range(N))
             for c in itertools.combinations_with_replacement(range(N), d)}
    if len(mons) != len(every) or set(mons) != every:
        return False
    if not is_pd_elimination(cert.P):
        return False
    V = _gram_poly(cert.P, mons)
    h, rho, kappa = Fraction(cert.h), Fraction(cert.rho_c), Fraction(cert.kappa)
    if not (h > 0 and rho >= 0 and 0 < kappa <= 1):
        return False
    keys = [(c.mode, c.graph) for c in cert.conditions]
    if len(set(keys)) != len(keys) or not all(
            m in ("CT", "DT") and g in cert.graph_set.graph_names for m, g in keys):
        return False
    conds = {(c.mode, c.graph): c for c in cert.conditions}
    for name, A in zip(cert.graph_set.graph_names, cert.graph_set.adjacency, strict=True):
        Lr = lrat_exact(laplacian_exact(A))
        unit = [tuple(1 if k == i else 0 for k in range(N)) for i in range(N)]
        Ly = [{unit[j]: Lr[i][j] for j in range(N) if Lr[i][j]} for i in range(N)]
        for mode in ("DT", "CT"):
            c = conds.get((mode, name))
            if c is None:
                if mode == "DT" or rho > 0 or kappa < 1:
                    return False
                continue
            if mode == "DT":
                Ay = [_poly_add({unit[i]: Fraction(1)}, Ly[i], -h) for i in range(N)]
                VA: dict = {}
                for e, coef in V.items():
                    term = {(0,) * N: coef}
                    for i, k in enumerate(e):
                        for _ in range(k):
                            term = _poly_mul(term, Ay[i])
                    VA = _poly_add(VA, term)
                target = _poly_add({e: kappa ** d * v for e, v in V.items()}, VA, Fraction(-1))
            else:
                target = {}
                for i in range(N):
                    dV = {tuple(k - (1 if j == i else 0) for j, k in enumerate(e)): coef * e[i]
                          for e, coef in V.items() if e[i] > 0}
                    target = _poly_add(target, _poly_mul(dV, Ly[i]))
                target = _poly_add(target, V, -2 * d * rho)
            if _gram_poly(c.gram, mons) != target or not is_pd_elimination(c.gram):
                return False
    return True


def fraction_polytope_oracle(d) -> bool:
    """Re-prove a polytope certificate *file dictionary* with Python Fractions only (no lmicons
    code, no numpy): parse every number as an exact string, build each Laplacian from the
    adjacency, the reduced map ``(I - h Lrat)`` with ``(Lrat)_ij = L_ij - L_nj``, and check
    ``h > 0``, ``0 <= lambda < 1``, rank ``N`` of the vertices (Gaussian elimination), exactly
    one coefficient row of length ``M`` per vertex for exactly the set's graphs, every
    identity ``A_s v_j = sum_k c_jk v_k`` and every ``sum_k |c_jk| <= lambda``."""
    def q(x):
        if not isinstance(x, str):
            raise TypeError(x)
        return Fraction(x)

    try:
        h, lam = q(d["h"]), q(d["lambda"])
        gsd = d["graph_set"]
        nodes = gsd["nodes"]
        n = len(nodes)
        N = n - 1
        if n < 2 or not h > 0 or not 0 <= lam < 1:
            return False
        V = [[q(x) for x in v] for v in d["vertices"]]
        M = len(V)
        if M == 0 or any(len(v) != N for v in V):
            return False
        # rank of the N x M matrix of the vertices
        R = [[V[j][i] for j in range(M)] for i in range(N)]
        rank, col = 0, 0
        while rank < N and col < M:
            piv = next((r for r in range(rank, N) if R[r][col] != 0), None)
            if piv is None:
                col += 1
                continue
            R[rank], R[piv] = R[piv], R[rank]
            for r in range(N):
                if r != rank and R[r][col] != 0:
                    f = R[r][col] / R[rank][col]
                    R[r] = [a - f * b for a, b in zip(R[r], R[rank], strict=True)]
            rank, col = rank + 1, col + 1
        if rank != N:
            return False
        graphs = gsd["graphs"]
        coeffs = d["coefficients"]
        if set(coeffs) != set(graphs):
            return False
        for g, spec in graphs.items():
            A = [[q(x) for x in row] for row in spec["adjacency"]]
            if len(A) != n or any(len(row) != n for row in A):
                return False
            if any(A[i][j] < 0 for i in range(n) for j in range(n) if i != j):
                return False
            L = [[(sum(A[i][k] for k in range(n) if k != i) if i == j else -A[i][j])
                  for j in range(n)] for i in range(n)]
            Lr = [[L[i][j] - L[n - 1][j] for j in range(N)] for i in range(N)]
            rows = [[q(x) for x in row] for row in coeffs[g]]
            if len(rows) != M or any(len(row) != M for row in rows):
                return False
            for v, c in zip(V, rows, strict=True):
                img = [v[i] - h * sum(Lr[i][k] * v[k] for k in range(N)) for i in range(N)]
                comb = [sum(c[k] * V[k][i] for k in range(M)) for i in range(N)]
                if img != comb or sum(abs(x) for x in c) > lam:
                    return False
        return True
    except (KeyError, TypeError, ValueError, ZeroDivisionError, AttributeError):
        return False


def _gauss(x):
    """An exact Gaussian rational ``"a"``, ``"bi"``, ``"a+bi"``, ``"a-bi"`` (own parser)."""
    if not isinstance(x, str):
        raise TypeError(x)
    x = x.replace(" ", "")
    if not x.endswith("i"):
        return (Fraction(x), Fraction(0))
    body = x[:-1]
    cut = max([t for t in range(1, len(body)) if body[t] in "+-"], default=0)
    re, im = (body[:cut], body[cut:]) if cut else ("0", body)
    return (Fraction(re), Fraction(im + "1" if im in ("", "+", "-") else im))


def _cmul(a, b):
    return (a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])


def _cdiv(a, b):
    d = b[0] * b[0] + b[1] * b[1]
    return ((a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d)


def _modulus_above(z) -> Fraction:
    """A rational ``>= |z|``: exact for a real or imaginary ``z``, else a decimal square root
    at 60 digits raised by 1e-50 relative (not the integer square roots lmicons uses)."""
    import decimal

    if z[0] == 0 or z[1] == 0:
        return abs(z[0]) + abs(z[1])
    x = z[0] * z[0] + z[1] * z[1]
    with decimal.localcontext() as ctx:
        ctx.prec = 60
        r = (decimal.Decimal(x.numerator) / decimal.Decimal(x.denominator)).sqrt()
        return Fraction(r) * (1 + Fraction(1, 10**50))


def fraction_complex_polytope_oracle(d) -> bool:
    """Re-prove a *complex* polytope certificate file dictionary with Python Fractions only
    (no lmicons code, no numpy): Gaussian rationals parsed by its own parser, the complex
    rank of the vertices by Gaussian elimination over ``Q[i]``, every identity ``A_s v_j =
    sum c v_k`` over ``Q[i]``, and every ``sum |c| <= lambda`` with the moduli bounded by
    decimal square roots."""
    try:
        h, lam = Fraction(d["h"]), Fraction(d["lambda"])
        if not isinstance(d["h"], str) or not isinstance(d["lambda"], str):
            return False
        gsd = d["graph_set"]
        n = len(gsd["nodes"])
        N = n - 1
        if n < 2 or not h > 0 or not 0 <= lam < 1:
            return False
        V = [[_gauss(x) for x in v] for v in d["vertices"]]
        M = len(V)
        if M == 0 or any(len(v) != N for v in V):
            return False
        R = [[V[j][i] for j in range(M)] for i in range(N)]
        rank, col, zero = 0, 0, (Fraction(0), Fraction(0))
        while rank < N and col < M:
            piv = next((r for r in range(rank, N) if R[r][col] != zero), None)
            if piv is None:
                col += 1
                continue
            R[rank], R[piv] = R[piv], R[rank]
            for r in range(N):
                if r != rank and R[r][col] != zero:
                    f = _cdiv(R[r][col], R[rank][col])
                    R[r] = [(a[0] - m[0], a[1] - m[1])
                            for a, m in zip(R[r], [_cmul(f, b) for b in R[rank]], strict=True)]
            rank, col = rank + 1, col + 1
        if rank != N:
            return False
        graphs, coeffs = gsd["graphs"], d["coefficients"]
        if set(coeffs) != set(graphs):
            return False
        for g, spec in graphs.items():
            A = [[Fraction(x) for x in row] for row in spec["adjacency"]]
            if any(not isinstance(x, str) for row in spec["adjacency"] for x in row):
                return False
            if any(A[i][j] < 0 for i in range(n) for j in range(n) if i != j):
                return False
            L = [[(sum(A[i][k] for k in range(n) if k != i) if i == j else -A[i][j])
                  for j in range(n)] for i in range(n)]
            Lr = [[L[i][j] - L[n - 1][j] for j in range(N)] for i in range(N)]
            rows = coeffs[g]
            if len(rows) != M:
                return False
            for v, row in zip(V, rows, strict=True):
                ks = [k for k, _ in row]
                if len(set(ks)) != len(ks) or any(not 1 <= k <= M for k in ks):
                    return False
                img = [(v[i][0] - h * sum(Lr[i][k] * v[k][0] for k in range(N)),
                        v[i][1] - h * sum(Lr[i][k] * v[k][1] for k in range(N)))
                       for i in range(N)]
                comb = [zero] * N
                total = Fraction(0)
                for k, c in row:
                    c = _gauss(c)
                    total += _modulus_above(c)
                    comb = [(a[0] + b[0], a[1] + b[1]) for a, b in
                            zip(comb, [_cmul(c, x) for x in V[k - 1]], strict=True)]
                if img != comb or total > lam:
                    return False
        return True
    except (KeyError, TypeError, ValueError, ZeroDivisionError, AttributeError):
        return False


def independent_check_certificate(cert) -> bool:
    """:func:`independent_check` (quadratic), :func:`independent_check_polynomial`,
    :func:`fraction_polytope_oracle` or :func:`fraction_complex_polytope_oracle` applied to an
    lmicons certificate's data."""
    if hasattr(cert, "vertices"):
        d = cert.to_dict()
        if d["format"].startswith("lmicons-complex-polytope"):
            return fraction_complex_polytope_oracle(d)
        return fraction_polytope_oracle(d)
    if hasattr(cert, "conditions"):
        return independent_check_polynomial(cert)
    return independent_check(cert.graph_set.adjacency, cert.h, cert.rho_c, cert.kappa, cert.P)


def polytope_norm_squared_oracle(cert):
    """``y -> ||y||_V^2`` for a (complex) polytope certificate, independently of lmicons'
    engines: ``min sum |c_k| : sum c_k v_k = y`` by scipy's HiGHS LP (real vertices, split
    ``c = c+ - c-``) or by a cvxpy SOCP with Clarabel (complex vertices)."""
    import cvxpy as cp
    from scipy.optimize import linprog

    d = cert.to_dict()
    cplx = d["format"].startswith("lmicons-complex-polytope")
    if cplx:
        V = np.array([[complex(float(Fraction(a)), float(Fraction(b))) for a, b in v]
                      for v in d["vertices"]]).T
    else:
        V = np.array([[float(Fraction(a)) for a in v] for v in d["vertices"]]).T

    def value(y):
        if not cplx:
            M = V.shape[1]
            r = linprog(np.ones(2 * M), A_eq=np.hstack([V, -V]), b_eq=y,
                        bounds=(0, None), method="highs")
            assert r.status == 0, r.message
            return r.fun ** 2
        c = cp.Variable(V.shape[1], complex=True)
        prob = cp.Problem(cp.Minimize(cp.sum(cp.abs(c))), [V @ c == y])
        prob.solve(solver=cp.CLARABEL)
        return prob.value ** 2
    return value


def switching_products_spectral_radius(laplacians, h: float, max_len: int) -> float:
    """Largest spectral radius (on the disagreement subspace) of every product of DT maps
    ``I - h L_s`` of length ``1..max_len``: brute force over all switching words."""
    n = np.asarray(laplacians[0]).shape[0]
    Q = disagreement_basis(n)
    maps = [Q.T @ (np.eye(n) - h * np.asarray(L, dtype=float)) @ Q for L in laplacians]
    M = np.stack(maps)
    worst = 0.0
    for k in range(1, max_len + 1):
        worst = max(worst, float(np.max(np.abs(np.linalg.eigvals(M)))))
        if k < max_len:
            M = np.concatenate([M @ A for A in maps])
    return worst


@dataclass(frozen=True)
class Simulation:
    """Outcome of :func:`simulate_switched`.

    ``worst_excess`` is ``max over steps of ln V(y(t)) - ln(exp(-2 rho_c t_c) kappa^t_d
    V(y(0)))``; ``log_bound`` the final ``ln(exp(-2 rho_c t_c) kappa^t_d)``;
    ``log_spread_ratio`` is ``ln((max x - min x)(T) / (max x - min x)(0))``.
    """

    worst_excess: float
    log_bound: float
    t_c: float
    t_d: int
    log_spread_ratio: float


def simulate_switched(adjacency, h, P, rho_c, kappa, rng, segments: int = 60,
                      ct_scale: float = 1.0, dt_block: int = 1) -> Simulation:
    """Simulate ``x`` under random switching between the CT modes ``dx/dt = -L_s x``
    (random durations, ``scipy.linalg.expm``) and the DT modes ``x+ = (I - h L_s) x``
    (blocks of 1..dt_block steps), from a random ``x0``, checking after *every* step the
    certified bound ``V(y(t)) <= exp(-2 rho_c t_c) kappa^t_d V(y(0))`` with
    ``V(y) = y^T P y``, ``y_i = x_i - x_n`` (or ``V = P(y)`` for a callable ``P``).

    The dynamics commute with adding a constant to every agent and with scaling, so after
    each step ``x`` is shifted by ``-x_n 1`` and normalised (the scale is tracked in logs):
    long runs neither underflow nor lose the disagreement to cancellation.
    """
    Ls = [laplacian_float(A) for A in adjacency]
    n = Ls[0].shape[0]
    Pf = None if callable(P) else float_matrix(P)
    h, rho_c, kappa = float(h), float(rho_c), float(kappa)
    log_kappa = math.log(kappa)
    x = rng.standard_normal(n)
    log_scale = 0.0

    def log_v(vec) -> float:
        y = vec[:-1] - vec[-1]
        v = float(P(y)) if Pf is None else float(y @ Pf @ y)
        return math.log(v) + 2 * log_scale if v > 0 else -math.inf

    def spread(vec) -> float:
        return float(vec.max() - vec.min())

    log_spread0 = math.log(spread(x))
    log_bound = 0.0
    log_v0 = log_v(x)
    worst = -math.inf
    t_c, t_d = 0.0, 0
    for _ in range(segments):
        s = int(rng.integers(len(Ls)))
        if rng.random() < 0.5:
            tau = float(rng.exponential(ct_scale))
            x = sla.expm(-tau * Ls[s]) @ x
            t_c += tau
            log_bound += -2 * rho_c * tau
            worst = max(worst, log_v(x) - log_v0 - log_bound)
        else:
            A = np.eye(n) - h * Ls[s]
            for _ in range(int(rng.integers(1, dt_block + 1))):
                x = A @ x
                t_d += 1
                log_bound += log_kappa
                worst = max(worst, log_v(x) - log_v0 - log_bound)
        x = x - x[-1]
        norm = float(np.linalg.norm(x))
        if norm == 0.0:  # exact consensus (e.g. a dead-beat DT step): V = 0 from now on
            return Simulation(worst, log_bound, t_c, t_d, -math.inf)
        x = x / norm
        log_scale += math.log(norm)
    log_spread = math.log(spread(x)) + log_scale
    return Simulation(worst, log_bound, t_c, t_d, log_spread - log_spread0)


# ---------------------------------------------------------------------------- strategies
@dataclass(frozen=True)
class Spec:
    """A random graph set: Fraction adjacency matrices plus the undirected flag."""

    mats: tuple[tuple[tuple[Fraction, ...], ...], ...]
    undirected: bool

    @property
    def n(self) -> int:
        return len(self.mats[0])

    def graph_set(self) -> lmicons.GraphSet:
        return lmicons.GraphSet.from_adjacency(
            [[list(r) for r in A] for A in self.mats],
            directed=False if self.undirected else None)

    def laplacians(self) -> list[np.ndarray]:
        return [laplacian_float(A) for A in self.mats]

    def all_spanning_trees(self) -> bool:
        return all(has_spanning_tree_oracle(A) for A in self.mats)


@st.composite
def adjacency_matrices(draw, n: int, undirected: bool, tree: bool) -> tuple:
    """One random adjacency matrix on n agents with weights from :data:`WEIGHTS`.

    With ``tree`` a random spanning tree (a random parent for each agent in a random
    order) is added first, so the graph surely has a directed spanning tree.
    """
    w = st.sampled_from(WEIGHTS)
    A = [[Fraction(0)] * n for _ in range(n)]
    if tree:
        order = draw(st.permutations(range(n)))
        for k in range(1, n):
            parent = order[draw(st.integers(0, k - 1))]
            A[order[k]][parent] = draw(w)  # order[k] listens to its parent
    extra = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1), w),
                          max_size=n))
    for i, j, v in extra:
        if i != j:
            A[i][j] = v
    if undirected:
        for i in range(n):
            for j in range(i):
                A[i][j] = A[j][i] = max(A[i][j], A[j][i])
    return tuple(tuple(r) for r in A)


@st.composite
def graph_set_specs(draw, min_n: int = 3, max_n: int = 6, max_m: int = 3,
                    trees: bool | None = True, undirected: bool | None = None) -> Spec:
    """Random small graph sets: n agents, m graphs, directed or undirected.

    ``trees=True`` forces a spanning tree in every graph; ``None`` leaves it to chance
    (some graphs may lack one); ``False`` forces at least one graph without a spanning
    tree (one agent of one graph is cut off: it hears no one and no one hears it).
    """
    n = draw(st.integers(min_n, max_n))
    m = draw(st.integers(1, max_m))
    und = draw(st.booleans()) if undirected is None else undirected
    mats = []
    for _ in range(m):
        tree = True if trees else draw(st.sampled_from([True, True, False]))
        mats.append(draw(adjacency_matrices(n, und, tree)))
    if trees is False:
        # make one agent of one graph isolated: nobody hears it and it hears nobody
        s = draw(st.integers(0, m - 1))
        v = draw(st.integers(0, n - 1))
        A = [list(r) for r in mats[s]]
        for j in range(n):
            A[v][j] = Fraction(0)
            A[j][v] = Fraction(0)
        mats[s] = tuple(tuple(r) for r in A)
    return Spec(tuple(mats), und)


def rational_fraction_of(x: float, t: Fraction) -> Fraction:
    """A short rational close to ``t * x`` (8 significant digits, rounded down)."""
    q = Fraction(t) * Fraction(x)
    if q <= 0:
        return Fraction(0)
    e = 8 - 1 - math.floor(math.log10(q))
    scale = Fraction(10) ** e
    return Fraction(math.floor(q * scale)) / scale


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="session")
def example():
    """Factory: ``example(name)`` returns the built-in GraphSet (cached per session)."""
    cache: dict[str, lmicons.GraphSet] = {}

    def get(name: str) -> lmicons.GraphSet:
        if name not in cache:
            cache[name] = lmicons.GraphSet.example(name)
        return cache[name]

    return get


@pytest.fixture(scope="session")
def paper1_certificate(example):
    """Certificate of paper Example 1 at h = 0.4056 (from :func:`lmicons.certify`)."""
    r = lmicons.certify(example("paper-example-1"), "0.4056")
    assert r.verdict is lmicons.Verdict.CERTIFIED
    return r.certificate


@pytest.fixture(scope="session")
def path3_kappa_certificate(example):
    """Certificate of path-3 at h = 0.6 with kappa = 0.65 (true factor 0.64)."""
    r = lmicons.certify(example("path-3"), "0.6", kappa="0.65")
    assert r.verdict is lmicons.Verdict.CERTIFIED
    return r.certificate


@pytest.fixture(scope="session")
def switching_pair_max_h(example):
    """``max_certified_h`` of the directed switching pair (SDP search), computed once."""
    return lmicons.max_certified_h(example("directed-switching-pair"), degree=2)
