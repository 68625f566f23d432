"""Benchmark: CT switching with a communication delay (issue 26).

Each row runs ``lmicons.max_delay(gs, order=N)`` (relative structure, otherwise the defaults:
rtol 1e-3, 16 solves) on an undirected switching set and records the certified ``tau_lo``
against ``tau_nec``, the smallest single mode's exact limit ``pi / (2 lambda_max)`` (which the
switched limit cannot exceed), the proved ``tau_fals`` just above it, the solves and the
seconds (absolute, on this shared 2-core machine; the load average is recorded). Every
certificate and counterexample is re-checked (``check()``).

Sets (undirected, unit weights unless said):

* ``paper-example-2`` - the paper's Example 2 (6 agents, 3 graphs);
* ``und-5-2`` - ``random_graph_set("random-undirected", 5, 2, p="0.5", seed=1)``;
* ``und-6-3`` - ``random_graph_set("random-undirected", 6, 3, p="0.4", seed=2)``;
* ``und-5-3-w`` - ``random_graph_set("random-undirected", 5, 3, p="0.5", weights=[1, 2],
  seed=3)``;
* ``und-10-2`` (scale row, default order only) - ``random_graph_set("random-undirected", 10, 2,
  p="0.3", seed=4)``.

The issue's target: with the default options the certified ``tau`` is at least 0.8 of
``tau_nec`` on at least 3 of the 4 sets (it cannot exceed it); the distance is reported where
it is missed.

Usage::

    python benchmarks/bench_delay.py                 # orders 0-3 on the 4 sets, the scale row
    python benchmarks/bench_delay.py --orders 1      # the default order only

Results go to benchmarks/results/delay.json and a markdown table is printed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import lmicons
from lmicons.search.delay import DEFAULT_ORDER

HERE = Path(__file__).resolve().parent

SETS = {
    "paper-example-2": lambda: lmicons.GraphSet.example("paper-example-2"),
    "und-5-2": lambda: lmicons.random_graph_set("random-undirected", 5, 2, p="0.5", seed=1),
    "und-6-3": lambda: lmicons.random_graph_set("random-undirected", 6, 3, p="0.4", seed=2),
    "und-5-3-w": lambda: lmicons.random_graph_set("random-undirected", 5, 3, p="0.5",
                                                  weights=[1, 2], seed=3),
}
SCALE = {"und-10-2": lambda: lmicons.random_graph_set("random-undirected", 10, 2, p="0.3",
                                                      seed=4)}
TARGET = 0.8


def row(name: str, make, order: int) -> dict:
    gs = make()
    t0 = time.perf_counter()
    r = lmicons.max_delay(gs, order=order)
    secs = time.perf_counter() - t0
    ok_cert = r.certificate is not None and r.certificate.check().valid
    ok_cex = r.counterexample is not None and r.counterexample.check().valid
    return {"set": name, "n": gs.n, "m": gs.m, "order": order, "verdict": r.verdict.name,
            "tau_lo": r.tau_lo, "tau_nec": r.tau_nec, "tau_fals": r.tau_fals,
            "fraction": r.fraction, "tau_solver": r.tau_solver, "solves": r.sdp_solves,
            "seconds": round(secs, 2), "certificate_checks": ok_cert,
            "counterexample_checks": ok_cex, "load": os.getloadavg()[0]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--orders", default="0,1,2,3")
    args = ap.parse_args()
    orders = [int(o) for o in args.orders.split(",")]
    rows = []
    for name, make in SETS.items():
        for N in orders:
            rows.append(row(name, make, N))
            print(json.dumps(rows[-1]), flush=True)
    for name, make in SCALE.items():
        rows.append(row(name, make, DEFAULT_ORDER))
        print(json.dumps(rows[-1]), flush=True)
    default = [r for r in rows if r["order"] == DEFAULT_ORDER and r["set"] in SETS]
    met = [r for r in default if r["fraction"] is not None and r["fraction"] >= TARGET]
    summary = {"default_order": DEFAULT_ORDER, "target": TARGET,
               "sets_meeting_target": len(met), "sets": len(default),
               "missed": {r["set"]: TARGET - (r["fraction"] or 0) for r in default
                          if r not in met}}
    out = {"machine": platform.platform(), "cpus": os.cpu_count(), "rows": rows,
           "summary": summary}
    path = HERE / "results" / "delay.json"
    path.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print()
    print("| set | n | m | order | tau_lo | tau_nec | tau_lo / tau_nec | solves | seconds |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        frac = "n/a" if r["fraction"] is None else f"{r['fraction']:.4f}"
        print(f"| {r['set']} | {r['n']} | {r['m']} | {r['order']} | {r['tau_lo']:.6g} | "
              f"{r['tau_nec']:.6g} | {frac} | {r['solves']} | {r['seconds']} |")
    print(f"\ndefault order {DEFAULT_ORDER}: {len(met)} of {len(default)} sets at >= {TARGET} "
          f"of tau_nec; missed: {summary['missed'] or 'none'}")


if __name__ == "__main__":
    main()
