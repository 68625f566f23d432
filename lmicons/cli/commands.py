"""The ``lmicons`` command: a thin layer over the Python API.

Exit codes: 0 certified / valid, 1 disproved / invalid, 3 inconclusive, 2 usage or input
error (a one-line message, no traceback).
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from typing import Any, TextIO

from .. import __version__
from ..counterexamples.falsify import find_counterexample
from ..errors import LmiconsError, LmiconsWarning
from ..model.bounds import analytic_bounds
from ..model.delay import parse_delay
from ..model.graphs import GraphSet, example_names, example_path
from ..proofs.counterexample import Counterexample
from ..proofs.jsonio import dumps
from ..proofs.registry import load_certificate, read_proof_file
from ..proofs.sector import SectorCertificate, SectorCounterexample
from ..proofs.verify import CheckResult
from ..search.certify import certify
from ..search.ladder import METHODS
from ..search.maxh import max_certified_h
from ..search.rates import max_decay_rate
from ..solvers.work import fatal_interrupts
from ..stages import recording, stage
from ..studies.sweep import cli_sweep
from .common import (
    EXIT,
    INTERRUPTED,
    USAGE_ERROR,
    _agent,
    _degree,
    _emit,
    _graphs,
    _positive_float,
    _positive_int,
    _Progress,
    _save,
    _sector,
    _trace_stages,
    agent_option,
    delay_option,
)
from .delay import add_delay_parser
from .dwell import add_dwell_parser, cmd_max_h_dwell
from .interrupt import interrupt_watchdog
from .outputs import (
    add_max_h_outputs,
    add_output_parsers,
    check_max_h_outputs,
    write_max_h_outputs,
)


def _cmd_bounds(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    with args.progress:
        b = analytic_bounds(_graphs(args.graphs), args.h)
    _emit(args, b, out)
    return 0


def _cmd_certify(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    with args.progress:
        r = certify(_graphs(args.graphs), args.h, rho_c=args.rho_c, kappa=args.kappa,
                    use_sdp=not args.no_sdp, falsify=not args.no_falsify, degree=args.degree,
                    sector=_sector(args), method=args.method, order=args.order,
                    time_limit=args.time_limit)
    _emit(args, r, out)
    _save(args, r.certificate, err)
    _save(args, r.counterexample, err, dest="save_counterexample", what="counterexample")
    return EXIT[r.verdict]


def _search_trace(args: argparse.Namespace, r: Any, out: TextIO) -> None:
    """``--trace`` of the searches: every step of the result's trace."""
    if args.trace and not args.json:
        out.write("\n  search trace:\n")
        for s in r.trace:
            out.write(f"    {s}\n")
        if not r.trace:
            out.write("    (no search step: see the stages)\n")


