"""Benchmark: invariant-polytope and stochastic certificates at the exact limit (issue 16).

Rows:

* ``directed-switching-pair`` with the 16-step cycle G1^8 G2^2 G1 G2^5 (target: an exact
  certificate within 1e-5 of 0.80586 in < 60 s), and the brute-force candidate search over
  every cycle up to length 16 that names it;
* random directed pairs (``random_graph_set("random-directed", n, 2, p, weights=[1, 2])``,
  n = 4..6, p in {0.3, 0.5}, seeds 0..11) whose limit is interior (the best cycle has two or
  more steps); the sets whose limit is a single mode (``h* = h_nec``) are counted;
* the 6-agent directed chain and ring (unit weights) and the directed ring: the stochastic
  certificate (target ``h_lo >= 1 - 1e-6`` in < 10 s) and the polytope's refusal (complex
  leading eigenvalue).

The candidate cycle of each set comes from a brute force written here (every Lyndon word up to
``--max-length``, default 12, and up to 4 steps longer when the best word reaches the cap; the
best ``rho^(1/len)`` moved down to its own crossing until it stops changing): issue 16's cycle
search is another module. The bracket is
``(h_fals - h_lo) / h_fals`` with ``h_fals`` the cycle checked exactly just above its crossing.

Usage::

    python benchmarks/bench_polytope.py                # every row
    python benchmarks/bench_polytope.py --quick        # the pair and four random sets
    python benchmarks/bench_polytope.py --save-proofs  # also write the proofs/ files

Results go to benchmarks/results/polytope.json; a markdown table is printed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

import lmicons
from lmicons.model.subspace import rational_reduced
from lmicons.proofs.exact import float_above, float_below
from lmicons.proofs.stochastic import stochastic_certificate
from lmicons.search.invariant_polytope import cycle_crossing, leading_eigenvalue
from lmicons.search.polytope import max_h_polytope

ROOT = Path(__file__).resolve().parent.parent
PAIR_CYCLE = [("DT", "G1")] * 8 + [("DT", "G2")] * 2 + [("DT", "G1")] + [("DT", "G2")] * 5


def lyndon(m: int, L: int):
    """Every Lyndon word over ``m`` letters of length ``<= L`` (Duval's generation)."""
    w = [-1]
    while w:
        w[-1] += 1
        yield tuple(w)
        k = len(w)
        while len(w) < L:
            w.append(w[len(w) - k])
        while w and w[-1] == m - 1:
            w.pop()


def best_word(maps: list[np.ndarray], L: int) -> tuple[tuple[int, ...], float]:
    """The Lyndon word of length <= L with the largest ``rho^(1/len)`` (prefix products)."""
    N = maps[0].shape[0]
    cache: dict[tuple[int, ...], np.ndarray] = {(): np.eye(N)}
    best, val = (), -1.0
    for w in lyndon(len(maps), L):
        T = maps[w[-1]] @ cache[w[:-1]] if w[:-1] in cache else None
        if T is None:
            T = np.eye(N)
            for i in w:
                T = maps[i] @ T
        cache[w] = T
        v = float(max(abs(np.linalg.eigvals(T)))) ** (1 / len(w))
        if v > val + 1e-13:
            best, val = w, v
    return best, val


def candidate(gs: lmicons.GraphSet, L: int) -> tuple[list[tuple], float | None]:
    """The best cycle up to length L at its own crossing (brute force)."""
    N = gs.n - 1
    lr = [np.array([float(v) for v in M.entries()]).reshape(N, N) for M in rational_reduced(gs)]
    h = min(lmicons.analytic_bounds(gs).h_nec, 10.0)
    prev = None
    cyc, hc = [], None
    for _ in range(20):
        w, _ = best_word([np.eye(N) - h * x for x in lr], L)
        cyc = [("DT", gs.graph_names[i]) for i in w]
        hc = cycle_crossing(gs, cyc)
        if w == prev or hc is None:
            break
        prev, h = w, hc * (1 - 1e-12)
    return cyc, hc


def word_text(cyc: list[tuple]) -> str:
    out, prev, k = [], None, 0
    for s in [c[1] for c in cyc] + [None]:
        if s == prev:
            k += 1
            continue
        if prev is not None:
            out.append(prev + (f"^{k}" if k > 1 else ""))
        prev, k = s, 1
    return " ".join(out)


def chain_and_ring(n: int = 6) -> lmicons.GraphSet:
    chain = [[0] * n for _ in range(n)]
    ring = [[0] * n for _ in range(n)]
    for i in range(1, n):
        chain[i][i - 1] = ring[i][i - 1] = 1
    ring[0][n - 1] = 1
    return lmicons.GraphSet.from_adjacency([chain, ring], names=["chain", "ring"],
                                           name=f"chain-and-ring-{n}")


def polytope_row(name: str, gs: lmicons.GraphSet, L: int, cycle=None, **opts) -> dict:
    t0 = time.perf_counter()
    if cycle is None:
        cycle, hc = candidate(gs, L)
    else:
        hc = cycle_crossing(gs, cycle)
    t_cand = time.perf_counter() - t0
    row = {"set": name, "n": gs.n, "cycle": word_text(cycle), "cycle_length": len(cycle),
           "h_cross": hc, "h_nec": lmicons.analytic_bounds(gs).h_nec,
           "candidate_seconds": t_cand}
    if hc is None:
        row.update(status="no crossing", reason="the candidate never reaches rho = 1")
        return row
    mu, ratio, v, why = leading_eigenvalue(gs, hc * (1 - 1e-6), cycle)
    row.update(leading="real" if v is not None else ("complex" if abs(mu.imag) > 0 else
                                                    "not dominant"),
               second_ratio=ratio)
    r = max_h_polytope(gs, cycle, hc, **opts)
    row.update(seconds=r.seconds, attempts=len(r.attempts), reason=r.reason,
               h_lo=None if r.h_lo is None else float_below(r.h_lo),
               h_fals=None if r.h_fals is None else float_above(r.h_fals), bracket=r.bracket)
    best = next((a for a in reversed(r.attempts) if a.certificate is not None),
                r.attempts[-1] if r.attempts else None)
    if best is not None:
        row.update(vertices=best.vertices if best.certificate else None,
                   generations=best.generations, lps=sum(a.lps for a in r.attempts))
    if r.certificate is not None:
        t1 = time.perf_counter()
        ok = r.certificate.check().valid
        row.update(status="certified" if ok else "CHECK FAILED",
                   check_seconds=time.perf_counter() - t1)
    else:
        row["status"] = "does not apply" if v is None else "no certificate"
    row["_result"] = r
    return row


def stochastic_row(name: str, gs: lmicons.GraphSet) -> dict:
    t0 = time.perf_counter()
    cert, why = stochastic_certificate(gs)
    return {"set": name, "n": gs.n, "kind": "stochastic",
            "h_lo": None if cert is None else float_below(cert.h),
            "h_nec": lmicons.analytic_bounds(gs).h_nec, "seconds": time.perf_counter() - t0,
            "status": "certified" if cert is not None and cert.check().valid else "none",
            "reason": why}


def loadavg() -> list[str]:
    try:
        with open("/proc/loadavg") as f:
            return f.read().split()[:3]
    except OSError:
        return []


def fmt(x, spec=".10g") -> str:
    return "-" if x is None else format(x, spec)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--max-length", type=int, default=12)
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--save-proofs", action="store_true")
    args = ap.parse_args()
    load = loadavg()
    opts = {"rtol": args.rtol, "max_vertices": 1000, "max_attempts": 6}
    rows, counted = [], []
    pair = lmicons.GraphSet.example("directed-switching-pair")
    t0 = time.perf_counter()
    found, _ = candidate(pair, 16)
    t_search = time.perf_counter() - t0
    r0 = polytope_row("directed-switching-pair", pair, 16, cycle=PAIR_CYCLE, **opts)
    r0["brute_force_up_to_16"] = {"cycle": word_text(found), "seconds": t_search,
                                  "same_necklace": sorted(word_text(found[i:] + found[:i])
                                                          for i in range(len(found)))[0]
                                  == sorted(word_text(PAIR_CYCLE[i:] + PAIR_CYCLE[:i])
                                            for i in range(len(PAIR_CYCLE)))[0]}
    rows.append(r0)
    sets = [(n, p, s) for n in (4, 5, 6) for p in ("0.3", "0.5") for s in range(12)]
    if args.quick:
        sets = [(4, "0.3", 1), (4, "0.3", 6), (5, "0.3", 10), (6, "0.3", 1)]
    for n, p, seed in sets:
        gs = lmicons.random_graph_set("random-directed", n=n, m=2, p=p, weights=[1, 2],
                                      seed=seed)
        cyc, hc = candidate(gs, args.max_length)
        if len(cyc) >= args.max_length - 1:      # the cap binds: look further, once
            cyc, hc = candidate(gs, args.max_length + 4)
        if len(cyc) <= 1:
            counted.append({"set": gs.name, "p": p, "h_nec": hc})
            continue
        row = polytope_row(f"{gs.name} p={p}", gs, args.max_length, cycle=cyc, **opts)
        if row["status"] != "certified" and len(cyc) >= args.max_length + 3:
            row["status"] += " (candidate at the length cap: the best cycle still grows)"
        st = stochastic_certificate(gs)[0]
        row["h_stochastic"] = None if st is None else float_below(st.h)
        rows.append(row)
    stoch = [stochastic_row("chain-and-ring-6", chain_and_ring(6)),
             stochastic_row("directed-ring-6", lmicons.GraphSet.example("directed-ring-6"))]
    rows.append(polytope_row("directed-ring-6", lmicons.GraphSet.example("directed-ring-6"), 1,
                             cycle=[("DT", "ring")], **opts))
    # its limit h* = 1 is where several products reach rho = 1 at once (no dominant cycle):
    # one small build shows it, the stochastic certificate above closes it
    rows.append(polytope_row("chain-and-ring-6", chain_and_ring(6), args.max_length,
                             **{**opts, "max_attempts": 1, "max_vertices": 300}))

    if args.save_proofs:
        r = r0["_result"]
        r.certificate.save(ROOT / "proofs" / "directed-switching-pair-max-h-polytope.json")
        r.counterexample.save(ROOT / "proofs"
                              / "directed-switching-pair-cycle16-counterexample.json")

    load_after = loadavg()
    print(f"load average before: {' '.join(load)}; after: {' '.join(load_after)}\n")
    print("| set | n | cycle (length) | leading | h_lo | h_fals | bracket | vertices | LPs | "
          "s | status |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['set']} | {r['n']} | {r['cycle']} ({r['cycle_length']}) | "
              f"{r.get('leading', '-')} | {fmt(r.get('h_lo'))} | {fmt(r.get('h_fals'))} | "
              f"{fmt(r.get('bracket'), '.2g')} | {fmt(r.get('vertices'), 'd')} | "
              f"{fmt(r.get('lps'), 'd')} | {fmt(r.get('seconds'), '.2f')} | {r['status']} |")
    print(f"\n{len(counted)} random sets have a single-mode limit (h* = h_nec; no row).")
    bf = r0["brute_force_up_to_16"]
    print(f"Brute force over every cycle up to 16 steps on the pair: {bf['cycle']} "
          f"({bf['seconds']:.1f} s, same necklace as issue 16's: {bf['same_necklace']}).\n")
    print("| set | stochastic h_lo | h_nec | s |\n|---|---|---|---|")
    for r in stoch:
        print(f"| {r['set']} | {fmt(r['h_lo'])} | {fmt(r['h_nec'])} | {r['seconds']:.3f} |")
    interior = [r for r in rows[1:] if r["set"].startswith("random")]
    real = [r for r in interior if r.get("leading") == "real"]
    good = [r for r in real if r.get("bracket") is not None and r["bracket"] <= 1e-5]
    print(f"\nRandom interior sets: {len(interior)}; real leading eigenvalue: {len(real)}; "
          f"bracket <= 1e-5: {len(good)}.")
    out = {"load_before": load, "load_after": load_after, "machine": platform.platform(),
           "cpus": os.cpu_count(),
           "rtol": args.rtol, "max_length": args.max_length,
           "rows": [{k: v for k, v in r.items() if k != "_result"} for r in rows],
           "single_mode_sets": counted, "stochastic": stoch}
    path = ROOT / "benchmarks" / "results" / "polytope.json"
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"\nwritten: {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
