"""Benchmark: switching with dwell times (issue 19).

Each row, in a fresh subprocess (peak memory = its maximum resident set size), runs
``lmicons.max_certified_h(gs, dwell=Dwell(K, tau, ct))`` as users run it (rtol 1e-6, the
``K = 1`` certificate, the dwell searches through the engine, the intervals below ``h_lo``,
the dwell-respecting cycle search for ``h_fals``) and re-checks the certificate and the
counterexample (``check()``, timed; every CT condition in ball arithmetic).

Rows:

* ``pair-dt-K`` - directed-switching-pair, DT modes only, ``K = 1, 2, 3, 5, 8``;
* ``pair-mix-K-tau`` - directed-switching-pair, CT and DT modes, DT runs ``>= K`` steps and CT
  runs ``>= tau`` (``tau = 0``: any length), ``K = 2, 3``, ``tau = 0, 1/10, 1``;
* ``copies10-dt-K`` - ``random_graph_set("relabelled-copies", n=10, m=2, p="0.3", seed=2)``,
  DT only, ``K = 1, 2, 3, 5``.

The issue's targets (directed-switching-pair, DT dwell): ``K = 2``: ``h_lo >= 0.7983`` and
bracket ``<= 1.5%``; ``K = 3``: ``h_lo >= 0.8068``; ``K >= 5``: ``h_lo >= h_nec (1 - 1e-4)``;
each in < 30 s. The load average is recorded with every row (the machine is shared).

Usage::

    python benchmarks/bench_dwell.py                       # every row
    python benchmarks/bench_dwell.py --only pair-dt-2

Results go to benchmarks/results/dwell.json (rows merged by name) and a markdown table is
printed.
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
from fractions import Fraction
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: name -> (set, K, tau, ct)
ROWS: dict[str, tuple[str, int, str, bool]] = {}
for _k in (1, 2, 3, 5, 8):
    ROWS[f"pair-dt-{_k}"] = ("pair", _k, "0", False)
for _k in (2, 3):
    for _t in ("0", "1/10", "1"):
        ROWS[f"pair-mix-{_k}-{_t}"] = ("pair", _k, _t, True)
for _k in (1, 2, 3, 5):
    ROWS[f"copies10-dt-{_k}"] = ("copies10", _k, "0", False)

#: the issue's targets by row: (h_lo at least, bracket at most, seconds at most)
TARGETS = {"pair-dt-2": (0.7983, 0.015, 30), "pair-dt-3": (0.8068, None, 30),
           "pair-dt-5": ("h_nec", None, 30), "pair-dt-8": ("h_nec", None, 30)}


def graph_set(name: str):
    import lmicons

    if name == "pair":
        return lmicons.GraphSet.example("directed-switching-pair")
    return lmicons.random_graph_set("relabelled-copies", n=10, m=2, p="0.3", seed=2)


def one_row(name: str) -> dict:
    """Run one row in this process (called in a subprocess)."""
    import lmicons
    from lmicons.counterexamples.cycles import cycle_str

    setname, K, tau, ct = ROWS[name]
    gs = graph_set(setname)
    d = lmicons.Dwell(K, tau, ct)
    t0 = time.perf_counter()
    r = lmicons.max_certified_h(gs, dwell=d)
    secs = time.perf_counter() - t0
    cert, cex = r.certificate, r.counterexample
    t1 = time.perf_counter()
    chk = cert.check() if cert is not None else None
    check_s = time.perf_counter() - t1
    t1 = time.perf_counter()
    cchk = cex.check() if cex is not None else None
    cex_s = time.perf_counter() - t1
    ct_edges = sum(1 for c in (chk.checks if chk else ()) if c.method.startswith("ball"))
    row = {"name": name, "set": setname, "n": gs.n, "m": gs.m, "K": K, "tau": tau, "ct": ct,
           "verdict": r.verdict.name, "h_lo": r.h_lo,
           "h_lo_exact": None if cert is None else str(cert.h),
           "h_cover": r.h_cover, "h_from": r.h_from, "h_fals": r.h_fals,
           "h_fals_exact": None if cex is None else str(cex.h), "h_nec": r.h_nec,
           "bracket": r.gap, "h_hi_basis": r.h_hi_basis,
           "variant": None if cert is None else cert.variant,
           "arbitrary": bool(cert is not None and cert.arbitrary),
           "pieces": None if cert is None else len(cert.pieces),
           "breakpoints": None if cert is None else len(cert.breakpoints),
           "cover_certificates": len(r.cover),
           "h_arbitrary": None if r.arbitrary is None else float(r.arbitrary.h),
           "counterexample": None if cex is None else cycle_str(cex.cycle),
           "counterexample_steps": None if cex is None else len(cex.cycle),
           "counterexample_has_ct": bool(cex is not None and any(s[0] == "CT"
                                                                 for s in cex.cycle)),
           "recheck": bool(chk is not None and chk.valid), "recheck_seconds": check_s,
           "ct_edges_ball_checked": ct_edges,
           "counterexample_recheck": bool(cchk is not None and cchk.valid),
           "counterexample_recheck_seconds": cex_s,
           "sdp_solves": r.sdp_solves, "falsify_searches": r.falsify_searches,
           "falsify_products": r.falsify_products, "seconds": secs, "reason": r.reason}
    tgt = TARGETS.get(name)
    if tgt is not None:
        lo, br, s = tgt
        need = r.h_nec * (1 - 1e-4) if lo == "h_nec" else lo
        misses = []
        if not r.h_lo >= need:
            misses.append(f"h_lo {r.h_lo:.6f} < {need:.6f} (short by "
                          f"{(need - r.h_lo) / need:.2e} relative)")
        if br is not None and not r.gap <= br:
            misses.append(f"bracket {r.gap:.3%} > {br:.1%}")
        if secs > s:
            misses.append(f"{secs:.1f} s > {s} s")
        row["target"] = {"h_lo_at_least": need, "bracket_at_most": br, "seconds_at_most": s,
                         "met": not misses, "misses": misses}
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    row["load_average"] = os.getloadavg()[0]
    return row


def run_row(name: str, timeout: float) -> dict:
    cmd = [sys.executable, __file__, "--row", name]
    load = os.getloadavg()[0]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                             env=dict(os.environ), check=False)
    except subprocess.TimeoutExpired:
        return {"name": name, "verdict": "TIMEOUT", "seconds": timeout, "load_before": load}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"name": name, "verdict": "ERROR", "error": out.stderr[-2000:],
                "load_before": load}
    row = json.loads(lines[-1])
    row["load_before"] = load
    return row


def _tau(r: dict) -> str:
    if not r["ct"]:
        return "DT only"
    return "any" if Fraction(r["tau"]) == 0 else r["tau"]


def table(rows: list[dict]) -> str:
    head = ("| row | K | CT runs | certified h_lo (variant) | (0, h] proved up to | h_fals "
            "(counterexample) | h_nec | bracket | solves | s | target | load |")
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        if "h_lo" not in r:
            lines.append(f"| {r['name']} | | | {r.get('verdict')} | | | | | | | | "
                         f"{r.get('load_before', 0):.1f} |")
            continue
        var = "K = 1 cert" if r["arbitrary"] else r["variant"]
        fals = ("h_nec" if r["h_fals"] is None else
                f"{r['h_fals']:.6f} ({r['counterexample_steps']} steps"
                + (", with CT" if r["counterexample_has_ct"] else "") + ")")
        tgt = r.get("target")
        goal = "-" if tgt is None else ("met" if tgt["met"] else
                                        "MISSED: " + "; ".join(tgt["misses"]))
        lines.append(f"| {r['name']} | {r['K']} | {_tau(r)} | {r['h_lo']:.6f} ({var}) | "
                     f"{r['h_cover']:.6f} | {fals} | {r['h_nec']:.6f} | {r['bracket']:.3%} | "
                     f"{r['sdp_solves']} | {r['seconds']:.1f} | {goal} | "
                     f"{r['load_average']:.1f} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--row", help=argparse.SUPPRESS)
    ap.add_argument("--only", action="append", default=[], help="row name (repeatable)")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per row")
    ap.add_argument("--out", default=str(HERE / "results" / "dwell.json"))
    args = ap.parse_args()
    if args.row:
        print(json.dumps(one_row(args.row)), flush=True)
        return
    names = args.only or list(ROWS)
    out = Path(args.out)
    old = json.loads(out.read_text())["rows"] if out.exists() else []
    rows = {r["name"]: r for r in old}
    for name in names:
        row = run_row(name, args.timeout)
        rows[name] = row
        print(json.dumps(row), flush=True)
        meta = {"python": platform.python_version(), "machine": platform.machine(),
                "cores": os.cpu_count(), "date": time.strftime("%Y-%m-%d %H:%M"),
                "note": "one subprocess per row; lmicons.max_certified_h(gs, dwell=...) at "
                        "its defaults (rtol 1e-6); peak_rss_mb = its maximum RSS; "
                        "load_average = 1-minute load when the row ended"}
        out.parent.mkdir(parents=True, exist_ok=True)
        ordered = [rows[k] for k in ROWS if k in rows]
        out.write_text(json.dumps({"meta": meta, "rows": ordered}, indent=1) + "\n")
    print()
    print(table([rows[k] for k in ROWS if k in rows]))


if __name__ == "__main__":
    main()
