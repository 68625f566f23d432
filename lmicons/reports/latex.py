"""LaTeX tables (booktabs) of a ``max-h`` result and of a study's summary, for a paper.

:func:`latex_table` takes a :class:`~lmicons.MaxHResult` (or its ``to_dict()``, i.e. the
output of ``lmicons max-h --json``), a :class:`~lmicons.SweepResult`, or a path: a sweep's
output directory (its ``results.parquet``, summarised by ``(n, m)`` as ``lmicons sweep
--report`` does) or a JSON file of a ``max-h`` result. The table needs ``\\usepackage{booktabs}``.
Printed lower ends are rounded down and upper ends up, as in the text output, so the printed
bracket always contains the proved one.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

from ..errors import ArgumentError
from ..proofs.exact import decimal_str
from ..searchresults import MaxHResult
from ..studies.summary import summarize
from ..studies.table import SweepResult, read_table

__all__ = ["latex_table", "latex_escape"]

_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
            "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
            "^": r"\textasciicircum{}"}


def latex_escape(text: str) -> str:
    """``text`` with LaTeX's special characters escaped.

    Examples
    --------
    >>> print(latex_escape("ring_10 & 50%"))
    ring\\_10 \\& 50\\%
    """
    return "".join(_SPECIAL.get(ch, ch) for ch in str(text))


def _sci(x: float | None, digits: int = 2) -> str:
    """``$5.00 \\times 10^{-7}$``; ``--`` for None."""
    if x is None or not math.isfinite(x):
        return "--"
    if x == 0:
        return "0"
    mant, exp = f"{x:.{digits}e}".split("e")
    e = int(exp)
    return f"${mant}$" if e == 0 else f"${mant} \\times 10^{{{e}}}$"


def _num(x: float | None, fmt: str) -> str:
    return "--" if x is None or not math.isfinite(float(x)) else format(x, fmt)


def _wrap(body: list[str], spec: str, caption: str, label: str | None, comment: str) -> str:
    lines = [f"% {' '.join(comment.split())}", "% needs \\usepackage{booktabs}",
             "\\begin{table}[htbp]", "  \\centering", f"  \\caption{{{caption}}}"]
    if label:
        lines.append(f"  \\label{{{label}}}")
    lines += [f"  \\begin{{tabular}}{{{spec}}}", "    \\toprule",
              *("    " + b for b in body), "    \\bottomrule", "  \\end{tabular}",
              "\\end{table}"]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- max-h
def _bound(d: Mapping[str, Any], key: str, *, up: bool) -> str | None:
    exact, x = d.get(f"{key}_exact"), d.get(key)
    if exact:
        return decimal_str(Fraction(exact), 10, up=up)
    if x is None or not math.isfinite(float(x)):
        return None
    return decimal_str(float(x), 10, up=up)


def _max_h_table(d: Mapping[str, Any], caption: str | None, label: str | None) -> str:
    name = str(d.get("graph_set") or "graph set")
    body = [r"Rung & Size & $h_{\mathrm{lo}}$ (certified) & Bracket width & Solves & "
            r"Seconds \\", r"\midrule"]
    for r in d.get("ladder") or ():
        h = "--" if r.get("h_lo") is None else decimal_str(float(r["h_lo"]), 10, up=False)
        body.append(f"{latex_escape(r.get('name', r.get('kind', '')))} & {r.get('size', '')} "
                    f"& {h} & {_sci(r.get('bracket'))} & {r.get('solves', '')} & "
                    f"{_num(r.get('seconds'), '.2f')} \\\\")
    if not d.get("ladder"):                         # no rungs (closed forms): the bracket
        body = []
    lo = _bound(d, "h_lo", up=False) or "--"
    fals = _bound(d, "h_fals", up=True)
    rows = [(r"$h_{\mathrm{lo}}$ (certified, exact)", lo)]
    if fals is not None:
        rows.append((r"$h_{\mathrm{fals}}$ (disproved)", fals))
    nec = d.get("h_nec")
    rows.append((r"$h_{\mathrm{nec}}$ (necessary)",
                 "--" if nec is None else decimal_str(float(nec), 10, up=True)))
    if body:
        body.append(r"\midrule")
    for text, value in rows:
        body.append(f"\\multicolumn{{2}}{{l}}{{{text}}} & {value} & & & \\\\")
    if fals is not None:
        body.append(f"\\multicolumn{{2}}{{l}}{{true limit in}} & "
                    f"\\multicolumn{{4}}{{l}}{{$[{lo}, {fals}]$, relative width "
                    f"{_sci(d.get('falsified_gap'))}}} \\\\")
    if caption is None:
        caption = (f"Largest certified $h$ for \\texttt{{{latex_escape(name)}}}: the ladder of "
                   "certificate kinds (each rung starts from the best level below it) and the "
                   "bracket on the true limit. Bracket width: "
                   r"$(h_{\mathrm{fals}} - h_{\mathrm{lo}}) / h_{\mathrm{fals}}$ after the rung.")
    note = f"lmicons max-h {name}: {d.get('verdict', '')}"
    cex = (d.get("counterexample") or {}).get("cycle_text")
    if cex:
        note += f"; h_fals from the cycle {cex}"
    return _wrap(body, "lrrrrr", caption, label, note)


# ---------------------------------------------------------------------------- studies
def _study_table(summary: Sequence[Mapping[str, Any]], task: str, name: str,
                 caption: str | None, label: str | None) -> str:
    head1 = r"$n$ & $m$ & Rows & Failed"
    head2 = r" & & &"
    if task == "max-h":
        head1 += (r" & \multicolumn{2}{c}{$h_{\mathrm{lo}} / h_{\mathrm{nec}}$}"
                  r" & \multicolumn{2}{c}{Bracket width}")
        head2 += " & Median & Worst & Median & Worst"
        rules = r"\cmidrule(lr){5-6} \cmidrule(lr){7-8} \cmidrule(lr){9-10}"
    elif task == "rate":
        head1 += (r" & \multicolumn{2}{c}{$\alpha$ (certified)}"
                  r" & \multicolumn{2}{c}{$\alpha / \alpha_{\mathrm{limit}}$}")
        head2 += " & Median & Worst & Median & Worst"
        rules = r"\cmidrule(lr){5-6} \cmidrule(lr){7-8} \cmidrule(lr){9-10}"
    else:
        head1 += r" & Certified & Disproved & Inconclusive"
        head2 += " & & &"
        rules = r"\cmidrule(lr){8-9}"
    head1 += r" & \multicolumn{2}{c}{Seconds} \\"
    head2 += r" & Median & Max \\"
    body = [head1, rules, head2, r"\midrule"]
    for s in summary:
        line = f"{s['n']} & {s['m']} & {s['rows']} & {s['failed']}"
        if task == "max-h":
            line += (f" & {_num(s.get('ratio_median'), '.4f')} & "
                     f"{_num(s.get('ratio_worst'), '.4f')} & {_sci(s.get('bracket_median'))}"
                     f" & {_sci(s.get('bracket_worst'), 1)}")
        elif task == "rate":
            line += (f" & {_num(s.get('alpha_median'), '.4g')} & "
                     f"{_num(s.get('alpha_worst'), '.4g')} & "
                     f"{_num(s.get('alpha_ratio_median'), '.4f')} & "
                     f"{_num(s.get('alpha_ratio_worst'), '.4f')}")
        else:
            line += f" & {s['certified']} & {s['disproved']} & {s['inconclusive']}"
        line += (f" & {_num(s.get('seconds_median'), '.2f')} & "
                 f"{_num(s.get('seconds_max'), '.2f')} \\\\")
        body.append(line)
    cols = 10 if task in ("max-h", "rate") else 9
    spec = "rr" + "r" * (cols - 2)
    if caption is None:
        what = {"max-h": "how much of $h_{\\mathrm{nec}}$ is certified and the bracket on the "
                         "true limit (worst: the smallest ratio, the widest bracket)",
                "rate": "the certified combined rate against its mode-wise limit (worst: the "
                        "smallest)"}.get(task, "the verdicts")
        caption = (f"Study \\texttt{{{latex_escape(name)}}} (task \\texttt{{{task}}}), by "
                   f"number of agents $n$ and graphs $m$: {what}.")
    return _wrap(body, spec, caption, label, f"lmicons study {name} ({task})")


def latex_table(obj: Any, *, caption: str | None = None, label: str | None = None) -> str:
    """A LaTeX table (booktabs) of a ``max-h`` result or of a study's summary.

    Parameters
    ----------
    obj : MaxHResult, dict, SweepResult, str or Path
        A result of :func:`lmicons.max_certified_h` or its ``to_dict()`` (``lmicons max-h
        --json``); a :class:`~lmicons.SweepResult`; a sweep's output directory; a JSON file
        of a ``max-h`` result.
    caption : str, optional
        LaTeX of the caption (default: says what the table shows).
    label : str, optional
        ``\\label{...}`` of the table.

    Returns
    -------
    str
        A ``table`` environment: for ``max-h`` the ladder (one row per rung: size, certified
        ``h_lo``, bracket width, solves, seconds) and the bracket (``h_lo``, ``h_fals``,
        ``h_nec``); for a study one row per ``(n, m)`` with the columns of ``lmicons sweep
        --report``.

    Raises
    ------
    ArgumentError
        Not one of those.

    Examples
    --------
    >>> import lmicons
    >>> res = lmicons.max_certified_h(lmicons.GraphSet.example("path-3"))
    >>> tex = latex_table(res, label="tab:p3")
    >>> "\\\\toprule" in tex and "\\\\label{tab:p3}" in tex
    True
    >>> [line.strip() for line in tex.splitlines() if "h_{\\\\mathrm{nec}}$ (" in line]
    ['\\\\multicolumn{2}{l}{$h_{\\\\mathrm{nec}}$ (necessary)} & 0.6666666667 & & & \\\\\\\\']
    """
    if isinstance(obj, MaxHResult):
        return _max_h_table(obj.to_dict(), caption, label)
    if isinstance(obj, SweepResult):
        return _study_table(obj.summary, obj.task, obj.study, caption, label)
    if isinstance(obj, Mapping):
        if "ladder" in obj and "h_lo" in obj:
            return _max_h_table(obj, caption, label)
        raise ArgumentError("latex_table takes a max-h result (with 'ladder' and 'h_lo'), a "
                            "sweep result or directory")
    if isinstance(obj, (str, Path)):
        path = Path(obj)
        if path.is_dir() or path.suffix == ".parquet":
            rows = read_table(path)
            if not rows:
                raise ArgumentError(f"{path}: the study's table has no rows")
            name = rows[0].get("study") or (path if path.is_dir() else path.parent).name
            return _study_table(summarize(rows), rows[0]["task"], str(name), caption, label)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ArgumentError(f"{path}: not a JSON file: {exc}") from None
        if isinstance(data, Mapping) and "ladder" in data and "h_lo" in data:
            return _max_h_table(data, caption, label)
        raise ArgumentError(f"{path}: not a max-h result (lmicons max-h --json writes one) "
                            "nor a sweep directory")
    raise ArgumentError(f"latex_table: cannot make a table of a {type(obj).__name__}")
