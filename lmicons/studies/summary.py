"""The summary of a sweep, from its table alone: a table by (n, m) and a figure.

:func:`summarize` groups the rows of ``results.parquet`` by the number of agents ``n`` and
graphs ``m``; :func:`summary_table` prints the groups; :func:`plot_summary` draws them
(a plain :class:`matplotlib.figure.Figure` with the Agg canvas: no pyplot, no display).
What is summarised depends on the task:

* ``max-h``: ``h_lo / h_nec`` (how much of the necessary limit a CQLF certifies; 1 means
  none is lost) and the relative width of the bracket ``[h_lo, h_fals]`` on the true limit
  (``(h_fals - h_lo) / h_fals``; with ``h_nec`` in place of ``h_fals`` when no
  counterexample was found);
* ``rate``: the certified combined rate ``alpha`` and ``alpha / alpha_limit`` (the mode-wise
  limit no CQLF beats);
* ``max-delay`` without ``h``: the certified ``tau_lo`` and ``tau_lo / tau_nec`` (how much of
  the smallest single-mode limit a Lyapunov-Krasovskii certificate reaches) and the relative
  width of ``[tau_lo, tau_fals]``; with ``h``: the largest DT delay ``d_lo`` certified;
* ``certify`` and ``falsify``: the verdict counts;

and always the number of rows, failed rows (errors) and the API call's seconds. "Worst" is
the smallest ratio and the widest bracket.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["summarize", "summary_table", "plot_summary"]

_VERDICTS = ("CERTIFIED", "DISPROVED", "INCONCLUSIVE")


def _stats(values: Iterable[Any]) -> dict[str, float | None]:
    v = np.array([float(x) for x in values if x is not None and np.isfinite(float(x))])
    if v.size == 0:
        return {"median": None, "q1": None, "q3": None, "min": None, "max": None}
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "min": float(v.min()),
            "max": float(v.max())}


def summarize(rows: Sequence[Mapping[str, Any]]) -> tuple[dict[str, Any], ...]:
    """One summary row per ``(n, m)``, sorted by ``n`` then ``m``.

    Parameters
    ----------
    rows : sequence of mapping
        Rows of a sweep's table (``status``, ``verdict``, ``n``, ``m``, ``task``,
        ``h_lo_over_h_nec``, ``bracket_width``, ``alpha``, ``alpha_limit``, ``seconds``).

    Returns
    -------
    tuple of dict
        ``n, m, rows, failed``, the verdict counts ``certified, disproved, inconclusive``,
        ``seconds_median, seconds_max``, and for ``max-h`` rows ``ratio_median, ratio_q1,
        ratio_q3, ratio_worst, bracket_median, bracket_worst``, for ``rate`` rows
        ``alpha_median, alpha_worst, alpha_ratio_median, alpha_ratio_q1, alpha_ratio_q3,
        alpha_ratio_worst``, for ``max-delay`` rows without ``h`` ``tau_lo_median,
        tau_lo_worst, tau_ratio_median, tau_ratio_q1, tau_ratio_q3, tau_ratio_worst,
        bracket_median, bracket_worst`` and with ``h`` ``d_lo_median, d_lo_q1, d_lo_q3,
        d_lo_worst, d_lo_max`` (None where no row has the value).

    Examples
    --------
    >>> rows = [{"n": 3, "m": 2, "task": "max-h", "status": "ok", "verdict": "CERTIFIED",
    ...          "h_lo_over_h_nec": r, "bracket_width": 0.1, "seconds": 0.5}
    ...         for r in (0.8, 0.9, 1.0)]
    >>> s = summarize(rows)[0]
    >>> s["rows"], s["certified"], s["ratio_median"], s["ratio_worst"]
    (3, 3, 0.9, 0.8)
    """
    groups: dict[tuple[str, int, int], list[Mapping[str, Any]]] = {}
    for r in rows:
        model = r.get("model") or "single integrator"
        groups.setdefault((model, int(r["n"]), int(r["m"])), []).append(r)
    models = {k[0] for k in groups}
    out = []
    for (model, n, m), rs in sorted(groups.items(), key=lambda kv: (kv[0][1], kv[0][2],
                                                                    kv[0][0])):
        ok = [r for r in rs if r.get("status") == "ok"]
        s: dict[str, Any] = {"n": n, "m": m, "rows": len(rs), "failed": len(rs) - len(ok)}
        if len(models) > 1:                  # a study over several agents' models
            s["model"] = model
        for v in _VERDICTS:
            s[v.lower()] = sum(1 for r in ok if r.get("verdict") == v)
        t = _stats(r.get("seconds") for r in ok)
        s["seconds_median"], s["seconds_max"] = t["median"], t["max"]
        tasks = {r.get("task") for r in rs}
        if "max-h" in tasks:
            q = _stats(r.get("h_lo_over_h_nec") for r in ok)
            b = _stats(r.get("bracket_width") for r in ok)
            s.update(ratio_median=q["median"], ratio_q1=q["q1"], ratio_q3=q["q3"],
                     ratio_worst=q["min"], bracket_median=b["median"], bracket_worst=b["max"])
        if "rate" in tasks:
            a = _stats(r.get("alpha") for r in ok)
            ar = _stats(r["alpha"] / r["alpha_limit"] for r in ok
                        if r.get("alpha") is not None and r.get("alpha_limit"))
            s.update(alpha_median=a["median"], alpha_worst=a["min"],
                     alpha_ratio_median=ar["median"], alpha_ratio_q1=ar["q1"],
                     alpha_ratio_q3=ar["q3"], alpha_ratio_worst=ar["min"])
        if "max-delay" in tasks:
            s.update(_max_delay_stats(ok))
        out.append(s)
    return tuple(out)


def _max_delay_stats(ok: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The ``max-delay`` summary of a group: ``d_lo`` (rows with ``h``) or ``tau_lo``."""
    if any(r.get("h_exact") is not None for r in ok):
        d = _stats(r.get("d_lo") for r in ok)           # -1: no d certified, not even 0
        return {"d_lo_median": d["median"], "d_lo_q1": d["q1"], "d_lo_q3": d["q3"],
                "d_lo_worst": d["min"], "d_lo_max": d["max"]}
    t = _stats(r.get("tau_lo") for r in ok)
    q = _stats(r.get("tau_lo_over_tau_nec") for r in ok)
    b = _stats(r.get("bracket_width") for r in ok)
    return {"tau_lo_median": t["median"], "tau_lo_worst": t["min"],
            "tau_ratio_median": q["median"], "tau_ratio_q1": q["q1"], "tau_ratio_q3": q["q3"],
            "tau_ratio_worst": q["min"], "bracket_median": b["median"],
            "bracket_worst": b["max"]}


