"""The dwell-time commands of ``lmicons``: ``max-h --dwell K[,TAU|,dt]`` and ``dwell``.

``lmicons dwell GRAPHS --dwell 1,2,3,5 [--tau T] [--dt-only] [--json] [--plot OUT.png]`` prints the
largest certified ``h`` for each dwell (:func:`lmicons.dwell_table`); with ``--h H`` it
answers the other question, the smallest DT dwell certified at ``H``
(:func:`lmicons.min_dwell`). Exit codes as for every command: 0 certified (every row), 1
disproved, 3 inconclusive, 2 usage or input error.
"""

from __future__ import annotations

import argparse
from typing import Any, TextIO

from ..errors import ArgumentError
from ..model.dwell import as_dwell
from .common import EXIT, _emit, _graphs, _save, agent_option

__all__ = ["add_dwell_parser", "cmd_dwell", "cmd_max_h_dwell"]


def _ks(text: str) -> list[int]:
    try:
        ks = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected integers >= 1 separated by commas, got "
                                         f"{text!r}") from None
    if not ks or min(ks) < 1:
        raise argparse.ArgumentTypeError(f"expected integers >= 1 separated by commas, got "
                                         f"{text!r}")
    return ks


def cmd_max_h_dwell(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``lmicons max-h GRAPHS --dwell K[,TAU|,dt]``: :func:`lmicons.max_certified_h` with
    ``dwell=`` (the other ``max-h`` options that apply: ``--rtol``, ``--max-solves``,
    ``--no-falsify``, ``--max-length``, ``--save``, ``--save-counterexample``, ``--trace``,
    ``--quiet``, ``--json``)."""
    from ..search.maxh import max_certified_h  # noqa: PLC0415

    dwell = as_dwell(args.dwell, source="--dwell")
    if getattr(args, "sector", None) is not None:
        raise ArgumentError("--dwell and --sector cannot be combined")
    with args.progress as prog:
        r = max_certified_h(_graphs(args.graphs), rtol=args.rtol, max_solves=args.max_solves,
                            progress=prog, falsify=not args.no_falsify,
                            falsify_options={"max_length": args.max_length}, dwell=dwell)
    _emit(args, r, out)
    if args.trace and not args.json:
        out.write("\n  search trace:\n")
        for s in r.trace:
            out.write(f"    {s}\n")
    _save(args, r.certificate, err)
    _save(args, r.counterexample, err, dest="save_counterexample", what="counterexample")
    return EXIT[r.verdict]


def cmd_dwell(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``lmicons dwell GRAPHS``: the dwell table, or with ``--h`` the smallest dwell."""
    from ..search.dwelltable import dwell_table, min_dwell  # noqa: PLC0415

    gs = _graphs(args.graphs)
    ct = not args.dt_only
    if args.dt_only and args.tau not in (None, "0"):
        raise ArgumentError("--tau is the CT dwell: it does not go with --dt-only")
    tau = args.tau or "0"
    if args.h is not None:
        with args.progress:
            m = min_dwell(gs, args.h, tau=tau, ct=ct, K_max=args.k_max,
                          falsify=not args.no_falsify)
        _emit(args, m, out)
        if args.save and m.certificate is not None:
            err.write(f"lmicons: certificate written to {m.certificate.save(args.save)}\n")
        if m.K_certified is not None:
            return 0
        hopeless = m.counterexample is not None and len(m.counterexample.cycle) == 1
        return 1 if hopeless else 3          # 1: one DT mode diverges, no dwell helps
    with args.progress:
        t = dwell_table(gs, args.K, tau=tau, ct=ct, rtol=args.rtol, max_solves=args.max_solves,
                        falsify=not args.no_falsify)
    _emit(args, t, out)
    if args.plot:
        from ..simulation.dwellplot import plot_dwell  # noqa: PLC0415 - matplotlib only when asked

        plot_dwell(t, path=args.plot)
        err.write(f"lmicons: figure written to {args.plot}\n")
    verdicts = {r.verdict for r in t.rows}
    return 0 if verdicts == {"CERTIFIED"} else (1 if "DISPROVED" in verdicts else 3)


def add_dwell_parser(sub: Any, common: Any) -> None:
    """Register ``lmicons dwell`` (``sub``: the subparsers; ``common``: adds ``--json``)."""
    sp = sub.add_parser("dwell", aliases=["dwell-table"],
                        help="largest certified h for each dwell time (dwell_table; or, with "
                             "--h, the smallest dwell certified at h: min_dwell)")
    sp.add_argument("graphs", metavar="GRAPHS",
                    help="a graph-set file (JSON or YAML) or the name of a built-in example "
                         "(lmicons examples)")
    sp.add_argument("--dwell", "--K", dest="K", type=_ks, default=[1, 2, 3, 5],
                    metavar="K1,K2,...",
                    help="DT dwells, as max-h --dwell K: each DT graph held for at least K "
                         "steps (1,2,3,5; --K is the former name)")
    sp.add_argument("--tau", default=None, metavar="T",
                    help="CT dwell: each CT graph held for at least T time units (exact; "
                         "default 0: any duration)")
    sp.add_argument("--dt-only", action="store_true",
                    help="DT modes only (the sampled network alone, no CT segments)")
    sp.add_argument("--h", default=None, metavar="H",
                    help="instead: the smallest DT dwell K certified at this h")
    sp.add_argument("--k-max", type=int, default=64, help="with --h: the largest K tried (64)")
    sp.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (1e-6)")
    sp.add_argument("--max-solves", type=int, default=24,
                    help="SDP budget per search (24)")
    sp.add_argument("--no-falsify", action="store_true",
                    help="skip the dwell-respecting counterexample search")
    sp.add_argument("--plot", metavar="OUT.png", help="write the h-versus-dwell figure there")
    sp.add_argument("--save", metavar="F", help="with --h: write the certificate to F")
    agent_option(sp)
    common(sp)
    sp.set_defaults(func=cmd_dwell)
