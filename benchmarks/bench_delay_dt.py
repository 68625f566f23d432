"""Benchmark: DT switching with a delay of ``d`` steps (issue 26, part 1).

Each row runs ``lmicons.max_certified_h(gs, delay=lmicons.Delay(d=d))`` with the defaults
(relative structure, DT-only switching, falsification on) in a fresh subprocess, re-checks
the certificate and the counterexample exactly, and records the bracket
``(h_fals - h_lo) / h_fals``, the kind that certified, the lifted dimension
``(n - 1)(d + 1)``, wall and CPU seconds (absolute, on this shared 2-core machine: no peer
tool decides delayed switching, so there is no baseline to take a ratio against; the load
average is recorded, and CPU seconds are the load-independent part).

Sets:

* ``pair`` - the built-in ``directed-switching-pair`` (4 agents, 2 digraphs);
* ``dir-N-S`` - ``random_graph_set("random-directed", N, 2, p=0.4, weights=[1, 2],
  seed=S)``, directed switching pairs with 4-6 agents;
* ``dir-10-S`` - the same with 10 agents (p = 0.3), the scale rows.

The issue's targets: ``d = 1, 2, 3`` on directed switching pairs with 4-6 agents, bracket
``<= 1e-4`` in under 2 minutes each; on 10-agent sets ``<= 2%``. The distance is reported
where a target is missed.

Usage::

    python benchmarks/bench_delay_dt.py                   # every row
    python benchmarks/bench_delay_dt.py --only pair       # rows whose name starts so
    python benchmarks/bench_delay_dt.py --d 1 --d 2       # these delays only

Results go to benchmarks/results/delay_dt.json (rows merged by name); a markdown table is
printed.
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

SMALL = {"pair": "example:directed-switching-pair", "dir-4-1": "random:4:1:0.4",
         "dir-5-2": "random:5:2:0.4", "dir-6-3": "random:6:3:0.4"}
SCALE = {"dir-10-1": "random:10:1:0.3", "dir-10-2": "random:10:2:0.3"}
DELAYS = (1, 2, 3)
#: (bracket, seconds) the issue asks
TARGET_SMALL = (1e-4, 120.0)
TARGET_SCALE = (2e-2, None)

CHILD = r"""
import json, os, resource, sys, time
import lmicons
spec, d = sys.argv[1], int(sys.argv[2])
if spec.startswith("example:"):
    gs = lmicons.GraphSet.example(spec.split(":", 1)[1])
else:
    _, n, seed, p = spec.split(":")
    gs = lmicons.random_graph_set("random-directed", int(n), 2, p=p, weights=[1, 2],
                                  seed=int(seed))
t0 = time.perf_counter()
c0 = time.process_time()
r = lmicons.max_certified_h(gs, delay=lmicons.Delay(d=d))
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
cert = r.certificate is not None and r.certificate.check().valid
cex = r.counterexample is not None and r.counterexample.check().valid
lifted = gs.with_delay(lmicons.Delay(d=d))
print(json.dumps({"n": gs.n, "m": gs.m, "d": d, "dim": lifted.dim,
                  "verdict": r.verdict.name, "h_lo": r.h_lo, "h_fals": r.h_fals,
                  "bracket": (None if not r.h_fals or not r.h_lo
                              else (r.h_fals - r.h_lo) / r.h_fals),
                  "kind": r.kind, "pointwise": r.pointwise,
                  "certificate_checks": cert, "counterexample_checks": cex,
                  "wall_seconds": round(wall, 2), "cpu_seconds": round(cpu, 2),
                  "load": os.getloadavg()[0]}))
"""


def run(name: str, spec: str, d: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    p = subprocess.run([sys.executable, "-c", CHILD, spec, str(d)], capture_output=True,
                       text=True, env=env, cwd=ROOT)
    if p.returncode != 0:
        return {"row": f"{name}-d{d}", "error": p.stderr.strip().splitlines()[-1]}
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["row"] = f"{name}-d{d}"
    bracket, secs = TARGET_SMALL if name in SMALL else TARGET_SCALE
    out["target_bracket"], out["target_seconds"] = bracket, secs
    b = out["bracket"]
    out["met"] = (b is not None and b <= bracket
                  and (secs is None or out["wall_seconds"] <= secs))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", action="append", default=[])
    ap.add_argument("--d", type=int, action="append", default=[],
                    help="only these delays (default 1, 2, 3)")
    ap.add_argument("--out", type=Path, default=HERE / "results" / "delay_dt.json",
                    help="results file (rows merged by name)")
    args = ap.parse_args()
    path = args.out
    old = json.loads(path.read_text()) if path.exists() else {"rows": []}
    rows = {r["row"]: r for r in old["rows"]}
    for name, spec in {**SMALL, **SCALE}.items():
        if args.only and not any(name.startswith(o) for o in args.only):
            continue
        for d in args.d or DELAYS:
            r = run(name, spec, d)
            rows[r["row"]] = r
            print(json.dumps(r), flush=True)
    out = {"machine": platform.platform(), "cpus": os.cpu_count(),
           "rows": sorted(rows.values(), key=lambda r: r["row"])}
    path.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print("\n| row | n | d | dim | kind | h_lo | h_fals | bracket | wall s | cpu s | met |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in out["rows"]:
        if "error" in r:
            print(f"| {r['row']} | error: {r['error']} |")
            continue
        b = "n/a" if r["bracket"] is None else f"{r['bracket']:.2e}"
        print(f"| {r['row']} | {r['n']} | {r['d']} | {r['dim']} | {r['kind']} | "
              f"{r['h_lo']:.8g} | {r['h_fals'] or float('nan'):.8g} | {b} | "
              f"{r['wall_seconds']} | {r['cpu_seconds']} | {r['met']} |")


if __name__ == "__main__":
    main()
