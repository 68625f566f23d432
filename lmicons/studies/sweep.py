"""Run a study on Dask: one task per graph set, every finished row recorded durably.

:func:`run_sweep` runs a :class:`~lmicons.studies.study.Study` on ``dask.distributed``: by default
on a ``LocalCluster`` of K worker processes on this machine (K = cores), or, given
``scheduler="tcp://host:port"``, on an existing Dask cluster (``dask scheduler`` plus
``dask worker`` processes on as many machines as there are), unchanged otherwise. Each task
calls the public API (:func:`~lmicons.max_certified_h`, :func:`~lmicons.certify`,
:func:`~lmicons.max_decay_rate` or :func:`~lmicons.find_counterexample`) with the study's
options and returns plain JSON data: the row's numbers and the certificate and
counterexample files.

The output directory ``DIR`` holds

* ``rows.jsonl`` - the record: one JSON line per finished row, appended and ``fsync``-ed
  as each result arrives (the row's files are written first, atomically, and fsync-ed with
  their directory, so a line never names a file a crash could take away). A line cut
  short by a kill is dropped when the directory is opened again;
* ``certificates/`` - ``ID.json`` (the certificate at ``h_lo``, or at ``h``),
  ``ID-counterexample.json``, and for ``rate`` ``ID-rho_c.json`` and ``ID-kappa.json``;
  each re-proved by ``lmicons check``, each named in its row with its SHA-256;
* ``results.parquet`` - the table (:data:`COLUMNS`, one row per graph set of the study,
  in study order), rewritten atomically at the end of every run (also after Ctrl-C);
* ``summary.png`` - the summary figure (:func:`lmicons.studies.summary.plot_summary`);
* ``study.json`` - the validated study of the last run.

Faults: a task that raises becomes a row with ``status = "error"`` and the message; a
worker process that dies mid-task is restarted by its nanny and the scheduler runs the task
again (Dask's ``distributed.scheduler.allowed-failures``, 3 by default; a task that kills
every worker it runs on becomes an error row). Rerunning the same study on the same ``DIR``
skips every recorded id, so a sweep killed with SIGKILL loses only the rows in flight.

Trust: a rerun skips a recorded row only if every file it names is there with the SHA-256 the
row recorded, and the row agrees with itself (:func:`lmicons.studies.sweep_verify.trust_problems`);
any other row, including one written by an older lmicons without SHA-256, is computed again.
:func:`sweep_report` lists such rows. :func:`verify_sweep` (``lmicons sweep --verify DIR``)
re-proves every file exactly and checks every row's numbers against its files.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import datetime as _dt
import json
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, TextIO

from ..errors import SweepError
from ..proofs.exact import fraction_str
from ..proofs.jsonio import VERSION, dumps, now
from .study import Study, load_study
from .sweep_verify import (
    LEGACY,
    sha256_bytes,
    sha_column,
    trust_problems,
)
from .table import (
    _NAMES,
    COLUMNS,
    SweepResult,
    _atomic_write,
    _fsync_dir,
    _locked,
    _result,
    _RowLog,
    _untrusted_line,
    _write_table,
    read_table,
    sweep_report,
    verify_sweep,
)
from .worker import TEST_HOOK, run_task

__all__ = ["COLUMNS", "SweepResult", "run_sweep", "run_task", "sweep_report", "read_table",
           "verify_sweep", "IN_PROCESS_ROWS"]

#: A run with at most this many rows left, and neither ``workers`` nor ``scheduler`` given,
#: computes them in this process: no cluster is started (its start-up is 10-30 s on the
#: shared 2-core machine), and the numbers are the same (the worker's own function).
IN_PROCESS_ROWS = 1


# ---------------------------------------------------------------------------- progress
class _Bar:
    """Rows done / total, failures, ETA on a stream: redrawn in a terminal, one line per
    row otherwise."""

    def __init__(self, stream: TextIO | None, name: str, total: int, done: int,
                 failed: int) -> None:
        self.stream, self.name, self.total = stream, name, total
        self.done, self.failed, self.start_done = done, failed, done
        self.t0 = time.perf_counter()
        self.tty = stream is not None and hasattr(stream, "isatty") and stream.isatty()
        self.dirty = False

    def restart(self) -> None:
        """Measure the rate from now on (the cluster is up)."""
        self.t0 = time.perf_counter()

    def text(self) -> str:
        new = self.done - self.start_done
        left = self.total - self.done
        el = time.perf_counter() - self.t0
        if new and left:
            eta = str(_dt.timedelta(seconds=round(el / new * left)))
        else:
            eta = "0:00:00" if not left else "?"
        return (f"sweep {self.name}: {self.done}/{self.total} rows, {self.failed} failed, "
                f"ETA {eta}")

    def note(self, text: str) -> None:
        if self.stream is None:
            return
        self.clear()
        self.stream.write(f"lmicons: {text}\n")
        self.stream.flush()

    def update(self, row: Mapping[str, Any]) -> None:
        self.done += 1
        self.failed += row.get("status") == "error"
        if self.stream is None:
            return
        what = row.get("verdict") or "error"
        secs = row.get("wall_seconds")
        line = self.text() + (f"  [{row['id']} {row.get('name')}: {what}"
                              + ("" if secs is None else f", {secs:.2f} s") + "]")
        if self.tty:
            self.stream.write("\r\033[K" + line)
            self.dirty = True
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def clear(self) -> None:
        if self.stream is not None and self.tty and self.dirty:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self.dirty = False


@contextlib.contextmanager
def _quiet_sigint(*, reraise: bool = False) -> Iterator[None]:
    """Hold Ctrl-C while a row, the record or the table is written; with ``reraise`` a
    Ctrl-C that came meanwhile is raised afterwards (else it is dropped: the sweep is
    already stopping)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
    if pending and reraise:
        raise KeyboardInterrupt


