"""Benchmark: does the default ``max-h`` reach the exact limit on small directed rings (issue 25)?

Every row runs ``lmicons.max_certified_h(gs)`` (the default, as users run it) in a fresh
subprocess, twice in the same run: on this checkout's code ("after") and on a baseline
checkout given by ``--baseline`` (default ``/work/main``: "before"), so that the two columns
see the same machine and load. Each subprocess reports wall seconds and CPU seconds
(``time.process_time``: the machine is shared), the bracket ``(h_fals - h_lo) / h_fals``, the
certificate's kind and whether it re-checks.

Sets (seeded, the same everywhere):

* ``ring{u,w}-N-O-S``: a directed ring ``1 -> 2 -> ... -> N -> 1`` (unit weights ``u``, or
  weights drawn from {1, 2, 3} ``w``) switching with ``O`` = 1 or 2 other digraphs,
  ``random_graph_set("random-directed", N, O, p="0.3", weights=[1, 2], seed=S)`` (each with
  a spanning tree), for N = 4..10 and seeds 0, 1;
* ``chord-N-S``: a directed ring and the same ring with one random chord (a near-commuting
  pair: its fastest cycles are long);
* ``four-3-S``: ``random_graph_set("random-directed", 4, 3, p="0.3", weights=[1, 2],
  seed=S)`` for S = 14, 45: four agents, three graphs, whose limit is ``h_nec`` of one DT mode
  with a complex pair (SOS degree 4 leaves 3.2e-5 and 2.3e-5 there).

Targets (issue 25): bracket <= 1e-5 in < 60 s each, and no set where the baseline certified
more. Results go to benchmarks/results/exact_limit.json (rows merged by name); a markdown table
is printed.

Usage::

    python benchmarks/bench_exact_limit.py                    # every row
    python benchmarks/bench_exact_limit.py --only ringu-8-1-0 --baseline /work/main
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TARGET = (1e-5, 60.0)

ROWS = ([f"ring{w}-{n}-{o}-{s}" for n in range(4, 11) for o in (1, 2) for w in "uw"
         for s in (0, 1)]
        + [f"chord-{n}-{s}" for n in (6, 8, 10) for s in (0, 1)]
        + ["four-3-14", "four-3-45"])


def graph_set(name: str):
    import numpy as np

    import lmicons

    kind, *args = name.split("-")
    if kind == "four":
        return lmicons.random_graph_set("random-directed", 4, 3, p="0.3", weights=[1, 2],
                                        seed=int(args[1]))
    if kind == "chord":
        n, s = map(int, args)
        rng = np.random.default_rng(2000 + s)
        ring = [[1 if j == (i - 1) % n else 0 for j in range(n)] for i in range(n)]
        chord = [row[:] for row in ring]
        u, v = (int(x) for x in rng.choice(n, 2, replace=False))
        chord[v][u] = 1
        return lmicons.GraphSet.from_adjacency([ring, chord], names=["ring", "chord"],
                                               name=name)
    n, o, s = map(int, args)
    rng = np.random.default_rng(1000 + s)
    w = [int(x) for x in rng.integers(1, 4, n)] if kind == "ringw" else [1] * n
    ring = [[w[i] if j == (i - 1) % n else 0 for j in range(n)] for i in range(n)]
    others = lmicons.random_graph_set("random-directed", n, o, p="0.3", weights=[1, 2],
                                      seed=s)
    mats = [ring] + [[list(r) for r in a] for a in others.adjacency]
    return lmicons.GraphSet.from_adjacency(mats, names=["ring"] + [f"G{k + 2}" for k in
                                                                   range(o)], name=name)


def one(name: str) -> dict:
    import time

    import lmicons

    gs = graph_set(name)
    t0, c0 = time.perf_counter(), time.process_time()
    r = lmicons.max_certified_h(gs)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    ok = r.certificate is None or r.certificate.check().valid
    return {"name": name, "n": gs.n, "m": gs.m, "wall": wall, "cpu": cpu, "kind": r.kind,
            "h_lo": r.h_lo, "h_fals": r.h_fals, "bracket": r.falsified_gap, "recheck": ok,
            "certificate": type(r.certificate).__name__,
            "rungs": [{"name": st.name, "h_lo": st.h_lo, "seconds": st.seconds,
                       "note": st.note[:160]} for st in r.ladder],
            "load_average": os.getloadavg()[0]}


def run(name: str, code: Path, timeout: float) -> dict:
    env = dict(os.environ, PYTHONPATH=str(code))
    try:
        out = subprocess.run([sys.executable, __file__, "--one", name], capture_output=True,
                             text=True, timeout=timeout, check=False, env=env, cwd="/")
    except subprocess.TimeoutExpired:
        return {"name": name, "error": f"timeout after {timeout:.0f} s"}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"name": name, "error": out.stderr[-1500:]}
    return json.loads(lines[-1])


def _fmt(x) -> str:
    return "n/a" if x is None else f"{x:.1e}"


def table(rows: dict) -> str:
    lines = ["| set | n | m | before: bracket, kind, wall/CPU s | after: bracket, kind, wall/CPU s "
             "| target met | not worse |", "|---|---|---|---|---|---|---|"]
    for name in ROWS:
        r = rows.get(name)
        if r is None:
            continue
        b, a = r["before"], r["after"]
        if "error" in a or "error" in b:
            lines.append(f"| {name} | | | {b.get('error', '')[:40]} | {a.get('error', '')[:40]} "
                         "| | |")
            continue
        met = a["bracket"] is not None and a["bracket"] <= TARGET[0] and a["wall"] < TARGET[1]
        worse = (b["h_lo"] > a["h_lo"] * (1 + 1e-12))
        lines.append(f"| {name} | {a['n']} | {a['m']} | {_fmt(b['bracket'])}, {b['kind']}, "
                     f"{b['wall']:.1f}/{b['cpu']:.1f} | {_fmt(a['bracket'])}, {a['kind']}, "
                     f"{a['wall']:.1f}/{a['cpu']:.1f} | {'yes' if met else 'NO'} | "
                     f"{'NO' if worse else 'yes'} |")
    done = [r for r in rows.values() if "error" not in r["after"]]
    met = [r for r in done if r["after"]["bracket"] is not None
           and r["after"]["bracket"] <= TARGET[0] and r["after"]["wall"] < TARGET[1]]
    lines.append("")
    lines.append(f"{len(met)} of {len(done)} sets within the target "
                 f"(bracket <= {TARGET[0]:g} in < {TARGET[1]:g} s)")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", default=None)
    ap.add_argument("--baseline", default="/work/main")
    ap.add_argument("--timeout", type=float, default=900)
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one)))
        return
    path = HERE / "results" / "exact_limit.json"
    data = json.loads(path.read_text()) if path.exists() else {"rows": {}}
    data["machine"] = {"platform": platform.platform(), "cpus": os.cpu_count(),
                       "python": sys.version.split()[0], "baseline": args.baseline}
    for name in args.only or ROWS:
        row = {"before": run(name, Path(args.baseline), args.timeout),
               "after": run(name, ROOT, args.timeout)}
        data["rows"][name] = row
        path.write_text(json.dumps(data, indent=1) + "\n")
        a = row["after"]
        print(name, {k: a.get(k) for k in ("bracket", "kind", "wall", "cpu", "error")},
              "before", {k: row["before"].get(k) for k in ("bracket", "kind", "wall")},
              flush=True)
    print(table(data["rows"]))


if __name__ == "__main__":
    main()
