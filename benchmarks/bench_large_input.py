"""Benchmark: what a user sees on a large input (issue 24), wall clock, start-up included.

The input is the ``chords`` family of bench_large_n.py: a directed ring on ``n`` agents with
``max(2, n // 10)`` random chords and two relabelled copies (seed 1), written to a graph-set
file with :func:`write_chords`. Each row runs one command as a user types it, in a fresh
process (``python -m lmicons ...``), and records its wall-clock time (interpreter start-up,
imports and reading the file included), its exit code and its verdict line:

* ``certify FILE --h 0.3 --time-limit 20`` (``h d_max = 0.9 < 1``: the stochastic bound),
* ``certify FILE --h 0.4 --time-limit 20`` (no cheap certificate: the size gates answer),
* ``max-h FILE --time-limit 20``,
* ``bounds FILE`` (three dense eigendecompositions of the reduced Laplacians),

and, for the interrupt, ``max-h FILE`` stopped by SIGINT after a few seconds: the time
from the signal to the exit and the exit code.

Usage::

    python benchmarks/bench_large_input.py                 # n = 2000
    python benchmarks/bench_large_input.py --n 500 --n 2000

Results go to benchmarks/results/large_input.json (rows merged by n and command) and a
markdown table is printed. The machine is shared: the load average is recorded per row.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def chords_graph_set(n: int, seed: int = 1, m: int = 3) -> dict:
    """The graph-set file (as a dictionary, edges listed) of bench_large_n.py's ``chords``
    family: a directed ring with ``max(2, n // 10)`` chords and ``m - 1`` relabelled
    copies."""
    sys.path.insert(0, str(HERE))
    from bench_large_n import chord_ring  # noqa: PLC0415

    rng = np.random.default_rng(seed)
    mats = [chord_ring(n, rng)]
    for _ in range(m - 1):
        p = rng.permutation(n)
        mats.append(mats[0][np.ix_(p, p)])
    graphs = {}
    for s, A in enumerate(mats):
        rows, cols = np.nonzero(A)
        # a_ij > 0: agent i listens to agent j, the edge j -> i
        graphs[f"G{s + 1}"] = {"edges": [[str(j + 1), str(i + 1)] for i, j in
                                         zip(rows.tolist(), cols.tolist(), strict=True)]}
    return {"name": f"chords-{n}-{m}-{seed}", "directed": True,
            "description": f"a directed ring on {n} agents with {max(2, n // 10)} random "
                           f"chords and {m - 1} relabelled copies (bench_large_n.py, family "
                           f"'chords', seed {seed})",
            "nodes": [str(i + 1) for i in range(n)], "graphs": graphs}


def write_chords(path: Path, n: int, seed: int = 1) -> Path:
    """Write :func:`chords_graph_set` to ``path`` (JSON) and return it."""
    path.write_text(json.dumps(chords_graph_set(n, seed)))
    return path


def _env() -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT), LMICONS_PROGRESS_INTERVAL="5")
    return env


def run(cmd: list[str], timeout: float) -> dict:
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-m", "lmicons", *cmd], capture_output=True,
                           text=True, timeout=timeout, env=_env(), check=False)
        secs = time.perf_counter() - t0
        first = (p.stdout.splitlines() or [""])[0]
        return {"command": " ".join(cmd), "wall_seconds": round(secs, 2), "exit": p.returncode,
                "verdict": first[:120], "progress_lines": p.stderr.count("\n"),
                "traceback": "Traceback" in p.stderr, "load_average": load}
    except subprocess.TimeoutExpired:
        return {"command": " ".join(cmd), "wall_seconds": timeout, "exit": None,
                "verdict": "TIMEOUT", "load_average": load}


def interrupt(cmd: list[str], after: float) -> dict:
    load = os.getloadavg()[0]
    p = subprocess.Popen([sys.executable, "-m", "lmicons", *cmd], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=_env())
    time.sleep(after)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    return {"command": f"SIGINT after {after:.0f} s: {' '.join(cmd)}",
            "wall_seconds": round(time.perf_counter() - t0, 3), "exit": p.returncode,
            "verdict": err.strip().splitlines()[-1][:120] if err.strip() else "",
            "traceback": "Traceback" in err, "load_average": load}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, action="append", default=[], help="agents (2000)")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per command")
    ap.add_argument("--out", default=str(HERE / "results" / "large_input.json"))
    args = ap.parse_args()
    out = Path(args.out)
    old = json.loads(out.read_text())["rows"] if out.exists() else []
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.n or [2000]:
            f = str(write_chords(Path(tmp) / f"chords-{n}.json", n))
            for cmd in (["certify", f, "--h", "0.3", "--time-limit", "20"],
                        ["certify", f, "--h", "0.4", "--time-limit", "20"],
                        ["max-h", f, "--time-limit", "20"],
                        ["bounds", f]):
                r = {"n": n, **run(cmd, args.timeout)}
                r["command"] = r["command"].replace(f, f"chords-{n}.json")
                print(json.dumps(r), flush=True)
                rows.append(r)
            r = {"n": n, **interrupt(["max-h", f], 8.0)}
            r["command"] = r["command"].replace(f, f"chords-{n}.json")
            print(json.dumps(r), flush=True)
            rows.append(r)
    keep = [r for r in old if (r["n"], r["command"]) not in {(x["n"], x["command"])
                                                            for x in rows}]
    merged = sorted(keep + rows, key=lambda r: (r["n"], r["command"]))
    out.write_text(json.dumps({"machine": {"platform": platform.platform(),
                                           "cpus": os.cpu_count(),
                                           "python": platform.python_version()},
                               "rows": merged}, indent=2) + "\n")
    print("| n | command | wall s | exit | first line | load |")
    print("|---|---|---|---|---|---|")
    for r in merged:
        print(f"| {r['n']} | `{r['command']}` | {r['wall_seconds']} | {r['exit']} | "
              f"{r['verdict']} | {r['load_average']:.1f} |")


if __name__ == "__main__":
    main()
