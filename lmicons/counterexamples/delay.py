"""Counterexamples to CT consensus with a delay: one mode held forever (issue 26).

* :func:`mode_limits` - the exact limit of every CT mode alone (rigorous enclosures,
  :func:`lmicons.proofs.delay_root.mode_limit`);
* :func:`mode_counterexample` - a proved counterexample of one mode at ``tau``: the kernel of
  ``Lrat_g`` (no spanning tree), or a root of ``s + mu e^{-s tau}`` in ``Re s > 0`` proposed by
  the Lambert W function (``s = W_k(-mu tau) / tau``, branches ``-3..3``; the principal branch
  holds the rightmost root) and enclosed by :func:`lmicons.proofs.delay_root.krawczyk_root`;
* :func:`find_delay_counterexample` - the mode with the fastest proved growth.

Floating point only proposes; every returned counterexample has passed its check.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from scipy.special import lambertw

from ..delayresults import ModeLimit
from ..model.graphs import GraphSet
from ..model.subspace import eigenvalue_enclosures, rational_reduced
from ..proofs.delay_root import DelayCounterexample, mode_limit
from ..proofs.exact import to_fraction
from ..proofs.jsonio import now

__all__ = ["find_delay_counterexample", "mode_counterexample", "mode_limits"]


def mode_limits(gs: GraphSet, structure: str) -> tuple[ModeLimit, ...]:
    """The exact delay limit of every mode alone (see :class:`lmicons.delayresults.ModeLimit`).

    Examples
    --------
    >>> [round(m.tau_star, 10) for m in mode_limits(GraphSet.example("path-3"), "relative")]
    [0.5235987756]
    >>> mode_limits(GraphSet.example("path-3"), "neighbours")[0].tau_star
    inf
    """
    out = []
    for s, g in enumerate(gs.graph_names):
        singular = rational_reduced(gs)[s].det() == 0
        if singular:
            out.append(ModeLimit(g, 0.0))
        elif structure == "neighbours":
            out.append(ModeLimit(g, math.inf))
        else:
            enc = mode_limit(gs, s)
            if enc is None:      # no rigorous enclosure (size gate): a float estimate only
                out.append(ModeLimit(g, _float_mode_limit(gs, s)))
            else:
                lo, hi = enc
                out.append(ModeLimit(g, float(lo + hi) / 2, lo, hi))
    return tuple(out)


def _float_mode_limit(gs: GraphSet, s: int) -> float:
    """``min_i (pi/2 - |arg mu_i|) / |mu_i|`` in floating point (no enclosure: a guide for
    the search, never a claim)."""
    L = rational_reduced(gs)[s]
    k = L.nrows()
    mu = np.linalg.eigvals(np.array([float(v) for v in L.entries()]).reshape(k, k))
    return float(np.min((math.pi / 2 - np.abs(np.angle(mu))) / np.abs(mu)))


def _dec(x: float) -> Fraction:
    """The short decimal a float prints as, exactly."""
    return to_fraction(repr(float(x)))


def _root_candidates(mu: complex, tau: float) -> list[complex]:
    """Roots of ``s + mu e^{-s tau}`` from the Lambert W branches, rightmost first."""
    roots = []
    for k in range(-3, 4):
        w = complex(lambertw(-mu * tau, k))
        s = w / tau
        # two Newton steps in floating point
        for _ in range(2):
            e = np.exp(-s * tau)
            f, df = s + mu * e, 1 - tau * mu * e
            if df == 0:
                break
            s = s - f / df
        if np.isfinite(s):
            roots.append(complex(s))
    return sorted(roots, key=lambda z: -z.real)


def mode_counterexample(gs: GraphSet, structure: str, tau: object, graph: str
                        ) -> DelayCounterexample | None:
    """A checked counterexample of mode ``graph`` alone at ``tau``, or None.

    Examples
    --------
    >>> gs = GraphSet.example("path-3")                 # tau* = pi/6 = 0.5235987756
    >>> mode_counterexample(gs, "relative", "0.5236", "P3").check().valid
    True
    >>> mode_counterexample(gs, "relative", "0.5235", "P3") is None
    True
    """
    t = to_fraction(tau, "tau")
    s = gs.graph_names.index(graph)
    created = now()
    if rational_reduced(gs)[s].det() == 0:
        cex = DelayCounterexample(gs, structure, graph, t, "kernel", created=created)
        return cex if cex.check().valid else None
    if structure != "relative" or t <= 0:
        return None
    tf = float(t)
    best = None
    for ball in eigenvalue_enclosures(gs, s) or ():
        mu = complex(float(ball.real.mid()), float(ball.imag.mid()))
        for root in _root_candidates(mu, tf):
            if root.real <= 0:
                break
            e = np.exp(-root * tf)
            resid = abs(root + mu * e) / max(abs(1 - tf * mu * e), 1e-300)
            re, im = _dec(root.real), _dec(root.imag)
            for scale in (4.0, 64.0, 1024.0):
                rad = max(scale * resid, 1e-13 * abs(root), 1e-300)
                if rad >= root.real / 2:
                    break
                cex = DelayCounterexample(gs, structure, graph, t, "root",
                                          (re, im, _dec(rad)), mu, created=created)
                if cex.check().valid:
                    if best is None or cex.growth > best.growth:
                        best = cex
                    break
            break          # the rightmost root of this eigenvalue was tried
    return best


def find_delay_counterexample(gs: GraphSet, structure: str, tau: object
                              ) -> DelayCounterexample | None:
    """The checked single-mode counterexample at ``tau`` with the fastest growth (a kernel
    one first), or None.

    Examples
    --------
    >>> gs = GraphSet.example("paper-example-2")
    >>> cex = find_delay_counterexample(gs, "relative", "0.33")
    >>> cex.graph, cex.kind, cex.check().valid
    ('c', 'root', True)
    """
    best = None
    for g in gs.graph_names:
        cex = mode_counterexample(gs, structure, tau, g)
        if cex is None:
            continue
        if cex.kind == "kernel":
            return cex
        if best is None or cex.growth > best.growth:
            best = cex
    return best
