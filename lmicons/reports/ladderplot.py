"""The figure of a ``max-h`` run: what each rung of the ladder certified, and the bracket.

:func:`plot_ladder` draws one or more results of :func:`lmicons.max_certified_h` (or their
``to_dict()``, the output of ``lmicons max-h --json``): a horizontal bar per rung up to the
``h_lo`` it certified (every ``h`` in ``(0, h_lo]`` is proved), the proved upper ends as
vertical lines (``h_fals``: a switching cycle diverges; ``h_nec``: a DT mode alone fails) and,
in a second panel, the relative width of the bracket on the true limit after each rung. The
rungs of further results (e.g. ``method="sos"``) are drawn below a line, their CQLF rung left
out (it is the first result's). This is the figure of ``lmicons max-h GRAPHS --plot F`` and of
the gallery's ladder examples.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ArgumentError
from ..proofs.exact import decimal_str

__all__ = ["plot_ladder"]

_COLORS = {"stochastic": "tab:gray", "cqlf": "tab:blue", "polytope": "tab:green",
           "sos": "tab:purple", "path-complete": "tab:cyan"}


def _view(res: Any) -> dict[str, Any]:
    """The numbers the figure needs, from a MaxHResult or its to_dict()."""
    d = res if isinstance(res, Mapping) else getattr(res, "to_dict", lambda: None)()
    if not isinstance(d, Mapping) or "ladder" not in d or "h_lo" not in d:
        raise ArgumentError("plot_ladder needs results of lmicons.max_certified_h (or their "
                            f"to_dict()), got {type(res).__name__}")
    rungs = [(r.get("name") or r.get("kind", "?"), r.get("kind", ""), float(r["h_lo"]),
              r.get("bracket")) for r in d["ladder"] if r.get("h_lo") is not None]
    if not rungs and d.get("h_lo"):              # closed forms: no rung ran
        rungs = [(d.get("kind") or "certificate", d.get("kind", ""), float(d["h_lo"]),
                  d.get("falsified_gap"))]
    return {"name": str(d.get("graph_set") or ""), "rungs": rungs,
            "h_fals": d.get("h_fals"), "h_nec": d.get("h_nec"),
            "cycle": len((d.get("counterexample") or {}).get("cycle") or ())}


def plot_ladder(result: Any, *more: Any, path: str | Path | None = None,
                title: str | None = None, bracket: bool = True,
                figsize: tuple[float, float] | None = None) -> Any:
    """Draw the certified ``h_lo`` of every rung against the proved upper ends.

    Parameters
    ----------
    result : MaxHResult or dict
        From :func:`lmicons.max_certified_h` (or its ``to_dict()``).
    *more : MaxHResult or dict
        Further runs on the same set (``method=`` one kind): their rungs are drawn below the
        first result's, without their CQLF rung.
    path : str or Path, optional
        Save the figure there (format from the suffix; 150 dpi).
    title : str, optional
        Figure title (default: the graph set).
    bracket : bool
        Add the second panel: the bracket width after each rung of ``result`` (log scale).
    figsize : (float, float), optional
        Inches (default 7.5 x 4.8, 11.5 x 4.8 with the bracket panel).

    Returns
    -------
    matplotlib.figure.Figure
        Axes 0: one bar per rung; axes 1 (with ``bracket``): one point per rung.

    Raises
    ------
    ArgumentError
        Not a max-h result, or no rung certified anything.

    Examples
    --------
    >>> import lmicons
    >>> res = lmicons.max_certified_h(lmicons.GraphSet.example("directed-switching-pair"))
    >>> fig = plot_ladder(res)
    >>> len(fig.axes), len(fig.axes[0].patches) == len([r for r in res.ladder if r.h_lo])
    (2, True)
    """
    views = [_view(r) for r in (result, *more)]
    rows: list[tuple[str, str, float]] = []
    for k, v in enumerate(views):
        rows += [(name, kind, h) for name, kind, h, _ in v["rungs"] if k == 0 or kind != "cqlf"]
    first = views[0]
    if not rows:
        raise ArgumentError("plot_ladder: no rung certified any h (nothing to draw)")
    try:
        from matplotlib.figure import Figure  # noqa: PLC0415
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plot_ladder needs matplotlib (pip install matplotlib)") from exc
    two = bracket and any(b is not None for *_, b in first["rungs"])
    fig = Figure(figsize=figsize or ((11.5 if two else 7.5), 4.8), layout="constrained")
    axes = fig.subplots(1, 2, width_ratios=(2.2, 1)) if two else [fig.subplots()]
    ax = axes[0]
    values = [h for *_, h in rows]
    ax.barh(range(len(rows)), values, color=[_COLORS.get(kind, "tab:olive")
                                             for _, kind, _ in rows])
    for i, h in enumerate(values):            # the value inside the bar's end
        ax.annotate(decimal_str(h, 6, up=False), (h, i), textcoords="offset points",
                    xytext=(-4, -3), fontsize=8, ha="right", color="white")
    if more:                                  # the first run above, the others below
        ax.axhline(len(first["rungs"]) - 0.5, color="black", lw=0.6)
    tops = [x for x in (first["h_fals"], first["h_nec"]) if x is not None and
            math.isfinite(float(x)) and float(x) > 0]
    if first["h_fals"] is not None:
        cyc = f" (diverging {first['cycle']}-step cycle)" if first["cycle"] else ""
        ax.axvline(first["h_fals"], color="tab:red", ls="--",
                   label=f"h_fals = {decimal_str(first['h_fals'], 7, up=True)}{cyc}")
    if first["h_nec"] is not None and float(first["h_nec"]) > 0:
        ax.axvline(first["h_nec"], color="black", ls=":", label="h_nec (each DT mode alone)")
    hi = max(tops + values) * 1.025
    lo = min(values)
    ax.set_xlim(max(0.0, lo - 0.15 * (hi - lo)), hi)
    ax.set_yticks(range(len(rows)), [name for name, _, _ in rows])
    ax.invert_yaxis()
    ax.set_xlabel("certified h_lo (exact certificate; every h in (0, h_lo] is proved)")
    if tops:
        ax.legend(loc="upper center", bbox_to_anchor=(0.45, -0.16), ncol=2, fontsize=8)
    if two:
        bx = axes[1]
        pts = [(name, b) for name, _, _, b in first["rungs"] if b is not None]
        bx.semilogy(range(len(pts)), [max(b, 1e-16) for _, b in pts], "s-",
                    color="tab:purple")
        for i, (_, b) in enumerate(pts):          # the last label left of its point
            last = i == len(pts) - 1 and i > 0
            bx.annotate(f"{b:.1e}", (i, max(b, 1e-16)), textcoords="offset points",
                        xytext=(-6 if last else 4, 4), fontsize=8,
                        ha="right" if last else "left")
        bx.set_xlim(-0.3, len(pts) - 0.7)
        bx.set_xticks(range(len(pts)), [name for name, _ in pts], rotation=30, fontsize=8,
                      ha="right")
        bx.set_ylabel("bracket (h_fals - h_lo) / h_fals")
        bx.set_title("bracket on the true limit, rung by rung", fontsize=9)
    fig.suptitle(title if title is not None else
                 f"{first['name']}: what each kind of certificate proves", fontsize=11)
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig
