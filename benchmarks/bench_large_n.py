"""Benchmark: max_certified_h at n = 30-500 with the first-order solver (issue 11).

Families (seeded, m = 3 graphs on n agents):

* ``directed``: three random digraphs (a directed ring plus random edges, p = 0.25), the
  ``directed`` family of bench_max_h.py; the CQLF limit is (nearly) ``h_nec``.
* ``permuted``: one random digraph (ring + p = 0.15) and two relabelled copies.
* ``chords``: a sparse directed ring with ``max(2, n // 10)`` random chords and two
  relabelled copies; the limit is interior (about 0.76-0.84 ``h_nec``), so the upper end
  must come from a dual certificate.

Each row runs ``max_certified_h(gs, rtol=1e-2, falsify=False, solver="first-order")`` in a
fresh subprocess (peak memory = the subprocess's maximum resident set size, Python and
libraries included) and reports the time (exact checks included), first-order iterations,
``h_lo``, the proved ``h_hi`` and the proved gap ``(h_hi_proved - h_lo) / h_hi_proved``. At
n <= 30 the same instance is also run with Clarabel (``solver="clarabel"``, rtol 1e-2) in the
same run, side by side. The load average is recorded with every row (the machine is shared).

Usage::

    python benchmarks/bench_large_n.py                  # n = 30, 50, 100, 200, 300
    python benchmarks/bench_large_n.py --n 500          # add rows
    python benchmarks/bench_large_n.py --only chords:100

Results go to benchmarks/results/large_n.json (rows are merged by family, n, seed) and a
markdown table is printed.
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

import numpy as np

HERE = Path(__file__).resolve().parent
RTOL = 1e-2


def ring_plus(n: int, p: float, rng: np.random.Generator) -> np.ndarray:
    A = (rng.random((n, n)) < p).astype(float)
    np.fill_diagonal(A, 0.0)
    for i in range(n):
        A[i, (i - 1) % n] = 1.0  # i listens to i-1: a directed ring
    return A


def chord_ring(n: int, rng: np.random.Generator) -> np.ndarray:
    A = np.zeros((n, n))
    for i in range(n):
        A[i, (i - 1) % n] = 1.0
    for _ in range(max(2, n // 10)):
        u, v = rng.choice(n, 2, replace=False)
        A[v, u] = 1.0  # v listens to u
    return A


def instance(family: str, n: int, seed: int, m: int = 3):
    import lmicons

    rng = np.random.default_rng(seed)
    if family == "directed":
        mats = [ring_plus(n, 0.25, rng) for _ in range(m)]
    elif family in ("permuted", "chords"):
        A0 = ring_plus(n, 0.15, rng) if family == "permuted" else chord_ring(n, rng)
        mats = [A0]
        for _ in range(m - 1):
            p = rng.permutation(n)
            mats.append(A0[np.ix_(p, p)])
    else:
        raise ValueError(family)
    return lmicons.GraphSet.from_adjacency(mats, name=f"{family}-{n}-{m}-{seed}")


def one_row(family: str, n: int, seed: int, solver: str) -> dict:
    """Run one instance in this process; returns the row (called in a subprocess)."""
    import lmicons

    gs = instance(family, n, seed)
    t0 = time.perf_counter()
    r = lmicons.max_certified_h(gs, rtol=RTOL, falsify=False, solver=solver)
    seconds = time.perf_counter() - t0
    iters = 0
    for s in r.trace:
        if "total " in s.note:
            iters = max(iters, int(s.note.split("total ")[1].split(")")[0]))
    dual_iters = sum(int(s.note.split("(")[-1].split(" ")[0]) for s in r.trace
                     if s.kind == "dual")
    exact = sum(s.seconds for s in r.trace if s.kind in ("exact-check", "dual-check"))
    ok = r.certificate is not None
    return {
        "family": family, "n": n, "m": 3, "seed": seed, "solver": solver, "rtol": RTOL,
        "verdict": r.verdict.name, "h_nec": r.h_nec, "h_lo": r.h_lo,
        "h_hi_proved": r.h_hi_proved, "h_hi_proved_basis": r.h_hi_proved_basis,
        "proved_gap": (r.h_hi_proved - r.h_lo) / r.h_hi_proved if ok else None,
        "seconds": seconds, "exact_check_seconds": exact, "solves": r.sdp_solves,
        "primal_iterations": iters, "dual_iterations": dual_iters,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "load_average": os.getloadavg()[0],
    }


def run_row(family: str, n: int, seed: int, solver: str, timeout: float) -> dict:
    cmd = [sys.executable, __file__, "--row", f"{family}:{n}:{seed}:{solver}"]
    load = os.getloadavg()[0]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                             env=dict(os.environ), check=False)
    except subprocess.TimeoutExpired:
        return {"family": family, "n": n, "m": 3, "seed": seed, "solver": solver,
                "verdict": "TIMEOUT", "seconds": timeout, "load_average": load}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"family": family, "n": n, "m": 3, "seed": seed, "solver": solver,
                "verdict": "ERROR", "error": out.stderr[-2000:], "load_average": load}
    row = json.loads(lines[-1])
    row["load_before"] = load
    return row


def table(rows: list[dict]) -> str:
    head = ("| family | n | solver | time s | primal / dual iterations | h_lo / h_nec | "
            "h_hi proved / h_nec | proved gap | exact check s | peak MB | load |")
    lines = [head, "|" + "---|" * 11]
    for r in sorted(rows, key=lambda r: (r["family"], r["n"], r["solver"])):
        if r.get("verdict") in ("TIMEOUT", "ERROR"):
            lines.append(f"| {r['family']} | {r['n']} | {r['solver']} | {r['verdict']} "
                         f"({r.get('seconds', 0):.0f} s) | | | | | | | "
                         f"{r.get('load_average', 0):.1f} |")
            continue
        gap = f"{r['proved_gap']:.2e}" if r.get("proved_gap") is not None else "n/a"
        its = (f"{r['primal_iterations']} / {r['dual_iterations']}"
               if r["solver"] == "first-order" else f"{r['solves']} SDP solves")
        lines.append(
            f"| {r['family']} | {r['n']} | {r['solver']} | {r['seconds']:.1f} | {its} | "
            f"{r['h_lo'] / r['h_nec']:.5f} | {r['h_hi_proved'] / r['h_nec']:.5f} "
            f"({r['h_hi_proved_basis']}) | {gap} | {r['exact_check_seconds']:.2f} | "
            f"{r['peak_rss_mb']:.0f} | {r['load_average']:.1f} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--row", help=argparse.SUPPRESS)
    ap.add_argument("--n", type=int, action="append", default=[],
                    help="agent counts (default 30, 50, 100, 200, 300)")
    ap.add_argument("--only", action="append", default=[], help="family:n (repeatable)")
    ap.add_argument("--families", default="directed,permuted,chords")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per row")
    ap.add_argument("--out", default=str(HERE / "results" / "large_n.json"))
    args = ap.parse_args()
    if args.row:
        family, n, seed, solver = args.row.split(":")
        print(json.dumps(one_row(family, int(n), int(seed), solver)), flush=True)
        return
    ns = args.n or [30, 50, 100, 200, 300]
    cases = [(f, n) for n in ns for f in args.families.split(",")]
    if args.only:
        cases = [(f, int(n)) for f, n in (s.split(":") for s in args.only)]
    out = Path(args.out)
    old = json.loads(out.read_text())["rows"] if out.exists() else []
    rows = {(r["family"], r["n"], r["seed"], r["solver"]): r for r in old}
    for family, n in cases:
        solvers = ["first-order"] + (["clarabel"] if n <= 30 else [])
        for solver in solvers:
            row = run_row(family, n, args.seed, solver, args.timeout)
            rows[(family, n, args.seed, solver)] = row
            print(json.dumps(row), flush=True)
            meta = {"rtol": RTOL, "python": platform.python_version(),
                    "machine": platform.machine(), "cores": os.cpu_count(),
                    "date": time.strftime("%Y-%m-%d %H:%M"),
                    "note": "one subprocess per row; peak_rss_mb = its maximum RSS; "
                            "load_average = 1-minute load when the row ended"}
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps({"meta": meta, "rows": list(rows.values())}, indent=1)
                           + "\n")
    print()
    print(table(list(rows.values())))


if __name__ == "__main__":
    main()
