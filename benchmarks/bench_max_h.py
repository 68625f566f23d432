"""Benchmark: lmicons.max_certified_h against a naive baseline, in the same run.

Families (seeded, reproducible):

* ``directed``: m random digraphs on n agents, each a directed ring (so it has a spanning
  tree) plus random extra edges (p = 0.25); for these h* usually equals h_nec.
* ``permuted``: one random digraph (ring + p = 0.15) and m - 1 randomly relabelled copies;
  every graph has the same spectrum, h* is interior (h*/h_nec about 0.85-0.99).
* ``undirected``: m connected Watts-Strogatz graphs (k = 4, beta = 0.3).

The naive baseline is what one writes first: at each trial h a fresh cvxpy problem
(maximise t s.t. P >= t I, P - A_s^T P A_s >= t I, trace P = n - 1, A_s = I - h Lbar_s), solved
with Clarabel's default settings, and midpoint bisection on [0, h_nec] until
hi - lo <= rtol h_nec (about 20 solves). A solve counts as feasible when it returns t > 0 with
status "optimal" or "optimal_inaccurate" (what a quick script accepts; lmicons itself never
trusts an inaccurate answer). Its h is not checked exactly: "h_lo rel. diff" shows how far it
lands from lmicons' certified h_lo.

Usage::

    python benchmarks/bench_max_h.py                 # the full table of the README
    python benchmarks/bench_max_h.py --quick         # n = 10 only, a smoke run
    python benchmarks/bench_max_h.py --only directed:30:5 --only undirected:100:3

Each row also times ``max_certified_h`` as users run it (falsification on: ``h_fals`` with
its work budget, see lmicons.search.maxh), as "with h_fals s" and "ratio, h_fals on".

Results are written to benchmarks/results/max_h.json and printed as a markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
import warnings
from pathlib import Path

import cvxpy as cp
import networkx as nx
import numpy as np

import lmicons
from lmicons.model.bounds import analytic_bounds
from lmicons.model.subspace import orthonormal_reduced

RTOL = 1e-6


# ---------------------------------------------------------------------------- instances
def ring_plus(n: int, p: float, rng: np.random.Generator) -> np.ndarray:
    A = (rng.random((n, n)) < p).astype(float)
    np.fill_diagonal(A, 0.0)
    for i in range(n):
        A[i, (i - 1) % n] = 1.0  # i listens to i-1: a directed ring
    return A


def instance(family: str, n: int, m: int, seed: int) -> lmicons.GraphSet:
    rng = np.random.default_rng(seed)
    if family == "directed":
        mats = [ring_plus(n, 0.25, rng) for _ in range(m)]
    elif family == "permuted":
        A0 = ring_plus(n, 0.15, rng)
        mats = [A0]
        for _ in range(m - 1):
            p = rng.permutation(n)
            mats.append(A0[np.ix_(p, p)])
    elif family == "undirected":
        graphs = [nx.connected_watts_strogatz_graph(n, 4, 0.3, seed=int(seed * 100 + s))
                  for s in range(m)]
        return lmicons.GraphSet.from_networkx(graphs, name=f"{family}-{n}-{m}-{seed}")
    else:
        raise ValueError(family)
    return lmicons.GraphSet.from_adjacency(mats, name=f"{family}-{n}-{m}-{seed}")


# ---------------------------------------------------------------------------- baseline
def naive_problem(lbars: list[np.ndarray], h: float) -> tuple[cp.Problem, cp.Variable]:
    """A fresh margin problem at h, written the obvious way (docs/DESIGN.md section 3 form)."""
    k = lbars[0].shape[0]
    P = cp.Variable((k, k), symmetric=True)
    t = cp.Variable()
    cons = [cp.trace(P) == k, P >> t * np.eye(k)]
    for L in lbars:
        A = np.eye(k) - h * L
        M = P - A.T @ P @ A
        cons.append(0.5 * (M + M.T) >> t * np.eye(k))
    return cp.Problem(cp.Maximize(t), cons), t


def naive_max_h(gs: lmicons.GraphSet, rtol: float, time_limit: float | None,
                total_limit: float | None = None) -> dict:
    lbars = list(orthonormal_reduced(gs))
    lo, hi = 0.0, analytic_bounds(gs).h_nec
    solves, statuses = 0, {}
    t0 = time.perf_counter()
    tol = rtol * hi
    while hi - lo > tol:
        h = 0.5 * (lo + hi)
        prob, t = naive_problem(lbars, h)
        opts = {} if time_limit is None else {"time_limit": time_limit}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                prob.solve(solver=cp.CLARABEL, **opts)
            status = prob.status
        except cp.SolverError:
            status = "solver_error"
        solves += 1
        statuses[status] = statuses.get(status, 0) + 1
        if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and t.value is not None and t.value > 0:
            lo = h
        else:
            hi = h
        if total_limit is not None and time.perf_counter() - t0 > total_limit:
            return {"h_lo": lo, "solves": solves, "seconds": time.perf_counter() - t0,
                    "statuses": statuses, "complete": False}
    return {"h_lo": lo, "solves": solves, "seconds": time.perf_counter() - t0,
            "statuses": statuses, "complete": True}


# ---------------------------------------------------------------------------- driver
DEFAULT = ([("directed", n, m) for n in (10, 20, 30) for m in (3, 5)]
           + [("permuted", n, m) for n in (10, 20, 30) for m in (3, 5)]
           + [("undirected", 50, 3), ("undirected", 100, 3)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="n = 10 only")
    ap.add_argument("--only", action="append", default=[],
                    help="family:n:m (repeatable), e.g. permuted:20:3")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--baseline-limit", type=float, default=120.0,
                    help="seconds per baseline solve before Clarabel stops it (120)")
    ap.add_argument("--baseline-total", type=float, default=900.0,
                    help="seconds per baseline bisection before it is cut off (900); a cut "
                         "run's time is a lower bound")
    ap.add_argument("--no-baseline-above", type=int, default=60,
                    help="for n above this the baseline is not run (at n = 100 one naive solve "
                         "took over 10 minutes and 20 GB here without finishing)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "max_h.json"))
    ap.add_argument("--merge", action="store_true",
                    help="replace matching rows of an existing --out file instead of rewriting "
                         "it (each row still compares lmicons and the baseline in one run)")
    args = ap.parse_args()
    cases = DEFAULT
    if args.only:
        cases = [(f, int(n), int(m)) for f, n, m in (s.split(":") for s in args.only)]
    elif args.quick:
        cases = [c for c in DEFAULT if c[1] == 10]
    rows = []
    lmicons.max_certified_h(instance("directed", 5, 2, 0))  # warm-up (imports, faer probe)
    for family, n, m in cases:
        gs = instance(family, n, m, args.seed)
        t0 = time.perf_counter()
        r = lmicons.max_certified_h(gs, rtol=RTOL, falsify=False)  # the CQLF search only
        ours = time.perf_counter() - t0
        assert r.certificate is not None and r.certificate.check().valid
        # as users run it: falsification on (h_fals, with its work budget)
        t0 = time.perf_counter()
        rf = lmicons.max_certified_h(gs, rtol=RTOL)
        with_fals = time.perf_counter() - t0
        row = {"family": family, "n": n, "m": m, "seed": args.seed,
               "seconds_falsify_on": with_fals, "h_fals": rf.h_fals,
               "falsify_searches": rf.falsify_searches,
               "load_average": os.getloadavg()[0],
               "h_nec": r.h_nec, "h_lo": r.h_lo, "h_hi": r.h_hi, "h_hi_basis": r.h_hi_basis,
               "h_hi_proved": r.h_hi_proved, "h_hi_proved_basis": r.h_hi_proved_basis,
               "gap": r.gap, "solves": r.sdp_solves, "seconds": ours,
               "certificate": r.certificate.method}
        if n <= args.no_baseline_above:
            base = naive_max_h(gs, RTOL, args.baseline_limit, args.baseline_total)
            row.update(base_h_lo=base["h_lo"], base_solves=base["solves"],
                       base_seconds=base["seconds"], base_statuses=base["statuses"],
                       base_complete=base["complete"],
                       time_ratio=base["seconds"] / ours,
                       time_ratio_falsify_on=base["seconds"] / with_fals,
                       h_rel_diff=(r.h_lo - base["h_lo"]) / r.h_lo)
        else:
            row.update(baseline="not run: one naive solve at n = 100 ran over 10 minutes and "
                                "20 GB of memory on this machine without finishing")
        rows.append(row)
        print(json.dumps(row), flush=True)
        all_rows = save(Path(args.out), rows, args.merge)  # after every row: nothing is lost
    print()
    print(table(all_rows))


def save(out: Path, rows: list[dict], merge: bool) -> list[dict]:
    """Write the results file (merging into an existing one if asked); returns its rows."""
    out.parent.mkdir(parents=True, exist_ok=True)
    if merge and out.exists():
        def key(r: dict) -> tuple:
            return (r["family"], r["n"], r["m"], r["seed"])
        new = {key(r): r for r in rows}
        old = json.loads(out.read_text())["rows"]
        rows = [new.pop(key(r), r) for r in old] + list(new.values())
    meta = {"rtol": RTOL, "python": platform.python_version(), "machine": platform.machine(),
            "cvxpy": cp.__version__, "lmicons": lmicons.__version__,
            "date": time.strftime("%Y-%m-%d")}
    out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| family | n | m | seed | h_lo / h_nec | gap | proved gap | lmicons solves "
             "| lmicons s | with h_fals s | baseline solves | baseline s | time ratio "
             "| ratio, h_fals on | baseline h error | load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "base_solves" in r:
            cut = "" if r["base_complete"] else ">= "
            bs, bt = cut + str(r["base_solves"]), cut + f"{r['base_seconds']:.1f}"
            ratio = cut + f"{r['time_ratio']:.1f}x"
            diff = f"{r['h_rel_diff']:+.1e}" if r["base_h_lo"] > 0 else "no h found"
        else:
            bs, bt, ratio, diff = "not run", "(see note)", "n/a", "n/a"
        proved = (r["h_hi_proved"] - r["h_lo"]) / r["h_hi_proved"]
        wf = r.get("seconds_falsify_on")
        wf_s = f"{wf:.2f}" if wf is not None else "-"
        rf = (f"{r['time_ratio_falsify_on']:.1f}x" if "time_ratio_falsify_on" in r and
              r.get("base_complete", True) else "n/a")
        load = f"{r['load_average']:.1f}" if "load_average" in r else "-"
        lines.append(f"| {r['family']} | {r['n']} | {r['m']} | {r['seed']} | "
                     f"{r['h_lo'] / r['h_nec']:.6f} | "
                     f"{r['gap']:.1e} | {proved:.1e} | {r['solves']} | {r['seconds']:.2f} | "
                     f"{wf_s} | {bs} | {bt} | {ratio} | {rf} | {diff} | {load} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
