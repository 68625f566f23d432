"""Benchmark: the default ``max-h`` on agents with dynamics (issue 23), and single integrators
before and after the agent model (the same run).

Every row runs ``lmicons.max_certified_h(gs, agent=...)`` with the defaults, in a fresh
subprocess, re-checks the certificate and the counterexample, and records the bracket
``(h_fals - h_lo) / h_fals``, the kind that certified, wall and CPU seconds (the machine is
shared: CPU seconds are the load-independent part) and, for the cycle behind ``h_fals``,
whether its leading eigenvalue is real (the polytope rung needs that).

Rows:

* ``di-*`` double integrators ``u_i = sum_j a_ij ((r_j - r_i) + 2 (v_j - v_i))`` (kp = 1,
  kv = 2), Euler: ``di-pair`` (directed-switching-pair), ``di-rand-N-S-M``
  (``random_graph_set("random-directed", n=N, m=M, p=0.3, weights=[1, 2], seed=S)``),
  ``di-chords-N-M`` (bench_large_n.py's rings with chords, relabelled, seed 1; at 15 and 20
  agents these gains fail the CT condition of Yu, Chen and Cao, so DISPROVED is the answer),
  ``di-copies-N-2`` (``relabelled-copies``, ``p = 0.3``, seed 0; n = 10, 15, 20, and n = 50:
  state dimension 98, the first-order path);
* ``si-*`` single integrators, run twice: with this checkout and with the commit before the
  agent model (``--before REV``, default 78fbb7e, checked out into a temporary worktree):
  the answers must be equal and the time no worse.

Usage::

    python benchmarks/bench_agents.py                 # every row
    python benchmarks/bench_agents.py --only di-pair --only si-pair

Results go to benchmarks/results/agents.json (rows merged by name); a markdown table is
printed with the issue's targets (``TARGETS``).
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
sys.path.insert(0, str(HERE))

SMALL = [(4, 1, 2), (4, 3, 2), (5, 0, 2), (5, 10, 2), (6, 1, 2), (4, 2, 3), (5, 3, 3),
         (6, 2, 3)]
DI = (["di-pair"] + [f"di-rand-{n}-{s}-{m}" for n, s, m in SMALL]
      + ["di-chords-10-2", "di-chords-15-2", "di-chords-20-2", "di-copies-10-2",
         "di-copies-15-2", "di-copies-20-2", "di-copies-50-2"])
SI = ["si-pair", "si-chain-ring-6", "si-rand-4-1-2", "si-rand-5-0-2", "si-rand-6-1-2",
      "si-copies-10-3"]
ROWS = DI + SI
#: (bracket, seconds) the issue asks of the default max-h (None: a proved h_lo is the target)
TARGETS: dict[str, tuple[float | None, float]] = {"di-pair": (1e-5, 60)}
for _n, _s, _m in SMALL:
    TARGETS[f"di-rand-{_n}-{_s}-{_m}"] = (1e-5, 60)
for _n in (10, 15, 20):
    TARGETS[f"di-copies-{_n}-2"] = (2e-2, 300)
TARGETS["di-chords-10-2"] = (2e-2, 300)
# di-chords-15-2 and -20-2: no target - with kp = 1, kv = 2 these rings fail Yu, Chen and
# Cao's condition kv^2 / kp > max Im(mu)^2 / (Re(mu) |mu|^2) (CT consensus itself fails), so
# the right answer is DISPROVED at every h (a checked CT mode)
TARGETS["di-copies-50-2"] = (None, 300)


def graph_set(name: str):
    from bench_large_n import instance

    import lmicons

    body = name.split("-", 1)[1]
    if body == "pair":
        return lmicons.GraphSet.example("directed-switching-pair")
    if body == "chain-ring-6":
        n = 6
        chain = [[1 if j == i - 1 else 0 for j in range(n)] for i in range(n)]
        ring = [[1 if j == (i - 1) % n else 0 for j in range(n)] for i in range(n)]
        return lmicons.GraphSet.from_adjacency([chain, ring], name="chain-ring-6",
                                               names=["chain", "ring"])
    kind, *nums = body.split("-")
    if kind == "rand":
        n, s, m = (int(v) for v in nums)
        return lmicons.random_graph_set("random-directed", n=n, m=m, p="0.3",
                                        weights=[1, 2], seed=s)
    if kind == "copies":
        n, m = (int(v) for v in nums)
        return lmicons.random_graph_set("relabelled-copies", n=n, m=m, p="0.3", seed=0)
    n, m = (int(v) for v in nums)
    return instance("chords", n, 1, m=m)


def _leading_real(gs, cex) -> bool | None:
    """Whether the leading eigenvalue of the cycle behind h_fals is real (floating point)."""
    import numpy as np

    from lmicons.model.subspace import orthonormal_reduced

    if cex is None:
        return None
    Ls = dict(zip(gs.graph_names, orthonormal_reduced(cex.graph_set), strict=True))
    h = float(cex.h)
    N = next(iter(Ls.values())).shape[0]
    T = np.eye(N)
    for step in cex.cycle:
        if step[0] != "DT":
            return None
        T = (np.eye(N) - h * Ls[step[1]]) @ T
    ev = np.linalg.eigvals(T)
    mu = ev[int(np.argmax(np.abs(ev)))]
    return bool(abs(mu.imag) <= 1e-9 * abs(mu))


def one(name: str) -> dict:
    import lmicons

    gs = graph_set(name)
    agent = lmicons.Agent.double_integrator(1, 2) if name.startswith("di-") else None
    t0, c0 = time.perf_counter(), time.process_time()
    r = lmicons.max_certified_h(gs, agent=agent) if agent is not None else \
        lmicons.max_certified_h(gs)
    secs, cpu = time.perf_counter() - t0, time.process_time() - c0
    ok = r.certificate is None or r.certificate.check().valid
    cok = r.counterexample is None or r.counterexample.check().valid
    dim = (gs.n - 1) * (2 if agent else 1)
    net = gs.with_agent(agent) if agent is not None else gs
    return {"name": name, "n": gs.n, "m": gs.m, "dim": dim,
            "seconds": secs, "cpu_seconds": cpu, "kind": r.kind, "verdict": r.verdict.name,
            "h_lo": r.h_lo, "h_lo_exact": None if r.certificate is None else
            str(r.certificate.h), "h_fals": r.h_fals, "h_nec": r.h_nec,
            "bracket": r.falsified_gap, "sdp_solves": r.sdp_solves,
            "recheck": ok and cok,
            "leading_real": _leading_real(net, r.counterexample),
            "rungs": [{"name": st.name, "h_lo": st.h_lo, "bracket": st.bracket,
                       "solves": st.solves, "seconds": st.seconds} for st in r.ladder],
            "load_average": os.getloadavg()[0]}


def run(name: str, timeout: float, pythonpath: str | None = None) -> dict:
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    load = os.getloadavg()[0]
    try:
        out = subprocess.run([sys.executable, __file__, "--one", name], capture_output=True,
                             text=True, timeout=timeout, check=False, env=env)
    except subprocess.TimeoutExpired:
        return {"name": name, "error": f"timeout after {timeout:.0f} s", "load_before": load}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"name": name, "error": out.stderr[-2000:], "load_before": load}
    row = json.loads(lines[-1])
    row["load_before"] = load
    return row


def _pct(x: float | None) -> str:
    return "n/a" if x is None else (f"{100 * x:.2f}%" if x >= 1e-4 else f"{x:.1e}")


def table(rows: dict) -> str:
    lines = ["| set | n | m | dim | bracket | kind | leading eig. | s (CPU s) | target | met |",
             "|" + "---|" * 10]
    for name in DI:
        r = rows.get(name)
        if r is None:
            continue
        if "error" in r:
            lines.append(f"| {name} | | | | {r['error'][:60]} | | | | | |")
            continue
        b, t = TARGETS.get(name, (None, None))
        met = ("" if t is None else
               "yes" if (b is None and r["h_lo"] > 0 or b is not None and r["bracket"]
                         is not None and r["bracket"] <= b) and r["seconds"] <= t else "no")
        lead = {True: "real", False: "complex", None: "-"}[r["leading_real"]]
        tgt = "" if t is None else (f"proved h_lo in {t} s" if b is None else
                                    f"{_pct(b)} in {t} s")
        cell = ("DISPROVED (no h)" if r.get("verdict") == "DISPROVED" and r["h_lo"] == 0
                else _pct(r["bracket"]))
        lines.append(f"| {name} | {r['n']} | {r['m']} | {r['dim']} | {cell} | "
                     f"{r['kind']} | {lead} | {r['seconds']:.1f} ({r['cpu_seconds']:.1f}) | "
                     f"{tgt} | {met} |")
    lines += ["", "| single integrators | h_lo now = before | bracket | s now (CPU) | "
              "s before (CPU) | ratio (CPU) |", "|---|---|---|---|---|---|"]
    for name in SI:
        r = rows.get(name)
        if r is None or "now" not in r or "before" not in r:
            continue
        a, b = r["now"], r["before"]
        if "error" in a or "error" in b:
            lines.append(f"| {name} | error | | | | |")
            continue
        same = a["h_lo_exact"] == b["h_lo_exact"] and a["h_fals"] == b["h_fals"]
        lines.append(f"| {name} | {'yes' if same else 'NO'} | {_pct(a['bracket'])} | "
                     f"{a['seconds']:.1f} ({a['cpu_seconds']:.1f}) | {b['seconds']:.1f} "
                     f"({b['cpu_seconds']:.1f}) | {a['cpu_seconds'] / b['cpu_seconds']:.2f} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", default=None)
    ap.add_argument("--timeout", type=float, default=1800)
    ap.add_argument("--before", default="78fbb7e",
                    help="the revision before the agent model, for the si-* rows")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one)))
        return
    path = HERE / "results" / "agents.json"
    data = json.loads(path.read_text()) if path.exists() else {"rows": {}}
    data["machine"] = {"platform": platform.platform(), "cpus": os.cpu_count(),
                       "python": sys.version.split()[0]}
    names = args.only or ROWS
    before_dir = None
    if any(n.startswith("si-") for n in names):
        before_dir = tempfile.mkdtemp(prefix="lmicons-before-")
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", before_dir,
                        args.before], check=True, capture_output=True)
    try:
        for name in names:
            if name.startswith("si-"):
                row = {"now": run(name, args.timeout, str(ROOT)),
                       "before": run(name, args.timeout, before_dir)}
                shown = row["now"]
            else:
                row = shown = run(name, args.timeout, str(ROOT))
            data["rows"][name] = row
            path.write_text(json.dumps(data, indent=1) + "\n")
            print(name, {k: shown.get(k) for k in ("seconds", "kind", "bracket", "error")},
                  flush=True)
    finally:
        if before_dir is not None:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            before_dir], check=False, capture_output=True)
    print(table(data["rows"]))


if __name__ == "__main__":
    main()
