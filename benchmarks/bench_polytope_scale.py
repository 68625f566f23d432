"""Benchmark: the invariant-polytope rung at n = 4-20, main's construction against this one.

For each set the candidate cycle is computed once (with this checkout): the cycle behind
``h_fals`` of ``lmicons.max_certified_h(gs, method="cqlf")`` for the named sets (as the ladder
uses it), and benchmarks/bench_polytope.py's brute-force candidate for the random 4-6 agent
pairs. Then, each in its own subprocess with a timeout:

* ``before``: ``max_h_polytope(gs, cycle, None, rtol=1e-6, **budget)`` with the code of a git
  ref (default ``main``, exported with ``git archive``);
* ``after``: the same call with this checkout's code;

both with the same work budget (default: this checkout's ``lmicons.search.ladder.POLYTOPE_BUDGET``;
for code without its ``widen`` option the same schedule of builds is replayed, one
``max_h_polytope`` call of one build each).
With ``--max-h`` the default ``lmicons.max_certified_h(gs)`` (the ladder as users run it) is
timed too, before and after.

Reported per row and code: wall and CPU seconds, vertices of the certificate, LPs (before: one
``linprog`` per membership, growth and rounding; after: membership tests, each one LP answered
by a facet bound, a warm simplex or HiGHS), the bracket ``(h_fals - h_lo) / h_fals`` and why a
build stopped; the 1-minute load average before and after each run (the machine is shared:
compare CPU seconds). ``after`` rows re-check their certificate once more (timed: the exact
check's share).

Sets: ``pair`` (directed-switching-pair), ``copies-10-3-p03-s0``, ``chords-10-3``,
``chords-15-3``, ``chords-20-2`` (benchmarks/bench_pathcomplete.py's ``graph_set``) and
``random-n{4,5,6}-s{seed}-p{p}`` (``random_graph_set("random-directed", n, 2, p,
weights=[1, 2], seed)``, the rows of benchmarks/bench_polytope.py).

Usage::

    python benchmarks/bench_polytope_scale.py                       # every row
    python benchmarks/bench_polytope_scale.py --only chords-10-3 --max-h
    python benchmarks/bench_polytope_scale.py --before 672f308 --timeout 600
    python benchmarks/bench_polytope_scale.py --max-h-only --after-root /path/to/merged/tree

Results go to benchmarks/results/polytope_scale.json (rows merged by set) and a markdown
table is printed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

#: the rows: named sets (bench_pathcomplete.graph_set) and random pairs (n, p, seed)
NAMED = ("pair", "chords-10-3", "copies-10-3-p03-s0", "chords-15-3", "chords-20-2")
RANDOM = ((4, "0.3", 1), (4, "0.3", 6), (5, "0.3", 10), (5, "0.5", 4), (5, "0.5", 9),
          (6, "0.3", 1), (6, "0.3", 5), (5, "0.3", 11))


def _random_name(n: int, p: str, seed: int) -> str:
    return f"random-n{n}-s{seed}-p{p.replace('.', '')}"


ROWS = list(NAMED) + [_random_name(*r) for r in RANDOM]


def graph_set(name: str):
    """The graph set of a row (with whichever lmicons is on the path)."""
    import lmicons

    if name.startswith("random-"):
        n, p, seed = next(r for r in RANDOM if _random_name(*r) == name)
        return lmicons.random_graph_set("random-directed", n=n, m=2, p=p, weights=[1, 2],
                                        seed=seed)
    sys.path.insert(0, str(HERE))
    from bench_pathcomplete import graph_set as named  # noqa: PLC0415

    return named(name)


def candidate(name: str) -> tuple[list, dict]:
    """The row's candidate cycle (step lists) and facts about it (this checkout's code)."""
    import lmicons
    from lmicons.counterexamples.cycles import step_to_list
    from lmicons.search.invariant_polytope import cycle_crossing, leading_eigenvalue

    gs = graph_set(name)
    t0 = time.perf_counter()
    if name.startswith("random-"):
        sys.path.insert(0, str(HERE))
        from bench_polytope import candidate as brute  # noqa: PLC0415

        cyc, _ = brute(gs, 12)
        if len(cyc) >= 11:
            cyc, _ = brute(gs, 16)
        source = "brute force over Lyndon words (bench_polytope.candidate)"
    else:
        r = lmicons.max_certified_h(gs, method="cqlf")
        cyc = list(r.counterexample.cycle) if r.counterexample is not None else []
        source = "the cycle behind h_fals of max_certified_h(gs, method='cqlf')"
    facts = {"n": gs.n, "m": gs.m, "cycle_length": len(cyc), "source": source,
             "candidate_seconds": time.perf_counter() - t0}
    hc = cycle_crossing(gs, cyc) if cyc else None
    facts["h_cross"] = hc
    if hc is not None:
        mu, ratio, v, why = leading_eigenvalue(gs, hc * (1 - 1e-6), cyc)
        facts.update(second_ratio=ratio, leading="real" if v is not None else "not usable",
                     leading_note=why)
    return [step_to_list(s) for s in cyc], facts


def _search(gs, cycle: list, budget: dict):
    """``max_h_polytope(gs, cycle, None, rtol=1e-6, **budget)``; for code without the
    ``widen`` option (main before this branch) its schedule is replayed: one build at
    ``eps = 5e-7 widen^i`` for ``i = 0, 1, ...`` until one certifies or ``max_attempts``
    builds were made (the same builds the option makes when at most one succeeds last)."""
    import inspect

    from lmicons.search.polytope import max_h_polytope

    if "widen" not in budget or "widen" in inspect.signature(max_h_polytope).parameters:
        res = max_h_polytope(gs, cycle, None, rtol=1e-6, **budget)
        return res, list(res.attempts)
    opts = {k: v for k, v in budget.items() if k not in ("widen", "max_attempts")}
    eps, attempts, res = 5e-7, [], None
    for _ in range(budget.get("max_attempts", 8)):
        res = max_h_polytope(gs, cycle, None, rtol=2 * eps, max_attempts=1, **opts)
        attempts += list(res.attempts)
        if res.certificate is not None or not res.attempts:
            break
        eps = min(eps * budget["widen"], 0.1)
    return res, attempts


def child(name: str, mode: str, cycle: list, budget: dict) -> dict:
    """One measurement in this process (called in a subprocess)."""
    import lmicons

    gs = graph_set(name)
    load0 = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    if mode == "max-h":
        r = lmicons.max_certified_h(gs)
        out = {"verdict": r.verdict.name, "h_lo": r.h_lo, "h_fals": r.h_fals,
               "kind": getattr(r, "kind", None),
               "bracket": None if r.h_fals is None or r.h_lo is None
               else (r.h_fals - r.h_lo) / r.h_fals,
               "ladder": [f"{s.kind} {s.order}: {s.seconds:.0f} s, {s.note[:60]}"
                          for s in getattr(r, "ladder", ())]}
    else:
        res, attempts = _search(gs, [tuple(s) for s in cycle], budget)
        best = attempts[-1] if attempts else None
        for a in attempts:
            if a.certificate is not None:
                best = a
        out = {"h_lo": None if res.h_lo is None else float(res.h_lo),
               "h_fals": None if res.h_fals is None else float(res.h_fals),
               "bracket": res.bracket, "attempts": len(attempts),
               "vertices": None if res.certificate is None else res.certificate.n_vertices,
               "lps": sum(a.lps for a in attempts),
               "generations": None if best is None else best.generations,
               "reason": res.reason[:300],
               "method": "" if res.certificate is None else res.certificate.method[:400]}
    out.update(seconds=time.perf_counter() - t0, cpu_seconds=time.process_time() - c0,
               load_before=load0, load_after=os.getloadavg()[0])
    if mode == "polytope" and res.certificate is not None and os.environ.get("RECHECK"):
        t1, c1 = time.perf_counter(), time.process_time()
        ok = res.certificate.check().valid
        out.update(recheck=ok, check_seconds=time.perf_counter() - t1,
                   check_cpu_seconds=time.process_time() - c1)
    return out


def run_child(code_root: Path, name: str, mode: str, cycle: list, budget: dict,
              timeout: float, recheck: bool) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(code_root), str(HERE)])
    env.pop("RECHECK", None)
    if recheck:
        env["RECHECK"] = "1"
    arg = json.dumps({"name": name, "mode": mode, "cycle": cycle, "budget": budget})
    load = os.getloadavg()[0]
    try:
        p = subprocess.run([sys.executable, __file__, "--child", arg], capture_output=True,
                           text=True, timeout=timeout, env=env, check=False, cwd=str(code_root))
    except subprocess.TimeoutExpired:
        return {"status": "TIMEOUT", "seconds": timeout, "load_before": load,
                "load_after": os.getloadavg()[0]}
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"status": "ERROR", "error": p.stderr[-1500:], "load_before": load}
    got = json.loads(lines[-1])
    got["status"] = ("certified" if got.get("h_lo") is not None else "no certificate") \
        if mode == "polytope" else got.get("verdict", "?")
    return got


def export(ref: str, dest: Path) -> Path:
    """``lmicons/`` of a git ref, unpacked under ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "lmicons"],
                          capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch, check=True)
    return dest


