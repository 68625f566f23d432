"""Figures of simulated runs, in the layout of Zheng, Ma and Wang (Figs. 2 and 4).

:func:`plot_simulation` draws a :class:`~lmicons.simulation.simulate.SimulationResult` as stacked
panels on a shared time axis ``t = t_c + t_d``:

1. the switching law (a step signal, 1 = CT, 0 = DT);
2. when the set has more than one graph, the active graph (a step signal, graph names on the
   y axis);
3. the agents' trajectories (one line per agent; a legend with the agents' names when there are
   at most 10); for agents with ``p`` states one panel per state component (positions and
   velocities for double integrators);
4. when the run was made with a certificate, ``V(t) = y^T P y`` on a log scale with the
   certified bound ``V(0) exp(-2 rho_c t_c) kappa^{t_d}`` (dashed).

The figure is a plain :class:`matplotlib.figure.Figure` (no pyplot, no display, nothing
registered globally), so it works on headless machines; matplotlib is imported only when a
figure is drawn, and is not a dependency of the rest of lmicons.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArgumentError
from ..proofs.exact import fraction_str
from .simulate import SimulationResult

__all__ = ["plot_simulation", "panel_count"]


def panel_count(result: SimulationResult) -> int:
    """Number of panels (axes) :func:`plot_simulation` draws for ``result``.

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    int
        2 (switching law, trajectories; ``1 + p`` for agents with ``p`` states), plus 1 when
        the set has more than one graph, plus 1 when ``result.V`` is present.

    Examples
    --------
    >>> import lmicons
    >>> from lmicons.simulation.simulate import simulate
    >>> gs = lmicons.GraphSet.example("path-3")
    >>> panel_count(simulate(gs, "0.5", [("DT", "P3")]))
    2
    """
    return 1 + result.p + (len(result.graph_names) > 1) + (result.V is not None)


def plot_simulation(
    result: SimulationResult,
    *,
    path: str | Path | None = None,
    title: str | None = None,
    figsize: tuple[float, float] | None = None,
) -> Any:
    """Draw a simulated run: switching law, active graph, trajectories, and ``V`` vs its bound.

    Parameters
    ----------
    result : SimulationResult
        From :func:`lmicons.simulation.simulate.simulate`.
    path : str or Path, optional
        Save the figure there (format from the suffix, e.g. ``.png`` or ``.pdf``; 150 dpi).
    title : str, optional
        Figure title (default: the graph set and ``h``).
    figsize : (float, float), optional
        Inches; default 8 wide and about 2 per panel high.

    Returns
    -------
    matplotlib.figure.Figure
        Its axes are the panels, top to bottom (see :func:`panel_count`).

    Raises
    ------
    ArgumentError
        ``result`` is not a :class:`~lmicons.simulation.simulate.SimulationResult`.
    ImportError
        matplotlib is not installed.

    Examples
    --------
    >>> import lmicons
    >>> from lmicons.simulation.simulate import Schedule, simulate
    >>> gs = lmicons.GraphSet.example("paper-example-2")
    >>> cert = lmicons.certify(gs, "0.01").certificate
    >>> r = simulate(gs, "0.01", Schedule.random(gs, 0, segments=6), certificate=cert)
    >>> fig = plot_simulation(r)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['mode', 'graph', 'x_i(t)', 'V(t)']
    >>> fig.axes[-1].get_xlabel(), fig.axes[-1].get_yscale()
    ('t = t_c + t_d', 'log')

    Notes
    -----
    A DT step is drawn as a jump at the end of its interval (the state is held over the step),
    as the samples of :func:`~lmicons.simulation.simulate.simulate` are laid out. Samples where
    ``V = 0`` (exact consensus) are left out of the log-scale panel.
    """
    if not isinstance(result, SimulationResult):
        raise ArgumentError(f"result must be a SimulationResult (from lmicons.simulation.simulate."
                            f"simulate), got {type(result).__name__}")
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plot_simulation needs matplotlib (pip install matplotlib)") from exc

    many_graphs = len(result.graph_names) > 1
    has_v = result.V is not None
    p = result.p
    ratios = ([1.0] + ([1.2] if many_graphs else []) + [3.0 if p == 1 else 2.2] * p
              + ([2.5] if has_v else []))
    if figsize is None:
        figsize = (8.0, 1.2 + 1.0 * sum(ratios))
    fig = Figure(figsize=figsize, layout="constrained")
    axes = list(fig.subplots(len(ratios), 1, sharex=True,
                             gridspec_kw={"height_ratios": ratios}))
    edges = np.asarray(result.segment_times, dtype=float)
    segs = result.schedule.segments

    ax = axes.pop(0)
    ax.stairs([1.0 if s.kind == "CT" else 0.0 for s in segs], edges, baseline=None,
              color="tab:blue", linewidth=1.5)
    ax.set_yticks([0, 1], ["DT", "CT"])
    ax.set_ylim(-0.25, 1.25)
    ax.set_ylabel("mode")
    ax.set_title("switching law")

    if many_graphs:
        ax = axes.pop(0)
        index = {g: k for k, g in enumerate(result.graph_names)}
        ax.stairs([float(index[s.graph]) for s in segs], edges, baseline=None,
                  color="tab:purple", linewidth=1.5)
        m = len(result.graph_names)
        ax.set_yticks(list(range(m)), list(result.graph_names))
        ax.set_ylim(-0.5, m - 0.5)
        ax.set_ylabel("graph")
        ax.set_title("active graph")

    names = _component_names(p)
    for j in range(p):
        ax = axes.pop(0)
        X = result.component(j) if p > 1 else result.states
        n = X.shape[0]
        for i in range(n):
            label = result.nodes[i] if i < len(result.nodes) else str(i + 1)
            ax.plot(result.times, X[i], linewidth=1.2, label=label)
        ax.set_ylabel("x_i(t)" if p == 1 else f"{names[j]}_i(t)")
        ax.set_title("agents' states" if p == 1 else f"agents' states: {names[j]}")
        if n <= 10 and j == 0:
            ax.legend(title="agent", fontsize="small", ncol=min(n, 5), loc="best")

    if has_v:
        ax = axes.pop(0)
        V = np.where(result.V > 0, result.V, np.nan)
        B = np.where(result.V_bound > 0, result.V_bound, np.nan)
        ax.plot(result.times, V, color="tab:blue", linewidth=1.4, label="V(t) = y^T P y")
        ax.plot(result.times, B, color="tab:red", linestyle="--", linewidth=1.2,
                label=f"V(0) exp(-2 rho_c t_c) kappa^t_d  (rho_c = {float(result.rho_c):.4g}, "
                      f"kappa = {float(result.kappa):.4g})")
        ax.set_yscale("log")
        ax.set_ylabel("V(t)")
        ax.set_title("V(t) = y^T P y and the certified bound")
        ax.legend(fontsize="small", loc="best")

    fig.axes[-1].set_xlabel("t = t_c + t_d")
    if title is None:
        title = f"{result.graph_set}: switched consensus at h = {fraction_str(result.h)}"
        if p > 1:
            title += f"\n{result.model}"
        if getattr(result, "coupling", None) is not None:
            title += f", f(z) = {result.coupling}"
    fig.suptitle(title)
    if path is not None:
        fig.savefig(Path(path), dpi=150)
    return fig


def _component_names(p: int) -> list[str]:
    """Names of the state components: ``r`` (position) and ``v`` (velocity) for ``p = 2``,
    ``x1 .. xp`` otherwise."""
    if p == 2:
        return ["r", "v"]
    return ["x"] if p == 1 else [f"x{j + 1}" for j in range(p)]
