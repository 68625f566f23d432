"""The figure of a dwell table: the bracket of ``h`` against the dwell time.

:func:`plot_dwell` draws a :class:`~lmicons.dwellresults.DwellTable` as one column per dwell:
the *certified* band (consensus proved at every ``h`` up to ``h_cover``; lighter up to
``h_lo``, proved at ``h_lo``), the *undecided* band up to the upper end, and the band *above
the limit*: from ``h_fals``, where a checked dwell-respecting cycle diverges, on (the limit
``sup {h : consensus at every h' in (0, h]}`` is below it), or from ``h_nec``, where a DT mode
held forever diverges at every larger ``h``; ``h_nec`` is a dashed line. A plain
:class:`matplotlib.figure.Figure` (no pyplot), as :mod:`lmicons.simulation.plot` draws.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..dwellresults import DwellTable
from ..errors import ArgumentError
from ..proofs.exact import fraction_str

__all__ = ["plot_dwell"]

_CERT, _OPEN, _FALSE = "#4c9f70", "#d9d9d9", "#c8553d"


def _label(row: Any) -> str:
    d = row.dwell
    if not d.ct:
        return f"K = {d.K}"
    return f"K = {d.K}\ntau = {fraction_str(d.tau)}"


def plot_dwell(table: DwellTable | dict[str, DwellTable], *, path: str | Path | None = None,
               title: str | None = None, figsize: tuple[float, float] | None = None,
               zoom: bool = True) -> Any:
    """Draw the bracket of ``h`` against the dwell: certified, undecided, above the limit.

    Parameters
    ----------
    table : DwellTable or dict of str to DwellTable
        From :func:`lmicons.dwell_table`; a dict draws one panel per table (its keys are the
        panel titles).
    path : str or Path, optional
        Save the figure there (format from the suffix; 150 dpi).
    title : str, optional
        Figure title (default: the graph set).
    figsize : (float, float), optional
        Inches (default 4.5 wide per panel, 4 high).
    zoom : bool
        Start the ``h`` axis a little below the smallest certified ``h`` (default), not at 0.

    Returns
    -------
    matplotlib.figure.Figure
        One axes per table: x the dwell, y ``h``; the legend below them (one column under a
        single panel); a panel's title is its key (one table: the figure's title alone names
        the set).

    Raises
    ------
    ArgumentError
        Not a :class:`DwellTable` (or a dict of them), or a table without rows.

    Examples
    --------
    >>> import lmicons
    >>> t = lmicons.dwell_table(lmicons.GraphSet.example("path-3"), [1, 2], falsify=False)
    >>> fig = plot_dwell(t)
    >>> fig.axes[0].get_ylabel(), len(fig.axes[0].get_xticks())
    ('h', 2)
    """
    tables = table if isinstance(table, dict) else {"": table}
    if not tables or any(not isinstance(t, DwellTable) or not t.rows for t in tables.values()):
        raise ArgumentError("plot_dwell needs DwellTable results with rows (lmicons.dwell_table)")
    try:
        from matplotlib.figure import Figure
        from matplotlib.patches import Patch
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plot_dwell needs matplotlib (pip install matplotlib)") from exc
    k = len(tables)
    fig = Figure(figsize=figsize or (4.5 * k, 4.0), layout="constrained")
    axes = fig.subplots(1, k, squeeze=False)[0]
    for ax, (name, t) in zip(axes, tables.items(), strict=True):
        rows = t.rows
        tops = [r.h_hi for r in rows]
        top = max(max(tops), t.h_nec) * 1.015
        los = [r.h_lo for r in rows if r.h_lo > 0]
        bottom = (min(los) * 0.985 if los else 0.0) if zoom else 0.0
        for i, r in enumerate(rows):
            x0, w = i - 0.35, 0.7
            cov = max(r.h_cover, bottom)
            if r.h_lo > bottom:
                ax.bar(i, cov - bottom, w, bottom, color=_CERT, edgecolor="none")
                if r.h_lo > cov:    # proved at h_lo, not on all of (h_cover, h_lo)
                    ax.bar(i, r.h_lo - cov, w, cov, color=_CERT, alpha=0.45,
                           edgecolor="none")
            lo = max(r.h_lo, bottom)
            ax.bar(i, r.h_hi - lo, w, lo, color=_OPEN, edgecolor="none")
            ax.bar(i, top - r.h_hi, w, r.h_hi, color=_FALSE, edgecolor="none",
                   alpha=1.0 if r.h_fals is not None else 0.6)
            ax.hlines([r.h_lo], x0, x0 + w, colors="black", linewidth=0.8)
        ax.axhline(t.h_nec, color="black", linestyle="--", linewidth=0.8)
        ax.annotate("h_nec", (len(rows) - 0.45, t.h_nec), xytext=(-2, 2),
                    textcoords="offset points", va="bottom", ha="right", fontsize=8)
        ax.set_xticks(range(len(rows)), [_label(r) for r in rows])
        ax.set_xlim(-0.6, len(rows) - 0.4)
        ax.set_ylim(bottom, top)
        ax.set_ylabel("h")
        ax.set_xlabel("dwell (DT steps K per run)")
        if name:                        # one table: the figure's title names the set
            ax.set_title(name, fontsize=10)
    handles = [Patch(color=_CERT, label="certified (every h up to the bar)"),
               Patch(color=_OPEN, label="undecided"),
               Patch(color=_FALSE, label="above the limit (a dwell-respecting cycle "
                                         "diverges at its lower edge)")]
    # one column under a single panel: three side by side are wider than it (and were cut)
    fig.legend(handles=handles, loc="outside lower center", ncols=3 if k > 1 else 1,
               fontsize=8, frameon=False)
    if title is not None or k == 1:
        fig.suptitle(title if title is not None else
                     f"{next(iter(tables.values())).graph_set}: h against the dwell time",
                     fontsize=11)
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig
