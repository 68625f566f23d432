"""Benchmark: the same answer idle and under load, and what the default work budgets cost.

Issue 17. Two parts, each call in a fresh subprocess:

1. **Reproducibility.** The default ``lmicons.max_certified_h(gs)`` on directed switching sets
   of n = 20, 50 and 100 agents (bench_large_n.py's ``chords`` and ``directed`` families, m = 3),
   run twice: on a quiet machine and beside three CPU-bound processes (``while True: pass``).
   Every field of ``to_dict()`` but the times (keys ending in ``seconds``, ``created``,
   ``provenance``) must be identical; the row records whether it is and, if not, the first
   differing key.
2. **Budgets.** The times of the default ``max_certified_h(gs)`` (falsification on, the whole
   ladder) at n = 5, 20, 100 and 300 (``directed`` family), with the number of SDP solves,
   cycle-search products and the certificate's kind: the work budgets count solves,
   iterations and products, scaled with n (lmicons.search.ladder,
   lmicons.counterexamples.smp.product_budget,
   lmicons.solvers.firstorder.default_budget), and this is what they cost on this machine.

Usage::

    python benchmarks/bench_reproducible.py                 # both parts
    python benchmarks/bench_reproducible.py --part budgets --n 5 20

Results go to benchmarks/results/reproducible.json and markdown tables are printed. The load
average is recorded with every run (the machine is shared).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_large_n import instance  # noqa: E402


def scrub(x):
    if isinstance(x, dict):
        return {k: scrub(v) for k, v in x.items()
                if not (k.endswith("seconds") or k in ("created", "provenance"))}
    if isinstance(x, list):
        return [scrub(v) for v in x]
    return x


def first_difference(a, b, path="") -> str | None:
    if type(a) is not type(b):
        return path or "(root)"
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{path}.{k}"
            d = first_difference(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{path}[len]"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = first_difference(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return None
    return None if a == b else (path or "(root)")


def one(family: str, n: int, seed: int) -> dict:
    """Run the default max-h once, in this process."""
    import resource

    import lmicons

    gs = instance(family, n, seed)
    t0 = time.perf_counter()
    r = lmicons.max_certified_h(gs)
    secs = time.perf_counter() - t0
    return {"family": family, "n": n, "seed": seed, "seconds": secs, "kind": r.kind,
            "h_lo": r.h_lo, "h_fals": r.h_fals, "h_nec": r.h_nec, "bracket": r.falsified_gap,
            "sdp_solves": r.sdp_solves, "falsify_products": r.falsify_products,
            "rungs": [st.name for st in r.ladder], "time_limited": r.time_limited,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "result": scrub(r.to_dict())}


def run(family: str, n: int, seed: int, busy: int = 0, timeout: float = 3600) -> dict:
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(busy)]
    try:
        load = os.getloadavg()[0]
        out = subprocess.run([sys.executable, __file__, "--one", f"{family}:{n}:{seed}"],
                             capture_output=True, text=True, timeout=timeout, check=False)
    finally:
        for p in procs:
            p.kill()
            p.wait()
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"family": family, "n": n, "seed": seed, "error": out.stderr[-2000:]}
    row = json.loads(lines[-1])
    row["load_before"] = load
    row["busy_processes"] = busy
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("both", "repro", "budgets"), default="both")
    ap.add_argument("--n", type=int, nargs="*", default=None)
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        family, n, seed = args.one.split(":")
        print(json.dumps(one(family, int(n), int(seed))))
        return
    path = HERE / "results" / "reproducible.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    data["machine"] = {"platform": platform.platform(), "cpus": os.cpu_count(),
                       "python": sys.version.split()[0]}
    if args.part in ("both", "repro"):
        rows = []
        for family, n in [("chords", 20), ("directed", 50), ("chords", 100)]:
            if args.n and n not in args.n:
                continue
            idle = run(family, n, 1, busy=0)
            loaded = run(family, n, 1, busy=3)
            diff = (first_difference(idle.get("result"), loaded.get("result"))
                    if "result" in idle and "result" in loaded else "error")
            rows.append({"family": family, "n": n, "identical": diff is None,
                         "first_difference": diff, "h_lo": idle.get("h_lo"),
                         "h_fals": idle.get("h_fals"), "kind": idle.get("kind"),
                         "seconds_idle": idle.get("seconds"),
                         "seconds_loaded": loaded.get("seconds"),
                         "load_idle": idle.get("load_before"),
                         "load_loaded": loaded.get("load_before")})
            print(rows[-1], flush=True)
        data["reproducibility"] = rows
        print("\n| set | identical idle / loaded | kind | h_lo | h_fals | s idle | s loaded |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['family']}-{r['n']} | {r['identical']} ({r['first_difference']}) | "
                  f"{r['kind']} | {r['h_lo']} | {r['h_fals']} | {r['seconds_idle']:.1f} | "
                  f"{r['seconds_loaded']:.1f} |")
    if args.part in ("both", "budgets"):
        rows = []
        for n in args.n or [5, 20, 100, 300]:
            row = run("directed", n, 1)
            row.pop("result", None)
            rows.append(row)
            print({k: v for k, v in row.items() if k != "rungs"}, flush=True)
        data["budgets"] = rows
        print("\n| n | seconds | kind | SDP solves | cycle products | bracket | peak MB | load |")
        print("|---|---|---|---|---|---|---|---|")
        for r in rows:
            if "error" in r:
                print(f"| {r['n']} | error | | | | | | |")
                continue
            b = "n/a" if r["bracket"] is None else f"{r['bracket']:.2e}"
            print(f"| {r['n']} | {r['seconds']:.1f} | {r['kind']} | {r['sdp_solves']} | "
                  f"{r['falsify_products']} | {b} | {r['peak_rss_mb']:.0f} | "
                  f"{r['load_before']:.1f} |")
    path.write_text(json.dumps(data, indent=1) + "\n")


if __name__ == "__main__":
    main()
