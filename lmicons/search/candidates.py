"""Lyapunov candidates that need no SDP, and the level a given ``P`` certifies.

* :func:`cheap_candidates` - ``P = I`` (optimal for undirected sets); for one digraph the
  eigenvector and the commuting constructions; for every commuting set the exact Stein chain
  of :mod:`lmicons.proofs.commuting`.
* :func:`own_h`, :func:`own_rates` - the largest ``h`` (the best rates) a ``P`` certifies, by
  generalized symmetric eigenproblems (docs/DESIGN.md section 4): the "jump" of the searches.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..model.graphs import GraphSet
from ..model.subspace import (
    ct_modes_converge,
    identity_rational,
    orth_to_rational,
    orthonormal_reduced,
    rational_to_orth,
)
from ..proofs.commuting import MAX_EXACT_SIZE, commuting_cqlf, is_commuting
from ..proofs.exact import dyadic_symmetric_matrix, round_down
from ..solvers.lmi import lyapunov_terms

__all__ = ["Candidate", "cheap_candidates", "commuting_levels", "own_h", "own_rates"]


@dataclass(frozen=True)
class Candidate:
    """A proposed Lyapunov matrix.

    Attributes
    ----------
    label : str
        Where it came from (``"P = I"``, ``"SDP"``, ...).
    P : numpy.ndarray
        Orthonormal basis, symmetric, ``trace P = n - 1``.
    exact : tuple or None
        The same ``P`` in the rational basis when it is known exactly (``P = I`` is
        ``I - J/n``); otherwise it is rounded to 52 bits for the exact check.
    claim_h : Fraction or None
        An ``h`` at which the exact ``P`` was constructed to hold (the commuting
        construction): the search proves it there first, whatever floating point says of an
        ill-conditioned ``P``.
    level : float or None
        The level of the solve that proposed it (None for a candidate that needs no solve):
        the solver found a certificate there, so its rounding is tried there too.
    data : object or None
        What else a family's candidate carries besides ``P`` (the multipliers of an
        S-procedure solve, the Gram matrices of an SOS solve).

    Examples
    --------
    >>> c = cheap_candidates(GraphSet.example("path-3"))[0]
    >>> c.label, c.P.tolist()
    ('P = I', [[1.0, 0.0], [0.0, 1.0]])
    >>> c.rational()                       # exact, in the basis y_i = x_i - x_n
    [[Fraction(2, 3), Fraction(-1, 3)], [Fraction(-1, 3), Fraction(2, 3)]]
    """

    label: str
    P: np.ndarray
    exact: tuple[tuple[Fraction, ...], ...] | None = None
    claim_h: Fraction | None = None
    level: float | None = field(default=None, compare=False)
    data: Any = field(default=None, repr=False, compare=False)

    def rational(self, p: Any = 1) -> list[list[Fraction]]:
        """``P`` in the rational basis ``y_i = x_i - x_n``, exactly symmetric.

        Parameters
        ----------
        p : GraphSet or int
            The graph set of the family (its basis: :func:`lmicons.model.subspace.basis_matrix`),
            or the states per agent of an undelayed family.

        Returns
        -------
        list of list of Fraction
            The exact form when known, else ``M^T P M`` rounded to 52 significant bits.

        Examples
        --------
        >>> [round(float(v), 12) for v in Candidate("P = I", np.eye(2)).rational()[0]]
        [0.666666666667, -0.333333333333]
        """
        if self.exact is not None:
            return [list(r) for r in self.exact]
        return dyadic_symmetric_matrix(orth_to_rational(self.P, p), bits=52)


def _normalized(P: np.ndarray) -> np.ndarray:
    P = 0.5 * (P + P.T)
    return P * (P.shape[0] / np.trace(P))


def cheap_candidates(gs: GraphSet, h: float | Sequence[float] | None = None
                     ) -> list[Candidate]:
    """Lyapunov candidates that need no SDP.

    Parameters
    ----------
    gs : GraphSet
    h : float or sequence of floats, optional
        Sampling period(s) for the commuting construction (one digraph only).

    Returns
    -------
    list of Candidate
        ``P = I``; for one digraph also the eigenvector construction (when ``Lbar`` is
        diagonalizable with a well-conditioned basis) and the commuting construction.

    Examples
    --------
    >>> for c in cheap_candidates(GraphSet.example("paper-example-1"), h=0.4):
    ...     print(c.label)
    P = I
    exact Stein chain (commuting set) at h = 0.4
    P = (V V*)^-1 (eigenvectors)
    commuting construction (lyap, dlyap)

    Notes
    -----
    Commuting construction: ``P1`` solves ``Lbar^T P1 + P1 Lbar = I`` and ``P`` solves
    ``A^T P A - P + P1 = 0`` with ``A = I - h Lbar``; since ``A`` commutes with ``Lbar``,
    ``P = sum_k (A^T)^k P1 A^k`` satisfies both LMIs (paper Theorem 2). O(n^3). For every
    commuting set (one graph, weighted copies of one graph, ...) up to
    :data:`lmicons.proofs.commuting.MAX_EXACT_SIZE` + 1 agents the Stein equations of the
    Narendra-Balakrishnan construction are also solved exactly
    (:func:`lmicons.proofs.commuting.commuting_cqlf`), which survives Jordan blocks.
    """
    k = gs.dim
    ident = tuple(tuple(r) for r in identity_rational(gs))
    out = [Candidate("P = I", np.eye(k), ident)]
    hs_all = [] if h is None else [h] if isinstance(h, (int, float, Fraction)) else list(h)
    if ct_modes_converge(gs) and is_commuting(gs) and gs.dim <= MAX_EXACT_SIZE:
        for hv in sorted(hs_all, reverse=True)[:2]:   # exact solves: the top levels only
            hq = hv if isinstance(hv, Fraction) else round_down(float(hv))
            if not hq > 0:
                continue
            P_ex = commuting_cqlf(gs, hq)
            if P_ex is None:
                continue
            Pf = rational_to_orth(np.array([[float(v) for v in r] for r in P_ex]), gs)
            if not np.all(np.isfinite(Pf)) or not np.trace(Pf) > 0:
                continue
            out.append(Candidate(f"exact Stein chain (commuting set) at h = {float(hq):.10g}",
                                 _normalized(Pf), tuple(tuple(r) for r in P_ex), hq))
    if gs.m != 1 or not ct_modes_converge(gs):
        return out
    Lb = orthonormal_reduced(gs)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            _, V = np.linalg.eig(Lb)
            if np.linalg.cond(V) < 1e8:
                Vi = np.linalg.inv(V)
                P = (Vi.conj().T @ Vi).real
                if np.all(np.isfinite(P)):
                    out.append(Candidate("P = (V V*)^-1 (eigenvectors)", _normalized(P)))
        except np.linalg.LinAlgError:
            pass
        hs = [float(x) for x in hs_all]
        if any(hv > 0 for hv in hs):
            # python-control (and the matplotlib it imports) only when a digraph needs it:
            # about 3 s of every command's start-up otherwise
            import control  # noqa: PLC0415
        for hv in hs:
            if not hv > 0:
                continue
            try:
                P1 = control.lyap(-Lb.T, np.eye(k))
                A = np.eye(k) - hv * Lb
                P = control.dlyap(A.T, _normalized(P1))
                if np.all(np.isfinite(P)):
                    label = "commuting construction (lyap, dlyap)"
                    if len(hs) > 1:
                        label += f" at h = {hv:.6g}"
                    out.append(Candidate(label, _normalized(P)))
            except Exception:  # noqa: BLE001 - a failed Lyapunov solve just gives no candidate
                pass
    return out


# ---------------------------------------------------------------------------- own levels
def _pd(P: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(P)
        return True
    except np.linalg.LinAlgError:
        return False


def _gev_min(F: np.ndarray, G: np.ndarray) -> float:
    """lambda_min(F, G) for symmetric F and G > 0; -inf if G is not numerically > 0."""
    try:
        w = sla.eigh(0.5 * (F + F.T), 0.5 * (G + G.T), eigvals_only=True, subset_by_index=[0, 0])
    except (np.linalg.LinAlgError, ValueError):
        return -math.inf
    v = float(w[0])
    return v if math.isfinite(v) else -math.inf


def own_h(P: np.ndarray, lbars: list[np.ndarray]) -> float:
    """The largest ``h`` a given ``P`` certifies (rate 0): ``min_s lambda_min(F_s, G_s)``.

    ``F_s = Lbar_s^T P + P Lbar_s``, ``G_s = Lbar_s^T P Lbar_s``; ``P`` certifies every
    ``h < own_h``. Returns ``-inf`` (or a value <= 0) when ``P`` certifies nothing.

    Parameters
    ----------
    P : numpy.ndarray
        Symmetric candidate in the orthonormal basis.
    lbars : list of numpy.ndarray
        Reduced generators ``Lbar_s`` (orthonormal basis).

    Returns
    -------
    float
        The floating-point level; ``-inf`` when ``P`` is not numerically positive definite
        (Cholesky fails) or some ``G_s`` is not.

    Examples
    --------
    >>> lbars = list(orthonormal_reduced(GraphSet.example("path-3")))
    >>> round(own_h(np.eye(2), lbars), 12)       # 2 / lambda_max
    0.666666666667
    """
    if not _pd(P):
        return -math.inf
    return min(_gev_min(*lyapunov_terms(L, P)) for L in lbars)


def own_rates(P: np.ndarray, lbars: list[np.ndarray], h: float) -> tuple[float, float]:
    """The rates ``(rho_c, kappa)`` a given ``P`` certifies at ``h`` (as suprema/infima).

    ``rho_P = min_s lambda_min(F_s, 2P)`` and ``kappa_P = max_s lambda_max(A_s^T P A_s, P)``.

    Parameters
    ----------
    P : numpy.ndarray
        Symmetric candidate in the orthonormal basis.
    lbars : list of numpy.ndarray
        Reduced generators ``Lbar_s`` (orthonormal basis).
    h : float
        Sampling period.

    Returns
    -------
    (float, float)
        ``(rho_P, kappa_P)`` in floating point; ``(-inf, inf)`` when ``P`` is not
        numerically positive definite.

    Examples
    --------
    >>> lbars = list(orthonormal_reduced(GraphSet.example("path-3")))
    >>> [round(x, 12) for x in own_rates(np.eye(2), lbars, 0.6)]
    [1.0, 0.64]
    """
    if not _pd(P):
        return -math.inf, math.inf
    terms = [lyapunov_terms(L, P) for L in lbars]
    rho = min(_gev_min(F, 2 * P) for F, _ in terms)
    # A^T P A = P - h F + h^2 G with A = I - h Lbar
    kap = -min(_gev_min(-(P - h * F + h * h * G), P) for F, G in terms)
    return rho, kap


def commuting_levels(h_nec: float, rtol: float) -> list[float]:
    """The levels at which :func:`cheap_candidates` tries the commuting constructions for
    ``max_certified_h``: just below ``h_nec`` and, since the floating-point construction
    degenerates near ``h_nec`` for Jordan blocks, a few levels further down.

    Examples
    --------
    >>> [round(x, 6) for x in commuting_levels(1.0, 1e-3)]
    [0.99975, 0.9995, 0.999, 0.99]
    """
    return sorted({h_nec * (1 - f) for f in (0.25 * rtol, 0.5 * rtol, 1e-4, 1e-3, 1e-2)
                   if f >= 0.25 * rtol}, reverse=True)
