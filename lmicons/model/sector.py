"""Sector-bounded couplings: the class of the paper's nonlinear protocol and its edge form.

The paper's last result (Corollary 1) is about the protocol

* CT: ``x_i' = sum_j a_ij f(x_j - x_i)``,
* DT: ``x_i+ = x_i + h sum_j a_ij f(x_j - x_i)``,

for every ``f`` that is odd, zero only at 0, and in the sector ``gamma1 z <= f(z) <= gamma2 z``
for ``z > 0`` (``0 < gamma1 <= gamma2``). This module holds

* :class:`Sector` - that class, as an exact value type (``Sector("1/2", 1)``);
* :class:`Coupling` - one concrete odd function in a sector, for simulation (built-ins:
  :meth:`Sector.tanh_coupling`, :meth:`Sector.saturation_coupling`, ...);
* :class:`EdgeForm` / :func:`edge_forms` - the *edge form* of each graph, the matrices the
  S-procedure LMI (:mod:`lmicons.solvers.sector_lmi`) and its exact check
  (:mod:`lmicons.proofs.sector`) are written in.

Edge form (docs/DESIGN.md section 10). For graph ``s`` list the unordered pairs ``e = {i, j}``,
``i < j`` (agents in ``nodes`` order), with ``a_ij + a_ji > 0``; ``z_e = x_j - x_i`` and
``w_e = f(z_e)``. Agent ``i`` receives ``a_ij f(x_j - x_i) = a_ij w_e`` and, because ``f`` is
odd, agent ``j`` receives ``a_ji f(x_i - x_j) = -a_ji w_e``. So with ``C`` (E x n, row ``e`` is
``(e_j - e_i)^T``) and ``H`` (n x E, column ``e`` is ``a_ij e_i - a_ji e_j``):
``z = C x``, CT ``x' = H w``, DT ``x+ = x + h H w``, and ``H C = -L`` (the linear ``f = id``).
One variable per pair uses the oddness of ``f``; for undirected graphs it is the note's form
(column ``a_ij (e_i - e_j)``), for a one-way edge ``j -> i`` the column is ``a_ij e_i``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import flint
import numpy as np

from ..errors import ArgumentError
from ..proofs.exact import fmpq_matrix, fraction_str, to_fraction
from .graphs import GraphSet
from .subspace import helmert_basis

__all__ = ["Sector", "Coupling", "COUPLINGS", "EdgeForm", "edge_forms", "closed_form_limit",
           "as_sector", "linear_text"]


def linear_text(gain: object) -> str:
    """``"z"``, ``"1/2 z"``: the linear coupling ``gain z`` as text.

    Examples
    --------
    >>> linear_text(1), linear_text(Fraction(1, 2))
    ('z', '1/2 z')
    """
    g = Fraction(gain)
    return "z" if g == 1 else f"{fraction_str(g)} z"


class _Required:
    """The default of a required argument, so that leaving it out is an ArgumentError."""

    def __repr__(self) -> str:
        return "<required>"


_REQUIRED = _Required()


@dataclass(frozen=True, init=False)
class Sector:
    """The class of couplings ``f``: odd, zero only at 0, ``gamma1 z <= f(z) <= gamma2 z`` for
    ``z > 0``.

    Parameters
    ----------
    gamma1, gamma2 : float, int, str or Fraction
        Read exactly (``"0.5"`` and ``0.5`` are 1/2); ``0 < gamma1 <= gamma2``, finite.
        ``gamma1 == gamma2`` is the linear protocol with gain ``gamma1``.

    Raises
    ------
    ArgumentError
        Not numbers, not finite, ``gamma1 <= 0`` or ``gamma1 > gamma2``, or not both given:
        ``Sector(g)`` is an error, not a shorthand (the linear coupling ``f(z) = g z`` is
        ``Sector(g, g)``, ``sector=(g, g)`` or ``"g,g"``, as everywhere else).

    Examples
    --------
    >>> s = Sector("0.5", 1)
    >>> s, s.gamma1, s.is_linear
    (Sector(gamma1=Fraction(1, 2), gamma2=Fraction(1, 1)), Fraction(1, 2), False)
    >>> str(s), Sector.parse("1/2,1") == s
    ('[1/2, 1]', True)
    >>> Sector(1, "1/2")
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: sector: need 0 < gamma1 <= gamma2, got gamma1 = 1, gamma2 = 1/2
    >>> Sector(1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: sector: expected Sector(gamma1, gamma2), two numbers ...

    Notes
    -----
    Every linear ``f(z) = gamma z`` with ``gamma1 <= gamma <= gamma2`` belongs to the class,
    so a claim "for every f in the sector" implies the linear claims at those gains (this is
    how lmicons disproves). Together with the sector, oddness gives
    ``(f(z) - gamma1 z)(gamma2 z - f(z)) >= 0`` for every real ``z``: the constraint of the
    S-procedure.
    """

    gamma1: Fraction
    gamma2: Fraction

    def __init__(self, gamma1: object = _REQUIRED, gamma2: object = _REQUIRED) -> None:
        if gamma1 is _REQUIRED or gamma2 is _REQUIRED:
            given = ", ".join(f"{k} = {v!r}" for k, v in (("gamma1", gamma1),
                                                          ("gamma2", gamma2))
                              if v is not _REQUIRED) or "nothing"
            raise ArgumentError(f"sector: expected Sector(gamma1, gamma2), two numbers with "
                                f"0 < gamma1 <= gamma2 (the linear coupling f(z) = g z is "
                                f"Sector(g, g)), got {given}")
        g1 = to_fraction(gamma1, "sector: gamma1")
        g2 = to_fraction(gamma2, "sector: gamma2")
        if not (0 < g1 <= g2):
            raise ArgumentError(f"sector: need 0 < gamma1 <= gamma2, got gamma1 = "
                                f"{fraction_str(g1)}, gamma2 = {fraction_str(g2)}")
        for name, g in (("gamma1", g1), ("gamma2", g2)):
            try:
                gf = float(g)
            except OverflowError:
                gf = math.inf
            if not (0.0 < gf < math.inf):
                e = math.log10(g.numerator) - math.log10(g.denominator)
                raise ArgumentError(f"sector: {name} = about 10^{e:.0f} is out of "
                                    "floating-point range")
        object.__setattr__(self, "gamma1", g1)
        object.__setattr__(self, "gamma2", g2)

    # -------------------------------------------------------------- constructors
    @classmethod
    def parse(cls, text: str) -> Sector:
        """A sector from ``"G1,G2"`` (as on the command line: ``--sector 0.5,1``).

        Raises
        ------
        ArgumentError
            Not two comma-separated numbers, or an invalid sector.

        Examples
        --------
        >>> Sector.parse("0.5, 1")
        Sector(gamma1=Fraction(1, 2), gamma2=Fraction(1, 1))
        >>> Sector.parse("0.5")
        Traceback (most recent call last):
        ...
        lmicons.errors.ArgumentError: sector: expected two numbers G1,G2 (e.g. 0.5,1), got '0.5'
        """
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) != 2 or not all(parts):
            raise ArgumentError(f"sector: expected two numbers G1,G2 (e.g. 0.5,1), got {text!r}")
        return cls(parts[0], parts[1])

    # -------------------------------------------------------------- views
    @property
    def is_linear(self) -> bool:
        """``gamma1 == gamma2``: the class holds the one linear coupling ``gamma1 z``."""
        return self.gamma1 == self.gamma2

    @property
    def product(self) -> Fraction:
        """``gamma1 gamma2`` (a coefficient of the S-procedure)."""
        return self.gamma1 * self.gamma2

    @property
    def mean(self) -> Fraction:
        """``(gamma1 + gamma2) / 2`` (a coefficient of the S-procedure)."""
        return (self.gamma1 + self.gamma2) / 2

    def contains(self, other: Sector) -> bool:
        """Whether every coupling of ``other`` is also in this sector.

        Examples
        --------
        >>> Sector(0.5, 1).contains(Sector(0.6, 0.9)), Sector(0.5, 1).contains(Sector(0.4, 1))
        (True, False)
        """
        return self.gamma1 <= other.gamma1 and other.gamma2 <= self.gamma2

    def to_dict(self) -> dict[str, str]:
        """``{"gamma1": "1/2", "gamma2": "1"}`` (exact strings)."""
        return {"gamma1": fraction_str(self.gamma1), "gamma2": fraction_str(self.gamma2)}

    def __str__(self) -> str:
        return f"[{fraction_str(self.gamma1)}, {fraction_str(self.gamma2)}]"

    def describe(self) -> str:
        """The class in words (for claims and reports)."""
        if self.is_linear:
            return f"the linear coupling f(z) = {linear_text(self.gamma1)}"
        return (f"every odd f with f(z) = 0 only at z = 0 and {linear_text(self.gamma1)} <= "
                f"f(z) <= {linear_text(self.gamma2)} for z > 0")

    # -------------------------------------------------------------- built-in couplings
    def coupling(self, name: str) -> Coupling:
        """A built-in coupling of this sector by name (see :data:`COUPLINGS`).

        Raises
        ------
        ArgumentError
            Unknown name (the valid names are listed).

        Examples
        --------
        >>> f = Sector(0.5, 1).coupling("tanh")
        >>> f.name, round(float(f(np.array([1.0]))[0]), 6)
        ('tanh', 0.880797)
        """
        make = COUPLINGS.get(str(name).strip().lower())
        if make is None:
            raise ArgumentError(f"unknown coupling {name!r}; built-in couplings: "
                                f"{', '.join(COUPLINGS)}")
        return make(self)

    def tanh_coupling(self) -> Coupling:
        """``f(z) = gamma1 z + (gamma2 - gamma1) tanh(z)`` (slope ``gamma2`` at 0, tends to
        ``gamma1`` for large ``|z|``)."""
        g1, d = float(self.gamma1), float(self.gamma2 - self.gamma1)
        return Coupling("tanh", self, lambda z: g1 * z + d * np.tanh(z),
                        f"{fraction_str(self.gamma1)} z + {fraction_str(self.gamma2 - self.gamma1)}"
                        " tanh(z)")

    def saturation_coupling(self) -> Coupling:
        """``f(z) = gamma1 z + (gamma2 - gamma1) clip(z, -1, 1)`` (gain ``gamma2`` on
        ``|z| <= 1``, then the slope drops to ``gamma1``; not differentiable at ``|z| = 1``)."""
        g1, d = float(self.gamma1), float(self.gamma2 - self.gamma1)
        return Coupling("sat", self, lambda z: g1 * z + d * np.clip(z, -1.0, 1.0),
                        f"{fraction_str(self.gamma1)} z + {fraction_str(self.gamma2 - self.gamma1)}"
                        " sat(z)")

    def rational_coupling(self) -> Coupling:
        """``f(z) = gamma1 z + (gamma2 - gamma1) z / (1 + z^2)`` (cubic near 0:
        ``gamma2 z - (gamma2 - gamma1) z^3 + ...``)."""
        g1, d = float(self.gamma1), float(self.gamma2 - self.gamma1)
        return Coupling("rational", self, lambda z: g1 * z + d * z / (1.0 + z * z),
                        f"{fraction_str(self.gamma1)} z + {fraction_str(self.gamma2 - self.gamma1)}"
                        " z / (1 + z^2)")

    def wavy_coupling(self) -> Coupling:
        """``f(z) = z (gamma1 + (gamma2 - gamma1) (1 + cos(3 z)) / 2)``: the gain ``f(z)/z``
        oscillates between ``gamma1`` and ``gamma2`` (touching both ends of the sector)."""
        g1, d = float(self.gamma1), float(self.gamma2 - self.gamma1)
        a, b = fraction_str(self.gamma1), fraction_str(self.gamma2 - self.gamma1)
        return Coupling("wavy", self, lambda z: z * (g1 + d * 0.5 * (1.0 + np.cos(3.0 * z))),
                        f"z ({a} + {b} (1 + cos 3z) / 2)")

    def linear_coupling(self, gamma: object | None = None) -> Coupling:
        """``f(z) = gamma z`` for a gain in the sector (default ``gamma2``, the worst one for
        the DT modes).

        Raises
        ------
        ArgumentError
            ``gamma`` outside ``[gamma1, gamma2]``.
        """
        g = self.gamma2 if gamma is None else to_fraction(gamma, "gamma")
        if not self.gamma1 <= g <= self.gamma2:
            raise ArgumentError(f"gain {fraction_str(g)} is outside the sector {self}")
        gf = float(g)
        return Coupling(f"linear {fraction_str(g)}", self, lambda z: gf * z,
                        f"{fraction_str(g)} z")


#: Built-in couplings by name: ``name -> (Sector -> Coupling)``.
COUPLINGS: dict[str, Callable[[Sector], Coupling]] = {
    "tanh": Sector.tanh_coupling,
    "sat": Sector.saturation_coupling,
    "rational": Sector.rational_coupling,
    "wavy": Sector.wavy_coupling,
    "lower": lambda s: s.linear_coupling(s.gamma1),
    "upper": lambda s: s.linear_coupling(s.gamma2),
}


@dataclass(frozen=True)
class Coupling:
    """One odd coupling function in a sector (vectorized over numpy arrays).

    Attributes
    ----------
    name : str
    sector : Sector
        A sector it lies in.
    function : callable
        ``numpy.ndarray -> numpy.ndarray``, elementwise.
    formula : str
        For reports and plot titles.

    Examples
    --------
    >>> f = Sector(0.5, 1).saturation_coupling()
    >>> f(np.array([-2.0, 0.5, 2.0])).tolist()
    [-1.5, 0.5, 1.5]
    """

    name: str
    sector: Sector
    function: Callable[[np.ndarray], np.ndarray] = field(repr=False, compare=False)
    formula: str = ""

    def __call__(self, z: np.ndarray) -> np.ndarray:
        return self.function(z)


def as_sector(sector: object) -> Sector:
    """A :class:`Sector` from a Sector, a pair ``(gamma1, gamma2)`` or a string ``"G1,G2"``.

    Raises
    ------
    ArgumentError
        Anything else, or an invalid sector.

    Examples
    --------
    >>> as_sector((0.5, 1)) == as_sector("0.5,1") == Sector("1/2", 1)
    True
    """
    if isinstance(sector, Sector):
        return sector
    if isinstance(sector, str):
        return Sector.parse(sector)
    if isinstance(sector, (tuple, list)) and len(sector) == 2:
        return Sector(sector[0], sector[1])
    raise ArgumentError(f"sector must be a Sector, a pair (gamma1, gamma2) or 'G1,G2', got "
                        f"{sector!r}")


# ---------------------------------------------------------------------------- edge form
@dataclass(frozen=True, eq=False)
class EdgeForm:
    """The edge form of one graph (see the module docstring).

    Attributes
    ----------
    graph : str
    pairs : tuple of (int, int)
        Agent indices ``(i, j)``, ``i < j``, with ``a_ij + a_ji > 0``, in lexicographic
        order: edge ``e`` has ``z_e = x_j - x_i``.
    weights : tuple of (Fraction, Fraction)
        ``(a_ij, a_ji)`` per pair.
    n : int

    Examples
    --------
    >>> ef = edge_forms(GraphSet.example("path-3"))[0]
    >>> ef.pairs, ef.E
    (((0, 1), (1, 2)), 2)
    >>> bool(np.allclose(ef.H() @ ef.C(), -GraphSet.example("path-3").laplacians[0]))
    True
    """

    graph: str
    pairs: tuple[tuple[int, int], ...]
    weights: tuple[tuple[Fraction, Fraction], ...]
    n: int

    @property
    def E(self) -> int:
        """Number of edge variables."""
        return len(self.pairs)

    def C(self) -> np.ndarray:
        """``C`` (E x n): ``z = C x``."""
        C = np.zeros((self.E, self.n))
        for e, (i, j) in enumerate(self.pairs):
            C[e, j], C[e, i] = 1.0, -1.0
        return C

    def H(self) -> np.ndarray:
        """``H`` (n x E): CT ``x' = H w``."""
        H = np.zeros((self.n, self.E))
        for e, ((i, j), (aij, aji)) in enumerate(zip(self.pairs, self.weights, strict=True)):
            H[i, e], H[j, e] = float(aij), -float(aji)
        return H

    def orthonormal(self) -> tuple[np.ndarray, np.ndarray]:
        """``(Cq, QH) = (C Q^T, Q H)`` in the orthonormal (Helmert) basis ``y = Q x``."""
        Q = helmert_basis(self.n)
        return self.C() @ Q.T, Q @ self.H()

    def rational(self) -> tuple[flint.fmpq_mat, flint.fmpq_mat]:
        """``(Cr, Hr)`` exactly, in the basis ``y_i = x_i - x_n``: ``z = Cr y`` (``Cr`` is
        ``C`` without its last column, as ``C 1 = 0``) and ``y' = Hr w`` (``Hr = E H``: row
        ``i`` is ``H_i - H_n``)."""
        k = self.n - 1
        Cr = [[Fraction(0)] * k for _ in range(self.E)]
        Hf = [[Fraction(0)] * self.E for _ in range(self.n)]
        for e, ((i, j), (aij, aji)) in enumerate(zip(self.pairs, self.weights, strict=True)):
            if j < k:
                Cr[e][j] = Fraction(1)
            if i < k:
                Cr[e][i] = Fraction(-1)
            Hf[i][e] = aij
            Hf[j][e] = -aji
        Hr = [[Hf[r][e] - Hf[self.n - 1][e] for e in range(self.E)] for r in range(k)]
        return (fmpq_matrix(Cr) if self.E else flint.fmpq_mat(0, k),
                fmpq_matrix(Hr) if self.E else flint.fmpq_mat(k, 0))

    def pair_labels(self, nodes: tuple[str, ...]) -> list[tuple[str, str]]:
        """The pairs as agent labels ``(node_i, node_j)``."""
        return [(nodes[i], nodes[j]) for i, j in self.pairs]


def edge_forms(gs: GraphSet) -> tuple[EdgeForm, ...]:
    """The edge form of every graph of ``gs`` (cached on ``gs``).

    Parameters
    ----------
    gs : GraphSet

    Returns
    -------
    tuple of EdgeForm
        In ``gs.graph_names`` order.

    Examples
    --------
    >>> [ef.E for ef in edge_forms(GraphSet.example("paper-example-1"))]   # 6 arcs, 5 pairs
    [5]
    """
    if "edge_forms" not in gs._cache:
        out = []
        for name, A in zip(gs.graph_names, gs.adjacency, strict=True):
            pairs, weights = [], []
            for i in range(gs.n):
                for j in range(i + 1, gs.n):
                    if A[i][j] > 0 or A[j][i] > 0:
                        pairs.append((i, j))
                        weights.append((A[i][j], A[j][i]))
            out.append(EdgeForm(name, tuple(pairs), tuple(weights), gs.n))
        gs._cache["edge_forms"] = tuple(out)
    return gs._cache["edge_forms"]


def closed_form_limit(gs: GraphSet, sector: Sector) -> float | None:
    """``min_s 2 / (gamma2 lambda_n(L_s))`` for undirected sets with connected graphs (the
    exact limit of ``h`` for the sector class), None otherwise (floating point).

    Examples
    --------
    >>> round(closed_form_limit(GraphSet.example("path-3"), Sector(0.5, 1)), 12)   # 2/3
    0.666666666667
    >>> closed_form_limit(GraphSet.example("paper-example-1"), Sector(0.5, 1)) is None
    True
    """
    if not gs.undirected or not gs.has_spanning_trees:
        return None
    lam_n = max(float(np.linalg.eigvalsh(L)[-1]) for L in gs.laplacians)
    return 2.0 / (float(sector.gamma2) * lam_n)
