"""Pictures of a certificate in the 2-D disagreement plane (three agents, or two with two
states each).

:func:`plot_level_set` draws the certified level set ``{V = 1}`` of a certificate and its
images under every DT map ``A_s = I - h L_s``, which lie inside the set (that is what the
certificate proves): the ellipse of a quadratic ``P`` (inside ``{V = kappa}``), the level
curve of a polynomial ``V`` of degree ``2d`` (inside ``{V = kappa^d}``), the polytope of a
polytope certificate (inside ``lambda`` times itself), and the ellipses ``{V_u = 1}`` of the
pieces of a path-complete or dwell certificate (one per node of its graph, no images: an edge
maps one piece's set into another's). Every set is star-shaped about 0 and homogeneous, so it
is drawn exactly by its radius in each direction, ``r(theta) = V(u_theta)^(-1/deg)``. The
coordinates are the orthonormal basis ``y = Q x`` (distances as in the plane ``sum x_i = 0``)
or the rational basis ``y_i = x_i - x_n`` of the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..model.subspace import basis_matrix, orthonormal_reduced, rational_reduced
from ..proofs.dwell import DwellCertificate
from ..proofs.exact import fraction_str
from ..proofs.linear_sector import LinearSectorCertificate
from ..proofs.pathcomplete import PathCompleteCertificate
from ..proofs.polynomial import PolynomialCertificate
from ..proofs.polytope import PolytopeCertificate
from ..proofs.quadratic import Certificate
from ..proofs.registry import load_certificate
from ..proofs.sector import SectorCertificate

__all__ = ["plot_level_set", "BASES"]

#: ``basis=`` of :func:`plot_level_set`
BASES = ("orthonormal", "rational")

_THETA = np.linspace(0.0, 2.0 * np.pi, 721)
_IMAGES = ("tab:orange", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive")


def _f(X: Any) -> np.ndarray:
    return np.array([[float(v) for v in row] for row in X], dtype=float)


def _radial(V: Any, to_rat: np.ndarray, degree: int) -> np.ndarray:
    """Points (2 x K) of ``{V = 1}`` in drawing coordinates: ``V`` takes rational ``y``."""
    u = np.vstack([np.cos(_THETA), np.sin(_THETA)])
    vals = np.array([V(to_rat @ u[:, k]) for k in range(u.shape[1])])
    if not np.all(vals > 0):
        raise ArgumentError("the certificate's V is not positive on the plane (not a "
                            "certificate lmicons checked)")
    return u * vals ** (-1.0 / degree)


def _labels(gs: GraphSet, basis: str) -> tuple[str, str]:
    if gs.n == 3 and gs.p == 1:
        a, b, c = (f"x_{v}" for v in gs.nodes)
        if basis == "rational":
            return f"y1 = {a} - {c}", f"y2 = {b} - {c}"
        return f"y1 = ({a} - {b}) / sqrt 2", f"y2 = ({a} + {b} - 2 {c}) / sqrt 6"
    return f"y1 ({basis} basis)", f"y2 ({basis} basis)"


def plot_level_set(cert: Any, *, path: str | Path | None = None, basis: str = "orthonormal",
                   images: bool = True, title: str | None = None,
                   figsize: tuple[float, float] | None = None, ax: Any = None) -> Any:
    """Draw the certified level set of a certificate with a 2-D disagreement subspace.

    Parameters
    ----------
    cert : certificate or path
        Quadratic, sector, polynomial (SOS), polytope, path-complete or dwell certificate
        (a linear-sector one draws its linear certificate), or its JSON file.
    path : str or Path, optional
        Save the figure there (format from the suffix; 150 dpi).
    basis : {"orthonormal", "rational"}
        The coordinates: ``y = Q x`` (default; the plane's true geometry) or
        ``y_i = x_i - x_n`` (the file's).
    images : bool
        Also draw the set's image under every DT map (dashed; quadratic, polynomial and
        polytope certificates) and the level it is proved to lie in (dotted).
    title : str, optional
    figsize : (float, float), optional
        Inches (default 5.2 x 5).
    ax : matplotlib Axes, optional
        Draw into it (its figure is returned) instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        One axes (or ``ax``'s figure): the level set first, then the images, then the level
        (the polytope: its boundary, its vertices, the images, lambda times it).

    Raises
    ------
    ArgumentError
        A set whose disagreement subspace is not 2-D (``gs.dim != 2``), a counterexample or
        a certificate without a level set (the stochastic bound).

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("switching-chains-3")
    >>> cert = lmicons.certify(gs, "0.45", kappa="0.95").certificate
    >>> fig = plot_level_set(cert)
    >>> len(fig.axes), len(fig.axes[0].lines)          # V = 1, two images, V = kappa
    (1, 4)
    """
    if isinstance(cert, (str, Path)):
        cert = load_certificate(cert)
    if basis not in BASES:
        raise ArgumentError(f"basis must be one of {', '.join(BASES)}, got {basis!r}")
    if isinstance(cert, LinearSectorCertificate):
        cert = cert.linear
    gs = getattr(cert, "graph_set", None)
    if not isinstance(gs, GraphSet):
        raise ArgumentError(f"plot_level_set: not a certificate ({type(cert).__name__})")
    if gs.dim != 2:
        raise ArgumentError(f"plot_level_set draws the 2-D disagreement plane (3 agents, or 2 "
                            f"with 2 states); {gs.name!r} has dimension {gs.dim}")
    kinds = (Certificate, SectorCertificate, PolynomialCertificate, PolytopeCertificate,
             PathCompleteCertificate, DwellCertificate)
    if not isinstance(cert, kinds):
        raise ArgumentError(f"plot_level_set: a {type(cert).__name__} has no level set to draw "
                            "(certificates with a Lyapunov function or a polytope do)")
    try:
        from matplotlib.figure import Figure  # noqa: PLC0415
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plot_level_set needs matplotlib (pip install matplotlib)") from exc
    g = gs.at(cert.h)
    M = basis_matrix(g)
    to_rat = np.linalg.inv(M) if basis == "orthonormal" else np.eye(2)
    maps = ([np.eye(2) - float(cert.h) * L for L in orthonormal_reduced(g)]
            if basis == "orthonormal" else
            [np.eye(2) - float(cert.h) * _f(L.tolist()) for L in rational_reduced(g)])
    own_axes = ax is None
    if ax is None:
        fig = Figure(figsize=figsize or (5.2, 5.4), layout="constrained")
        ax = fig.subplots()
    else:
        fig = ax.figure
    names = gs.graph_names
    level, what = None, ""
    if isinstance(cert, (Certificate, SectorCertificate, PolynomialCertificate)):
        if isinstance(cert, PolynomialCertificate):
            mons = np.array(cert.monomials)
            P = _f(cert.P)

            def V(y: np.ndarray) -> float:
                m = np.prod(y[None, :] ** mons, axis=1)
                return float(m @ P @ m)
            deg, what = cert.degree, f"SOS V of degree {cert.degree}"
            shrink = float(cert.kappa) ** cert.d
        else:
            P = _f(cert.P)

            def V(y: np.ndarray) -> float:
                return float(y @ P @ y)
            deg, what, shrink = 2, "V = y^T P y", float(cert.kappa)
        pts = _radial(V, to_rat, deg)
        ax.plot(pts[0], pts[1], color="tab:blue", lw=2, label=f"{{V = 1}}: {what}")
        if images and not isinstance(cert, SectorCertificate):
            for k, (s, A) in enumerate(zip(names, maps, strict=True)):
                img = A @ pts
                ax.plot(img[0], img[1], ls="--", lw=1.2, color=_IMAGES[k % len(_IMAGES)],
                        label=f"image under DT({s})")
            if shrink < 1:
                level = pts * shrink ** (1.0 / deg)
                lab = ("kappa" if deg == 2 else f"kappa^{cert.d}")
                ax.plot(level[0], level[1], ":", color="black", lw=1,
                        label=f"{{V = {lab}}}, kappa = {float(cert.kappa):.4g}")
    elif isinstance(cert, PolytopeCertificate):
        Vr = _f(cert.vertices).T                       # columns
        Vd = (M @ Vr) if basis == "orthonormal" else Vr
        poly = _hull(np.hstack([Vd, -Vd]))
        ax.plot(poly[0], poly[1], color="tab:green", lw=2,
                label=f"the polytope absco(V), {cert.n_vertices} vertices")
        ax.plot(np.r_[Vd[0], -Vd[0]], np.r_[Vd[1], -Vd[1]], "o", color="tab:green", ms=4)
        if images:
            for k, (s, A) in enumerate(zip(names, maps, strict=True)):
                img = _hull(A @ np.hstack([Vd, -Vd]))
                ax.plot(img[0], img[1], ls="--", lw=1.2, color=_IMAGES[k % len(_IMAGES)],
                        label=f"image under DT({s})")
            lam = float(cert.lam)
            ax.plot(lam * poly[0], lam * poly[1], ":", color="black", lw=1,
                    label=f"lambda times it, lambda = {lam:.6g}")
        what = "invariant polytope"
    else:
        graph = cert.graph if isinstance(cert, PathCompleteCertificate) else cert._graph
        for u, Pu in enumerate(cert.pieces):
            P = _f(Pu)
            pts = _radial(lambda y, P=P: float(y @ P @ y), to_rat, 2)
            ax.plot(pts[0], pts[1], lw=1.6, label=f"{{V_u = 1}}, node {graph.node_name(u)}")
        what = (f"path-complete, {len(cert.pieces)} pieces"
                if isinstance(cert, PathCompleteCertificate) else
                f"dwell ({cert.variant}), {len(cert.pieces)} pieces")
    ax.grid(True, alpha=0.3)
    ax.set_aspect("equal", adjustable="datalim")
    xl, yl = _labels(gs, basis)
    ax.set_xlabel(xl, fontsize=9)
    ax.set_ylabel(yl, fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
              frameon=False)
    label = {Certificate: "CQLF", SectorCertificate: "sector CQLF",
             PolytopeCertificate: "invariant polytope"}.get(type(cert), what)
    head = f"{label} at h = {fraction_str(cert.h)}"
    ax.set_title(title if title is not None else head if own_axes is False else
                 f"{gs.name}: {head}", fontsize=9)
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig


def _hull(points: np.ndarray) -> np.ndarray:
    """The closed boundary (2 x K) of the convex hull of 2-D points (2 x J)."""
    from scipy.spatial import ConvexHull  # noqa: PLC0415

    hull = ConvexHull(points.T)
    idx = list(hull.vertices) + [hull.vertices[0]]     # counter-clockwise in 2-D
    return points[:, idx]
