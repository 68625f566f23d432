"""Agents with dynamics of their own: the model ``(A, B, K)`` and its reduction.

An agent has ``p`` states and ``q`` inputs, ``x_i' = A x_i + B u_i``, and applies the coupling
``u_i = K sum_j a_ij (x_j - x_i)``. In mode ``s`` (graph ``G_s``, Laplacian ``L_s``) the
network is

* CT: ``x' = M_s x`` with ``M_s = I_n (x) A - L_s (x) B K``;
* DT, ``"euler"`` (the paper's construction, as in Lin and Jia's DT second-order consensus):
  ``x(k+1) = (I + h M_s) x(k)``;
* DT, ``"zoh"`` (sampled data, the input held over each period):
  ``x(k+1) = (I (x) e^{hA} - L_s (x) Gamma(h) K) x(k)``, ``Gamma(h) = int_0^h e^{tA} dt B``.

Consensus is ``x_i - x_j -> 0`` for every pair (the agreement itself may move: double
integrators drift at a common velocity). ``L_s 1 = 0`` makes ``span{1} (x) R^p`` invariant, so
on the disagreement ``y = (E (x) I_p) x`` (``E = [I_{n-1}, -1]``) the modes are
``y' = -F_s y`` and ``y+ = (I - h F_s) y`` with the exact rational

    F_s = Lrat_s (x) B K - I_{n-1} (x) A,

the single integrator's ``Lrat_s`` with the agent in it. That is the one reduction
(:meth:`Agent.generator`, :meth:`Agent.exact_generator`): every search, solver and proof of
lmicons sees the family of ``F_s`` (:func:`lmicons.model.subspace.rational_reduced`) and
nothing else of the agent. The single integrator ``(0, 1, 1)`` gives ``F_s = Lrat_s``, bit for
bit.

The ZOH map is not of the Euler form in ``h``; at one sampling period ``h`` it is
``I - h G_s(h)`` with ``G_s(h) = (I (x) (I - e^{hA}) + Lrat_s (x) Gamma(h) K) / h``, so a ZOH
network is *bound* to its ``h`` (:meth:`GraphSet.at`) and the family it gives holds at that ``h``
only, for DT-only switching (docs/guide/agents.md). ``e^{hA}`` and ``Gamma(h)`` are exact
when ``A`` is nilpotent (integrator chains: finite sums).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..errors import AgentError, ArgumentError
from ..proofs.exact import fraction_str, to_fraction, to_level
from .agentinput import Matrix, exact_matrix

__all__ = ["Agent", "DISCRETIZATIONS", "as_agent"]

#: the DT subsystems an agent model can have
DISCRETIZATIONS = ("euler", "zoh")

def _mul(X: Matrix, Y: Matrix) -> Matrix:
    return tuple(tuple(sum((X[i][k] * Y[k][j] for k in range(len(Y))), Fraction(0))
                       for j in range(len(Y[0]))) for i in range(len(X)))


def _eye(p: int) -> Matrix:
    return tuple(tuple(Fraction(int(i == j)) for j in range(p)) for i in range(p))


def _show(X: Matrix) -> list[list[str]]:
    return [[fraction_str(v) for v in row] for row in X]


def _kron_exact(L: flint.fmpq_mat, X: Matrix, Y: Matrix | None = None,
                scale: Fraction = Fraction(1)) -> flint.fmpq_mat:
    """``(L (x) X - I (x) Y) * scale`` exactly (``X``, ``Y`` p x p)."""
    k = L.nrows()
    p = len(X)
    Ls = L.tolist()
    out = [[Fraction(0)] * (k * p) for _ in range(k * p)]
    for i in range(k):
        for j in range(k):
            lij = Ls[i][j]
            lf = Fraction(int(lij.p), int(lij.q))
            if lf == 0 and (Y is None or i != j):
                continue
            for a in range(p):
                for b in range(p):
                    v = lf * X[a][b]
                    if Y is not None and i == j:
                        v -= Y[a][b]
                    out[i * p + a][j * p + b] = v * scale
    M = flint.fmpq_mat(k * p, k * p)
    for r in range(k * p):
        for c in range(k * p):
            v = out[r][c]
            if v:
                M[r, c] = flint.fmpq(v.numerator, v.denominator)
    return M


@dataclass(frozen=True)
class Agent:
    """An agent's linear dynamics and its coupling gain: ``x_i' = A x_i + B u_i``,
    ``u_i = K sum_j a_ij (x_j - x_i)``.

    Parameters
    ----------
    A : array-like, p x p
        The agent's own dynamics (may be unstable: only the disagreement must decay).
    B : array-like, p x q
    K : array-like, q x p
        The coupling gain applied to the relative states.
    discretization : {"euler", "zoh"}
        The DT subsystem: ``"euler"`` (default, the paper's ``x(k+1) = x(k) + h (A x + B u)``)
        or ``"zoh"`` (sampled data, the input held over each period; DT-only switching, at
        one ``h``).
    name : str
        A label for tables (default: a description of the matrices).
    h : optional
        The sampling period a ``"zoh"`` agent is bound to (set by :meth:`at`; None: unbound).

    Every entry is read exactly: ints, Fractions, decimal strings (``"0.1"`` is 1/10),
    fractions (``"1/3"``), floats as the decimal they print as.

    Raises
    ------
    AgentError
        Wrong shapes, entries that are not finite real numbers, an unknown discretization.

    Examples
    --------
    >>> di = Agent.double_integrator(1, 2)
    >>> di.p, di.q, di.BK
    (2, 1, ((Fraction(0, 1), Fraction(0, 1)), (Fraction(1, 1), Fraction(2, 1))))
    >>> str(di)
    'double integrator (kp=1, kv=2), euler'
    >>> Agent.single_integrator().is_single_integrator
    True
    """

    A: Matrix
    B: Matrix
    K: Matrix
    discretization: str = "euler"
    name: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        A = exact_matrix(self.A, "A")
        B = exact_matrix(self.B, "B")
        K = exact_matrix(self.K, "K")
        p = len(A)
        if len(A[0]) != p:
            raise AgentError(f"agent: A is {p} x {len(A[0])}: it must be square (p x p)")
        if len(B) != p:
            raise AgentError(f"agent: B has {len(B)} row(s), but A is {p} x {p}: B must be "
                             f"{p} x q")
        q = len(B[0])
        if len(K) != q or len(K[0]) != p:
            raise AgentError(f"agent: K must be q x p = {q} x {p} (B has {q} column(s), A is "
                             f"{p} x {p}), got {len(K)} x {len(K[0])}")
        if self.discretization not in DISCRETIZATIONS:
            raise AgentError(f"agent: discretization must be one of "
                             f"{', '.join(DISCRETIZATIONS)}, got {self.discretization!r}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "K", K)
        for what, X in (("A", A), ("B", B), ("K", K)):
            for i, row in enumerate(X):
                for j, v in enumerate(row):
                    if v != 0 and not Fraction(1, 10 ** 150) < abs(v) < 10 ** 150:
                        raise AgentError(f"agent: {what} entry ({i + 1}, {j + 1}) is out of "
                                         "the floating-point range (1e-150 .. 1e150)")

    # ------------------------------------------------------------------ presets
    @classmethod
    def single_integrator(cls) -> Agent:
        """``x_i' = u_i``, ``u_i = sum_j a_ij (x_j - x_i)``: the paper's model, ``(0, 1, 1)``.

        Examples
        --------
        >>> Agent.single_integrator().p
        1
        """
        return cls([[0]], [[1]], [[1]], name="single integrator")

    @classmethod
    def double_integrator(cls, kp: Any = 1, kv: Any = 1, *,
                          discretization: str = "euler") -> Agent:
        """Position and velocity: ``r' = v``, ``v' = u``, ``u_i = sum_j a_ij (kp (r_j - r_i) +
        kv (v_j - v_i))``.

        Parameters
        ----------
        kp, kv : number
            Position and velocity gains, read exactly.
        discretization : {"euler", "zoh"}

        Returns
        -------
        Agent
            ``A = [[0, 1], [0, 0]]``, ``B = [[0], [1]]``, ``K = [[kp, kv]]``.

        Examples
        --------
        >>> Agent.double_integrator("1/2", 3).K
        ((Fraction(1, 2), Fraction(3, 1)),)
        """
        kpq, kvq = to_fraction(kp, "kp"), to_fraction(kv, "kv")
        return cls([[0, 1], [0, 0]], [[0], [1]], [[kpq, kvq]], discretization=discretization,
                   name=f"double integrator (kp={fraction_str(kpq)}, kv={fraction_str(kvq)})")

    @classmethod
    def from_statespace(cls, sys: Any, K: Any, *, discretization: str = "euler",
                        name: str = "") -> Agent:
        """An agent from a python-control ``StateSpace`` (its ``A`` and ``B``) and a gain.

        Parameters
        ----------
        sys : control.StateSpace
            Continuous time (``sys.dt`` 0 or None); ``C`` and ``D`` are not used.
        K : array-like, q x p
        discretization : {"euler", "zoh"}
        name : str

        Raises
        ------
        AgentError
            ``sys`` is not a continuous-time state-space model, or the shapes disagree.

        Examples
        --------
        >>> import control
        >>> sys = control.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0)
        >>> Agent.from_statespace(sys, [[1, 2]]) == Agent.double_integrator(1, 2)
        True
        """
        A = getattr(sys, "A", None)
        B = getattr(sys, "B", None)
        if A is None or B is None:
            raise AgentError(f"agent: from_statespace needs a control.StateSpace, got "
                             f"{type(sys).__name__}")
        dt = getattr(sys, "dt", 0)
        if dt not in (0, None):
            raise AgentError(f"agent: the state-space model is discrete time (dt = {dt}); "
                             "give the continuous-time model")
        return cls(np.asarray(A, dtype=float), np.asarray(B, dtype=float), K,
                   discretization=discretization, name=name)

    @classmethod
    def lqr_coupling(cls, A: Any, B: Any, Q: Any = None, R: Any = None, *,
                     coupling: Any = 1, digits: int = 10, discretization: str = "euler",
                     name: str = "") -> Agent:
        """The Riccati design of the coupling gain for users who have only ``(A, B)``.

        ``K = c R^{-1} B^T P`` with ``P > 0`` the stabilizing solution of
        ``A^T P + P A - P B R^{-1} B^T P + Q = 0`` (python-control's ``lqr``), rounded to
        ``digits`` significant decimal digits (the rounded ``K`` is what is verified).

        Parameters
        ----------
        A, B : array-like
        Q, R : array-like, optional
            Weights (default identities), ``Q >= 0``, ``R > 0``.
        coupling : number
            The coupling strength ``c``.
        digits : int
        discretization : {"euler", "zoh"}
        name : str

        Returns
        -------
        Agent

        Raises
        ------
        AgentError
            The Riccati equation has no stabilizing solution (``(A, B)`` not stabilizable).

        Notes
        -----
        For this ``K``, ``A - mu B K`` is Hurwitz for every complex ``mu`` with
        ``c Re(mu) >= 1/2`` (the unbounded consensus region: Zhang, Lewis and Das, IEEE TAC
        56 (2011) 1948-1952; the framework of Li, Duan, Chen and Huang, IEEE TCAS-I 57 (2010)
        213-224), so CT consensus holds on every graph with a spanning tree once
        ``c >= 1 / (2 min Re mu)`` over its nonzero Laplacian eigenvalues. O(p^3).

        Examples
        --------
        >>> ag = Agent.lqr_coupling([[0, 1], [0, 0]], [[0], [1]])
        >>> [float(v) for v in ag.K[0]]                    # [1, sqrt(3)]
        [1.0, 1.732050808]
        """
        import control  # noqa: PLC0415 - python-control is slow to import

        Af = np.asarray(A, dtype=float)
        Bf = np.asarray(B, dtype=float)
        if Af.ndim != 2 or Bf.ndim != 2 or Af.shape[0] != Af.shape[1] or Bf.shape[0] != Af.shape[0]:
            raise AgentError(f"agent: lqr_coupling needs A p x p and B p x q, got A "
                             f"{Af.shape} and B {Bf.shape}")
        p, q = Bf.shape
        Qf = np.eye(p) if Q is None else np.asarray(Q, dtype=float)
        Rf = np.eye(q) if R is None else np.asarray(R, dtype=float)
        c = float(to_fraction(coupling, "coupling"))
        try:
            Kf, _, _ = control.lqr(Af, Bf, Qf, Rf)
        except Exception as exc:  # noqa: BLE001 - python-control raises several kinds
            raise AgentError(f"agent: no stabilizing Riccati solution for (A, B, Q, R): "
                             f"{exc}") from None
        Kq = [[Fraction(f"{c * float(v):.{int(digits)}g}") for v in row]
              for row in np.asarray(Kf)]
        return cls(Af, Bf, Kq, discretization=discretization,
                   name=name or f"LQR coupling (c={fraction_str(to_fraction(coupling))})")

    # ------------------------------------------------------------------ views
    @property
    def p(self) -> int:
        """States per agent."""
        return len(self.A)

    @property
    def q(self) -> int:
        """Inputs per agent."""
        return len(self.B[0])

    @property
    def BK(self) -> Matrix:
        """The exact p x p product ``B K``."""
        return _mul(self.B, self.K)

    @property
    def is_single_integrator(self) -> bool:
        """True for the paper's model: ``p = 1``, ``A = 0``, ``B K = 1``, Euler."""
        return (self.p == 1 and self.A[0][0] == 0 and self.BK[0][0] == 1
                and self.discretization == "euler")

    @property
    def nilpotent(self) -> bool:
        """True when ``A^p = 0`` (an integrator chain): then ``e^{hA}`` is a finite sum."""
        X = self.A
        for _ in range(self.p - 1):
            X = _mul(X, self.A)
        return all(v == 0 for row in X for v in row)

    def __str__(self) -> str:
        label = self.name or (f"agent A={_show(self.A)}, B={_show(self.B)}, K={_show(self.K)}")
        return f"{label}, {self.discretization}"

    # ------------------------------------------------------------------ the file format
    def to_dict(self) -> dict[str, Any]:
        """``{"name", "A", "B", "K", "discretization"}``, every entry an exact string.

        Examples
        --------
        >>> Agent.double_integrator(1, 2).to_dict()["K"]
        [['1', '2']]
        """
        out: dict[str, Any] = {}
        if self.name:
            out["name"] = self.name
        out.update(A=_show(self.A), B=_show(self.B), K=_show(self.K),
                   discretization=self.discretization)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "agent") -> Agent:
        """The inverse of :meth:`to_dict` (also the agent file of the CLI's ``--agent FILE``).

        Raises
        ------
        AgentError
            Missing or unknown keys, bad matrices (the message names ``source``).

        Examples
        --------
        >>> Agent.from_dict({"A": [[0]], "B": [[1]], "K": [["1/2"]]}).K
        ((Fraction(1, 2),),)
        """
        if not isinstance(data, Mapping):
            raise AgentError(f"{source}: an agent is an object with A, B, K")
        unknown = sorted(str(k) for k in data if k not in ("name", "A", "B", "K",
                                                            "discretization"))
        if unknown:
            raise AgentError(f"{source}: unknown key(s) {', '.join(unknown)} (expected A, B, "
                             "K, discretization, name)")
        missing = [k for k in ("A", "B", "K") if k not in data]
        if missing:
            raise AgentError(f"{source}: missing {', '.join(missing)}")
        try:
            return cls(data["A"], data["B"], data["K"],
                       discretization=str(data.get("discretization", "euler")),
                       name=str(data.get("name", "")))
        except (AgentError, ArgumentError) as exc:
            msg = str(exc)
            msg = msg[len("agent: "):] if msg.startswith("agent: ") else msg
            raise AgentError(f"{source}: {msg}") from None

    # ------------------------------------------------------------------ the reduction
    @property
    def exact(self) -> bool:
        """Whether the DT maps are exact rationals: Euler, or ZOH with a nilpotent ``A``
        (otherwise ``e^{hA}`` is enclosed in ball arithmetic, :meth:`ball_dt_blocks`)."""
        return self.discretization == "euler" or self.nilpotent

    def ball_dt_blocks(self, h: Fraction, prec: int = 192
                       ) -> tuple[flint.arb_mat, flint.arb_mat]:
        """Rigorous ball enclosures of ``(e^{hA}, Gamma(h) K)`` at ``h``: arb's matrix
        exponential of Van Loan's ``h [[A, B], [0, 0]]``, whose exponential is
        ``[[e^{hA}, Gamma(h)], [0, I]]`` (any ``A``).

        Examples
        --------
        >>> ag = Agent([[0, 1], [-1, 0]], [[0], [1]], [[1, 1]], discretization="zoh")
        >>> E, GK = ag.ball_dt_blocks(Fraction(1))
        >>> abs(float(E[0, 0].mid()) - 0.5403023058681398) < 1e-15, E[0, 0].rad() < 1e-40
        (True, True)
        """
        h = _bound(h)
        p, q = self.p, self.q
        hq = flint.fmpq(h.numerator, h.denominator)
        with flint.ctx.workprec(prec):
            M = flint.arb_mat(p + q, p + q)
            for i in range(p):
                for j in range(p):
                    v = self.A[i][j]
                    M[i, j] = flint.arb(flint.fmpq(v.numerator, v.denominator) * hq)
                for j in range(q):
                    v = self.B[i][j]
                    M[i, p + j] = flint.arb(flint.fmpq(v.numerator, v.denominator) * hq)
            X = M.exp()
            E = flint.arb_mat([[X[i, j] for j in range(p)] for i in range(p)])
            G = flint.arb_mat([[X[i, p + j] for j in range(q)] for i in range(p)])
            K = flint.arb_mat([[flint.arb(flint.fmpq(v.numerator, v.denominator)) for v in row]
                               for row in self.K])
            return E, G * K

    def _float_blocks(self, h: Fraction) -> tuple[np.ndarray, np.ndarray]:
        """``(e^{hA}, Gamma(h) K)`` in floating point (any ``A``; Van Loan, scipy)."""
        import scipy.linalg as sla  # noqa: PLC0415

        p, q, h = self.p, self.q, float(_bound(h))
        big = np.zeros((p + q, p + q))
        big[:p, :p] = [[float(v) for v in r] for r in self.A]
        big[:p, p:] = [[float(v) for v in r] for r in self.B]
        ex = sla.expm(h * big)
        return ex[:p, :p], ex[:p, p:] @ np.array([[float(v) for v in r] for r in self.K])

    def _zoh_blocks(self, h: Fraction) -> tuple[Matrix, Matrix]:
        """``(e^{hA}, Gamma(h) K)`` exactly (``A`` nilpotent)."""
        h = _bound(h)
        if not self.nilpotent:
            raise ArgumentError(
                "the sampled-data maps of a non-nilpotent A are not rational (e^{hA} is "
                "enclosed in ball arithmetic: lmicons.model.subspace.ball_dt_maps)")
        p = self.p
        E = [list(r) for r in _eye(p)]
        G = [[Fraction(0)] * p for _ in range(p)]      # int_0^h e^{tA} dt = sum h^(k+1) A^k/(k+1)!
        Ak = _eye(p)
        for k in range(p):
            ck = h ** k / math.factorial(k)
            gk = h ** (k + 1) / math.factorial(k + 1)
            for i in range(p):
                for j in range(p):
                    if k > 0:
                        E[i][j] += ck * Ak[i][j]
                    G[i][j] += gk * Ak[i][j]
            Ak = _mul(Ak, self.A)
        GK = _mul(_mul(tuple(tuple(r) for r in G), self.B), self.K)
        return tuple(tuple(r) for r in E), GK

    def _blocks(self, h: Fraction | None) -> tuple[Matrix, Matrix, Fraction]:
        """``(X, Y, scale)`` with the reduced generator ``(L (x) X - I (x) Y) * scale``."""
        if self.discretization == "zoh":
            h = _bound(h)
            E, GK = self._zoh_blocks(h)
            p = self.p
            Y = tuple(tuple(E[i][j] - Fraction(int(i == j)) for j in range(p)) for i in range(p))
            return GK, Y, 1 / h
        return self.BK, self.A, Fraction(1)

    def exact_generator(self, L: flint.fmpq_mat, h: Fraction | None = None) -> flint.fmpq_mat:
        """The exact reduced generator ``F`` of one graph from its ``Lrat`` (Euler:
        ``Lrat (x) B K - I (x) A``; ZOH at ``h``: ``G(h)``, with ``I - h G(h)`` the ZOH map).

        Examples
        --------
        >>> from lmicons.proofs.exact import fmpq_matrix
        >>> Agent.double_integrator(1, 2).exact_generator(fmpq_matrix([[1]])).tolist()
        [[0, -1], [1, 2]]
        """
        X, Y, scale = self._blocks(h)
        return _kron_exact(L, X, Y, scale)

    def generator(self, Lbar: np.ndarray, h: Fraction | None = None) -> np.ndarray:
        """The float reduced generator of one graph from its orthonormal ``Lbar`` (the same
        formula as :meth:`exact_generator`, in the basis ``Q (x) I_p``).

        Examples
        --------
        >>> Agent.double_integrator(1, 2).generator(np.array([[1.0]])).tolist()
        [[0.0, -1.0], [1.0, 2.0]]
        """
        k = Lbar.shape[0]
        if not self.exact:                 # ZOH, any A: floats of the same formula
            E, GK = self._float_blocks(h)
            return (np.kron(Lbar, GK) + np.kron(np.eye(k), np.eye(self.p) - E)) / float(h)
        X, Y, scale = self._blocks(h)
        Xf = np.array([[float(v) for v in r] for r in X])
        Yf = np.array([[float(v) for v in r] for r in Y])
        return (np.kron(Lbar, Xf) - np.kron(np.eye(k), Yf)) * float(scale)

    def full_generator(self, L: np.ndarray) -> np.ndarray:
        """The CT generator on the whole state: ``M = I_n (x) A - L (x) B K`` (``x' = M x``).

        Examples
        --------
        >>> Agent.double_integrator(1, 1).full_generator(np.array([[1.0, -1.0], [-1.0, 1.0]])
        ...                                             ).shape
        (4, 4)
        """
        Af = np.array([[float(v) for v in r] for r in self.A])
        BKf = np.array([[float(v) for v in r] for r in self.BK])
        return np.kron(np.eye(L.shape[0]), Af) - np.kron(L, BKf)

    def full_dt_map(self, L: np.ndarray, h: float) -> np.ndarray:
        """The DT map on the whole state at ``h``: ``I + h M`` (Euler) or
        ``I (x) e^{hA} - L (x) Gamma(h) K`` (ZOH; float, any ``A``).

        Examples
        --------
        >>> import numpy as np
        >>> L = np.array([[1.0, -1.0], [-1.0, 1.0]])
        >>> ag = Agent.double_integrator(1, 1, discretization="zoh")
        >>> bool(np.allclose(ag.full_dt_map(L, 0.0), np.eye(4)))
        True
        """
        n = L.shape[0]
        if self.discretization == "euler":
            return np.eye(n * self.p) + h * self.full_generator(L)
        import scipy.linalg as sla  # noqa: PLC0415

        p, q = self.p, self.q
        Af = np.array([[float(v) for v in r] for r in self.A])
        Bf = np.array([[float(v) for v in r] for r in self.B])
        Kf = np.array([[float(v) for v in r] for r in self.K])
        big = np.zeros((p + q, p + q))
        big[:p, :p], big[:p, p:] = Af, Bf
        ex = sla.expm(h * big)          # [[e^{hA}, Gamma(h)], [0, I]] (Van Loan)
        return np.kron(np.eye(n), ex[:p, :p]) - np.kron(L, ex[:p, p:] @ Kf)


