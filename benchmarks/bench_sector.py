"""Benchmark and target measurement for the nonlinear protocol (sector-bounded couplings).

Two tables, every instance seeded:

* ``undirected``: connected Watts-Strogatz graph sets (k = 4, beta = 0.3, m = 3) and the
  paper's Example 2. ``max_certified_h(gs, sector=...)`` (the closed form, no SDP) against
  the exact limit ``min_s 2 / (gamma2 lambda_n(L_s))`` (numpy), whether ``certify`` is
  DISPROVED 1e-6 above it, Corollary 1's bound, and - as the baseline, in the same run for
  n <= 10 - the generic route: the S-procedure SDP bisected to the same rtol (what one would
  do without the closed form), its h and its time.
* ``directed``: the directed examples and random directed sets (m = 2 rings plus random edges):
  the bracket ``h_lo (S-procedure certificate) <= h_fals (cycle of f = gamma2 z) <=
  h_nec / gamma2``, the CQLF limit of the linear coupling ``gamma2 z`` (an upper bound for any
  common quadratic V), and the S-procedure with one multiplier per *arc* (no use of oddness,
  the design note's prototype), bisected at the solver level.

Usage::

    python benchmarks/bench_sector.py            # both tables (a few minutes on 2 cores)
    python benchmarks/bench_sector.py --quick    # small instances only

Results go to benchmarks/results/sector.json and are printed as markdown tables.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from fractions import Fraction
from pathlib import Path

import networkx as nx
import numpy as np

import lmicons
from lmicons.model.sector import EdgeForm, edge_forms
from lmicons.solvers.sector_lmi import SectorProblem

RTOL = 1e-6
SECTORS = [lmicons.Sector("1/2", 1), lmicons.Sector("1/10", 3)]


def undirected_set(n: int, m: int, seed: int) -> lmicons.GraphSet:
    graphs = [nx.connected_watts_strogatz_graph(n, 4, 0.3, seed=int(seed * 100 + s))
              for s in range(m)]
    return lmicons.GraphSet.from_networkx(graphs, name=f"ws-{n}-{m}-{seed}")


def directed_set(n: int, m: int, seed: int) -> lmicons.GraphSet:
    rng = np.random.default_rng(seed)
    mats = []
    for _ in range(m):
        A = (rng.random((n, n)) < 0.2).astype(float)
        np.fill_diagonal(A, 0.0)
        for i in range(n):
            A[i, (i - 1) % n] = 1.0
        mats.append(A)
    return lmicons.GraphSet.from_adjacency(mats, name=f"directed-{n}-{m}-{seed}")


def bisect(prob: SectorProblem, sector: lmicons.Sector, hi: float, rtol: float
           ) -> tuple[float, int]:
    """Plain bisection on h with the S-procedure SDP (solver answers only, not checked)."""
    lo, solves = 0.0, 0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        out = prob.solve(sector, h=mid)
        solves += 1
        if out.accurate and out.margin > 0:
            lo = mid
        else:
            hi = mid
    return lo, solves


def arc_forms(gs: lmicons.GraphSet) -> list[EdgeForm]:
    """One edge variable per arc j -> i (the oddness of f unused)."""
    out = []
    for name, A in zip(gs.graph_names, gs.adjacency, strict=True):
        pairs, w = [], []
        for i in range(gs.n):
            for j in range(gs.n):
                if A[i][j] > 0:
                    if i < j:
                        pairs.append((i, j))
                        w.append((A[i][j], Fraction(0)))
                    else:
                        pairs.append((j, i))
                        w.append((Fraction(0), A[i][j]))
        out.append(EdgeForm(name, tuple(pairs), tuple(w), gs.n))
    return out


def undirected_row(gs: lmicons.GraphSet, sector: lmicons.Sector, baseline: bool) -> dict:
    g2 = float(sector.gamma2)
    limit = min(2 / (g2 * np.linalg.eigvalsh(L)[-1]) for L in gs.laplacians)
    t0 = time.perf_counter()
    r = lmicons.max_certified_h(gs, sector=sector, rtol=RTOL, falsify=False)
    secs = time.perf_counter() - t0
    above = lmicons.certify(gs, Fraction(limit * (1 + 1e-6)), sector=sector, falsify=False)
    row = {"set": gs.name, "n": gs.n, "m": gs.m, "sector": str(sector),
           "limit": limit, "h_lo": r.h_lo, "rel_gap": (limit - r.h_lo) / limit,
           "checked": bool(r.certificate is not None and r.certificate.check().valid),
           "sdp_solves": r.sdp_solves, "seconds": secs,
           "above_disproved": above.verdict is lmicons.Verdict.DISPROVED,
           "corollary1": r.paper_bound, "h_lo_over_cor1": r.h_lo / r.paper_bound}
    if baseline:
        t0 = time.perf_counter()
        prob = SectorProblem(edge_forms(gs), ct=False, dt=True)
        h_b, solves = bisect(prob, sector, r.h_nec, RTOL)
        row.update(baseline_h=h_b, baseline_solves=solves,
                   baseline_seconds=time.perf_counter() - t0)
    return row


def directed_row(gs: lmicons.GraphSet, sector: lmicons.Sector) -> dict:
    t0 = time.perf_counter()
    r = lmicons.max_certified_h(gs, sector=sector, rtol=RTOL)
    secs = time.perf_counter() - t0
    lin = lmicons.max_certified_h(gs, rtol=RTOL, falsify=False)
    arcs, _ = bisect(SectorProblem(arc_forms(gs), ct=False, dt=True), sector, r.h_nec, 1e-7)
    return {"set": gs.name, "n": gs.n, "m": gs.m, "sector": str(sector), "h_lo": r.h_lo,
            "checked": bool(r.certificate is not None and r.certificate.check().valid),
            "h_fals": r.h_fals, "h_nec_over_g2": r.h_nec,
            "cqlf_gamma2": lin.h_lo / float(sector.gamma2), "arcs_only": arcs,
            "sdp_solves": r.sdp_solves, "seconds": secs,
            "fals_seconds": r.falsify_seconds}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    load = os.getloadavg()[0]
    und_sets = [lmicons.GraphSet.example("paper-example-2")]
    sizes = [(6, 3), (10, 3)] if args.quick else [(6, 3), (10, 3), (30, 3), (60, 3)]
    und_sets += [undirected_set(n, m, seed) for n, m in sizes for seed in range(2)]
    und = []
    for gs in und_sets:
        for sector in SECTORS:
            row = undirected_row(gs, sector, baseline=gs.n <= 10)
            und.append(row)
            print(row, flush=True)
    dir_sets = [lmicons.GraphSet.example(x) for x in
                ("paper-example-1", "directed-switching-pair", "switching-chains-3",
                 "directed-ring-6")]
    dir_sets += [directed_set(5, 2, seed) for seed in range(2 if args.quick else 4)]
    dire = []
    for gs in dir_sets:
        row = directed_row(gs, SECTORS[0])
        dire.append(row)
        print(row, flush=True)
    out = {"machine": platform.platform(), "load_average_at_start": load,
           "lmicons": lmicons.__version__, "rtol": RTOL, "undirected": und, "directed": dire}
    path = Path(__file__).resolve().parent / "results" / "sector.json"
    path.write_text(json.dumps(out, indent=1), encoding="utf-8")

    print("\n| set | n | sector | exact limit | h_lo rel. gap | checked | SDP solves | s | "
          "above: DISPROVED | h_lo / Cor. 1 | baseline SDP bisection: h rel. gap, solves, s | "
          "time ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in und:
        if "baseline_h" in r:
            b = (f"{(r['limit'] - r['baseline_h']) / r['limit']:.1e}, {r['baseline_solves']}, "
                 f"{r['baseline_seconds']:.2f}")
            ratio = f"{r['baseline_seconds'] / r['seconds']:.0f}x"
        else:
            b, ratio = "not run", "n/a"
        print(f"| {r['set']} | {r['n']} | {r['sector']} | {r['limit']:.8f} | {r['rel_gap']:.1e} "
              f"| {r['checked']} | {r['sdp_solves']} | {r['seconds']:.3f} | "
              f"{r['above_disproved']} | {r['h_lo_over_cor1']:.3f} | {b} | {ratio} |")
    print("\n| set | n | m | h_lo (certified) | h_fals | h_nec / gamma2 | CQLF limit of "
          "gamma2 z | one multiplier per arc (solver) | SDP solves | s (with h_fals) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in dire:
        fals = "none" if r["h_fals"] is None else f"{r['h_fals']:.6f}"
        print(f"| {r['set']} | {r['n']} | {r['m']} | {r['h_lo']:.6f} | {fals} | "
              f"{r['h_nec_over_g2']:.6f} | {r['cqlf_gamma2']:.6f} | {r['arcs_only']:.6f} | "
              f"{r['sdp_solves']} | {r['seconds']:.2f} |")
    print(f"\nload average at start: {load:.2f}")


if __name__ == "__main__":
    main()