def _f(x: Any, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def summary_table(summary: Sequence[Mapping[str, Any]], task: str) -> str:
    """The summary as an aligned text table (one line per ``(n, m)``).

    Parameters
    ----------
    summary : sequence of mapping
        From :func:`summarize`.
    task : str
        Chooses the columns (see the module docstring).

    Returns
    -------
    str

    Examples
    --------
    >>> rows = [{"n": 3, "m": 2, "task": "certify", "status": "ok", "verdict": "CERTIFIED",
    ...          "seconds": 0.5}]
    >>> print(summary_table(summarize(rows), "certify"))
        n   m  rows  failed  certified  disproved  inconclusive  median s   max s
        3   2     1       0          1          0             0      0.50    0.50
    """
    head = f"{'n':>3} {'m':>3}  {'rows':>4}  {'failed':>6}"
    steps = any("d_lo_median" in s for s in summary)
    if task == "max-delay" and steps:
        head += f"  {'d_lo median':>11}  {'min':>5}  {'max':>5}"
    elif task == "max-delay":
        head += (f"  {'tau_lo median':>13}  {'worst':>9}  {'tau_lo/tau_nec median':>21}  "
                 f"{'worst':>7}  {'bracket median':>14}")
    elif task == "max-h":
        head += (f"  {'h_lo/h_nec median':>17}  {'worst':>7}  {'bracket median':>14}  "
                 f"{'worst':>7}")
    elif task == "rate":
        head += (f"  {'alpha median':>12}  {'worst':>9}  {'alpha/limit median':>18}  "
                 f"{'worst':>7}")
    else:
        head += f"  {'certified':>9}  {'disproved':>9}  {'inconclusive':>12}"
    head += f"  {'median s':>8}  {'max s':>6}"
    models = any("model" in s for s in summary)
    if models:
        head += "  model"
    lines = [head]
    for s in summary:
        line = f"{s['n']:>3} {s['m']:>3}  {s['rows']:>4}  {s['failed']:>6}"
        if task == "max-delay" and steps:
            line += (f"  {_f(s.get('d_lo_median'), '.1f'):>11}  "
                     f"{_f(s.get('d_lo_worst'), '.0f'):>5}  {_f(s.get('d_lo_max'), '.0f'):>5}")
        elif task == "max-delay":
            line += (f"  {_f(s.get('tau_lo_median'), '.6g'):>13}  "
                     f"{_f(s.get('tau_lo_worst'), '.5g'):>9}  "
                     f"{_f(s.get('tau_ratio_median'), '.6f'):>21}  "
                     f"{_f(s.get('tau_ratio_worst'), '.5f'):>7}  "
                     f"{_f(s.get('bracket_median'), '.2e'):>14}")
        elif task == "max-h":
            line += (f"  {_f(s.get('ratio_median'), '.6f'):>17}  "
                     f"{_f(s.get('ratio_worst'), '.5f'):>7}  "
                     f"{_f(s.get('bracket_median'), '.2e'):>14}  "
                     f"{_f(s.get('bracket_worst'), '.1e'):>7}")
        elif task == "rate":
            line += (f"  {_f(s.get('alpha_median'), '.6g'):>12}  "
                     f"{_f(s.get('alpha_worst'), '.5g'):>9}  "
                     f"{_f(s.get('alpha_ratio_median'), '.6f'):>18}  "
                     f"{_f(s.get('alpha_ratio_worst'), '.5f'):>7}")
        else:
            line += (f"  {s['certified']:>9}  {s['disproved']:>9}  "
                     f"{s['inconclusive']:>12}")
        line += f"  {_f(s['seconds_median'], '.2f'):>8}  {_f(s['seconds_max'], '.2f'):>6}"
        if models:
            line += f"  {s.get('model', '')}"
        lines.append(line)
    return "\n".join("  " + x for x in lines)


def plot_summary(summary: Sequence[Mapping[str, Any]], task: str, path: str | Path,
                 *, title: str = "") -> Path:
    """Draw the summary against ``n``, one line per ``m``, and write it to ``path``.

    ``max-h``: the median of ``h_lo / h_nec`` with its quartile band and the worst value
    (triangles); ``rate``: the same for ``alpha / alpha_limit``; ``max-delay``: the same for
    ``tau_lo / tau_nec`` (``tau_lo`` itself where no single mode has a finite limit: the
    neighbours structure), or for ``d_lo`` (with ``h``); ``certify`` / ``falsify``: the
    fraction of rows certified / disproved.

    Parameters
    ----------
    summary : sequence of mapping
        From :func:`summarize`.
    task : str
    path : str or Path
        PNG (or any format matplotlib writes).
    title : str

    Returns
    -------
    Path

    Examples
    --------
    >>> import os, tempfile
    >>> rows = [{"n": n, "m": 2, "task": "max-h", "status": "ok", "verdict": "CERTIFIED",
    ...          "h_lo_over_h_nec": 1 - 0.01 * n, "bracket_width": 0.0, "seconds": 0.1}
    ...         for n in (3, 4, 5)]
    >>> p = plot_summary(summarize(rows), "max-h", os.path.join(tempfile.mkdtemp(), "s.png"))
    >>> p.stat().st_size > 0
    True
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415
    from matplotlib.figure import Figure  # noqa: PLC0415

    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    if task == "max-h":
        key, band, label = "ratio_median", ("ratio_q1", "ratio_q3"), "h_lo / h_nec"
        worst_key = "ratio_worst"
    elif task == "rate":
        key, band = "alpha_ratio_median", ("alpha_ratio_q1", "alpha_ratio_q3")
        label, worst_key = "alpha / alpha_limit", "alpha_ratio_worst"
    elif task == "max-delay" and any("d_lo_median" in s for s in summary):
        key, band, label, worst_key = "d_lo_median", ("d_lo_q1", "d_lo_q3"), "d_lo", "d_lo_worst"
    elif task == "max-delay" and any(s.get("tau_ratio_median") is not None for s in summary):
        key, band = "tau_ratio_median", ("tau_ratio_q1", "tau_ratio_q3")
        label, worst_key = "tau_lo / tau_nec", "tau_ratio_worst"
    elif task == "max-delay":
        key, band, label, worst_key = "tau_lo_median", None, "tau_lo", "tau_lo_worst"
    else:
        key, band, worst_key = None, None, ""
        label = "fraction certified" if task == "certify" else "fraction disproved"
    for m in sorted({s["m"] for s in summary}):
        rows = [s for s in summary if s["m"] == m]
        ns = np.array([s["n"] for s in rows], dtype=float)
        if key is None:
            count = "certified" if task == "certify" else "disproved"
            ys = np.array([s[count] / s["rows"] if s["rows"] else np.nan for s in rows])
            ax.plot(ns, ys, "o-", label=f"m = {m}")
            continue
        ys = np.array([np.nan if s.get(key) is None else s[key] for s in rows], dtype=float)
        lo, hi = ([np.array([np.nan if s.get(b) is None else s[b] for s in rows], dtype=float)
                   for b in band] if band is not None else (ys, ys))
        worst = np.array([np.nan if s.get(worst_key) is None else s[worst_key]
                          for s in rows], dtype=float)
        (line,) = ax.plot(ns, ys, "o-", label=f"m = {m} (median)")
        ax.fill_between(ns, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
        ax.plot(ns, worst, "v", color=line.get_color(), alpha=0.7,
                label=f"m = {m} (worst)")
    ax.set_xlabel("n (agents)")
    ax.set_ylabel(label + ("" if key is None or band is None else "  (band: quartiles)"))
    if key is None:
        ax.set_ylim(-0.05, 1.05)
    ax.set_xticks(sorted({s["n"] for s in summary}))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", ncol=2 if len({s["m"] for s in summary}) > 1 else 1)
    if title:
        ax.set_title(title)
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path
