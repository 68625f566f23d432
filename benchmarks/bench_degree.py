"""Benchmark: the degree ladder (polynomial SOS certificates) against the quadratic CQLF, in
the same run, on the sets where the quadratic leaves a gap.

Rows: ``directed-switching-pair`` and seeded random directed switching sets with n = 4-6 agents
and m = 2-3 graphs (the ``directed`` and ``permuted`` families of bench_max_h.py) whose
quadratic limit is interior (the CQLF's h_lo is below h_nec). Each row runs, as users run it
(falsification on):

* ``max_certified_h(gs, degree=2)``: today's quadratic search, the baseline;
* ``max_certified_h(gs)``: the default ``degree="auto"`` ladder (4, 6, 8 while the bracket
  [h_lo, h_fals] is wider than 0.5% and the lifted size is <= 35, within 60 s).

Reported: the bracket ``(h_fals - h_lo) / h_fals`` of each, the best degree, its lifted size,
the time of each, and the ladder's rungs; every certificate is re-checked exactly. Targets (issue
8): directed-switching-pair <= 0.5% in < 60 s; the random rows median <= 0.5%, worst <= 2%, each
< 120 s.

Usage::

    python benchmarks/bench_degree.py            # the README table
    python benchmarks/bench_degree.py --quick    # directed-switching-pair and two random rows
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import lmicons

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_max_h import instance  # noqa: E402


def interior_sets(per: int, quick: bool) -> list[lmicons.GraphSet]:
    """The first ``per`` seeds of each (family, n, m) whose CQLF limit is interior."""
    out = []
    combos = [(f, n, m) for f in ("directed", "permuted") for n in (4, 5, 6) for m in (2, 3)]
    if quick:
        combos = combos[:2]
    for family, n, m in combos:
        found = 0
        for seed in range(200):
            gs = instance(family, n, m, seed)
            if not gs.has_spanning_trees:
                continue
            r = lmicons.max_certified_h(gs, degree=2, falsify=False)
            if r.certificate is not None and r.h_lo < r.h_nec * (1 - 1e-4):
                out.append(gs)
                found += 1
                if found >= per:
                    break
    return out


def run_row(gs: lmicons.GraphSet) -> dict:
    t0 = time.perf_counter()
    q = lmicons.max_certified_h(gs, degree=2)
    tq = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = lmicons.max_certified_h(gs)
    tr = time.perf_counter() - t0
    for res in (q, r):
        assert res.certificate is None or res.certificate.check().valid
        if res.counterexample is not None:
            assert res.counterexample.check().valid
            assert res.certificate is None or res.certificate.h < res.counterexample.h
    return {
        "name": gs.name, "n": gs.n, "m": gs.m, "h_nec": r.h_nec,
        "h_fals": r.h_fals,
        "quadratic": {"h_lo": q.h_lo, "bracket": q.falsified_gap, "seconds": tq,
                      "solves": q.sdp_solves},
        "ladder": {"h_lo": r.h_lo, "bracket": r.falsified_gap, "seconds": tr,
                   "solves": r.sdp_solves, "degree": r.degree,
                   "rungs": [x.to_dict() for x in r.ladder]},
    }


def table(rows: list[dict]) -> str:
    head = ("| set | n | m | quadratic h_lo / h_fals | bracket (quadratic) | best degree | "
            "lifted size | bracket (ladder) | quadratic s | ladder s | rungs (degree: h_lo) |")
    out = [head, "|" + "---|" * 11]
    for r in rows:
        q, lad = r["quadratic"], r["ladder"]
        hf = r["h_fals"] or r["h_nec"]
        size = next((x["lifted_size"] for x in lad["rungs"] if x["degree"] == lad["degree"]),
                    r["n"] - 1)
        rungs = ", ".join(f"{x['degree']}: {x['h_lo']:.6f}" if x["h_lo"] is not None else
                          f"{x['degree']}: -" for x in lad["rungs"])

        def pct(x: float | None) -> str:
            return "n/a" if x is None else f"{100 * x:.3f}%"
        out.append(f"| {r['name']} | {r['n']} | {r['m']} | {q['h_lo'] / hf:.5f} | "
                   f"{pct(q['bracket'])} | {lad['degree']} | {size} | {pct(lad['bracket'])} | "
                   f"{q['seconds']:.1f} | {lad['seconds']:.1f} | {rungs} |")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--per", type=int, default=1, help="random sets per (family, n, m)")
    args = ap.parse_args()
    load = os.getloadavg()[0]
    sets = [lmicons.GraphSet.example("directed-switching-pair")]
    sets += interior_sets(args.per, args.quick)
    rows = []
    for gs in sets:
        row = run_row(gs)
        rows.append(row)
        print(f"{row['name']}: quadratic {row['quadratic']['bracket']}, ladder "
              f"{row['ladder']['bracket']} (degree {row['ladder']['degree']}, "
              f"{row['ladder']['seconds']:.1f} s)", flush=True)
    rnd = [r["ladder"]["bracket"] for r in rows[1:] if r["ladder"]["bracket"] is not None]
    summary = {
        "pair_bracket": rows[0]["ladder"]["bracket"], "pair_seconds": rows[0]["ladder"]["seconds"],
        "random_median_bracket": float(np.median(rnd)) if rnd else None,
        "random_worst_bracket": float(max(rnd)) if rnd else None,
        "random_worst_seconds": max(r["ladder"]["seconds"] for r in rows[1:]) if rows[1:]
        else None,
    }
    out = {"date": time.strftime("%Y-%m-%d"), "machine": platform.platform(),
           "cores": os.cpu_count(), "load_average_at_start": load,
           "load_average_at_end": os.getloadavg()[0], "lmicons": lmicons.__version__,
           "rows": rows, "summary": summary}
    path = Path(__file__).resolve().parent / "results" / "degree.json"
    path.write_text(json.dumps(out, indent=1))
    print(table(rows))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