def _bound(h: Fraction | None) -> Fraction:
    """The sampling period a ZOH map is taken at (the network's bound ``h``)."""
    if h is None:
        raise ArgumentError("a 'zoh' agent's maps depend on h: bind the network to its sampling "
                            "period first (GraphSet.at(h)); the API does this with the h of "
                            "the question")
    return to_level(h, "h")


def as_agent(value: Any, *, source: str = "agent") -> Agent | None:
    """An :class:`Agent` from what the API accepts: an Agent, None (the single integrator), a
    mapping (the file layout), or a preset string ``"single-integrator"``,
    ``"double-integrator:kp=1,kv=2"`` (optionally ``",zoh"``).

    Raises
    ------
    AgentError
        Anything else.

    Examples
    --------
    >>> as_agent("double-integrator:kp=1,kv=2") == Agent.double_integrator(1, 2)
    True
    >>> as_agent("double-integrator:kv=3,zoh").discretization
    'zoh'
    >>> as_agent("triple")
    Traceback (most recent call last):
    ...
    lmicons.errors.AgentError: agent: unknown preset 'triple' (single-integrator, double-integrator)
    """
    if value is None or isinstance(value, Agent):
        return value
    if isinstance(value, Mapping):
        return Agent.from_dict(value, source=source)
    if isinstance(value, str):
        head, _, rest = value.strip().partition(":")
        opts: dict[str, str] = {}
        disc = "euler"
        for part in filter(None, (s.strip() for s in rest.split(","))):
            if part in DISCRETIZATIONS:
                disc = part
                continue
            k, eq, v = part.partition("=")
            if not eq:
                raise AgentError(f"{source}: {part!r} in {value!r} is not key=value")
            opts[k.strip()] = v.strip()
        if head == "single-integrator" and not opts:
            return Agent.single_integrator() if disc == "euler" else Agent(
                [[0]], [[1]], [[1]], discretization=disc, name="single integrator")
        if head == "double-integrator":
            bad = sorted(set(opts) - {"kp", "kv"})
            if bad:
                raise AgentError(f"{source}: unknown gain(s) {', '.join(bad)} for "
                                 "double-integrator (kp, kv)")
            return Agent.double_integrator(opts.get("kp", "1"), opts.get("kv", "1"),
                                           discretization=disc)
        raise AgentError(f"{source}: unknown preset {head!r} (single-integrator, "
                         "double-integrator)")
    raise AgentError(f"{source}: expected an Agent, a preset string or a mapping with A, B, K, "
                     f"got {type(value).__name__}")