def _f(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def _cell(r: dict | None) -> str:
    if not r:
        return "| - | - | - | - |"
    if r.get("status") in ("TIMEOUT", "ERROR"):
        return f"| > {r['seconds']:.0f} ({r['status']}) | - | - | - |" if r.get("seconds") \
            else f"| {r['status']} | - | - | - |"
    br = r.get("bracket")
    return (f"| {r['seconds']:.1f} ({r['cpu_seconds']:.1f}) | {_f(r.get('vertices'), 'd')} | "
            f"{_f(r.get('lps'), 'd')} | "
            + (f"{br:.1e}" if br is not None else "none: " + _why(r.get("reason", ""))) + " |")


def _why(reason: str) -> str:
    for key in ("vertex budget", "LP budget", "generation budget", "complex",
                "not strictly dominant", "no room"):
        if key in reason:
            return key
    return reason[:40]


def table(rows: dict) -> str:
    head = ("| set | n | m | cycle | mu2/mu | before: s (cpu) | vertices | LPs | bracket | "
            "after: s (cpu) | vertices | LPs | bracket | check s (cpu) | load |")
    out = [head, "|" + "---|" * 15]
    for name in ROWS:
        r = rows.get(name)
        if r is None:
            continue
        f = r["facts"]
        b, a = r.get("before"), r.get("after")
        chk = "-" if not a or "check_seconds" not in a else \
            f"{a['check_seconds']:.1f} ({a['check_cpu_seconds']:.1f})"
        loads = [x.get("load_before") for x in (b, a) if x] + \
            [x.get("load_after") for x in (b, a) if x and x.get("load_after") is not None]
        load = f"{min(loads):.1f}-{max(loads):.1f}" if loads else "-"
        out.append(f"| {name} | {f['n']} | {f['m']} | {f['cycle_length']} | "
                   f"{_f(f.get('second_ratio'), '.3f')} " + _cell(b) + _cell(a)[1:]
                   + f" {chk} | {load} |")
    return "\n".join(out)


def maxh_table(rows: dict) -> str:
    out = ["| set | before: bracket | s (cpu) | kind | after: bracket | s (cpu) | kind | load |",
           "|" + "---|" * 8]
    for name in ROWS:
        r = rows.get(name, {})
        b, a = r.get("maxh_before"), r.get("maxh_after")
        if not (b or a):
            continue

        def c(x):
            if not x:
                return "- | - | -"
            if x.get("status") in ("TIMEOUT", "ERROR"):
                return f"{x['status']} | {x.get('seconds', 0):.0f} | -"
            br = x.get("bracket")
            return (f"{'-' if br is None else f'{100 * br:.4f}%'} | "
                    f"{x['seconds']:.0f} ({x['cpu_seconds']:.0f}) | {x.get('kind')}")
        loads = [x.get("load_before") for x in (b, a) if x and x.get("load_before")]
        out.append(f"| {name} | {c(b)} | {c(a)} | "
                   f"{'-' if not loads else f'{min(loads):.1f}-{max(loads):.1f}'} |")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--only", action="append", default=[], help="row name (repeatable)")
    ap.add_argument("--before", default="main", help="git ref of the 'before' code")
    ap.add_argument("--no-before", action="store_true")
    ap.add_argument("--max-h", action="store_true", help="also time the default max-h")
    ap.add_argument("--max-h-only", action="store_true", help="time the default max-h only")
    ap.add_argument("--after-root", default=str(ROOT),
                    help="directory holding the 'after' lmicons/ (default: this checkout)")
    ap.add_argument("--budget", help="JSON work budget (default: the ladder's)")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per run")
    ap.add_argument("--out", default=str(HERE / "results" / "polytope_scale.json"))
    args = ap.parse_args()
    if args.child:
        a = json.loads(args.child)
        print(json.dumps(child(a["name"], a["mode"], a["cycle"], a["budget"])), flush=True)
        return
    sys.path.insert(0, str(ROOT))
    from lmicons.search.ladder import POLYTOPE_BUDGET

    budget = json.loads(args.budget) if args.budget else dict(POLYTOPE_BUDGET)
    names = args.only or ROWS
    out = Path(args.out)
    rows = json.loads(out.read_text())["rows"] if out.exists() else {}
    after_root = Path(args.after_root)
    with tempfile.TemporaryDirectory() as tmp:
        before_root = None if args.no_before else export(args.before, Path(tmp) / "before")
        for name in names:
            cycle, facts = candidate(name)
            row = {"facts": facts, "cycle": cycle, "budget": budget}
            if not args.max_h_only:
                if before_root is not None:
                    row["before"] = run_child(before_root, name, "polytope", cycle, budget,
                                              args.timeout, False)
                row["after"] = run_child(after_root, name, "polytope", cycle, budget,
                                         args.timeout, True)
            if args.max_h or args.max_h_only:
                if before_root is not None:
                    row["maxh_before"] = run_child(before_root, name, "max-h", [], {},
                                                   args.timeout, False)
                row["maxh_after"] = run_child(after_root, name, "max-h", [], {},
                                              args.timeout, False)
                row["maxh_after_root"] = str(after_root)
            old = rows.get(name, {})
            old.update(row)
            rows[name] = old
            print(json.dumps({name: row})[:2000], flush=True)
            meta = {"before": args.before, "budget": budget, "timeout": args.timeout,
                    "after_root": str(after_root),
                    "python": platform.python_version(), "cores": os.cpu_count(),
                    "date": time.strftime("%Y-%m-%d %H:%M"),
                    "note": "one subprocess per run; seconds are wall clock on a shared "
                            "machine (load = 1-minute load average before/after each run): "
                            "compare cpu_seconds"}
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    print()
    print(table(rows))
    if any("maxh_after" in r for r in rows.values()):
        print()
        print(maxh_table(rows))


if __name__ == "__main__":
    main()
