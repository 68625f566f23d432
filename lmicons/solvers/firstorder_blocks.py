"""The pieces of the first-order solver: the smoothed minimum eigenvalue and normalized blocks.

:class:`_Smoother` is the soft minimum of the eigenvalues of a list of symmetric matrices
(with the weights that make its gradient), using partial eigendecompositions for large
matrices; :class:`_Block` one normalized LMI block ``C^{-1} (a P + F - g G) C^{-T}`` with its
adjoint. The CQLF solver (:mod:`lmicons.solvers.firstorder`), its dual search
(:mod:`lmicons.solvers.firstorder_dual`) and the path-complete solver
(:mod:`lmicons.solvers.pcfirstorder`) build on these (internal).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .lmi import _sym

__all__ = ["_Smoother", "_Block", "_block", "_low_eigh", "_sym_stack"]


# ---------------------------------------------------------------------------- linear algebra
def _sym_stack(X: np.ndarray) -> np.ndarray:
    """The symmetric part in the last two axes (a matrix, or a stack of pieces)."""
    return 0.5 * (X + np.swapaxes(X, -1, -2))


def _low_eigh(X: np.ndarray, r: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``r`` smallest eigenpairs of a symmetric matrix (all of them for small sizes)."""
    n = X.shape[0]
    if n <= 120 or r >= n // 2:
        w, U = np.linalg.eigh(X)
        return w[:r], U[:, :r]
    w, U = sla.eigh(X, subset_by_index=[0, r - 1], driver="evr", check_finite=False)
    return w, U


class _Smoother:
    """Soft minimum of the eigenvalues of a list of symmetric matrices, with its weights.

    Keeps, per matrix, how many of its lowest eigenpairs carried weight last time, so that
    large matrices need only a partial eigendecomposition."""

    def __init__(self, count: int, size: int) -> None:
        self.rank = [min(size, 8)] * count
        self.size = size

    def __call__(self, Xs: Sequence[np.ndarray], mu: float
                 ) -> tuple[float, float, list[tuple[np.ndarray, np.ndarray]]]:
        """Return ``(min eigenvalue, smoothed min, [(U_i, w_i)])`` with ``sum w = 1``: the
        smoothing weights ``W_i = U_i diag(w_i) U_i^T``."""
        pairs = [_low_eigh(X, self.rank[i]) for i, X in enumerate(Xs)]
        lo = min(float(w[0]) for w, _ in pairs)
        cut = lo + 36.0 * mu
        out = []
        total = 0.0
        for i, (w, U) in enumerate(pairs):
            # a partial decomposition must reach past the cut (else the weights are short)
            while len(w) < self.size and w[-1] < cut:
                w, U = _low_eigh(Xs[i], min(self.size, 2 * len(w)))
            keep = w < cut
            e = np.exp(-(w[keep] - lo) / mu)
            total += float(e.sum())
            out.append((U[:, keep], e))
            n_keep = int(keep.sum())
            self.rank[i] = min(self.size, max(8, n_keep + 8, int(1.25 * n_keep)))
        smooth = lo - mu * math.log(total)
        return lo, smooth, [(U, e / total) for U, e in out]


# ---------------------------------------------------------------------------- the primal
@dataclass
class _Block:
    """One normalized LMI block ``X = C^{-1} M(P) C^{-T}`` with ``M(P) = a P + F - g G``
    (``F = L^T P + P L``, ``G = L^T P L``; ``b = 0`` drops ``F`` and ``G``) and
    ``N = C C^T`` the normalizer."""

    L: np.ndarray | None
    a: float
    g: float
    Ci: np.ndarray          # C^{-1}
    K: np.ndarray | None    # L C^{-T}

    def forward(self, P: np.ndarray) -> np.ndarray:
        PCt = P @ self.Ci.T
        X = self.a * (self.Ci @ PCt) if self.a else np.zeros_like(P)
        if self.K is not None:
            Y = self.K.T @ PCt
            X = X + Y + Y.T
            if self.g:
                X = X - self.g * (self.K.T @ (P @ self.K))
        return _sym(X)

    def adjoint(self, U: np.ndarray, w: np.ndarray) -> np.ndarray:
        """``M^*(C^{-T} W C^{-1})`` for ``W = U diag(w) U^T``."""
        V = self.Ci.T @ U                     # C^{-T} U
        Vw = V * w
        out = self.a * (Vw @ V.T) if self.a else 0.0
        if self.K is not None:
            KU = self.K @ U                   # L C^{-T} U
            LW = KU * w @ V.T                 # L W'
            out = out + LW + LW.T
            if self.g:
                out = out - self.g * ((KU * w) @ KU.T)
        return out

    def accumulate(self, grad: np.ndarray, U: np.ndarray, w: np.ndarray) -> None:
        """Add the block's gradient contribution (:meth:`adjoint`) to ``grad`` in place
        (blocks over several matrices, :mod:`lmicons.solvers.pcfirstorder`, add to their slices)."""
        grad += self.adjoint(U, w)


def _block(k: int, L: np.ndarray | None, a: float, g: float, N: np.ndarray | None) -> _Block:
    Ci = np.eye(k)
    if N is not None:
        try:
            C = np.linalg.cholesky(_sym(N))
            Ci = sla.solve_triangular(C, np.eye(k), lower=True)
        except np.linalg.LinAlgError:
            Ci = np.eye(k) / math.sqrt(max(float(np.linalg.norm(N, 2)), 1e-300))
    K = None if L is None else L @ Ci.T
    return _Block(L, a, g, Ci, K)
