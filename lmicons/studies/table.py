"""The record of a sweep: ``rows.jsonl``, ``results.parquet``, and what reads them back.

The durable row log (:class:`_RowLog`: one fsync-ed JSON line per finished row, under a lock
on the output directory), the atomic file writes, the table (:data:`COLUMNS`,
:func:`read_table`), the result of a run or a report (:class:`SweepResult`,
:func:`sweep_report`) and the exact re-check of a finished sweep (:func:`verify_sweep`). The
directory layout is described in :mod:`lmicons.studies.sweep`, which runs the sweep and writes here.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import SweepError
from .summary import plot_summary, summarize, summary_table
from .sweep_verify import (
    SweepVerification,
    trust_problems,
    verify_row,
)

__all__ = ['COLUMNS', 'SweepResult', 'read_table', 'sweep_report', 'verify_sweep']


#: Columns of ``results.parquet`` and their Arrow types.
COLUMNS: tuple[tuple[str, str], ...] = (
    ("id", "string"), ("study", "string"), ("task", "string"), ("name", "string"),
    ("model", "string"),
    ("family", "string"), ("p", "float64"), ("p_exact", "string"), ("weights", "string"),
    ("seed", "int64"), ("source", "string"), ("n", "int64"), ("m", "int64"),
    ("h", "float64"), ("h_exact", "string"), ("options", "string"),
    ("status", "string"), ("verdict", "string"), ("reason", "string"),
    ("h_lo", "float64"), ("h_lo_exact", "string"), ("h_hi", "float64"),
    ("h_hi_basis", "string"), ("h_hi_proved", "float64"), ("h_hi_proved_basis", "string"),
    ("h_fals", "float64"), ("h_fals_exact", "string"), ("h_nec", "float64"),
    ("h_lo_over_h_nec", "float64"), ("bracket_width", "float64"), ("degree", "int64"),
    ("kind", "string"), ("order", "int64"),
    ("rho_c", "float64"), ("kappa", "float64"), ("alpha", "float64"),
    ("rho_c_limit", "float64"), ("kappa_limit", "float64"), ("alpha_limit", "float64"),
    ("tau_lo", "float64"), ("tau_lo_exact", "string"), ("tau_fals", "float64"),
    ("tau_fals_exact", "string"), ("tau_nec", "float64"), ("tau_lo_over_tau_nec", "float64"),
    ("d_lo", "int64"), ("d_fals", "int64"),
    ("method", "string"), ("cycle", "string"), ("cycle_length", "int64"),
    ("products", "int64"), ("exhaustive", "bool"), ("sdp_solves", "int64"),
    ("falsify_searches", "int64"), ("falsify_products", "int64"),
    ("seconds", "float64"), ("wall_seconds", "float64"),
    ("certificate", "string"), ("counterexample", "string"),
    ("rho_c_certificate", "string"), ("kappa_certificate", "string"),
    ("certificate_sha256", "string"), ("counterexample_sha256", "string"),
    ("rho_c_certificate_sha256", "string"), ("kappa_certificate_sha256", "string"),
    ("error", "string"), ("traceback", "string"), ("worker", "string"),
    ("finished", "string"), ("lmicons", "string"),
)


# ---------------------------------------------------------------------------- the record
def _atomic_write(path: Path, data: bytes) -> None:
    """Write ``path`` whole or not at all: a temporary file, fsync-ed, renamed over it (the
    rename is durable once the directory is fsync-ed too: :func:`_fsync_dir`)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _fsync_dir(path: Path) -> None:
    """fsync a directory, so that the files created or renamed in it survive a crash."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # pragma: no cover - Windows: directories cannot be opened
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - a file system that cannot fsync a directory
        pass
    finally:
        os.close(fd)


def _read_records(data: bytes) -> tuple[dict[str, dict[str, Any]], int, int]:
    """The rows of ``rows.jsonl``'s bytes (the last line of an id wins), the number of
    lines dropped (not JSON objects with an id) and where the last complete line ends."""
    rows: dict[str, dict[str, Any]] = {}
    dropped = 0
    end = data.rfind(b"\n") + 1
    if end < len(data):  # a line cut short by a kill
        dropped += 1
    for line in data[:end].splitlines():
        try:
            row = json.loads(line)
            rows[str(row["id"])] = row  # the last line of an id wins (retries)
        except (ValueError, KeyError, TypeError):
            dropped += 1
    return rows, dropped, end


class _RowLog:
    """``rows.jsonl``: one JSON line per finished row, appended and fsync-ed."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: dict[str, dict[str, Any]] = {}
        self.dropped = 0
        new = not path.exists()
        if not new:
            data = path.read_bytes()
            self.rows, self.dropped, end = _read_records(data)
            if end < len(data):  # a line cut short by a kill: drop it
                with open(path, "r+b") as f:
                    f.truncate(end)
        self.file = open(path, "ab")  # noqa: SIM115 - closed by close()
        if new:
            _fsync_dir(path.parent)

    def append(self, row: dict[str, Any]) -> None:
        line = json.dumps(row, allow_nan=False, separators=(",", ":")) + "\n"
        self.file.write(line.encode())
        self.file.flush()
        os.fsync(self.file.fileno())
        self.rows[row["id"]] = row

    def close(self) -> None:
        self.file.close()


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    try:
        import fcntl  # noqa: PLC0415 - POSIX only
    except ImportError:  # pragma: no cover - Windows: no lock
        yield
        return
    with open(out / ".lock", "a+") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SweepError(f"{out}: another lmicons sweep is writing to this directory") \
                from None
        except OSError:  # a file system without locks: go on unlocked
            yield
            return
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _schema() -> Any:
    import pyarrow as pa  # noqa: PLC0415

    types = {"string": pa.string(), "float64": pa.float64(), "int64": pa.int64(),
             "bool": pa.bool_()}
    return pa.schema([(name, types[t]) for name, t in COLUMNS])


