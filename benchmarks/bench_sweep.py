"""Benchmark: the study runner (``lmicons.run_sweep`` on a Dask LocalCluster) against a plain
loop of the same API calls, and 2 worker processes against 1, in the same run.

The study: ``max-h`` with default options (falsification on) on 40 ``random-undirected`` sets
(n = 60, m = 3, p = 0.15, weights {1, 2}, seeds 0..39): tasks of about half a second each, all
alike (``P = I`` proved exactly, ``h_nec`` from the exact spectra, one rigorous single-mode
check for ``h_fals``; each result ships a certificate and a counterexample of a 60-agent set).
Directed sets cost from 0.1 s to over 10 s per task at the same size (a few need many SDP
solves or long cycle searches), which would measure the tail of one task rather than the
runner.

Each round runs, in a rotating order (the machine is shared: rotating spreads a neighbour's
load over all three):

* **plain loop** - ``max_certified_h(gs)`` for every row in this process (after one untimed
  warm-up call), each call timed, on a fresh copy of the graph set (a ``GraphSet`` caches its
  spectra, so reusing the study's objects would make later rounds faster);
* **sweep, 1 worker** and **sweep, 2 workers** - ``run_sweep`` into a fresh directory on a
  fresh ``LocalCluster``; the progress stream is timestamped, so every row's arrival is known.
  Reported: the end-to-end wall time (cluster start, the workers' imports, the tasks, the
  record, closing the cluster, the table and the figure) and the steady state: the time from
  the first row's arrival to the last.

From each round:

* **throughput ratio** (target >= 1.7): the rate of 2 workers over the rate of 1, in the steady
  state (with K workers: the rows after the K-th over the time since the K-th arrived) and
  end to end;
* **overhead per task** (target < 50 ms): in the 1-worker run, the steady-state time minus the
  plain loop's time of the same rows (all but the first to arrive), per row - everything the
  runner adds to a call: shipping the task and the result, rebuilding the graph set, the
  certificate files, the fsync-ed row, and computing in a worker process rather than here;
  and, separately, the steady-state time minus the API calls' own time on the worker (the
  ``seconds`` column), per row - the runner's work alone; and the ratio of the API calls'
  time in the worker to the loop's. The fixed cost (cluster start and the workers' first
  imports, up to the first row) is reported apart.

The medians over the rounds are the results. The loop runs with one BLAS/OpenMP thread, as
Dask's nanny sets for its workers. The load average is recorded before every phase.

Usage::

    python benchmarks/bench_sweep.py              # the README's numbers (3 rounds, ~6 min)
    python benchmarks/bench_sweep.py --rows 10 --rounds 1   # a smoke run

Results go to benchmarks/results/sweep.json.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"  # as Dask's nanny sets for its workers; before numpy loads

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import lmicons  # noqa: E402


class Clock:
    """A progress stream that timestamps every finished row."""

    def __init__(self) -> None:
        self.times: list[tuple[float, str]] = []

    def write(self, text: str) -> None:
        if "rows," in text and "[" in text:
            self.times.append((time.perf_counter(), text.split("[")[1].split()[0]))

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False


def sweep(study: lmicons.Study, workers: int) -> dict:
    with tempfile.TemporaryDirectory() as d:
        clock = Clock()
        t0 = time.perf_counter()
        res = lmicons.run_sweep(study, Path(d) / "out", workers=workers, progress=clock,
                                memory_limit="2GiB")
        wall = time.perf_counter() - t0
        rows = {r["id"]: r for r in lmicons.read_table(Path(d) / "out")}
    assert res.complete and res.failed == 0 and res.computed == len(study.rows)
    times = [t for t, _ in clock.times]
    # the steady state starts when every worker has delivered its first row
    return {"workers": workers, "wall": wall, "first_row": times[0] - t0,
            "steady": times[-1] - times[workers - 1],
            "rate": (len(times) - workers) / (times[-1] - times[workers - 1]),
            "order": [i for _, i in clock.times],
            "intervals": [b - a for a, b in zip(times, times[1:], strict=False)],
            "api_seconds": sum(r["seconds"] for r in rows.values()),
            "api": {r["id"]: r["seconds"] for r in rows.values()},
            "verdicts": {r["id"]: r["verdict"] for r in rows.values()}}


def loop(study: lmicons.Study) -> dict:
    times: dict[str, float] = {}
    verdicts: dict[str, str] = {}
    t0 = time.perf_counter()
    for row in study.rows:
        # a fresh copy: a GraphSet caches its spectra, and the workers start from a dict too
        gs = lmicons.GraphSet.from_dict(row.graph_set.to_dict())
        t = time.perf_counter()
        r = lmicons.max_certified_h(gs)
        times[row.id] = time.perf_counter() - t
        verdicts[row.id] = r.verdict.name
    return {"wall": time.perf_counter() - t0, "times": times, "verdicts": verdicts}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--n", type=int, default=60)
    ap.add_argument("--p", default="0.15")
    ap.add_argument("--family", default="random-undirected")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "sweep.json"))
    args = ap.parse_args()
    study = lmicons.Study.from_dict({
        "name": "bench-sweep", "task": "max-h",
        "graphs": {"family": args.family, "n": args.n, "m": 3, "p": args.p,
                   "weights": [1, 2], "seeds": args.rows}})
    n = len(study.rows)
    lmicons.max_certified_h(lmicons.random_graph_set(args.family, args.n, 3, p=args.p,
                                                     seed=10**6))  # warm-up, untimed
    phases = {"loop": lambda: loop(study), "sweep_1": lambda: sweep(study, 1),
              "sweep_2": lambda: sweep(study, 2)}
    names = list(phases)
    rounds = []
    for k in range(args.rounds):
        got, loads = {}, {}
        for name in names[k % 3:] + names[:k % 3]:
            loads[name] = os.getloadavg()[0]
            got[name] = phases[name]()
        lp, one, two = got["loop"], got["sweep_1"], got["sweep_2"]
        assert one["verdicts"] == lp["verdicts"] == two["verdicts"]
        later = one["order"][1:]  # every row but the first to arrive
        rnd = {
            "order": names[k % 3:] + names[:k % 3], "load_1min": loads,
            "loop_wall": lp["wall"], "loop_calls": sum(lp["times"].values()),
            "loop_median": statistics.median(lp["times"].values()),
            "loop_max": max(lp["times"].values()),
            "sweep_1": {k2: v for k2, v in one.items() if k2 not in ("order", "verdicts",
                                                                     "api", "intervals")},
            "sweep_2": {k2: v for k2, v in two.items() if k2 not in ("order", "verdicts",
                                                                     "api", "intervals")},
            "ratio_steady": two["rate"] / one["rate"],
            "ratio_end_to_end": one["wall"] / two["wall"],
            "overhead_vs_loop": (one["steady"] - sum(lp["times"][i] for i in later))
            / len(later),
            "overhead_runner": (one["steady"] - sum(one["api"][i] for i in later))
            / len(later),
            "fixed_cost_1": one["first_row"] - lp["times"][one["order"][0]],
            # the same API calls, timed inside the worker (the seconds column) and here
            "worker_vs_loop_compute": one["api_seconds"] / sum(lp["times"].values()),
        }
        rounds.append(rnd)
        print(f"round {k + 1}: load {', '.join(f'{x:.2f}' for x in loads.values())}; loop "
              f"{rnd['loop_calls']:.2f} s; 1 worker {one['wall']:.2f} s (steady "
              f"{one['steady']:.2f} s, first row {one['first_row']:.2f} s); 2 workers "
              f"{two['wall']:.2f} s (steady "
              f"{two['steady']:.2f} s); ratio {rnd['ratio_steady']:.2f}x steady, "
              f"{rnd['ratio_end_to_end']:.2f}x end to end; overhead "
              f"{rnd['overhead_vs_loop'] * 1e3:.1f} ms vs loop, "
              f"{rnd['overhead_runner'] * 1e3:.1f} ms runner; API calls in the worker "
              f"{rnd['worker_vs_loop_compute']:.3f}x the loop's", flush=True)

    def med(key: str) -> float:
        return statistics.median(r[key] for r in rounds)

    result = {
        "meta": {"python": platform.python_version(), "machine": platform.machine(),
                 "lmicons": lmicons.__version__, "dask": __import__("distributed").__version__,
                 "date": datetime.date.today().isoformat(), "cores": os.cpu_count(),
                 "rows": n, "rounds": args.rounds,
                 "task": f"max-h, defaults, {args.family} n = {args.n}, m = 3, p = {args.p}"},
        "median": {"loop_calls": med("loop_calls"),
                   "worker_vs_loop_compute": med("worker_vs_loop_compute"),
                   "sweep_1_wall": statistics.median(r["sweep_1"]["wall"] for r in rounds),
                   "sweep_2_wall": statistics.median(r["sweep_2"]["wall"] for r in rounds),
                   "ratio_steady": med("ratio_steady"),
                   "ratio_end_to_end": med("ratio_end_to_end"),
                   "overhead_vs_loop": med("overhead_vs_loop"),
                   "overhead_runner": med("overhead_runner"),
                   "fixed_cost_1": med("fixed_cost_1")},
        "rounds": rounds,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    m = result["median"]
    print(f"medians over {args.rounds} round(s), {n} tasks: loop {m['loop_calls']:.2f} s, "
          f"1 worker {m['sweep_1_wall']:.2f} s, 2 workers {m['sweep_2_wall']:.2f} s end to end")
    print(f"2 vs 1 workers: {m['ratio_steady']:.2f}x steady state, "
          f"{m['ratio_end_to_end']:.2f}x end to end (target >= 1.7x)")
    print(f"overhead per task: {m['overhead_vs_loop'] * 1e3:.1f} ms next to the plain loop, "
          f"{m['overhead_runner'] * 1e3:.1f} ms runner alone (target < 50 ms); fixed cost "
          f"before the first row {m['fixed_cost_1']:.2f} s; the API calls themselves took "
          f"{m['worker_vs_loop_compute']:.3f}x as long in the worker as in the loop")
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
