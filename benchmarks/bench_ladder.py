"""Benchmark: the default ``max-h`` (the whole ladder) side by side with the CQLF (issues 15, 16).

For every row, in fresh subprocesses (peak memory = the subprocess's maximum resident set size):

* **CQLF**: ``lmicons.max_certified_h(gs, degree=2)``: the quadratic certificate and the
  counterexample search (today's answer before the ladder);
* **default**: ``lmicons.max_certified_h(gs)`` as users run it: the stochastic rung, the CQLF,
  ``h_fals`` (the spectrum-maximizing cycle's crossing), the polytope, SOS and path-complete
  rungs within their size gates and work budget.

Reported: the bracket ``(h_fals - h_lo) / h_fals`` of each (against its own ``h_fals``; the
default's ``h_fals`` may be lower, when the polytope rung's cycle check is), the certificate's
kind, the rungs that ran, seconds, SDP solves, peak memory and the load. Every certificate is
re-checked (``check()``) in the subprocess.

Rows: ``pair`` (directed-switching-pair); ``chain-ring-6`` (a directed 6-chain and a directed
6-ring, unit weights); ``rand-N-S-P`` (``random_graph_set("random-directed", n=N, m=2, p=P,
weights=[1, 2], seed=S)``: the sets of bench_polytope.py whose limit is interior);
``copies-10-3`` (``random_graph_set("relabelled-copies", n=10, m=3, p="0.3", seed=0)``);
``chords-N-M[-S]`` (bench_large_n.py's chords family: a directed ring with ``max(2, n // 10)``
random chords and relabelled copies, seed ``S``, default 1); ``ring-100`` (the built-in
``relabelled-ring-100``). With ``--baseline PATH`` the default also runs on that checkout's
code (the "before" column, e.g. ``/work/main``) in the same run; every subprocess reports
wall and CPU seconds (``time.process_time``: the machine is shared).

Usage::

    python benchmarks/bench_ladder.py                       # every row
    python benchmarks/bench_ladder.py --only pair --only chords-10-3

Results go to benchmarks/results/ladder.json (rows merged by name) and a markdown table is
printed. The issue targets are listed per row (``TARGETS``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

RANDOM = [(4, 1, "0.3"), (4, 3, "0.3"), (4, 6, "0.3"), (4, 9, "0.3"), (4, 1, "0.5"),
          (5, 0, "0.3"), (5, 10, "0.3"), (5, 11, "0.3"), (5, 4, "0.5"), (5, 9, "0.5"),
          (6, 1, "0.3"), (6, 5, "0.3")]
ROWS = (["pair", "chain-ring-6"] + [f"rand-{n}-{s}-{p}" for n, s, p in RANDOM]
        + ["copies-10-3", "chords-10-3", "chords-12-3", "chords-12-3-2", "chords-14-3-3",
           "chords-15-3", "chords-15-3-2", "chords-20-2", "chords-20-3", "chords-25-2",
           "chords-25-2-2", "chords-25-3", "chords-30-2", "chords-30-3", "ring-100"])
#: (bracket, seconds) the issues ask of the default max-h
TARGETS = {"pair": (1e-5, 60), "chain-ring-6": (1e-6, 10), "copies-10-3": (5e-3, 240),
           "chords-10-3": (5e-3, 240), "ring-100": (0.10, 300)}
# issue 25: rings with chords, 12-15 agents <= 0.5%, 20-30 agents <= 2% (m = 2), <= 3% (m = 3),
# each within 5 minutes
for _name in ROWS:
    if _name.startswith("chords-") and _name != "chords-10-3":
        _n, _m = (int(x) for x in _name.split("-")[1:3])
        TARGETS[_name] = ((5e-3 if _n <= 15 else 2e-2 if _m == 2 else 3e-2), 300)
for _n, _s, _p in RANDOM:
    TARGETS[f"rand-{_n}-{_s}-{_p}"] = (1e-5, 60)


def graph_set(name: str):
    from bench_large_n import instance

    import lmicons

    if name == "pair":
        return lmicons.GraphSet.example("directed-switching-pair")
    if name == "chain-ring-6":
        n = 6
        chain = [[1 if j == i - 1 else 0 for j in range(n)] for i in range(n)]
        ring = [[1 if j == (i - 1) % n else 0 for j in range(n)] for i in range(n)]
        return lmicons.GraphSet.from_adjacency([chain, ring], name="chain-ring-6",
                                               names=["chain", "ring"])
    if name.startswith("rand-"):
        _, n, s, p = name.split("-")
        return lmicons.random_graph_set("random-directed", n=int(n), m=2, p=p,
                                        weights=[1, 2], seed=int(s))
    if name == "copies-10-3":
        return lmicons.random_graph_set("relabelled-copies", n=10, m=3, p="0.3", seed=0)
    if name == "ring-100":
        return lmicons.GraphSet.example("relabelled-ring-100")
    _, n, m, *seed = name.split("-")          # chords-N-M[-S]: seed S (default 1)
    return instance("chords", int(n), int(seed[0]) if seed else 1, m=int(m))


def one(name: str, mode: str) -> dict:
    import lmicons

    gs = graph_set(name)
    t0, c0 = time.perf_counter(), time.process_time()
    r = lmicons.max_certified_h(gs, degree=2) if mode == "cqlf" else lmicons.max_certified_h(gs)
    secs, cpu = time.perf_counter() - t0, time.process_time() - c0
    ok = r.certificate is None or r.certificate.check().valid
    return {"name": name, "mode": mode, "n": gs.n, "m": gs.m, "seconds": secs, "cpu": cpu,
            "kind": r.kind, "h_lo": r.h_lo, "h_fals": r.h_fals, "h_nec": r.h_nec,
            "bracket": r.falsified_gap, "sdp_solves": r.sdp_solves, "recheck": ok,
            "rungs": [{"name": st.name, "h_lo": st.h_lo, "bracket": st.bracket,
                       "solves": st.solves, "seconds": st.seconds,
                       "note": st.note[:160]} for st in r.ladder],
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "load_average": os.getloadavg()[0]}


def run(name: str, mode: str, timeout: float, code: Path | None = None) -> dict:
    load = os.getloadavg()[0]
    env = dict(os.environ, PYTHONPATH=str(code or HERE.parent))
    try:
        out = subprocess.run([sys.executable, __file__, "--one", f"{name}:{mode}"],
                             capture_output=True, text=True, timeout=timeout, check=False,
                             env=env)
    except subprocess.TimeoutExpired:
        return {"name": name, "mode": mode, "error": f"timeout after {timeout:.0f} s",
                "load_before": load}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"name": name, "mode": mode, "error": out.stderr[-2000:], "load_before": load}
    row = json.loads(lines[-1])
    row["load_before"] = load
    return row


def _pct(x: float | None) -> str:
    return "n/a" if x is None else (f"{100 * x:.2f}%" if x >= 1e-4 else f"{x:.1e}")


def table(rows: dict) -> str:
    lines = ["| set | n | m | CQLF bracket | before | default bracket | kind | rungs | s CQLF | "
             "s default (CPU) | target | met | load |", "|" + "---|" * 13]
    for name in ROWS:
        r = rows.get(name)
        if r is None:
            continue
        c, d = r.get("cqlf", {}), r.get("default", {})
        if "error" in d or "error" in c:
            lines.append(f"| {name} | | | {c.get('error', '')[:40]} | {d.get('error', '')[:40]}"
                         " | | | | | | | |")
            continue
        tgt = TARGETS.get(name)
        met = ("" if tgt is None else
               "yes" if d["bracket"] is not None and d["bracket"] <= tgt[0]
               and d["seconds"] <= tgt[1] else "no")
        rungs = ", ".join(st["name"] for st in d["rungs"] if st["h_lo"] is not None
                          and st["name"] not in ("CQLF",))
        b = r.get("before", {})
        before = ("" if not b else b.get("error", "")[:20] if "error" in b else
                  f"{_pct(b['bracket'])} {b['kind']}")
        cpu = f" ({d['cpu']:.0f})" if "cpu" in d else ""
        lines.append(f"| {name} | {d['n']} | {d['m']} | {_pct(c['bracket'])} | {before} | "
                     f"{_pct(d['bracket'])} | {d['kind']} | {rungs} | {c['seconds']:.1f} | "
                     f"{d['seconds']:.1f}{cpu} | "
                     f"{'' if tgt is None else f'{_pct(tgt[0])} in {tgt[1]} s'} | {met} | "
                     f"{d['load_before']:.1f} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", default=None)
    ap.add_argument("--timeout", type=float, default=1800)
    ap.add_argument("--baseline", default=None,
                    help="also run the default on this checkout's code (e.g. /work/main): "
                         "the 'before' column, in the same run")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        name, mode = args.one.split(":")
        print(json.dumps(one(name, mode)))
        return
    path = HERE / "results" / "ladder.json"
    data = json.loads(path.read_text()) if path.exists() else {"rows": {}}
    data["machine"] = {"platform": platform.platform(), "cpus": os.cpu_count(),
                       "python": sys.version.split()[0]}
    for name in args.only or ROWS:
        row = {"cqlf": run(name, "cqlf", args.timeout),
               "default": run(name, "default", args.timeout)}
        if args.baseline:
            row["before"] = run(name, "default", args.timeout, Path(args.baseline))
        data["rows"][name] = row
        path.write_text(json.dumps(data, indent=1) + "\n")
        d = row["default"]
        print(name, {k: d.get(k) for k in ("seconds", "kind", "bracket", "error")}, flush=True)
    print(table(data["rows"]))


if __name__ == "__main__":
    main()
