"""The delay command of ``lmicons``: ``max-delay`` (CT switching with a communication delay).

``lmicons max-delay GRAPHS [--structure relative|neighbours] [--order N]`` prints the bracket
``[tau_lo certified, tau_fals disproved]`` on the largest CT delay (:func:`lmicons.max_delay`);
with ``--delay tau=T[,structure=S]`` it decides that one delay instead
(:func:`lmicons.certify_delay`). Exit codes as for every command: 0 certified, 1 disproved,
3 inconclusive, 2 usage or input error.
"""

from __future__ import annotations

import argparse
from typing import Any, TextIO

from ..errors import ArgumentError
from ..model.delay import STRUCTURES, parse_delay
from .common import EXIT, _emit, _graphs, _positive_int, _save

__all__ = ["add_delay_parser", "cmd_max_delay"]


def cmd_max_delay(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``lmicons max-delay GRAPHS``: the bracket, or with ``--delay`` one decision."""
    from ..search.delay import certify_delay, max_delay  # noqa: PLC0415 - keeps --help light

    gs = _graphs(args.graphs)
    if args.h is not None:
        if args.delay is not None:
            raise ArgumentError("give --h (the largest DT delay d at h) or --delay (one CT "
                                "delay), not both")
        with args.progress as prog:
            r = max_delay(gs, h=args.h, structure=args.structure or "relative",
                          max_steps=args.max_steps, progress=prog)
        _emit(args, r, out)
        return EXIT[r.verdict]
    if args.delay is not None:
        d = parse_delay(args.delay)
        if d.tau is None:
            raise ArgumentError("--delay: max-delay decides CT delays: give tau=TIME (DT "
                                "delays d=STEPS are not covered by this command)")
        if args.structure is not None and args.structure != d.structure:
            raise ArgumentError(f"--structure {args.structure} disagrees with --delay "
                                f"structure={d.structure}")
        with args.progress:
            r = certify_delay(gs, d, order=args.order, falsify=not args.no_falsify)
        _emit(args, r, out)
        _save(args, r.certificate, err)
        _save(args, r.counterexample, err, dest="save_counterexample", what="counterexample")
        return EXIT[r.verdict]
    with args.progress as prog:
        r = max_delay(gs, structure=args.structure or "relative", order=args.order,
                      rtol=args.rtol, max_solves=args.max_solves,
                      falsify=not args.no_falsify, progress=prog)
    _emit(args, r, out)
    if args.trace and not args.json:
        out.write("\n  search trace:\n")
        for step in r.trace:
            out.write(f"    {step}\n")
    _save(args, r.certificate, err)
    _save(args, r.counterexample, err, dest="save_counterexample", what="counterexample")
    return EXIT[r.verdict]


def _rtol(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}") from None
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {v}")
    return v


def _order(text: str) -> int:
    from ..proofs.delay_lk import MAX_ORDER  # noqa: PLC0415

    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer in [0, {MAX_ORDER}], got "
                                         f"{text!r}") from None
    if not 0 <= v <= MAX_ORDER:
        raise argparse.ArgumentTypeError(f"expected an integer in [0, {MAX_ORDER}], got {v}")
    return v


def add_delay_parser(sub: Any, common: Any) -> None:
    """Register ``lmicons max-delay`` (``sub``: the subparsers; ``common``: adds ``--json``)."""
    from ..search.delay import DEFAULT_ORDER  # noqa: PLC0415

    sp = sub.add_parser(
        "max-delay", help="largest CT communication delay tau, bracketed (with --delay, "
                          "decide one tau; with --h, the largest DT delay d at h)",
        description="CT switching with a communication delay tau: the largest tau certified "
                    "by a Lyapunov-Krasovskii functional (every tau in [0, tau_lo]) and the "
                    "smallest disproved by one mode (a root of its characteristic "
                    "quasi-polynomial in Re s > 0). Single integrators.")
    sp.add_argument("graphs", metavar="GRAPHS")
    sp.add_argument("--structure", choices=list(STRUCTURES), default=None,
                    help="relative: x' = -L x(t - tau) (default); neighbours: "
                         "x' = -D x + A x(t - tau)")
    sp.add_argument("--delay", metavar="tau=T[,structure=S]", default=None,
                    help="instead: decide consensus at this one delay (exact T)")
    sp.add_argument("--h", default=None, metavar="H",
                    help="instead: the largest DT delay d (steps) at this sampling period, for "
                         "DT-only switching of the lifted history (every d <= d_lo certified)")
    sp.add_argument("--max-steps", type=_positive_int, default=32, metavar="D",
                    help="with --h: the largest d tried (32)")
    sp.add_argument("--order", type=_order, default=DEFAULT_ORDER, metavar="N",
                    help=f"Bessel-Legendre order of the functional: 0 Jensen, 1 Wirtinger, "
                         f"higher is stronger and slower (default {DEFAULT_ORDER})")
    sp.add_argument("--rtol", type=_rtol, default=1e-3,
                    help="relative width of the search bracket (1e-3)")
    sp.add_argument("--max-solves", type=_positive_int, default=16,
                    help="SDP budget (16)")
    sp.add_argument("--no-falsify", action="store_true",
                    help="no single-mode counterexample")
    sp.add_argument("--save", metavar="F", help="write the certificate to F (JSON)")
    sp.add_argument("--save-counterexample", metavar="F",
                    help="write the counterexample to F (JSON)")
    common(sp)
    sp.set_defaults(func=cmd_max_delay)