@contextlib.contextmanager
def _dask(workers: int | None, scheduler: str | None, memory_limit: str | None,
          timeout: float) -> Iterator[tuple[Any, str]]:
    from distributed import Client, LocalCluster  # noqa: PLC0415 - heavy, only here

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=timeout, set_as_default=False)
        except Exception as exc:  # noqa: BLE001 - any failure to connect is one line
            raise SweepError(f"cannot reach the Dask scheduler at {scheduler!r}: "
                             f"{' '.join(str(exc).split())}") from None
        try:
            yield client, f"the Dask cluster at {scheduler}"
        finally:
            with _quiet_sigint():
                client.close()
        return
    k = workers if workers is not None else (os.cpu_count() or 1)
    import dask  # noqa: PLC0415

    # no statistical profiler in the workers: it samples every thread's stack every 10 ms,
    # holding the GIL the task needs (the nannies pass this config to their workers)
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(
            n_workers=k, threads_per_worker=1, processes=True, dashboard_address=None,
            host="127.0.0.1", memory_limit=memory_limit if memory_limit is not None else "auto",
            silence_logs=logging.CRITICAL, preload=["lmicons.studies.worker"],
            # a worker's log lines (a heartbeat racing the shutdown, a restart) would land in
            # the user's terminal; what matters reaches the rows (errors, retried tasks).
            # The scheduler's HTTP routes (no dashboard): loopback, any port
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    try:
        client = Client(cluster, set_as_default=False)
        try:
            yield client, f"a LocalCluster of {k} worker process{'es' if k > 1 else ''}"
        finally:
            with _quiet_sigint():
                client.close()
    finally:
        with _quiet_sigint():
            cluster.close()


def _meta(study: Study) -> dict[str, Any]:
    return {"study": study.name, "task": study.task,
            "h": None if study.h is None else float(study.h),
            "h_exact": None if study.h is None else fraction_str(study.h),
            "options": json.dumps(study.options, sort_keys=True), "lmicons": VERSION}


def _finish(study: Study, out: Path, log: _RowLog, *, computed: int, skipped: int,
            interrupted: bool, lost: int, cluster: str, seconds: float,
            stale: Mapping[str, Any], untrusted: tuple[str, ...]) -> SweepResult:
    # the id fixes the computation; the names come from the study as it is now. A record
    # found untrusted and not computed again yet (interrupted) stays out of the table.
    meta = {k: v for k, v in _meta(study).items() if k != "lmicons"}
    rows = [{**log.rows[r.id], **meta, **r.meta()} for r in study.rows
            if r.id in log.rows and log.rows[r.id] is not stale.get(r.id)]
    table = out / "results.parquet"
    _write_table(table, rows)
    return _result(study.name, study.task, out, rows, len(study.rows), computed=computed,
                   skipped=skipped, interrupted=interrupted, lost=lost, cluster=cluster,
                   seconds=seconds, untrusted=untrusted)


def run_sweep(
    study: Study | str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: TextIO | bool | None = None,
    retry_errors: bool = False,
    memory_limit: str | None = None,
    timeout: float = 30.0,
) -> SweepResult:
    """Run a study on Dask, recording every row in ``out`` as it finishes; resumable.

    Parameters
    ----------
    study : Study or path
        A :class:`~lmicons.studies.study.Study` or a study file (:func:`~lmicons.load_study`).
    out : str or Path
        Output directory (created). Rows already recorded there are not computed again.
    workers : int, optional
        Worker processes of the local cluster (default: the number of cores; with at most
        :data:`IN_PROCESS_ROWS` rows to compute and no ``workers`` or ``scheduler`` given,
        the row runs in this process and no cluster is started).
    scheduler : str, optional
        Address of a running Dask scheduler (``"tcp://host:8786"``): submit there instead
        of starting a local cluster. Its workers must have lmicons installed; they send the
        results back, so they need no shared file system.
    progress : stream or bool, optional
        Where the progress bar goes (True: ``sys.stderr``; default: none).
    retry_errors : bool
        Compute rows recorded with an error again (their new line replaces the old one).
    memory_limit : str, optional
        Per local worker (``"2GiB"``; default Dask's share of the machine's memory).
    timeout : float
        Seconds to wait for the scheduler.

    Returns
    -------
    SweepResult
        Counts, the table and figure paths and the summary by ``(n, m)``.

    Raises
    ------
    StudyError
        The study file is invalid.
    SweepError
        Both ``workers`` and ``scheduler`` given, ``out`` is a file or in use by another
        sweep, or the scheduler cannot be reached.

    Examples
    --------
    On a cluster of threads in this process (the default is ``workers`` processes):

    >>> import tempfile
    >>> from distributed import LocalCluster
    >>> from lmicons import Study
    >>> study = Study.from_dict({"task": "max-h", "graphs": {
    ...     "family": "random-undirected", "n": [3, 4], "m": 2, "p": 0.5, "seeds": 2}})
    >>> out = tempfile.mkdtemp()
    >>> with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as c:
    ...     r = run_sweep(study, out, scheduler=c.scheduler_address)
    ...     again = run_sweep(study, out, scheduler=c.scheduler_address)
    >>> r.complete, r.computed, r.verdicts, again.computed, again.skipped
    (True, 4, {'CERTIFIED': 4}, 0, 4)
    >>> [(s["n"], s["rows"], round(s["ratio_worst"], 6)) for s in r.summary]  # P = I
    [(3, 2, 1.0), (4, 2, 1.0)]

    Notes
    -----
    Ctrl-C (KeyboardInterrupt) cancels the pending tasks, closes the cluster, writes the
    table of the rows recorded so far and returns with ``interrupted=True``. Each task's
    ``seconds`` is the API call's own time; ``wall_seconds`` adds rebuilding the graph set
    and serializing the result on the worker.
    """
    t0 = time.perf_counter()
    if workers is not None and scheduler is not None:
        raise SweepError("give either workers (a local cluster) or scheduler (an existing "
                         "Dask cluster), not both")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SweepError(f"workers must be an integer >= 1, got {workers!r}")
    if memory_limit is not None and memory_limit != "auto":
        from dask.utils import parse_bytes  # noqa: PLC0415

        try:
            if parse_bytes(memory_limit) <= 0:
                raise ValueError
        except (ValueError, TypeError):
            raise SweepError(f"memory limit must be a size such as '2GiB', got "
                             f"{memory_limit!r}") from None
    if not (isinstance(timeout, (int, float)) and timeout > 0):
        raise SweepError(f"timeout must be a number of seconds > 0, got {timeout!r}")
    if not isinstance(study, Study):
        study = load_study(study)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SweepError(f"{out}: exists and is not a directory")
    (out / "certificates").mkdir(parents=True, exist_ok=True)
    stream = sys.stderr if progress is True else (progress or None)
    with _locked(out):
        log = _RowLog(out / "rows.jsonl")
        try:
            _atomic_write(out / "study.json", dumps(study.to_dict()).encode())
            _fsync_dir(out)
            todo, stale, untrusted = _resume(study, out, log, retry_errors)
            ids = {r.id for r in todo}
            before = [log.rows[r.id] for r in study.rows if r.id in log.rows and r.id not in ids]
            bar = _Bar(stream, study.name, len(study.rows), len(before),
                       sum(r.get("status") == "error" for r in before))
            if log.dropped:
                bar.note(f"{out / 'rows.jsonl'}: dropped {log.dropped} incomplete line(s) "
                         "(a run killed while writing); those rows are computed again")
            legacy = [line for line in untrusted if line.endswith(LEGACY)]
            for line in untrusted:
                if not line.endswith(LEGACY):
                    bar.note(f"{line}: not trusted, computed again")
            if legacy:
                bar.note(f"{len(legacy)} recorded row(s) were written by an older lmicons, "
                         "with no SHA-256 of their files: not trusted, computed again")
            state: dict[str, Any] = {"computed": 0, "lost": 0, "cluster": ""}
            interrupted = False
            try:
                if todo:
                    _submit(study, todo, out, log, bar, state, workers, scheduler,
                            memory_limit, timeout)
            except KeyboardInterrupt:
                interrupted = True
            bar.clear()
            with _quiet_sigint():
                return _finish(study, out, log, computed=state["computed"],
                               skipped=len(before), interrupted=interrupted,
                               lost=state["lost"], cluster=state["cluster"],
                               seconds=time.perf_counter() - t0, stale=stale,
                               untrusted=untrusted)
        finally:
            log.close()


def _resume(study: Study, out: Path, log: _RowLog, retry_errors: bool
            ) -> tuple[list[Any], dict[str, Any], tuple[str, ...]]:
    """The rows to compute: not recorded, failed (with ``retry_errors``), or recorded but not
    trusted (:func:`~lmicons.studies.sweep_verify.trust_problems`); the untrusted records (kept out
    of the table until computed again) and one line on each."""
    todo: list[Any] = []
    stale: dict[str, Any] = {}
    lines: list[str] = []
    for r in study.rows:
        rec = log.rows.get(r.id)
        if rec is None or (retry_errors and rec.get("status") == "error"):
            todo.append(r)
            continue
        problems = trust_problems(rec, out)
        if problems:
            # a legacy row (no SHA-256) is reported as such only when that is all
            problems.sort(key=lambda p: p[1] == LEGACY)
            stale[r.id] = rec
            lines.append(_untrusted_line(r.id, r.graph_set.name, problems))
            todo.append(r)
    return todo, stale, tuple(lines)


def _submit(study: Study, todo: list[Any], out: Path, log: _RowLog, bar: _Bar,
            state: dict[str, Any], workers: int | None, scheduler: str | None,
            memory_limit: str | None, timeout: float) -> None:
    """Run the rows ``todo``, recording each as it arrives; counts go to ``state``."""
    from distributed import as_completed  # noqa: PLC0415

    meta = _meta(study)
    if (len(todo) <= IN_PROCESS_ROWS and workers is None and scheduler is None
            and not os.environ.get(TEST_HOOK)):
        # a study this small: the row in this process, with the worker's own function (the
        # same numbers: every computation pins its threads), no cluster to start (10-30 s)
        state["cluster"] = "this process (no cluster started for one row)"
        bar.restart()
        for row in todo:
            res = run_task(study.spec(row))
            with _quiet_sigint(reraise=True):
                rec = _record(out, log, row, meta, res)
                state["computed"] += 1
                bar.update(rec)
        return
    by_key = {f"lmicons-row-{r.id}": r for r in todo}
    with _dask(workers, scheduler, memory_limit, timeout) as (client, cluster):
        state["cluster"] = cluster
        futures = client.map(run_task, [study.spec(r) for r in todo], key=list(by_key))
        bar.restart()
        try:
            for fut in as_completed(futures, loop=client.loop):
                row = by_key[fut.key]
                try:
                    res = fut.result()
                except Exception as exc:  # noqa: BLE001 - the task's own failure
                    res = _failed(row.id, exc)
                    if res is None:
                        state["lost"] += 1
                        continue
                fut.release()
                with _quiet_sigint(reraise=True):
                    rec = _record(out, log, row, meta, res)
                    state["computed"] += 1
                    bar.update(rec)
        except KeyboardInterrupt:
            with _quiet_sigint():
                bar.clear()
                bar.note("interrupted: cancelling the pending tasks; recorded rows stay")
                client.cancel(futures)
            raise


def _failed(row_id: str, exc: BaseException) -> dict[str, Any] | None:
    """The error row of a task whose future raised; None for a cancelled task (lost: not
    recorded, so the next run computes it).

    Examples
    --------
    >>> from distributed.client import FutureCancelledError
    >>> _failed("x", FutureCancelledError("k", reason="cluster restarted")) is None
    True
    >>> _failed("x", RuntimeError("boom"))["fields"]["error"]
    'RuntimeError: boom'
    """
    # distributed's FutureCancelledError is one, under another name
    if isinstance(exc, concurrent.futures.CancelledError):
        return None
    name = type(exc).__name__
    why = " (the worker running it died repeatedly)" if name == "KilledWorker" else ""
    return {"id": row_id, "files": {},
            "fields": {"status": "error", "error": f"{name}: {exc}{why}"[:4000]}}


def _record(out: Path, log: _RowLog, row: Any, meta: Mapping[str, Any],
            res: Mapping[str, Any]) -> dict[str, Any]:
    """Write the row's files (atomically, each with its SHA-256 in the row), fsync the
    directory, then append the row's line (fsync): a line never names a file that a crash
    could still take away."""
    rec: dict[str, Any] = {**meta, **row.meta()}
    rec.update({k: v for k, v in res["fields"].items() if k in _NAMES})
    certs = out / "certificates"
    for kind, data in res["files"].items():
        fname = f"{row.id}.json" if kind == "certificate" else \
            f"{row.id}-{kind.replace('_certificate', '')}.json"
        # compact JSON: the pretty form of Certificate.save costs 20x more at n = 60
        blob = (json.dumps(data, separators=(",", ":")) + "\n").encode()
        _atomic_write(certs / fname, blob)
        rec[kind] = f"certificates/{fname}"
        rec[sha_column(kind)] = sha256_bytes(blob)
    if res["files"]:
        _fsync_dir(certs)  # the renames are durable before the line that names the files
    rec["finished"] = now()
    log.append(rec)
    return rec


# ---------------------------------------------------------------------------- CLI
def cli_sweep(args: Any, out: TextIO, err: TextIO) -> int:
    """Handler of ``lmicons sweep`` (see :func:`lmicons.cli.commands.build_parser`).

    Exit codes: 0 every row recorded and none failed; 1 some rows failed (their errors are
    in the table) or were lost by the cluster; 130 interrupted by Ctrl-C (rerun to resume);
    2 usage or input error.
    """
    if getattr(args, "verify", None) is not None:
        return _cli_verify(args, out)
    try:
        res = _cli_run(args, err)
    except KeyboardInterrupt:  # before the cluster ran (loading the study, starting up)
        err.write("lmicons: interrupted\n")
        return 130
    if res.report:
        for line in res.untrusted:
            err.write(f"lmicons: {line}: not trusted\n")
    if args.json:
        out.write(dumps(res.to_dict()))
    else:
        out.write(str(res) + "\n")
    if res.interrupted:
        return 130
    return 1 if res.failed or not res.complete or (res.report and res.untrusted) else 0


def _cli_verify(args: Any, out: TextIO) -> int:
    """``lmicons sweep --verify DIR``: 0 every file re-proves and every row matches, 1 not."""
    if args.study is not None or args.out is not None or args.report is not None:
        raise SweepError("--verify DIR checks an existing sweep: give no STUDY, --out or "
                         "--report")
    if args.workers is not None or args.scheduler is not None:
        raise SweepError("--verify DIR runs the exact checks here: --workers/--scheduler do "
                         "not apply")
    v = verify_sweep(args.verify)
    out.write(dumps(v.to_dict()) if args.json else str(v) + "\n")
    return 0 if v.ok else 1


def _cli_run(args: Any, err: TextIO) -> SweepResult:
    if args.report is not None:
        if args.study is not None or args.out is not None:
            raise SweepError("--report DIR redraws an existing sweep: give no STUDY or --out")
        if args.workers is not None or args.scheduler is not None:
            raise SweepError("--report DIR computes nothing: --workers/--scheduler do not "
                             "apply")
        return sweep_report(args.report)
    if args.study is None or args.out is None:
        raise SweepError("give a study file and --out DIR (or --report DIR, or --verify DIR)")
    return run_sweep(args.study, args.out, workers=args.workers, scheduler=args.scheduler,
                     progress=None if args.quiet else err, retry_errors=args.retry_errors,
                     memory_limit=args.memory_limit, timeout=args.timeout)