def _write_table(path: Path, rows: list[dict[str, Any]]) -> None:
    import pyarrow as pa  # noqa: PLC0415
    import pyarrow.parquet as pq  # noqa: PLC0415

    names = [c for c, _ in COLUMNS]
    table = pa.Table.from_pylist([{c: r.get(c) for c in names} for r in rows],
                                 schema=_schema())
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a sweep's ``results.parquet`` (or of its directory), as dictionaries.

    Parameters
    ----------
    path : str or Path
        The table, or the sweep's output directory.

    Returns
    -------
    list of dict
        One per row, keys :data:`COLUMNS`.

    Raises
    ------
    SweepError
        No table there, or not a sweep's table.

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp())
    >>> _write_table(out / "results.parquet", [{"id": "3f2a", "task": "max-h", "n": 5,
    ...                                          "m": 2, "status": "ok", "h_lo": 0.75}])
    >>> row = read_table(out)[0]                 # the directory or the file itself
    >>> row["id"], row["n"], row["h_lo"], row["verdict"]
    ('3f2a', 5, 0.75, None)
    >>> read_table(out / "elsewhere")            # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.SweepError: .../elsewhere: no results table (run the sweep first)
    """
    import pyarrow as pa  # noqa: PLC0415
    import pyarrow.parquet as pq  # noqa: PLC0415

    path = Path(path)
    if path.is_dir():
        path = path / "results.parquet"
    if not path.exists():
        raise SweepError(f"{path}: no results table (run the sweep first)")
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise SweepError(f"{path}: not a parquet table: {exc}") from None
    missing = [c for c in ("id", "task", "n", "m", "status") if c not in table.column_names]
    if missing:
        raise SweepError(f"{path}: not a sweep's table (no column {', '.join(missing)})")
    return table.to_pylist()


# ---------------------------------------------------------------------------- the runner
@dataclass(frozen=True)
class SweepResult:
    """What a sweep (or its report) produced.

    Attributes
    ----------
    study : str
    task : str
    out : str
        The output directory.
    table : str
        ``DIR/results.parquet``.
    figure : str or None
        ``DIR/summary.png``.
    rows : int
        Graph sets in the study.
    done : int
        Rows recorded (finished or failed).
    failed : int
        Rows whose task raised (``status == "error"``).
    computed : int
        Tasks submitted by this run (0 when everything was recorded already).
    skipped : int
        Rows recorded before this run.
    verdicts : dict
        Recorded rows per verdict.
    summary : tuple of dict
        :func:`lmicons.studies.summary.summarize` of the table.
    interrupted : bool
        Stopped by Ctrl-C (the recorded rows stay; rerun to finish).
    lost : int
        Tasks the cluster lost (cancelled from outside); the next run computes them.
    cluster : str
    seconds : float
    report : bool
        Made by :func:`sweep_report` from the table alone (nothing was run).
    untrusted : tuple of str
        One line per recorded row that was not trusted
        (:func:`~lmicons.studies.sweep_verify.trust_problems`: a file it names changed, is missing,
        or has no SHA-256; or the row disagrees with itself): computed again by this run, or
        (a report) listed.

    Examples
    --------
    >>> r = SweepResult("s", "max-h", "out", "out/results.parquet", None, 2, 2, 0, 0, 2,
    ...                 {"CERTIFIED": 2}, ())
    >>> r.complete, r.to_dict()["verdicts"]
    (True, {'CERTIFIED': 2})
    """

    study: str
    task: str
    out: str
    table: str
    figure: str | None
    rows: int
    done: int
    failed: int
    computed: int
    skipped: int
    verdicts: dict[str, int]
    summary: tuple[dict[str, Any], ...] = field(repr=False)
    interrupted: bool = False
    lost: int = 0
    cluster: str = ""
    seconds: float = 0.0
    report: bool = False
    untrusted: tuple[str, ...] = ()

    @property
    def complete(self) -> bool:
        """Every row of the study is recorded."""
        return self.done == self.rows

    def to_dict(self) -> dict[str, Any]:
        return {"study": self.study, "task": self.task, "out": self.out, "table": self.table,
                "figure": self.figure, "rows": self.rows, "done": self.done,
                "failed": self.failed, "computed": self.computed, "skipped": self.skipped,
                "verdicts": dict(self.verdicts), "complete": self.complete,
                "interrupted": self.interrupted, "lost": self.lost, "cluster": self.cluster,
                "seconds": self.seconds, "report": self.report,
                "untrusted": list(self.untrusted),
                "summary": [dict(s) for s in self.summary]}

    def __str__(self) -> str:
        state = ("REPORT" if self.report else "INTERRUPTED" if self.interrupted else
                 "COMPLETE" if self.complete else "INCOMPLETE")
        counts = ", ".join(f"{v} {k}" for k, v in sorted(self.verdicts.items())) or "none"
        if self.report:
            lines = [f"{state}: study {self.study!r} (task {self.task}), {self.done} rows in "
                     f"the table, {self.failed} failed", ""]
        else:
            lines = [f"{state}: study {self.study!r} (task {self.task}), {self.done}/"
                     f"{self.rows} rows recorded, {self.failed} failed", "",
                     f"  this run    {self.computed} computed, {self.skipped} already "
                     "recorded" + (f", {self.seconds:.1f} s" if self.computed else "")
                     + (f" on {self.cluster}" if self.cluster else "")]
        lines.append(f"  verdicts    {counts}")
        if self.lost:
            lines.append(f"  lost        {self.lost} tasks lost by the cluster (rerun)")
        if self.untrusted:
            k = len(self.untrusted)
            what = (f"{k} row{'s' if k > 1 else ''} not trusted (see stderr): rerun the sweep "
                    "to compute them again; lmicons sweep --verify DIR re-proves every file"
                    if self.report else
                    f"{k} recorded row{'s' if k > 1 else ''} not trusted (a file changed or "
                    "missing, no SHA-256, or the row disagrees with itself): computed again")
            lines.append(f"  untrusted   {what}")
        lines.append(f"  table       {self.table}")
        if self.figure:
            lines.append(f"  figure      {self.figure}")
        if not self.report and (self.interrupted or not self.complete):
            lines.append("  rerun the same command to compute the missing rows")
        if self.summary:
            lines += ["", summary_table(self.summary, self.task)]
        return "\n".join(lines)


def _result(name: str, task: str, out: Path, rows: list[dict[str, Any]], total: int,
            **kw: Any) -> SweepResult:
    summary = summarize(rows)
    figure = None
    if summary:
        figure = str(plot_summary(summary, task, out / "summary.png",
                                  title=f"{name} ({task}, {len(rows)} rows)"))
    verdicts: dict[str, int] = {}
    for r in rows:
        key = r.get("verdict") or "ERROR"
        verdicts[key] = verdicts.get(key, 0) + 1
    return SweepResult(name, task, str(out), str(out / "results.parquet"), figure, total,
                       len(rows), sum(r.get("status") == "error" for r in rows),
                       verdicts=verdicts, summary=summary, **kw)


def _untrusted_line(rid: str, name: Any, problems: list[tuple[str, str]]) -> str:
    file, what = problems[0]
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    return f"row {rid} ({name}): {file + ': ' if file else ''}{what}{more}"


_NAMES = {c for c, _ in COLUMNS}


def sweep_report(out: str | Path) -> SweepResult:
    """Redraw a sweep's summary table and figure from ``DIR/results.parquet`` alone.

    Parameters
    ----------
    out : str or Path
        The sweep's output directory.

    Returns
    -------
    SweepResult
        ``computed = 0``; ``rows`` and ``done`` count the table's rows; ``untrusted`` one
        line per row not to be trusted as it stands (a file it names is missing, changed
        since the sweep wrote it, or has no SHA-256 because an older lmicons wrote it; or
        the row disagrees with itself): the figure and table still include them.

    Raises
    ------
    SweepError
        No table in ``out``.

    Examples
    --------
    >>> import tempfile
    >>> sweep_report(tempfile.mkdtemp())  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.SweepError: ...results.parquet: no results table (run the sweep first)
    """
    out = Path(out)
    rows = read_table(out)
    if not rows:
        raise SweepError(f"{out / 'results.parquet'}: the table has no rows")
    name, task = rows[0].get("study") or out.name, rows[0]["task"]
    untrusted = []
    for r in rows:
        problems = trust_problems(r, out)
        if problems:
            untrusted.append(_untrusted_line(r["id"], r.get("name"), problems))
    return _result(name, task, out, rows, len(rows), computed=0, skipped=len(rows),
                   report=True, untrusted=tuple(untrusted))


_EVIDENCE = ("status", "verdict", "h_lo", "h_lo_exact", "h_fals", "h_fals_exact", "degree",
             "kind", "order", "tau_lo", "tau_lo_exact", "tau_fals", "tau_fals_exact", "d_lo",
             "d_fals", "rho_c", "kappa", "alpha", "cycle_length", "certificate", "counterexample",
             "rho_c_certificate", "kappa_certificate", "certificate_sha256",
             "counterexample_sha256", "rho_c_certificate_sha256", "kappa_certificate_sha256")


def verify_sweep(out: str | Path) -> SweepVerification:
    """Re-prove every file of a sweep and check every row's numbers against its files.

    Parameters
    ----------
    out : str or Path
        The sweep's output directory.

    Returns
    -------
    SweepVerification
        ``ok`` when nothing differs; else one :class:`~lmicons.studies.sweep_verify.Mismatch` per
        difference (file, row id, what).

    Raises
    ------
    SweepError
        Neither ``results.parquet`` nor ``rows.jsonl`` in ``out``.

    Examples
    --------
    >>> import tempfile
    >>> verify_sweep(tempfile.mkdtemp())  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.SweepError: ...: no sweep here (neither results.parquet nor rows.jsonl)

    Notes
    -----
    The rows checked are the table's and every line of ``rows.jsonl`` (the last of its id)
    whose verdict, numbers or files differ from the table's row (or that the table lacks:
    a run killed before it wrote the table). Each row goes through
    :func:`lmicons.studies.sweep_verify.verify_row`: the exact checks of its files, in this process,
    one after the other; the directory is only read.
    """
    out = Path(out)
    table, log = out / "results.parquet", out / "rows.jsonl"
    if not table.exists() and not log.exists():
        raise SweepError(f"{out}: no sweep here (neither results.parquet nor rows.jsonl)")
    rows = read_table(table) if table.exists() else []
    records = _read_records(log.read_bytes())[0] if log.exists() else {}
    todo = [(r, "results.parquet") for r in rows]
    in_table = {r["id"]: r for r in rows}
    for rid, rec in records.items():
        t = in_table.get(rid)
        if t is None or any(t.get(c) != rec.get(c) for c in _EVIDENCE):
            todo.append((rec, "rows.jsonl"))
    found: list[Any] = []
    files = disproofs = 0
    for row, source in todo:
        bad, f, d = verify_row(row, out, source=source)
        found += bad
        files += f
        disproofs += d
    return SweepVerification(str(out), len(todo), files, tuple(found), disproofs)
