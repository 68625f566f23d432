"""The ``lmicons`` commands that write files for other tools and papers.

* ``lmicons export FILE --to npz|npy|mat|csv|latex [--out DIR]``: a proof file's matrices
  (:func:`lmicons.export_certificate`), or a LaTeX table (:func:`lmicons.latex_table`) of a
  ``max-h --json`` result or a sweep's directory;
* ``lmicons plot-rates GRAPHS [--h-range LO,HI[,POINTS]] --out F.png``: the certified rates
  against ``h`` (:func:`lmicons.rate_curve`, :func:`lmicons.plot_rate_curve`);
* ``lmicons plot-certificate FILE --out F.png``: the level set of a certificate of a 3-agent
  set (:func:`lmicons.plot_level_set`);
* ``lmicons max-h ... --plot F.png --latex F.tex``: the ladder figure
  (:func:`lmicons.plot_ladder`) and table of the run (:func:`add_max_h_outputs`,
  :func:`write_max_h_outputs`).

Exit codes: 0 written, 2 usage or input error (``plot-rates``: 0 if every point is certified,
3 if not).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, TextIO

from ..errors import ArgumentError
from ..proofs.jsonio import dumps
from .common import _graphs, _positive_int

__all__ = ["add_output_parsers", "add_max_h_outputs", "check_max_h_outputs",
           "write_max_h_outputs"]

_TO = ("npz", "npy", "mat", "csv", "latex")


def _figure(fn: Any, target: str, *args: Any, **kw: Any) -> None:
    """Draw and save a figure; matplotlib's 'unknown format' is an input error."""
    try:
        fn(*args, path=target, **kw)
    except ValueError as exc:
        if isinstance(exc, ArgumentError):
            raise
        raise ArgumentError(f"{target}: {exc}") from None


