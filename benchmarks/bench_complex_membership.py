"""Benchmark: SOCP memberships (lmicons) against polygonal LP memberships for complex polytopes.

A balanced complex polytope's gauge is a second-order cone program (``|c_k| <= t_k``). The
alternative is to replace each disc by a regular ``p``-gon: the polytope of the ``p`` rotated
copies ``e^(2 pi i l / p) v`` of every vertex in ``R^(2N)``, whose memberships are LPs that
:class:`lmicons.solvers.polytope_lp.AbscoNorm` solves warm. Its gauge exceeds the complex one by
up to ``1 / cos(pi / p)``, so the growth keeps adding the rotating orbit of the leading
eigenvector. This script grows both from the same cycle, scaled maps and start (the leading
eigenvector and its conjugate), with the ladder's vertex budget (3000 real vertices for the
polygons, i.e. ``3000 / (p / 2)`` rotation classes), and reports vertices, generations,
membership tests and seconds.

Usage::

    python benchmarks/bench_complex_membership.py

Results: benchmarks/results/complex_membership.json.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

ROWS = [("ringu-8-1-0", 5e-7), ("ringu-8-1-0", 1e-3), ("four-3-14", 5e-7)]
GONS = (8, 16, 64)


def _real2(x):
    return np.concatenate([x.real, x.imag])


def grow_polygon(B, starts, p, max_vertices=3000, max_gen=60, tol=1e-10):
    from lmicons.solvers.polytope_lp import AbscoNorm

    N = B[0].shape[0]
    P = AbscoNorm(2 * N)
    rots = [np.exp(2j * np.pi * k / p) for k in range(p // 2)]    # +- gives the other half

    def add(v):
        for r in rots:
            P.add(_real2(r * v))

    for v in starts:
        add(v)
    new, tests = list(starts), 0
    for g in range(max_gen):
        nxt = []
        for v in new:
            for Bs in B:
                w = Bs @ v
                m = P.norm(_real2(w), outside_above=1 + tol)
                tests += 1
                if m.value > 1 + tol:
                    add(w)
                    nxt.append(w)
                    if max_vertices < P.M:
                        return {"closed": False, "vertices": P.M, "generations": g + 1,
                                "tests": tests}
        if not nxt:
            return {"closed": True, "vertices": P.M, "generations": g + 1, "tests": tests}
        new = nxt
    return {"closed": False, "vertices": P.M, "generations": max_gen, "tests": tests}


def row(name: str, eps: float) -> dict:
    from bench_exact_limit import graph_set

    import lmicons
    from lmicons.search.invariant_polytope import (
        _float_lrat,
        _product,
        build_polytope,
        cycle_crossing,
    )

    gs = graph_set(name)
    cyc = lmicons.max_certified_h(gs, degree=2).counterexample.cycle
    idx = [gs.graph_names.index(s[1]) for s in cyc]
    hc = cycle_crossing(gs, cyc)
    h = hc * (1 - eps)
    A = [np.eye(gs.dim) - h * L for L in _float_lrat(gs)]
    ev, W = np.linalg.eig(_product(A, idx))
    top = int(np.argmax(abs(ev)))
    r = abs(ev[top]) ** (1 / len(idx))
    B = [a / (r + 0.9 * (1 - r)) for a in A]
    v = W[:, top] / np.linalg.norm(W[:, top])
    t0, c0 = time.perf_counter(), time.process_time()
    a = build_polytope(gs, h, cyc)
    out = {"set": name, "eps": eps, "n": gs.n, "socp": {
        "closed": a.certificate is not None, "vertices": a.vertices, "tests": a.lps,
        "wall": time.perf_counter() - t0, "cpu": time.process_time() - c0}}
    for p in GONS:
        t0, c0 = time.perf_counter(), time.process_time()
        g = grow_polygon(B, [v, v.conj()], p)
        g.update(wall=time.perf_counter() - t0, cpu=time.process_time() - c0)
        out[f"{p}-gon"] = g
    return out


def main() -> None:
    rows = []
    for name, eps in ROWS:
        rows.append(row(name, eps))
        print(json.dumps(rows[-1]), flush=True)
    (HERE / "results" / "complex_membership.json").write_text(
        json.dumps({"rows": rows}, indent=1) + "\n")
    print("| set | eps | SOCP: closed, complex vertices, s | " + " | ".join(
        f"{p}-gon LPs: closed, real vertices, s" for p in GONS) + " |")
    for r in rows:
        cells = [f"{r['socp']['closed']}, {r['socp']['vertices']}, {r['socp']['wall']:.1f}"]
        cells += [f"{r[f'{p}-gon']['closed']}, {r[f'{p}-gon']['vertices']}, "
                  f"{r[f'{p}-gon']['wall']:.1f}" for p in GONS]
        print(f"| {r['set']} | {r['eps']:g} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