def _cmd_max_h(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    check_max_h_outputs(args)
    if args.dwell is not None:
        return cmd_max_h_dwell(args, out, err)
    sector = _sector(args)
    with args.progress as prog:
        dopts = {} if args.target is None else {"target": args.target}
        r = max_certified_h(_graphs(args.graphs), rtol=args.rtol, max_solves=args.max_solves,
                            progress=prog, falsify=not args.no_falsify,
                            falsify_options={"max_length": args.max_length},
                            degree=args.degree, degree_options=dopts, sector=sector,
                            solver=args.solver, method=args.method, order=args.order,
                            time_limit=args.time_limit)
    _emit(args, r, out)
    _search_trace(args, r, out)
    _save(args, r.certificate, err)
    _save(args, r.counterexample, err, dest="save_counterexample", what="counterexample")
    write_max_h_outputs(args, r, err)
    return EXIT[r.verdict]


def _cmd_falsify(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    taus = None if args.tau is None else [t for t in args.tau.split(",") if t.strip()]
    with args.progress:
        r = find_counterexample(_graphs(args.graphs), args.h, max_length=args.max_length,
                                taus=taus, modes=args.modes, norm=args.norm,
                                max_level=args.max_level, max_products=args.max_products,
                                sector=_sector(args), time_limit=args.time_limit)
    _emit(args, r, out)
    _save(args, r.counterexample, err, what="counterexample")
    return EXIT[r.verdict]


def _cmd_simulate(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from ..simulation.simulate import Schedule, simulate  # noqa: PLC0415 - keeps 'lmicons --help' light

    gs = _graphs(args.graphs)
    sector = _sector(args)
    if args.coupling is not None and sector is None:
        raise LmiconsError("--coupling needs --sector G1,G2 (the class the coupling lies in)")
    coupling = None if sector is None else (args.coupling or "tanh")
    if sector is not None:
        sector.coupling(coupling)  # an unknown name is an input error before any work
    if args.schedule is not None and args.random is not None:
        raise LmiconsError("give either --schedule F or --random SEED, not both")
    if args.schedule is not None:
        sched = Schedule.load(args.schedule)
    else:
        sched = Schedule.random(gs, 0 if args.random is None else args.random,
                                segments=args.segments, p_dt=args.p_dt)
    x0 = None
    if args.x0 is not None:
        try:
            x0 = [float(v) for v in args.x0.split(",") if v.strip()]
        except ValueError:
            raise LmiconsError(f"--x0 must be comma-separated numbers, got {args.x0!r}") from None
    cert, note = None, ""
    if args.certificate is not None:
        cert = load_certificate(args.certificate)
        if isinstance(cert, (Counterexample, SectorCounterexample)):
            raise LmiconsError(f"{args.certificate}: a counterexample, not a certificate")
        if (sector is not None) != isinstance(cert, SectorCertificate):
            raise LmiconsError(f"{args.certificate}: a run with --sector needs a sector "
                               "certificate, a linear run a linear one")
    with args.progress:
        if args.certificate is None and not args.no_bound:
            rate = max_decay_rate(gs, args.h, sector=sector)
            cert = rate.certificate
            if cert is None:
                note = f"no certified decay bound at this h: {rate.reason}"
        res = simulate(gs, args.h, sched, x0, certificate=cert, dt_duration=args.dt_duration,
                       coupling=coupling, sector=sector)
    if args.save_schedule:
        sched.save(args.save_schedule)
        err.write(f"lmicons: schedule written to {args.save_schedule}\n")
    if args.plot:
        from ..simulation.plot import plot_simulation  # noqa: PLC0415 - matplotlib only when plotting

        try:
            plot_simulation(res, path=args.plot)
        except ValueError as exc:  # matplotlib: unknown file format
            raise LmiconsError(f"--plot {args.plot}: {exc}") from None
        err.write(f"lmicons: figure written to {args.plot}\n")
    if args.json:
        out.write(dumps(res.to_dict()))
    else:
        out.write(str(res) + "\n")
        if note:
            out.write(f"  {note}\n")
    return 1 if res.bound_respected is False else 0


def _cmd_rate(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    with args.progress as prog:
        r = max_decay_rate(_graphs(args.graphs), args.h, rtol=args.rtol,
                           max_solves=args.max_solves, progress=prog, degree=args.degree,
                           sector=_sector(args), method=args.method, order=args.order,
                           time_limit=args.time_limit)
    _emit(args, r, out)
    _search_trace(args, r, out)
    c = r.certificate
    if args.save and c is not None:
        # the combined rate's certificate: one V for both rates, so its own rho_c and kappa
        # are weaker than the table's best ones, which come from separate certificates
        own = ", ".join(f"{k} = {float(getattr(c, k)):.10g}" for k in ("rho_c", "kappa")
                        if getattr(c, k, None) is not None)
        err.write(f"lmicons: the combined-rate (alpha) certificate: one V certifying "
                  f"{own} together; the best rho_c and kappa of the table are certified "
                  "separately (--save-rho-c, --save-kappa)\n")
    _save(args, c, err, what="combined-rate certificate")
    _save(args, r.rho_c_certificate, err, dest="save_rho_c", what="rho_c certificate")
    _save(args, r.kappa_certificate, err, dest="save_kappa", what="kappa certificate")
    return EXIT[r.verdict]


def _cmd_check(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    # not a proof file at all (not JSON, not an object, an unknown format, a graph-set
    # file): CertificateError, an input error (exit 2, one line naming the file)
    kind, data = read_proof_file(args.certificate)
    try:
        with args.progress, stage("reading and re-proving the file"):
            cert = kind.from_dict(data, source=str(args.certificate))
    except LmiconsError as exc:  # a proof file whose entries do not parse: an invalid proof
        res = CheckResult(False, str(exc))
        if args.json:
            out.write(dumps(res.to_dict()))
        else:
            out.write(f"INVALID: {exc}\n")
        return 1
    # a counterexample was already re-proved while loading (its evidence is recomputed)
    with args.progress, stage("exact check"):
        res = (cert.evidence if isinstance(cert, (Counterexample, SectorCounterexample))
               else cert.check())
    if args.json:
        d = res.to_dict()
        d["claim"] = cert.claim
        out.write(dumps(d))
    else:
        out.write(str(res) + "\n")
        if res.valid:
            out.write(f"\n  {cert.claim}\n")
    return 0 if res.valid else 1


def _cmd_sweep(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    return cli_sweep(args, out, err)


def _cmd_examples(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    rows = []
    for name in example_names():
        gs = GraphSet.load(example_path(name))
        rows.append({"name": name, "agents": gs.n, "graphs": gs.m,
                     "kind": "undirected" if gs.undirected else "directed",
                     "description": gs.description})
    if args.json:
        out.write(dumps(rows))
        return 0
    out.write(f"{'name':<26}{'agents':>7}{'graphs':>7}  {'kind':<11} description\n")
    for r in rows:
        d = r["description"]
        d = d if len(d) <= 70 else d[:67] + "..."
        out.write(f"{r['name']:<26}{r['agents']:>7}{r['graphs']:>7}  {r['kind']:<11} {d}\n")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``lmicons`` command.

    Subcommands ``bounds``, ``certify``, ``max-h``, ``dwell``, ``max-delay``, ``falsify``,
    ``simulate``, ``rate``, ``check``, ``sweep``, ``examples``, ``export``, ``plot-rates`` and
    ``plot-certificate``; each
    sets ``func`` to its handler, which :func:`main` calls.

    Returns
    -------
    argparse.ArgumentParser

    Examples
    --------
    >>> args = build_parser().parse_args(["certify", "path-3", "--h", "0.6"])
    >>> args.command, args.graphs, args.h, args.kappa
    ('certify', 'path-3', '0.6', '1')
    """
    p = argparse.ArgumentParser(
        prog="lmicons",
        description="Exactly re-checked certificates for the consensus of switched "
                    "(continuous/discrete-time) multi-agent systems.",
        epilog="GRAPHS is a graph-set file (JSON/YAML, a CSV edge list, GraphML or a MATLAB "
               ".mat file) or a built-in example name (see 'lmicons examples'). Exit codes: "
               "0 certified/valid, 1 disproved/invalid, 3 inconclusive, 2 usage or input error.")
    p.add_argument("--version", action="version", version=f"lmicons {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(sp: argparse.ArgumentParser, quiet: bool = True) -> None:
        sp.add_argument("--json", action="store_true", help="machine-readable output")
        if quiet:
            sp.add_argument("--quiet", action="store_true",
                            help="no progress line on stderr (by default one every few "
                                 "seconds while the command runs)")
        sp.add_argument("--trace", action="store_true",
                        help="after the result: every step of the search (max-h, rate) and "
                             "the stages the command went through, with their times")

    def graphs(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("graphs", metavar="GRAPHS",
                        help="a graph-set file (JSON or YAML) or the name of a built-in "
                             "example (lmicons examples)")

    def degree(sp: argparse.ArgumentParser, default: str, what: str) -> None:
        sp.add_argument("--degree", type=_degree, default=default, metavar="D",
                        help=f"degree of the Lyapunov function V: 2 (quadratic), 4, 6, 8, ... "
                             f"or auto ({what}; default {default})")
    def ladder_opts(sp: argparse.ArgumentParser, rates: bool = False) -> None:
        sp.add_argument("--method", default="auto", choices=list(METHODS),
                        help="the kinds of certificate the ladder climbs above the CQLF: "
                             "auto (all, cheapest first, within size gates), or one of them "
                             "(whatever the size)" + (
                                 "; for rates: cqlf (quadratic only), sos (the SOS degrees), "
                                 "path-complete (also lowers the DT factor with path-complete "
                                 "certificates up to --order); polytope certifies no rate"
                                 if rates else ""))
        sp.add_argument("--order", type=_positive_int, default=None, metavar="K",
                        help="highest De Bruijn order of the path-complete rungs (4, within "
                             "the size gates)")
        sp.add_argument("--time-limit", type=_positive_float, default=None,
                        metavar="SECONDS",
                        help="wall-clock limit on every stage, exact arithmetic included "
                             "(default none: every budget counts work, so the answer is the "
                             "same on every machine; a result the limit cut says so: "
                             "time_limited)")

    def sector_opt(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--sector", metavar="G1,G2", default=None,
                        help="the paper's nonlinear protocol: every odd coupling f with "
                             "G1 z <= f(z) <= G2 z for z > 0 (e.g. 0.5,1)")

    sp = sub.add_parser("bounds", aliases=["analytic-bounds"],
                        help="the paper's analytic bounds and h_nec (analytic_bounds)")
    graphs(sp)
    sp.add_argument("--h", default=None, help="also evaluate the rate formulas at this h")
    agent_option(sp)
    common(sp)
    sp.set_defaults(func=_cmd_bounds)

    sp = sub.add_parser("certify", help="certify or disprove consensus at one h (certify)")
    graphs(sp)
    sp.add_argument("--h", required=True, help="sampling period (exact decimal or p/q)")
    sp.add_argument("--rho-c", default="0", help="CT rate to certify (default 0)")
    sp.add_argument("--kappa", default="1", help="DT factor to certify (default 1)")
    sp.add_argument("--no-sdp", action="store_true", help="closed-form candidates only")
    sp.add_argument("--no-falsify", action="store_true",
                    help="no switching-cycle search when no CQLF is found")
    sp.add_argument("--save", metavar="F", help="write the certificate to F (JSON)")
    sp.add_argument("--save-counterexample", metavar="F",
                    help="write the counterexample (a diverging switching cycle) to F")
    degree(sp, "auto", "auto: quadratic, then the ladder's rungs within their size gates")
    ladder_opts(sp)
    sector_opt(sp)
    delay_option(sp)
    agent_option(sp)
    common(sp)
    sp.set_defaults(func=_cmd_certify)

    sp = sub.add_parser("max-h", aliases=["max-certified-h"],
                        help="largest certified sampling period, bracketed (max_certified_h)")
    graphs(sp)
    sp.add_argument("--rtol", type=float, default=1e-6, help="relative bracket width (1e-6)")
    sp.add_argument("--max-solves", type=int, default=40, help="SDP budget (40)")
    sp.add_argument("--save", metavar="F", help="write the certificate at h_lo to F (JSON)")
    sp.add_argument("--no-falsify", action="store_true",
                    help="skip the counterexample search for h_fals")
    sp.add_argument("--max-length", type=_positive_int, default=16,
                    help="longest switching cycle searched for h_fals (16)")
    sp.add_argument("--save-counterexample", metavar="F",
                    help="write the counterexample at h_fals to F (JSON)")
    degree(sp, "auto", "auto: climb the ladder (polytope, SOS 4, 6, 8, path-complete orders "
                       "1-3) while the bracket [h_lo, h_fals] is wider than --target, within "
                       "size gates and a work budget; D: SOS degrees up to D")
    sp.add_argument("--target", type=float, default=None,
                    help="degree=auto: stop climbing below this relative bracket width "
                         "(0.005)")
    ladder_opts(sp)
    sector_opt(sp)
    sp.add_argument("--solver", choices=("auto", "clarabel", "first-order"), default="auto",
                    help="SDP seam: Clarabel below 36 agents, first order from there on "
                         "(auto), or forced")
    sp.add_argument("--dwell", metavar="K[,TAU|,dt]", default=None,
                    help="switching with dwell times: each DT graph held >= K steps (and each "
                         "CT graph >= TAU, or DT modes only)")
    delay_option(sp)
    agent_option(sp)
    add_max_h_outputs(sp)
    common(sp)
    sp.set_defaults(func=_cmd_max_h)
    add_dwell_parser(sub, common)
    add_delay_parser(sub, common)

    sp = sub.add_parser("falsify", aliases=["find-counterexample"],
                        help="search a switching cycle that does not converge at h "
                             "(find_counterexample)")
    graphs(sp)
    sp.add_argument("--h", required=True, help="sampling period (exact decimal or p/q)")
    sp.add_argument("--max-length", type=_positive_int, default=None,
                    help="longest cycle searched (default: deepen until the work budget)")
    sp.add_argument("--max-products", type=_positive_int, default=None,
                    help="work budget: products examined (default scaled with n: "
                         "2e8 / ((n-1)^3 + 1000), between 200 and 200000)")
    sp.add_argument("--time-limit", type=_positive_float, default=None, metavar="SECONDS",
                    help="wall-clock limit on every stage (default none: the budget counts "
                         "work, and the answer is the same on every machine)")
    sp.add_argument("--tau", default=None, metavar="T1,T2",
                    help="CT durations to use as steps (default h/2,2h; '' for DT only)")
    sp.add_argument("--modes", default="CT+DT", choices=["CT+DT", "DT", "CT"],
                    help="kinds of steps (CT+DT)")
    sp.add_argument("--norm", default="auto", choices=["auto", "sdp", "identity"],
                    help="pruning norm: least-violating CQLF at h (sdp), Euclidean (identity), "
                         "or sdp up to n = 31 agents (auto)")
    sp.add_argument("--max-level", type=_positive_int, default=20000,
                    help="products kept per cycle length (20000)")
    sp.add_argument("--save", metavar="F", help="write the counterexample to F (JSON)")
    sector_opt(sp)
    delay_option(sp)
    agent_option(sp)
    common(sp)
    sp.set_defaults(func=_cmd_falsify)

    sp = sub.add_parser("simulate", help="simulate a switching schedule (and plot it)")
    graphs(sp)
    sp.add_argument("--h", required=True, help="sampling period")
    sp.add_argument("--schedule", metavar="F", help="schedule JSON file")
    sp.add_argument("--random", type=int, metavar="SEED",
                    help="seeded random schedule (the default, with seed 0)")
    sp.add_argument("--segments", type=_positive_int, default=40,
                    help="random schedule: draws (40)")
    sp.add_argument("--p-dt", type=float, default=0.5,
                    help="random schedule: probability of a DT draw (0.5)")
    sp.add_argument("--x0", default=None, metavar="X1,X2,...",
                    help="initial state (default 1, 2, ..., n)")
    sp.add_argument("--dt-duration", type=float, default=1.0,
                    help="time units per DT step (1, the paper's t = t_c + t_d)")
    sp.add_argument("--certificate", metavar="CERT",
                    help="draw V and the bound of this certificate (default: the best "
                         "certified decay rate at h)")
    sp.add_argument("--no-bound", action="store_true", help="no V panel (no certificate)")
    sp.add_argument("--plot", metavar="OUT.png", help="write the figure there")
    sp.add_argument("--save-schedule", metavar="F", help="write the schedule to F (JSON)")
    sector_opt(sp)
    sp.add_argument("--coupling", metavar="NAME", default=None,
                    help="with --sector: the coupling f to run (tanh, sat, rational, wavy, "
                         "lower, upper; default tanh)")
    delay_option(sp)
    agent_option(sp)
    common(sp)
    sp.set_defaults(func=_cmd_simulate)

    sp = sub.add_parser("rate", aliases=["max-decay-rate"],
                        help="best certified decay rates at h (max_decay_rate)")
    graphs(sp)
    sp.add_argument("--h", required=True, help="sampling period")
    sp.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (1e-6)")
    sp.add_argument("--max-solves", type=int, default=40, help="SDP budget per search (40)")
    sp.add_argument("--save", metavar="F",
                    help="write the combined-rate (alpha) certificate to F: one V certifying "
                         "its own rho_c and kappa together, weaker than the table's best ones")
    sp.add_argument("--save-rho-c", metavar="F", help="write the best rho_c's certificate to F")
    sp.add_argument("--save-kappa", metavar="F", help="write the best kappa's certificate to F")
    degree(sp, "2", "the quadratic V; auto: SOS degrees 4, 6, 8 for each rate while it "
                    "stays short of its limit, within the size gates (minutes where the "
                    "quadratic takes a second, so not the default)")
    ladder_opts(sp, rates=True)
    sector_opt(sp)
    delay_option(sp)
    agent_option(sp)
    common(sp)
    sp.set_defaults(func=_cmd_rate)

    sp = sub.add_parser(
        "check", help="re-prove a certificate or counterexample file exactly",
        description="Re-prove a proof file of any kind (certificate or counterexample) "
                    "exactly, with no solver. Exit codes: 0 valid, 1 invalid (a proof file "
                    "that does not re-prove, or whose entries do not parse), 2 not a proof "
                    "file at all (missing, not JSON, not a JSON object, an unknown format, a "
                    "graph-set file).")
    sp.add_argument("certificate", metavar="CERT",
                    help="a certificate or counterexample file (JSON) written by --save")
    common(sp)
    sp.set_defaults(func=_cmd_check)

    sp = sub.add_parser(
        "sweep", help="run a study over many graph sets on Dask (resumable), or --report",
        description="Run a study file (YAML/JSON: task, h, options, graphs) with one Dask "
                    "task per graph set, on a local cluster of K worker processes or on an "
                    "existing Dask cluster. Every finished row is recorded in DIR/rows.jsonl; "
                    "rerunning resumes. Writes DIR/results.parquet, DIR/certificates/ and "
                    "DIR/summary.png. Exit codes: 0 all rows done, 1 some rows failed "
                    "(--report: or are not trusted; --verify: a mismatch), 130 interrupted, "
                    "2 usage or input error.")
    sp.add_argument("study", nargs="?", metavar="STUDY", help="study file (YAML or JSON)")
    sp.add_argument("--out", metavar="DIR", help="output directory (resumed if it exists)")
    sp.add_argument("--workers", type=_positive_int, metavar="K",
                    help="worker processes of the local cluster (default: cores)")
    sp.add_argument("--scheduler", metavar="ADDRESS",
                    help="submit to a running Dask scheduler (tcp://host:port) instead")
    sp.add_argument("--report", metavar="DIR",
                    help="redraw the summary table and figure of DIR from its table "
                         "(rows whose files are missing or changed are listed on stderr; exit 1)")
    sp.add_argument("--verify", metavar="DIR",
                    help="re-prove every file of DIR exactly and check every row's numbers "
                         "against its files: one line per mismatch, exit 1 if any")
    sp.add_argument("--retry-errors", action="store_true",
                    help="compute rows recorded with an error again")
    sp.add_argument("--memory-limit", metavar="SIZE", default=None,
                    help="memory per local worker, e.g. 2GiB (default: Dask's share)")
    sp.add_argument("--timeout", type=float, default=30.0, metavar="SECONDS",
                    help="wait this long for the scheduler (30)")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    common(sp, quiet=False)
    sp.set_defaults(func=_cmd_sweep)

    sp = sub.add_parser("examples", help="list the built-in example graph sets")
    common(sp)
    sp.set_defaults(func=_cmd_examples)
    add_output_parsers(sub, common)
    return p


def main(argv: Sequence[str] | None = None, *, stdout: TextIO | None = None,
         stderr: TextIO | None = None) -> int:
    """Run the ``lmicons`` command; returns the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name (default ``sys.argv[1:]``).
    stdout, stderr : text stream, optional
        Where output and messages go (default ``sys.stdout`` / ``sys.stderr``).

    Returns
    -------
    int
        0 certified / valid, 1 disproved / invalid, 3 inconclusive, 2 usage or input error.
        Input errors (:class:`~lmicons.errors.LmiconsError`, ``OSError``) are reported as
        one line on ``stderr``, not raised; an :class:`~lmicons.errors.LmiconsWarning` is
        printed as a warning line.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> main(["certify", "path-3", "--h", "0.6"], stdout=out, stderr=io.StringIO())
    0
    >>> out.getvalue().splitlines()[0]
    'CERTIFIED: path-3 at h = 3/5'
    >>> err = io.StringIO()
    >>> main(["certify", "no-such-set", "--h", "0.6"], stdout=out, stderr=err)
    2
    >>> err.getvalue()[:47]
    "lmicons: error: 'no-such-set' is neither a file"
    """
    out = stdout if stdout is not None else sys.stdout
    err = stderr if stderr is not None else sys.stderr
    if argv is None and threading.current_thread() is threading.main_thread():
        # the command line: Python's Ctrl-C again (lmicons._start gave the imports the
        # default action); KeyboardInterrupt is caught below
        signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return _main(argv, out, err)
    except KeyboardInterrupt:   # Ctrl-C outside a command's work (parsing): no traceback
        err.write("lmicons: interrupted\n")
        return INTERRUPTED


def _main(argv: Sequence[str] | None, out: TextIO, err: TextIO) -> int:
    parser = build_parser()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or usage error (2)
        return int(exc.code) if isinstance(exc.code, int) else USAGE_ERROR
    quiet = getattr(args, "quiet", False) or args.func is _cmd_sweep  # sweep: its own bar
    args.progress = _Progress(err, not quiet, command=args.command)
    # (sweep stops its cluster itself on Ctrl-C: no watcher that could cut that short)
    watchdog = interrupt_watchdog(err) if argv is None and args.func is not _cmd_sweep \
        else None
    fatal_interrupts(watchdog is not None)   # long flint calls: Ctrl-C ends the process
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if getattr(args, "agent", None) is not None and getattr(args, "graphs", None):
                args.graphs = _graphs(args.graphs).with_agent(_agent(args.agent))
            if getattr(args, "model_delay", None) is not None and getattr(args, "graphs", None):
                args.graphs = _graphs(args.graphs).with_delay(
                    parse_delay(args.model_delay, source="--delay"))
            with recording() as log:
                code = args.func(args, out, err)
            _trace_stages(args, log, out)
        except KeyboardInterrupt:  # Ctrl-C: a one-line message, no traceback
            args.progress.done()
            err.write("lmicons: interrupted\n")
            code = INTERRUPTED
        except BrokenPipeError:  # output piped into e.g. head: not an error
            code = 0
        except (LmiconsError, OSError) as exc:
            args.progress.done()
            err.write(f"lmicons: error: {exc}\n")
            code = USAGE_ERROR
        finally:
            args.progress.done()
            if watchdog is not None:
                watchdog()
                fatal_interrupts(False)
        for w in caught:
            if issubclass(w.category, LmiconsWarning):
                err.write(f"lmicons: warning: {w.message}\n")
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
