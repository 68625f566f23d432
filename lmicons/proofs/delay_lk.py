"""The Lyapunov-Krasovskii conditions of a CT delay certificate, exactly (issue 26).

CT switching among the modes ``x'(t) = -L_s x(t - tau)`` (``"relative"``) or
``x'(t) = -D_s x(t) + A_s x(t - tau)`` (``"neighbours"``) is certified by one
Bessel-Legendre Lyapunov-Krasovskii functional of order ``N`` (Seuret and Gouaisbaut,
"Hierarchy of LMI conditions for the stability analysis of time-delay systems", Systems &
Control Letters 81, 2015; ``N = 0`` is the Jensen-based functional, ``N = 1`` the
Wirtinger-based one of Seuret and Gouaisbaut, Automatica 49, 2013), common to every mode::

    V = eta^T P eta + int_{t-tau}^t y^T Q y ds + tau int_{-tau}^0 int_{t+th}^t u^T R u ds dth

proofs/README.md ("Delay certificates") derives it; in short:

* **relative**: ``E L_s = Lrat_s E`` (``E = [I, -1]``), so ``y = E x`` obeys
  ``y' = -Lrat_s y(t - tau)`` on its own; ``z = y``, ``u = y'`` (``r = n - 1``);
* **neighbours**: ``E D_s`` and ``E A_s`` do not reduce (``E D_s 1 = E d_s != 0`` unless all
  in-degrees are equal), but the system is invariant under ``x -> x + c 1`` (``c`` one
  constant), so it lives on the history modulo constants; ``z = x``, ``u = x'`` (``r = n``).

With the normalized Legendre moments ``w_j = (1/tau) int_{-tau}^0 l_j(th) z(t+th) dth``
(``l_j(th) = P_j(2 th / tau + 1)``, so ``l_j(0) = 1``, ``l_j(-tau) = (-1)^j``) the vector
``zeta`` holds (relative) ``(y, y(t-tau), w_0, ..., w_{N-1})`` or (neighbours)
``(y, x(t-tau) - x, w_0 - x, w_1, ..., w_{N-1})``: coordinates of the quotient. The maps of
:class:`LKMaps` read from ``zeta`` ``z(t)`` (``Z0``), ``z(t-tau)`` (``Z1``), ``w_j`` (``W``),
``u(t)`` in mode ``s`` (``U``) and ``y = Ey z``; with
``Psi_k = Z0 - (-1)^k Z1 - sum_{j<k, k-j odd} 2 (2j+1) W_j`` (so ``Psi_k zeta = int l_k u``)
the argument of ``P`` is ``eta = (y, Omega_0, Omega_1, ..., Omega_{N-1})``
(``Omega_j = tau w_j``; for neighbours ``Omega_0 - tau x``, which is invariant), and::

    eta = (H0 + tau H1) zeta,   eta' = (G0_s + tau G1_s) zeta,
    relative:   H0 = [Z0; 0; ...],    H1 = [0; W_0; ...; W_{N-1}],
                G0_s = [U_s; Psi_0; ...; Psi_{N-1}],   G1_s = 0,
    neighbours: H0 = [E Z0; 0; ...],  H1 = [0; W_0 - Z0; W_1; ...; W_{N-1}],
                G0_s = [E U_s; Psi_0; ...; Psi_{N-1}], G1_s = [0; -U_s; 0; ...],
    dV/dt <= zeta^T Phi_s(tau) zeta,
    Phi_s(tau) = He((H0 + tau H1)^T P (G0_s + tau G1_s)) + (Ey Z0)^T Q (Ey Z0)
                 - (Ey Z1)^T Q (Ey Z1) + tau^2 U_s^T R U_s - sum_{k=0}^{N} (2k+1) Psi_k^T R Psi_k,
    V >= eta^T (P + D(Q, tau)) eta,
    D(Q, tau) = (1/tau) (J0 + tau J1)^T Q (J0 + tau J1)
                + (1/tau) sum_{j>=1} (2j+1) B_j^T Ey^T Q Ey B_j

(``(J0 + tau J1) eta = Ey Omega_0``, ``B_j eta = Omega_j``: Bessel's inequality on
``int y^T Q y``). ``Phi_s(tau) = Phi0 + tau Phi1 + tau^2 Phi2``. For the relative structure
``Phi2 = U^T R U >= 0`` and ``J1 = 0``: ``Phi_s`` is convex in ``tau`` and ``D`` decreasing, so
the conditions at ``tau_from`` and at ``tau`` give them on all of ``[tau_from, tau]``; the
neighbours structure's ``Phi2`` has the indefinite ``He(H1^T P G1)`` (the drift ``Omega_0 -
tau x`` is what lets its functional grow with ``tau``: without it the conditions stop near
``0.75`` on the path of 3 agents at every order), so its certificates claim one ``tau``.
:func:`verify_delay_lk` decides all of it over the rationals
(:func:`lmicons.proofs.exact.is_positive_definite`); nothing here calls a solver.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import flint

from ..model.graphs import GraphSet
from ..model.subspace import rational_reduced
from .exact import fmpq_matrix, fraction_str, identity, is_positive_definite
from .verify import CheckResult, LMICheck

__all__ = ["LKBlocks", "LKMaps", "lk_maps", "lk_blocks", "lk_terms", "positivity_matrix",
           "verify_delay_lk", "MAX_ORDER"]

#: the highest Bessel-Legendre order accepted (the conditions grow like (N + 2) n)
MAX_ORDER = 8


@dataclass(frozen=True)
class LKMaps:
    """The exact maps of the conditions for one graph set, structure and order.

    Attributes
    ----------
    structure : str
    order : int
        ``N``.
    zeta : tuple of (name, size, kind)
        The blocks of ``zeta``; ``kind`` is ``"y"`` (a disagreement coordinate, ``n - 1``)
        or ``"x"`` (an agents' vector, ``n``).
    eta : tuple of (name, size, kind)
        The blocks of ``eta`` (the argument of ``P``).
    z_kind : str
        ``"y"`` (relative: ``z = y``) or ``"x"`` (neighbours: ``z = x``).
    Z0, Z1 : flint.fmpq_mat
        ``z(t)`` and ``z(t - tau)`` (for neighbours: the representative with ``x_n(t) = 0``).
    W : tuple of flint.fmpq_mat
        ``w_0, ..., w_{N-1}``.
    U : tuple of flint.fmpq_mat
        ``u(t) = z'(t)`` in each mode, in ``gs.graph_names`` order.
    Ey : flint.fmpq_mat
        ``y = Ey z`` (``I`` or ``E = [I, -1]``).
    """

    structure: str
    order: int
    zeta: tuple[tuple[str, int, str], ...]
    eta: tuple[tuple[str, int, str], ...]
    z_kind: str
    Z0: flint.fmpq_mat
    Z1: flint.fmpq_mat
    W: tuple[flint.fmpq_mat, ...]
    U: tuple[flint.fmpq_mat, ...]
    Ey: flint.fmpq_mat

    @property
    def dim_zeta(self) -> int:
        return sum(b[1] for b in self.zeta)

    @property
    def dim_eta(self) -> int:
        return sum(b[1] for b in self.eta)

    @property
    def k(self) -> int:
        """Size of ``Q`` (``n - 1``)."""
        return self.Ey.nrows()

    @property
    def r(self) -> int:
        """Size of ``R`` (the dimension of ``u``)."""
        return self.Ey.ncols()


def _zeros(r: int, c: int) -> flint.fmpq_mat:
    return flint.fmpq_mat(r, c)


def _select(blocks: Sequence[tuple[str, int, str]], name: str) -> flint.fmpq_mat:
    """The rows of ``zeta`` in block ``name``: ``size x dim`` with an identity in place."""
    dim = sum(b[1] for b in blocks)
    off = 0
    for b, size, _ in blocks:
        if b == name:
            return flint.fmpq_mat(size, dim, [1 if j == off + i else 0 for i in range(size)
                                              for j in range(dim)])
        off += size
    raise KeyError(name)


def _stack(mats: Sequence[flint.fmpq_mat]) -> flint.fmpq_mat:
    cols = mats[0].ncols()
    rows = []
    for M in mats:
        rows.extend(M.tolist())
    return flint.fmpq_mat(len(rows), cols, [v for r in rows for v in r])


def lk_maps(gs: GraphSet, structure: str, order: int) -> LKMaps:
    """The exact maps of the conditions (see the module docstring); cached on ``gs``.

    Parameters
    ----------
    gs : GraphSet
        Single integrators (``gs.agent is None``).
    structure : {"relative", "neighbours"}
    order : int
        The Bessel-Legendre order ``N >= 0``.

    Examples
    --------
    >>> maps = lk_maps(GraphSet.example("path-3"), "relative", 1)
    >>> [b[0] for b in maps.zeta], maps.dim_zeta, maps.dim_eta
    (['y', 'y_tau', 'w0'], 6, 4)
    >>> maps.U[0].tolist()          # u = y' = -Lrat y(t - tau)
    [[0, 0, -1, 0, 0, 0], [0, 0, 1, -3, 0, 0]]
    >>> m = lk_maps(GraphSet.example("path-3"), "neighbours", 1)
    >>> m.dim_zeta, [b[0] for b in m.eta]                        # (n-1) + n + n; k + n
    (8, ['y', 'Omega0 - tau x'])
    """
    key = ("delay_lk_maps", structure, order)
    if key in gs._cache:
        return gs._cache[key]
    n, k, N = gs.n, gs.n - 1, order
    if structure == "relative":
        zeta = (("y", k, "y"), ("y_tau", k, "y")) + tuple((f"w{j}", k, "y") for j in range(N))
        eta = (("y", k, "y"),) + tuple((f"Omega{j}", k, "y") for j in range(N))
        Z0, Z1 = _select(zeta, "y"), _select(zeta, "y_tau")
        W = tuple(_select(zeta, f"w{j}") for j in range(N))
        U = tuple(-(Lr * Z1) for Lr in rational_reduced(gs))
        Ey = identity(k)
        z_kind = "y"
    elif structure == "neighbours":
        zeta = (("y", k, "y"), ("d_tau", n, "x")) + ((("d0", n, "x"),) if N else ()) \
            + tuple((f"w{j}", n, "x") for j in range(1, N))
        eta = (("y", k, "y"),) + ((("Omega0 - tau x", n, "x"),) if N else ()) \
            + tuple((f"Omega{j}", n, "x") for j in range(1, N))
        Rm = fmpq_matrix([[int(i == j) for j in range(k)] for i in range(n)])   # [I; 0]
        Ey = fmpq_matrix([[1 if j == i else (-1 if j == n - 1 else 0) for j in range(n)]
                          for i in range(k)])                                   # [I, -1]
        Ry = Rm * _select(zeta, "y")
        Z0 = Ry
        Z1 = Ry + _select(zeta, "d_tau")
        W = ((Ry + _select(zeta, "d0"),) if N else ()) \
            + tuple(_select(zeta, f"w{j}") for j in range(1, N))
        U = []
        for L in gs.exact_laplacians:
            Lm = fmpq_matrix(L)
            Am = fmpq_matrix([[(L[i][i] if i == j else 0) - L[i][j] for j in range(n)]
                              for i in range(n)])
            U.append(-(Lm * Ry) + Am * _select(zeta, "d_tau"))
        U = tuple(U)
        z_kind = "x"
    else:  # pragma: no cover - callers validate the structure
        raise ValueError(f"unknown delay structure {structure!r}")
    maps = LKMaps(structure, N, zeta, eta, z_kind, Z0, Z1, W, U, Ey)
    gs._cache[key] = maps
    return maps


@dataclass(frozen=True)
class LKBlocks:
    """The matrices of the module docstring, exactly: ``Psi_0..Psi_N``, ``H0``, ``H1``,
    ``G0_s``, ``G1_s`` (one per graph), and ``J0``, ``J1``, ``B_j`` of the positivity."""

    Psi: tuple[flint.fmpq_mat, ...]
    H0: flint.fmpq_mat
    H1: flint.fmpq_mat
    G0: tuple[flint.fmpq_mat, ...]
    G1: tuple[flint.fmpq_mat, ...]
    J0: flint.fmpq_mat
    J1: flint.fmpq_mat
    B: tuple[flint.fmpq_mat, ...]


def _eta_select(maps: LKMaps, i: int) -> flint.fmpq_mat:
    return _select(tuple((str(j), b[1], b[2]) for j, b in enumerate(maps.eta)), str(i))


def lk_blocks(maps: LKMaps) -> LKBlocks:
    """The blocks of the conditions (see the module docstring), exactly."""
    N, d, k, e = maps.order, maps.dim_zeta, maps.k, maps.dim_eta
    Psi = []
    for kk in range(N + 1):
        M = maps.Z0 - maps.Z1 if kk % 2 == 0 else maps.Z0 + maps.Z1
        for j in range(kk):
            if (kk - j) % 2 == 1:
                M = M - (2 * (2 * j + 1)) * maps.W[j]
        Psi.append(M)
    drift = maps.structure == "neighbours"
    H0 = _stack([maps.Ey * maps.Z0] + [_zeros(b[1], d) for b in maps.eta[1:]])
    if N:
        first = maps.W[0] - maps.Z0 if drift else maps.W[0]
        H1 = _stack([_zeros(k, d), first] + list(maps.W[1:]))
    else:
        H1 = _zeros(k, d)
    G0 = tuple(_stack([maps.Ey * U] + Psi[:N]) for U in maps.U)
    if drift and N:
        G1 = tuple(_stack([_zeros(k, d), -U] + [_zeros(b[1], d) for b in maps.eta[2:]])
                   for U in maps.U)
    else:
        G1 = tuple(_zeros(e, d) for _ in maps.U)
    # Ey Omega_0 = (J0 + tau J1) eta
    if N:
        J0 = maps.Ey * _eta_select(maps, 1)
        J1 = _eta_select(maps, 0) if drift else _zeros(k, e)
    else:
        J0, J1 = _zeros(k, e), _zeros(k, e)
    B = tuple(_eta_select(maps, j + 1) for j in range(1, N))
    return LKBlocks(tuple(Psi), H0, H1, G0, G1, J0, J1, B)


def lk_terms(maps: LKMaps, P: flint.fmpq_mat, Q: flint.fmpq_mat, R: flint.fmpq_mat
             ) -> list[tuple[flint.fmpq_mat, flint.fmpq_mat, flint.fmpq_mat]]:
    """``(Phi0, Phi1, Phi2)`` per graph: ``Phi_s(tau) = Phi0 + tau Phi1 + tau^2 Phi2``."""
    b = lk_blocks(maps)
    Y0, Y1 = maps.Ey * maps.Z0, maps.Ey * maps.Z1
    base = Y0.transpose() * Q * Y0 - Y1.transpose() * Q * Y1
    for kk, Pk in enumerate(b.Psi):
        base = base - (2 * kk + 1) * (Pk.transpose() * R * Pk)
    out = []
    H0t, H1t = b.H0.transpose(), b.H1.transpose()
    for U, G0, G1 in zip(maps.U, b.G0, b.G1, strict=True):
        X0 = H0t * P * G0
        X1 = H1t * P * G0 + H0t * P * G1
        X2 = H1t * P * G1
        out.append((base + X0 + X0.transpose(), X1 + X1.transpose(),
                    U.transpose() * R * U + X2 + X2.transpose()))
    return out


def positivity_matrix(maps: LKMaps, P: flint.fmpq_mat, Q: flint.fmpq_mat,
                      tau: Fraction) -> flint.fmpq_mat:
    """``P + D(Q, tau)`` (``tau > 0``), or the ``y`` block of ``P`` at ``tau = 0`` (where
    ``V = y^T P_yy y``)."""
    k = maps.k
    if tau == 0:
        return flint.fmpq_mat(k, k, [P[i, j] for i in range(k) for j in range(k)])
    b = lk_blocks(maps)
    t = flint.fmpq(tau.numerator, tau.denominator)
    J = b.J0 + t * b.J1
    D = J.transpose() * Q * J
    EQE = maps.Ey.transpose() * Q * maps.Ey
    for j, Bj in enumerate(b.B, start=1):
        D = D + (2 * j + 1) * (Bj.transpose() * EQE * Bj)
    return P + D / t


def _q(x: Fraction) -> flint.fmpq:
    return flint.fmpq(x.numerator, x.denominator)


def verify_delay_lk(gs: GraphSet, structure: str, order: int, tau_from: Fraction,
                    tau: Fraction, P: Any, Q: Any, R: Any) -> CheckResult:
    """Prove (or refute) exactly that ``(P, Q, R)`` is a delay certificate on
    ``[tau_from, tau]``.

    Parameters
    ----------
    gs : GraphSet
        Single integrators; exact weights.
    structure : {"relative", "neighbours"}
    order : int
        ``0 <= N <= MAX_ORDER``.
    tau_from, tau : Fraction
        ``0 <= tau_from <= tau``.
    P, Q, R : rational matrices (nested sequences or fmpq_mat)
        In the rational coordinates of :func:`lk_maps` (``P`` on ``eta``, ``Q`` on ``y``,
        ``R`` on ``u``).

    Returns
    -------
    CheckResult
        Valid iff every matrix is symmetric and ``Q > 0``, ``R > 0``, the positivity matrix
        at ``tau`` ``> 0`` and ``-Phi_s > 0`` at ``tau`` and at ``tau_from`` for every graph.

    Examples
    --------
    >>> from lmicons.model.subspace import identity_rational
    >>> gs = GraphSet.example("path-3")            # lambda_max = 3: exact limit pi/6 = 0.5236
    >>> I = identity_rational(3)                   # the orthonormal identity, exactly
    >>> half = [[v / 2 for v in row] for row in I]
    >>> P, Q, R = half, half, I                    # Jensen (N = 0): valid for tau < 1/3
    >>> verify_delay_lk(gs, "relative", 0, Fraction(0), Fraction(3, 10), P, Q, R).valid
    True
    >>> verify_delay_lk(gs, "relative", 0, Fraction(0), Fraction(1, 2), P, Q, R).reason
    'LK P3 at tau = 1/2: -Phi(tau) is not positive definite (negative-direction)'
    """
    t0 = time.perf_counter()
    checks: list[LMICheck] = []

    def bad(reason: str) -> CheckResult:
        return CheckResult(False, reason, tuple(checks), time.perf_counter() - t0)

    tau_from, tau = Fraction(tau_from), Fraction(tau)
    if gs.agent is not None:
        return bad("delay certificates cover single integrators only (agents with dynamics "
                   "are not covered)")
    if structure not in ("relative", "neighbours"):
        return bad(f"unknown delay structure {structure!r}")
    if isinstance(order, bool) or not isinstance(order, int) or not 0 <= order <= MAX_ORDER:
        return bad(f"order N = {order!r} is not an integer in [0, {MAX_ORDER}]")
    if not 0 <= tau_from <= tau:
        return bad(f"the delays are not 0 <= tau_from <= tau (tau_from = "
                   f"{fraction_str(tau_from)}, tau = {fraction_str(tau)})")
    if structure == "neighbours" and tau_from != tau:
        return bad("a neighbours certificate claims one delay (tau_from = tau): its conditions "
                   "are not convex in tau")
    maps = lk_maps(gs, structure, order)
    mats = {}
    for name, X, size in (("P", P, maps.dim_eta), ("Q", Q, maps.k), ("R", R, maps.r)):
        Xm = X if isinstance(X, flint.fmpq_mat) else fmpq_matrix(X)
        if Xm.nrows() != size or Xm.ncols() != size:
            return bad(f"{name} is {Xm.nrows()} x {Xm.ncols()}, expected {size} x {size}")
        if Xm != Xm.transpose():
            return bad(f"{name} is not symmetric")
        mats[name] = Xm
    Pm, Qm, Rm = mats["P"], mats["Q"], mats["R"]
    pos_name = "P + D(Q)/tau > 0" if tau > 0 else "P_yy > 0"
    for name, X in (("Q > 0", Qm), ("R > 0", Rm),
                    (pos_name, positivity_matrix(maps, Pm, Qm, tau))):
        r = is_positive_definite(X)
        checks.append(LMICheck(name, r.positive_definite, r.method))
        if not r.positive_definite:
            return bad(f"{name.split(' >')[0]} is not positive definite ({r.method})")
    levels = [tau] + ([tau_from] if tau_from != tau else [])
    for name, (F0, F1, F2) in zip(gs.graph_names, lk_terms(maps, Pm, Qm, Rm), strict=True):
        for lv in levels:
            q = _q(lv)
            r = is_positive_definite(-(F0 + q * F1 + (q * q) * F2))
            label = f"LK {name} at tau = {fraction_str(lv)}"
            checks.append(LMICheck(label, r.positive_definite, r.method))
            if not r.positive_definite:
                return bad(f"{label}: -Phi(tau) is not positive definite ({r.method})")
    span = (f"every tau in [{fraction_str(tau_from)}, {fraction_str(tau)}]"
            if tau_from != tau else f"tau = {fraction_str(tau)}")
    return CheckResult(True, f"all {len(checks)} matrix inequalities proved positive definite "
                             f"over the rationals: the functional decreases along every mode "
                             f"at {span}", tuple(checks), time.perf_counter() - t0)
