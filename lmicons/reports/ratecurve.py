"""The certified decay rates against ``h``, against the mode-wise limits.

:func:`rate_curve` runs :func:`lmicons.max_decay_rate` at every ``h`` of a grid and takes the
mode-wise limits of :func:`lmicons.analytic_bounds` at the same ``h`` (no common quadratic
Lyapunov function certifies a CT rate above ``rho_c_limit``, a DT factor below
``kappa_limit``): the certified value and its limit bracket the best quadratic rate.
:func:`plot_rate_curve` draws both, one panel for the DT factor ``kappa`` and one for the CT
rate ``rho_c``. This is ``lmicons plot-rates GRAPHS --h-range LO,HI,POINTS``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArgumentError
from ..model.bounds import analytic_bounds
from ..model.graphs import GraphSet
from ..proofs.exact import to_level
from ..search.rates import max_decay_rate

__all__ = ["RatePoint", "RateCurve", "rate_curve", "plot_rate_curve"]


@dataclass(frozen=True)
class RatePoint:
    """The certified rates at one ``h`` and the mode-wise limits there.

    Attributes
    ----------
    h : str
        The sampling period, exact (a short decimal).
    verdict : str
        Of :func:`lmicons.max_decay_rate` at ``h``: CERTIFIED, DISPROVED or INCONCLUSIVE.
    rho_c, kappa, alpha : float or None
        The certified CT rate, DT factor and combined rate (None unless CERTIFIED).
    rho_c_limit, kappa_limit, alpha_limit : float or None
        The mode-wise limits (:func:`lmicons.analytic_bounds`).
    sdp_solves : int
    seconds : float
    """

    h: str
    verdict: str
    rho_c: float | None
    kappa: float | None
    alpha: float | None
    rho_c_limit: float | None
    kappa_limit: float | None
    alpha_limit: float | None
    sdp_solves: int = 0
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class RateCurve:
    """Certified rates on a grid of ``h``: :func:`rate_curve`.

    Attributes
    ----------
    graph_set : str
    h_nec : float
        Consensus fails for every ``h >= h_nec``.
    points : tuple of RatePoint
        In increasing ``h``.
    seconds : float

    Examples
    --------
    >>> c = rate_curve(GraphSet.example("path-3"), ["0.2", "0.6"])
    >>> p = c.points[1]
    >>> [q.verdict for q in c.points], round(p.kappa, 6), round(p.kappa_limit, 9)
    (['CERTIFIED', 'CERTIFIED'], 0.64, 0.64)
    """

    graph_set: str
    h_nec: float
    points: tuple[RatePoint, ...]
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"graph_set": self.graph_set, "h_nec": self.h_nec, "seconds": self.seconds,
                "points": [p.to_dict() for p in self.points]}

    def __str__(self) -> str:
        def f(x: float | None) -> str:
            return "-" if x is None else f"{x:.6g}"
        lines = [f"certified decay rates of {self.graph_set} against h (h_nec = "
                 f"{self.h_nec:.6g}): certified value, mode-wise limit", "",
                 f"  {'h':>10}  {'verdict':<12}  {'kappa':>9}  {'limit':>9}  {'rho_c':>9}  "
                 f"{'limit':>9}  {'alpha':>9}  {'limit':>9}  {'solves':>6}"]
        for p in self.points:
            lines.append(f"  {p.h:>10}  {p.verdict:<12}  {f(p.kappa):>9}  {f(p.kappa_limit):>9}"
                         f"  {f(p.rho_c):>9}  {f(p.rho_c_limit):>9}  {f(p.alpha):>9}  "
                         f"{f(p.alpha_limit):>9}  {p.sdp_solves:>6}")
        lines.append(f"  {len(self.points)} points in {self.seconds:.2f} s")
        return "\n".join(lines)


def _grid(h_range: Sequence[Any], points: int) -> list[str]:
    if len(h_range) != 2:
        raise ArgumentError(f"h_range is (lo, hi), got {h_range!r}")
    lo, hi = (float(to_level(x, "h")) for x in h_range)
    if not lo < hi:
        raise ArgumentError(f"h_range: lo < hi needed, got {lo:g}, {hi:g}")
    if points < 2:
        raise ArgumentError(f"points must be >= 2, got {points}")
    return [f"{x:.6g}" for x in np.linspace(lo, hi, points)]


def rate_curve(gs: GraphSet, hs: Sequence[Any] | None = None, *,
               h_range: Sequence[Any] | None = None, points: int = 10,
               **options: Any) -> RateCurve:
    """The best certified rates at every ``h`` of a grid, and the mode-wise limits.

    Parameters
    ----------
    gs : GraphSet
    hs : sequence of h, optional
        The sampling periods (read exactly, as everywhere).
    h_range : (lo, hi), optional
        Without ``hs``: ``points`` equally spaced values from ``lo`` to ``hi`` (rounded to 6
        significant digits; default ``h_nec / 20`` to ``0.98 h_nec``).
    points : int
        Size of the grid of ``h_range`` (10).
    **options
        Keyword arguments of :func:`lmicons.max_decay_rate` (``degree``, ``rtol``,
        ``max_solves``, ``sector``, ``time_limit``, ...), used at every ``h``.

    Returns
    -------
    RateCurve

    Raises
    ------
    ArgumentError
        A bad grid; a set without a spanning tree in some graph (``h_nec = 0``) and no
        ``hs``.
    """
    t0 = time.perf_counter()
    b0 = analytic_bounds(gs)
    if hs is None:
        if h_range is None:
            if not b0.h_nec > 0:
                raise ArgumentError(f"{gs.name}: h_nec = 0 (a graph has no spanning tree): "
                                    "consensus fails at every h; give the grid")
            h_range = (f"{b0.h_nec / 20:.6g}", f"{0.98 * b0.h_nec:.6g}")
        hs = _grid(h_range, points)
    out = []
    for h in hs:
        hq = to_level(h, "h")
        r = max_decay_rate(gs, hq, **options)
        b = analytic_bounds(gs, hq)
        ok = r.verdict.name == "CERTIFIED"
        out.append(RatePoint(h if isinstance(h, str) else f"{float(hq):.10g}", r.verdict.name,
                             r.rho_c if ok else None, r.kappa if ok else None,
                             r.alpha if ok else None, b.rho_c_limit, b.kappa_limit,
                             b.alpha_limit, r.sdp_solves, r.seconds))
    out.sort(key=lambda p: float(to_level(p.h, "h")))
    return RateCurve(gs.name, b0.h_nec, tuple(out), time.perf_counter() - t0)


def plot_rate_curve(curve: RateCurve, *, path: str | Path | None = None,
                    title: str | None = None, figsize: tuple[float, float] | None = None
                    ) -> Any:
    """Draw a :class:`RateCurve`: the certified DT factor and CT rate against ``h``, each with
    its mode-wise limit on the other side of the band no CQLF enters.

    Parameters
    ----------
    curve : RateCurve
        From :func:`rate_curve`.
    path : str or Path, optional
        Save the figure there (format from the suffix; 150 dpi).
    title : str, optional
    figsize : (float, float), optional
        Inches (default 10 x 4).

    Returns
    -------
    matplotlib.figure.Figure
        Two axes (``kappa``, ``rho_c``), each with the certified line and the limit line
        (and ``h_nec`` when it is in the range).

    Examples
    --------
    >>> c = rate_curve(GraphSet.example("path-3"), ["0.2", "0.4", "0.6"])
    >>> fig = plot_rate_curve(c)
    >>> len(fig.axes), [len(ax.lines) for ax in fig.axes]
    (2, [2, 2])
    """
    if not isinstance(curve, RateCurve) or not curve.points:
        raise ArgumentError("plot_rate_curve needs a RateCurve with points (rate_curve)")
    try:
        from matplotlib.figure import Figure  # noqa: PLC0415
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plot_rate_curve needs matplotlib (pip install matplotlib)") from exc

    def col(name: str) -> np.ndarray:
        return np.array([np.nan if getattr(p, name) is None else getattr(p, name)
                         for p in curve.points], dtype=float)

    hs = np.array([float(to_level(p.h, "h")) for p in curve.points])
    fig = Figure(figsize=figsize or (10, 4), layout="constrained")
    axes = fig.subplots(1, 2)
    panels = (("kappa", "DT factor kappa  (V+ <= kappa V; lower is faster)", "below"),
              ("rho_c", "CT rate rho_c  (dV/dt <= -2 rho_c V; higher is faster)", "above"))
    for ax, (key, label, side) in zip(axes, panels, strict=True):
        got, lim = col(key), col(f"{key}_limit")
        (line,) = ax.plot(hs, got, "o-", color="tab:blue", label="certified (exact certificate)")
        ax.plot(hs, lim, "--", color="black", lw=1,
                label=f"mode-wise limit (no CQLF certifies {side} it)")
        ax.fill_between(hs, got, lim, where=np.isfinite(got) & np.isfinite(lim),
                        color=line.get_color(), alpha=0.12, linewidth=0)
        if curve.h_nec > 0 and hs.min() <= curve.h_nec <= hs.max():
            ax.axvline(curve.h_nec, color="tab:red", ls=":", lw=1)
            ax.text(curve.h_nec, 0.02, " h_nec", color="tab:red", fontsize=8,
                    transform=ax.get_xaxis_transform())
        ax.set_xlabel("sampling period h")
        ax.set_ylabel(label, fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    missing = [p.h for p in curve.points if p.verdict != "CERTIFIED"]
    note = "" if not missing else f" (no certificate at h = {', '.join(missing[:4])}" + \
        ("..." if len(missing) > 4 else "") + ")"
    fig.suptitle(title if title is not None else
                 f"{curve.graph_set}: certified decay rates against h{note}", fontsize=11)
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig
