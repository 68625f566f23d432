"""Benchmark: the counterexample search (switching cycles) against brute-force enumeration.

For seeded directed switching sets with n = 10 agents and m = 3 graphs (the ``directed`` and
``permuted`` families of ``bench_max_h.py``, where the CQLF limit h_lo is interior):

* **bracket** - ``max_certified_h`` gives ``h_lo``; ``smallest_falsified_h`` (cycles of up to
  16 steps, pruning norm = the certificate's P) gives ``h_fals``; reported: searches, cycles
  examined, seconds, and the bracket ``[h_lo, h_fals]`` around the true limit.
* **one search** - with cycles of up to ``--length`` steps (default 6, where enumeration is
  still feasible): lmicons' pruned search (``find_counterexample``) against the baseline
  measured in the same run, brute-force enumeration of every product of the same letters up
  to the same length (batched numpy eigenvalues, no pruning), at two h: ``h_fals_6``, the
  bracket's upper end when only cycles of up to that length are searched (so a diverging
  short cycle exists there), and ``h_mid = (h_lo + h_fals_6) / 2``. Both must agree on
  whether a diverging cycle exists; the ratios are products and seconds.

Usage::

    python benchmarks/bench_falsify.py                # the README's table
    python benchmarks/bench_falsify.py --seeds 0 1    # fewer instances

Results go to benchmarks/results/falsify.json and are printed as a markdown table.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

import lmicons
from lmicons.counterexamples.disproof import h_nec_upper
from lmicons.counterexamples.falsify import _letters, default_taus
from lmicons.proofs.exact import round_up

sys.path.insert(0, str(Path(__file__).parent))
from bench_max_h import instance  # noqa: E402


def brute_force(mats: list[np.ndarray], length: int, chunk: int = 50000) -> tuple[int, float,
                                                                                  bool]:
    """Every product of up to ``length`` letters; (products, best rho, any rho >= 1)."""
    letters = np.stack(mats)
    level = letters.copy()
    products, best = 0, 0.0
    for L in range(1, length + 1):
        if L > 1:
            level = np.einsum("aij,bjk->baik", letters, level).reshape(-1, *letters.shape[1:])
        for i in range(0, len(level), chunk):
            rho = np.max(np.abs(np.linalg.eigvals(level[i:i + chunk])), axis=1)
            best = max(best, float(rho.max()))
        products += len(level)
    return products, best, best >= 1.0


def one_search(gs: lmicons.GraphSet, h: Fraction, length: int, P: np.ndarray) -> dict:
    t0 = time.perf_counter()
    r = lmicons.find_counterexample(gs, h, max_length=length, norm=P)
    ours = time.perf_counter() - t0
    steps, mats = _letters(gs, h, default_taus(h), "CT+DT")
    t0 = time.perf_counter()
    bp, best, found = brute_force(mats, length)
    base = time.perf_counter() - t0
    ours_found = r.verdict is lmicons.Verdict.DISPROVED or r.candidate is not None
    return {"h": float(h), "letters": len(steps), "verdict": r.verdict.name,
            "cycle_length": None if r.cycle is None else len(r.cycle),
            "products": r.products, "seconds": ours, "base_products": bp,
            "base_seconds": base, "base_found": found, "agree": found == ours_found,
            "product_ratio": bp / max(r.products, 1), "time_ratio": base / ours}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--families", nargs="+", default=["directed", "permuted"])
    ap.add_argument("--length", type=int, default=6, help="cycle length of the comparison")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "falsify.json"))
    args = ap.parse_args()
    lmicons.find_counterexample(instance("directed", 5, 2, 0), "0.3")   # warm-up
    rows = []
    for family in args.families:
        for seed in args.seeds:
            gs = instance(family, 10, 3, seed)
            r = lmicons.max_certified_h(gs, falsify=False)
            P = r.certificate.P_orthonormal()
            t0 = time.perf_counter()
            cex, runs = lmicons.smallest_falsified_h(
                gs, r.certificate.h, Fraction(h_nec_upper(gs)), max_length=16, norm=P)
            secs = time.perf_counter() - t0
            row = {"family": family, "n": 10, "m": 3, "seed": seed, "h_nec": r.h_nec,
                   "h_lo": r.h_lo, "h_fals": None if cex is None else float(cex.h),
                   "cycle": (None if cex is None
                             else lmicons.counterexamples.cycles.cycle_str(cex.cycle)),
                   "searches": len(runs), "products": sum(x.products for x in runs),
                   "seconds": secs}
            if cex is not None and r.h_lo < float(cex.h) * (1 - 1e-6):
                short, _ = lmicons.smallest_falsified_h(
                    gs, r.certificate.h, Fraction(h_nec_upper(gs)), max_length=args.length,
                    norm=P)
                row["h_fals_short"] = float(short.h)
                mid = round_up((r.h_lo + float(short.h)) / 2, 10)
                row["at_mid"] = one_search(gs, mid, args.length, P)
                row["at_h_fals"] = one_search(gs, short.h, args.length, P)
            rows.append(row)
            print(json.dumps(row), flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"python": platform.python_version(), "machine": platform.machine(),
            "lmicons": lmicons.__version__, "date": time.strftime("%Y-%m-%d"),
            "length": args.length}
    out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    print()
    print(table(rows, args.length))


def table(rows: list[dict], length: int) -> str:
    lines = ["| family | seed | h_lo / h_nec | h_fals / h_nec | bracket width | searches | "
             "cycles examined | seconds | one search at h_mid: cycles, s (brute force) | "
             "at h_fals_6 | time ratio mid / h_fals_6 | agree |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        hf = r["h_fals"]
        width = "n/a" if hf is None else f"{(hf - r['h_lo']) / hf:.1e}"
        m, f = r.get("at_mid"), r.get("at_h_fals")
        if m is None or f is None:
            cmp = "| n/a | n/a | n/a | n/a |"
        else:
            def cell(x: dict) -> str:
                return (f"{x['products']}, {x['seconds']:.3f} ({x['base_products']}, "
                        f"{x['base_seconds']:.2f})")
            cmp = (f"| {cell(m)} | {cell(f)} | {m['time_ratio']:.0f}x / "
                   f"{f['time_ratio']:.0f}x | {m['agree'] and f['agree']} |")
        lines.append(f"| {r['family']} | {r['seed']} | {r['h_lo'] / r['h_nec']:.5f} | "
                     + ("none" if hf is None else f"{hf / r['h_nec']:.5f}")
                     + f" | {width} | {r['searches']} | {r['products']} | {r['seconds']:.2f} "
                     + cmp)
    lines.append(f"\n(one-search comparisons: cycles of up to {length} steps, 9 letters)")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