# ---------------------------------------------------------------------------- export
def _cmd_export(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    src = Path(args.file)
    to = "latex" if args.latex else args.to
    if to is None:
        raise ArgumentError("say what to write: --to npz|npy|mat|csv|latex (or --latex)")
    if not src.exists():
        raise ArgumentError(f"{src}: no such file or directory")
    if to == "latex":
        from ..reports.latex import latex_table  # noqa: PLC0415

        tex = latex_table(src)
        if src.is_dir():
            target = Path(args.out or src) / "summary.tex"
        else:
            target = Path(args.out or src.parent) / f"{src.stem}.tex"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(tex, encoding="utf-8")
    else:
        from ..reports.export import export_certificate  # noqa: PLC0415

        if src.is_dir():
            raise ArgumentError(f"{src}: a directory; --to {to} exports a proof file (a "
                                "sweep's directory gives --to latex)")
        base = Path(args.out or src.parent)
        base.mkdir(parents=True, exist_ok=True)
        name = {"npz": f"{src.stem}.npz", "npy": f"{src.stem}.npz", "mat": f"{src.stem}.mat",
                "csv": f"{src.stem}-csv"}[to]
        target = export_certificate(src, base / name, to=to)
    if args.json:
        out.write(dumps({"written": str(target), "to": to}))
    else:
        out.write(f"{target}\n")
    return 0


# ---------------------------------------------------------------------------- figures
def _h_range(text: str) -> tuple[str, str, int | None]:
    parts = [t.strip() for t in text.split(",")]
    if len(parts) not in (2, 3) or not all(parts):
        raise argparse.ArgumentTypeError(f"expected LO,HI or LO,HI,POINTS, got {text!r}")
    points = None
    if len(parts) == 3:
        try:
            points = int(parts[2])
        except ValueError:
            raise argparse.ArgumentTypeError(f"POINTS must be an integer, got {parts[2]!r}"
                                             ) from None
    return parts[0], parts[1], points


def _cmd_plot_rates(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from ..reports.ratecurve import plot_rate_curve, rate_curve  # noqa: PLC0415

    gs = _graphs(args.graphs)
    h_range, points = None, args.points
    if args.h_range is not None:
        lo, hi, k = args.h_range
        h_range, points = (lo, hi), k or points
    curve = rate_curve(gs, h_range=h_range, points=points, degree=args.degree,
                       max_solves=args.max_solves)
    if args.json:
        out.write(dumps(curve.to_dict()))
    else:
        out.write(str(curve) + "\n")
    if args.out:
        _figure(plot_rate_curve, args.out, curve)
        err.write(f"lmicons: figure written to {args.out}\n")
    return 0 if all(p.verdict == "CERTIFIED" for p in curve.points) else 3


def _cmd_plot_certificate(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from ..reports.levelset import plot_level_set  # noqa: PLC0415

    _figure(plot_level_set, args.out, args.certificate, basis=args.basis,
            images=not args.no_images)
    if args.json:
        out.write(dumps({"written": args.out}))
    else:
        out.write(f"{args.out}\n")
    return 0


def add_output_parsers(sub: Any, common: Any) -> None:
    """Register ``export``, ``plot-rates`` and ``plot-certificate`` (``sub``: the
    subparsers; ``common``: adds ``--json``)."""
    sp = sub.add_parser(
        "export", help="a proof file's matrices as .npz/.mat/CSV, or a LaTeX table",
        description="Write the matrices of a certificate or counterexample file for NumPy "
                    "(.npz), MATLAB (.mat) or a spreadsheet (a directory of CSV files), in "
                    "both bases (keys ending _rat: y_i = x_i - x_n, the file's exact "
                    "rationals as doubles; _orth: the orthonormal basis of the SDPs), with "
                    "the reduced generators L_rat_s / L_orth_s, the DT maps and h; or a "
                    "LaTeX table (booktabs) of a 'lmicons max-h --json' result or of a "
                    "sweep's directory. Prints the path written.")
    sp.add_argument("file", metavar="FILE",
                    help="a proof file (JSON), a max-h result (JSON) or a sweep directory")
    sp.add_argument("--to", choices=_TO, default=None,
                    help="npz (npy: the same .npz archive), mat, csv, or latex")
    sp.add_argument("--latex", action="store_true", help="the same as --to latex")
    sp.add_argument("--out", metavar="DIR",
                    help="where to write (default: beside FILE; a sweep's summary.tex inside "
                         "its directory)")
    common(sp)
    sp.set_defaults(func=_cmd_export)

    sp = sub.add_parser(
        "plot-rates", help="certified decay rates against h, against the mode-wise limits",
        description="Run the best-decay-rate search at every h of a grid and print (and "
                    "with --out draw) the certified DT factor kappa and CT rate rho_c "
                    "against the mode-wise limits no CQLF beats. Exit code 0 when every h "
                    "is certified, 3 otherwise.")
    sp.add_argument("graphs", metavar="GRAPHS",
                    help="a graph-set file (JSON, YAML, CSV, GraphML, .mat) or example name")
    sp.add_argument("--h-range", type=_h_range, default=None, metavar="LO,HI[,POINTS]",
                    help="the grid of h (default h_nec/20 to 0.98 h_nec)")
    sp.add_argument("--points", type=_positive_int, default=10,
                    help="points of the grid when --h-range gives none (10)")
    sp.add_argument("--degree", default=2, type=int, metavar="D",
                    help="degree of V in the rate searches (2: quadratic)")
    sp.add_argument("--max-solves", type=int, default=40, help="SDP budget per search (40)")
    sp.add_argument("--out", metavar="OUT.png", help="write the figure there")
    common(sp)
    sp.set_defaults(func=_cmd_plot_rates)

    sp = sub.add_parser(
        "plot-certificate", help="the certified level set of a 3-agent certificate",
        description="Draw the certified level set {V = 1} of a certificate whose "
                    "disagreement subspace is 2-D (three agents): the ellipse of a "
                    "quadratic P, the level curve of an SOS V, the polytope of a polytope "
                    "certificate, the pieces of a path-complete or dwell certificate, with "
                    "the images under every DT map.")
    sp.add_argument("certificate", metavar="CERT", help="a certificate file (JSON)")
    sp.add_argument("--out", metavar="OUT.png", required=True, help="write the figure there")
    sp.add_argument("--basis", choices=("orthonormal", "rational"), default="orthonormal",
                    help="coordinates: y = Q x (orthonormal, default) or y_i = x_i - x_n")
    sp.add_argument("--no-images", action="store_true",
                    help="the level set alone, without its images under the DT maps")
    common(sp)
    sp.set_defaults(func=_cmd_plot_certificate)


# ---------------------------------------------------------------------------- max-h
def add_max_h_outputs(sp: argparse.ArgumentParser) -> None:
    """``max-h --plot F --latex F``: the ladder figure and table of the run."""
    sp.add_argument("--plot", metavar="OUT.png",
                    help="write the ladder figure: the certified h_lo of every rung against "
                         "h_fals and h_nec, and the bracket rung by rung")
    sp.add_argument("--latex", metavar="OUT.tex",
                    help="write a LaTeX table (booktabs) of the ladder and the bracket")


def check_max_h_outputs(args: argparse.Namespace) -> None:
    """Refuse ``--plot`` / ``--latex`` where they do not apply, before any work."""
    if getattr(args, "dwell", None) is not None and (getattr(args, "plot", None)
                                                     or getattr(args, "latex", None)):
        raise ArgumentError("--plot and --latex draw the ladder of arbitrary switching; with "
                            "--dwell use 'lmicons dwell GRAPHS --plot F'")


def write_max_h_outputs(args: argparse.Namespace, result: Any, err: TextIO) -> None:
    """Write the figure and the table a ``max-h`` run was asked for."""
    if getattr(args, "latex", None):
        from ..reports.latex import latex_table  # noqa: PLC0415

        Path(args.latex).write_text(latex_table(result), encoding="utf-8")
        err.write(f"lmicons: LaTeX table written to {args.latex}\n")
    if getattr(args, "plot", None):
        from ..reports.ladderplot import plot_ladder  # noqa: PLC0415

        try:
            _figure(plot_ladder, args.plot, result)
        except ArgumentError as exc:     # e.g. nothing certified: the run's answer stands
            err.write(f"lmicons: no figure written: {exc}\n")
            return
        err.write(f"lmicons: figure written to {args.plot}\n")
