"""Benchmark: h_fals from the spectrum-maximizing cycle search, before and after.

For each graph set, the default ``max_certified_h(gs, degree=2)`` is run twice in fresh
subprocesses, alternating: **before** with the code of ``--before`` (default ``/work/main``,
the code this branch started from: h_fals by bisection on h with a time budget of half the CQLF
search's seconds) and **after** with this checkout (h_fals = the crossing of the best cycle
found, work budgets only). Reported: ``h_lo``, ``h_fals`` before and after, their ratio,
seconds (total and the counterexample search), products examined, searches, the length of the
counterexample's cycle, and the load average next to each run.

Then, in this process, **one search** at the new ``h_fals``: :func:`lmicons.best_cycle`
(exhaustive to ``L`` steps, DT letters) against numpy brute force over every DT word of up to
``L`` steps, measured in the same run: both best growths (they must agree to 1e-9 when the
search is exhaustive), products and seconds, and their ratios.

Sets: directed-switching-pair; 20-agent relabelled rings with chords (m = 3,
``bench_large_n.chord_ring``); the ``directed`` and ``permuted`` families at n = 10, m = 3
(``bench_max_h.instance``).

Usage::

    python benchmarks/bench_smp.py                    # the table in the report
    python benchmarks/bench_smp.py --quick            # directed-switching-pair and one ring

Results go to benchmarks/results/smp.json and are printed as a markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

CHILD = r"""
import json, sys, time
import lmicons
gs = lmicons.GraphSet.from_dict(json.loads(sys.stdin.read()))
t0 = time.perf_counter()
r = lmicons.max_certified_h(gs, degree=2)
secs = time.perf_counter() - t0
c = r.counterexample
print(json.dumps({"h_lo": r.h_lo, "h_fals": r.h_fals, "h_nec": r.h_nec, "seconds": secs,
                  "falsify_seconds": r.falsify_seconds, "products": r.falsify_products,
                  "searches": r.falsify_searches,
                  "h_fals_exact": None if c is None else str(c.h),
                  "cycle_length": None if c is None else len(c.cycle),
                  "lmicons": lmicons.__file__}))
"""


def load() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0])


def child(code: Path, gs_json: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(code))
    before = load()
    out = subprocess.run([sys.executable, "-c", CHILD], input=gs_json, env=env, cwd=str(code),
                         capture_output=True, text=True, timeout=3600, check=True)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    row["load"] = [before, load()]
    return row


def sets(quick: bool) -> list:
    sys.path.insert(0, str(HERE))
    from bench_large_n import instance as large  # noqa: PLC0415
    from bench_max_h import instance as small  # noqa: PLC0415

    import lmicons  # noqa: PLC0415 - after sys.path

    out = [lmicons.GraphSet.example("directed-switching-pair")]
    out += [large("chords", 20, s) for s in ((1,) if quick else (0, 1, 2))]
    if not quick:
        out += [small(f, 10, 3, s) for f in ("directed", "permuted") for s in (0, 1)]
    return out


def brute(mats: list[np.ndarray], length: int) -> tuple[float, int]:
    """Largest rho^(1/t) over every word of up to ``length`` letters; products formed."""
    letters = np.stack(mats)
    level = letters.copy()
    best, products = 0.0, 0
    for t in range(1, length + 1):
        if t > 1:
            level = np.matmul(letters[:, None], level[None]).reshape(-1, *letters.shape[1:])
        products += len(level)
        for i in range(0, len(level), 20000):
            g = np.max(np.abs(np.linalg.eigvals(level[i:i + 20000])), axis=1) ** (1.0 / t)
            best = max(best, float(g.max()))
    return best, products


def one_search(gs, h: Fraction) -> dict:
    import lmicons  # noqa: PLC0415
    from lmicons.counterexamples.bestcycle import _letters  # noqa: PLC0415

    length = {2: 14, 3: 8}.get(gs.m, 6)
    t0 = time.perf_counter()
    r = lmicons.best_cycle(gs, h, max_length=length, max_products=10**7)
    ours = time.perf_counter() - t0
    _, mats = _letters(gs, h, (), "DT")
    t0 = time.perf_counter()
    g, bp = brute(mats, length)
    base = time.perf_counter() - t0
    agree = (not r.exhaustive) or abs(r.growth - g) <= 1e-9 * g
    return {"length": length, "growth": r.growth, "brute_growth": g,
            "exhaustive": r.exhaustive, "agree": agree,
            "products": r.products, "radii": r.radii, "seconds": ours, "brute_products": bp,
            "brute_seconds": base, "product_ratio": bp / max(r.products, 1),
            "time_ratio": base / max(ours, 1e-9)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", default="/work/main", help="checkout of the old code")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(HERE / "results" / "smp.json"))
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    rows = []
    for gs in sets(args.quick):
        data = json.dumps(gs.to_dict())
        before = child(Path(args.before), data)
        after = child(ROOT, data)
        row = {"set": gs.name, "n": gs.n, "m": gs.m, "before": before, "after": after}
        if after["h_fals_exact"] is not None:
            row["one_search"] = one_search(gs, Fraction(after["h_fals_exact"]))
        rows.append(row)
        print(json.dumps(row), flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"python": platform.python_version(), "machine": platform.machine(),
            "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d"), "before": args.before}
    out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    print()
    print(table(rows))


def table(rows: list[dict]) -> str:
    lines = ["| set | n | m | h_lo | h_fals before | h_fals after | after / before | cycle | "
             "s before (fals) | s after (fals) | products before / after | load | "
             "one search: cycles, s (brute force) | agree |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        b, a, o = r["before"], r["after"], r.get("one_search")
        ratio = ("n/a" if b["h_fals"] is None or a["h_fals"] is None
                 else f"{a['h_fals'] / b['h_fals']:.5f}")
        cmp = "n/a | n/a" if o is None else (
            f"{o['products']}, {o['seconds']:.3f} ({o['brute_products']}, "
            f"{o['brute_seconds']:.2f}; {o['time_ratio']:.0f}x) | {o['agree']}")
        lines.append(
            f"| {r['set']} | {r['n']} | {r['m']} | {a['h_lo']:.6f} | "
            f"{b['h_fals'] or float('nan'):.6f} | {a['h_fals'] or float('nan'):.6f} | {ratio} | "
            f"{b['cycle_length']} -> {a['cycle_length']} | {b['seconds']:.1f} "
            f"({b['falsify_seconds']:.2f}) | {a['seconds']:.1f} ({a['falsify_seconds']:.2f}) | "
            f"{b['products']} / {a['products']} | {b['load'][0]:.1f}, {a['load'][0]:.1f} | {cmp} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
