"""lmicons sweep: a study on a Dask LocalCluster of 2 worker processes, faults and resume.

One module-scoped cluster (2 worker processes, loopback only, no dashboard) carries the
test hooks of lmicons.studies.worker.TEST_HOOK in its workers' environment: the first task kills its
worker process once (the scheduler must run it again), one graph set's task raises, and every
task start is traced to a file, so the tests can count what was computed.
"""

from __future__ import annotations

import io
import json
import logging
import os
import shutil
import signal
import statistics
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path

import pytest

import lmicons
from lmicons import GraphSet, SweepError, random_graph_set, read_table, run_sweep
from lmicons.cli.commands import main
from lmicons.proofs.exact import float_below, fraction_str
from lmicons.studies.sweep import _record
from lmicons.studies.sweep_verify import FILE_COLUMNS, SHA_COLUMNS
from lmicons.studies.table import COLUMNS, _RowLog, verify_sweep
from lmicons.studies.worker import TEST_HOOK, _rebuild

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[1]
STUDY = """\
name: small-directed
task: max-h
options: {rtol: 1.0e-4}
graphs:
  family: random-directed
  n: [3, 4, 5]
  m: 2
  p: 0.5
  weights: [1, 2]
  seeds: 7
"""
RAISES = "random-directed-n4-m2-s5"
CRASHES = "crashes-every-worker"


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def hooks(tmp_path_factory):
    d = tmp_path_factory.mktemp("hooks")
    return {"crash_once": str(d / "crashed"), "raise_for": [RAISES], "crash_for": [CRASHES],
            "trace": str(d / "trace")}


@pytest.fixture(scope="module")
def cluster(hooks):
    """A LocalCluster of 2 worker processes whose workers run the test hooks."""
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=None, host="127.0.0.1",
                                 memory_limit="2GiB", silence_logs=logging.ERROR,
                                 env={TEST_HOOK: json.dumps(hooks)},
                                 scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    yield c
    c.close()


def traced(hooks):
    p = Path(hooks["trace"])
    return p.read_text().split() if p.exists() else []


@pytest.fixture(scope="module")
def swept(tmp_path_factory, cluster, hooks):
    d = tmp_path_factory.mktemp("sweep")
    (d / "study.yaml").write_text(STUDY)
    study = lmicons.load_study(d / "study.yaml")
    res = run_sweep(study, d / "out", scheduler=cluster.scheduler_address)
    return study, res, d / "out", traced(hooks)


def rebuild(row):
    """The graph set of a row from its family parameters and seed alone."""
    return random_graph_set(row["family"], row["n"], row["m"], p=row["p_exact"],
                            weights=row["weights"].split(","), seed=row["seed"])


# ---------------------------------------------------------------------------- the sweep
def test_sweep_records_every_row_once_in_the_table(swept):
    study, res, out, _ = swept
    rows = read_table(out)
    assert [r["id"] for r in rows] == [r.id for r in study.rows]
    assert res.complete and res.rows == res.done == len(study.rows) == 21
    assert res.computed == 21 and res.skipped == 0 and res.failed == 1
    lines = (out / "rows.jsonl").read_text().splitlines()
    assert sorted(json.loads(x)["id"] for x in lines) == sorted(r.id for r in study.rows)
    assert set(rows[0]) == {c for c, _ in COLUMNS}
    assert (out / "summary.png").stat().st_size > 0


def test_rows_match_direct_api_calls(swept):
    """Every row's verdict, h_nec, h_lo and h_fals agree with max_certified_h called here
    on the graph set rebuilt from (family, parameters, seed)."""
    study, _, out, _ = swept
    for row in read_table(out):
        if row["status"] != "ok":
            continue
        gs = rebuild(row)
        assert gs.name == row["name"]
        r = lmicons.max_certified_h(gs, rtol=1e-4)
        assert row["verdict"] == r.verdict.name
        assert row["h_nec"] == pytest.approx(r.h_nec, rel=1e-12)
        assert row["h_lo"] == pytest.approx(r.h_lo, rel=2e-4)
        assert row["h_lo"] <= row["h_nec"] * (1 + 1e-9)
        assert row["h_lo_over_h_nec"] == pytest.approx(row["h_lo"] / row["h_nec"])
        assert row["degree"] == (r.degree if r.certificate is not None else None)
        assert (row["h_fals"] is None) == (r.h_fals is None)
        if r.h_fals is not None:
            assert row["h_fals"] == pytest.approx(r.h_fals, rel=2e-3)
            assert row["h_lo"] <= row["h_fals"]
            assert row["bracket_width"] == pytest.approx(
                (row["h_fals"] - row["h_lo"]) / row["h_fals"])


def test_every_saved_certificate_and_counterexample_passes_check(swept):
    """The files named in the rows re-prove exactly, for the row's own graph set and h."""
    _, _, out, _ = swept
    n_cert = n_cex = 0
    for row in read_table(out):
        if row["status"] != "ok":
            assert row["certificate"] is None
            continue
        cert_path = out / row["certificate"]
        assert lmicons.check(cert_path).valid
        cert = lmicons.load_certificate(cert_path)
        assert cert.graph_set == rebuild(row)
        assert cert.h == Fraction(row["h_lo_exact"])
        # a quadratic max-h certificate proves consensus alone (rho_c = 0, kappa = 1); a
        # polytope norm proves its own rates with it: kappa = lambda^2 < 1 (issue 25)
        assert (cert.kappa == Fraction(cert.lam) ** 2 < 1) if hasattr(cert, "lam") else (
            cert.rho_c == 0 and cert.kappa == 1)
        n_cert += 1
        if row["counterexample"] is not None:
            cex = lmicons.load_certificate(out / row["counterexample"])
            assert cex.check().valid and cex.graph_set == cert.graph_set
            assert cex.h == Fraction(row["h_fals_exact"])
            n_cex += 1
    assert n_cert == 20 and n_cex >= 1
    code, text, _ = run("check", str(out / "certificates" / f"{read_table(out)[0]['id']}.json"))
    assert code == 0 and text.startswith("VALID")


def test_a_task_that_raises_becomes_a_row_with_its_error(swept):
    _, res, out, _ = swept
    bad = [r for r in read_table(out) if r["status"] == "error"]
    assert [r["name"] for r in bad] == [RAISES]
    assert bad[0]["error"].startswith("RuntimeError: test hook") and bad[0]["verdict"] is None
    assert "Traceback" in bad[0]["traceback"]
    assert res.verdicts == {"CERTIFIED": 20, "ERROR": 1}


def test_a_worker_killed_during_a_task_still_yields_its_row(swept, hooks):
    """The first task killed its worker process (os._exit) once; Dask ran it again."""
    study, _, out, trace = swept
    crashed = Path(hooks["crash_once"]).read_text()
    assert crashed in {r.id for r in study.rows}
    assert trace.count(crashed) == 2  # the attempt that died, and the retry
    assert all(trace.count(r.id) == 1 for r in study.rows if r.id != crashed)
    row = next(r for r in read_table(out) if r["id"] == crashed)
    assert row["status"] == "ok" and row["verdict"] == "CERTIFIED"
    assert lmicons.check(out / row["certificate"]).valid


def test_a_second_run_computes_nothing(swept, cluster, hooks):
    study, _, out, trace = swept
    before = (out / "rows.jsonl").read_bytes()
    res = run_sweep(study, out, scheduler=cluster.scheduler_address)
    assert res.computed == 0 and res.skipped == 21 and res.complete
    assert traced(hooks) == trace  # no task started on any worker
    assert (out / "rows.jsonl").read_bytes() == before
    # retry_errors recomputes exactly the failed row; the table still has it once
    res = run_sweep(study, out, scheduler=cluster.scheduler_address, retry_errors=True)
    bad = next(r.id for r in study.rows if r.graph_set.name == RAISES)
    assert res.computed == 1 and traced(hooks) == trace + [bad]
    ids = [r["id"] for r in read_table(out)]
    assert ids == [r.id for r in study.rows]
    # the record: one line more, for the retried row, and the newest line is what counts
    lines = [json.loads(x) for x in (out / "rows.jsonl").read_text().splitlines()]
    assert len(lines) == 22 and lines[-1]["id"] == bad
    assert [x["id"] for x in lines[:-1]] == [json.loads(x)["id"] for x in
                                             before.decode().splitlines()]
    assert next(r for r in read_table(out) if r["id"] == bad)["finished"] == \
        lines[-1]["finished"]


def test_report_redraws_table_and_figure_from_the_table_alone(swept, tmp_path):
    """--report on a directory holding results.parquet and the certificates prints the
    (n, m) table; its medians and worst values match the table's rows (statistics.median)."""
    _, _, out, _ = swept
    (tmp_path / "results.parquet").write_bytes((out / "results.parquet").read_bytes())
    shutil.copytree(out / "certificates", tmp_path / "certificates")
    code, text, err = run("sweep", "--report", str(tmp_path))
    assert code == 1 and err == ""  # one row of the table failed; every file as recorded
    assert text.startswith("REPORT: study 'small-directed' (task max-h), 21 rows in the table, "
                           "1 failed")
    assert (tmp_path / "summary.png").stat().st_size > 0
    code, d, _ = run("sweep", "--report", str(tmp_path), "--json")
    summary = json.loads(d)["summary"]
    rows = read_table(tmp_path)
    assert [(s["n"], s["m"]) for s in summary] == [(3, 2), (4, 2), (5, 2)]
    for s in summary:
        group = [r for r in rows if r["n"] == s["n"]]
        ok = [r for r in group if r["status"] == "ok"]
        ratios = [r["h_lo"] / r["h_nec"] for r in ok]
        assert s["rows"] == len(group) == 7 and s["failed"] == len(group) - len(ok)
        assert s["ratio_median"] == pytest.approx(statistics.median(ratios))
        assert s["ratio_worst"] == pytest.approx(min(ratios))
        assert s["bracket_worst"] == pytest.approx(max(r["bracket_width"] for r in ok))
        assert s["seconds_median"] == pytest.approx(statistics.median(
            r["seconds"] for r in ok))
        line = next(x for x in text.splitlines() if x.split()[:2] == [str(s["n"]), "2"])
        assert f"{s['ratio_median']:.6f}" in line and f" {s['rows']} " in line
    # the table alone: every row that names a file is listed as not trusted, one line each
    shutil.rmtree(tmp_path / "certificates")
    code, text, err = run("sweep", "--report", str(tmp_path))
    named = sorted(r["id"] for r in rows if r["certificate"] or r["counterexample"])
    assert code == 1 and len(named) == 20 and "untrusted   20 rows not trusted" in text
    lines = err.splitlines()
    assert sorted(x.split()[2] for x in lines) == named
    assert all(x.startswith("lmicons: row ") and "the file is missing" in x for x in lines)


def test_other_tasks_and_graph_files_on_the_cluster(cluster, tmp_path):
    """task rate on files rows and task certify on a family: rows equal direct calls,
    the rate certificates re-check with the row's rates."""
    (tmp_path / "g").mkdir()
    for name in ("path-3", "paper-example-2", "directed-switching-pair"):
        (tmp_path / "g" / f"{name}.json").write_text(
            json.dumps(GraphSet.example(name).to_dict()))
    (tmp_path / "rate.yaml").write_text("task: rate\nh: 0.3\noptions: {rtol: 1.0e-4}\n"
                                        "graphs: {files: 'g/*.json'}\n")
    res = run_sweep(tmp_path / "rate.yaml", tmp_path / "rate",
                    scheduler=cluster.scheduler_address)
    assert res.complete and res.failed == 0
    for row in read_table(tmp_path / "rate"):
        assert row["source"] == f"g/{row['name']}.json"
        gs = GraphSet.load(tmp_path / row["source"])
        r = lmicons.max_decay_rate(gs, "0.3", rtol=1e-4)
        assert row["verdict"] == r.verdict.name and row["family"] == "files"
        assert row["alpha"] == pytest.approx(r.alpha, rel=1e-3)
        cert = lmicons.load_certificate(tmp_path / "rate" / row["certificate"])
        assert cert.check().valid and float(cert.kappa) >= row["kappa"] * (1 - 1e-12)
        for kind in ("rho_c_certificate", "kappa_certificate"):
            assert lmicons.check(tmp_path / "rate" / row[kind]).valid
    (tmp_path / "cert.yaml").write_text(
        "task: certify\nh: 0.45\ngraphs: {family: relabelled-copies, n: [3, 4], m: 3, "
        "p: 0.4, seeds: 2}\n")
    res = run_sweep(tmp_path / "cert.yaml", tmp_path / "cert",
                    scheduler=cluster.scheduler_address)
    assert res.complete and sum(res.verdicts.values()) == 4
    for row in read_table(tmp_path / "cert"):
        r = lmicons.certify(rebuild(row), "0.45")
        assert row["verdict"] == r.verdict.name and row["h_exact"] == "9/20"
        if row["certificate"]:
            assert lmicons.check(tmp_path / "cert" / row["certificate"]).valid
        if row["counterexample"]:
            assert lmicons.check(tmp_path / "cert" / row["counterexample"]).valid


def test_a_task_that_kills_every_worker_becomes_an_error_row(swept, cluster, tmp_path):
    """With no retries left (allowed-failures 0 here) Dask gives up on a task whose worker
    dies (KilledWorker): its row records the error, the other rows are computed."""
    (tmp_path / "g").mkdir()
    for name, new in (("path-3", CRASHES), ("star-5", "star-5")):
        d = GraphSet.example(name).to_dict()
        (tmp_path / "g" / f"{new}.json").write_text(json.dumps({**d, "name": new}))
    (tmp_path / "s.yaml").write_text("task: max-h\ngraphs: {files: 'g/*.json'}\n")

    def allow(n):
        def set_it(dask_scheduler):
            old, dask_scheduler.allowed_failures = dask_scheduler.allowed_failures, n
            return old
        return set_it

    with distributed.Client(cluster, set_as_default=False) as client:
        old = client.run_on_scheduler(allow(0))
        try:
            res = run_sweep(tmp_path / "s.yaml", tmp_path / "out",
                            scheduler=cluster.scheduler_address)
        finally:
            client.run_on_scheduler(allow(old))
    rows = {r["name"]: r for r in read_table(tmp_path / "out")}
    assert res.complete and res.failed == 1
    assert rows[CRASHES]["status"] == "error" and "KilledWorker" in rows[CRASHES]["error"]
    assert "died repeatedly" in rows[CRASHES]["error"]
    assert rows["star-5"]["status"] == "ok" and rows["star-5"]["verdict"] == "CERTIFIED"


# ---------------------------------------------------------------------------- trust
def copy_of(out: Path, tmp_path: Path) -> Path:
    dest = tmp_path / "copy"
    shutil.copytree(out, dest, ignore=shutil.ignore_patterns(".lock"))
    return dest


def records(out: Path) -> list[dict]:
    return [json.loads(x) for x in (out / "rows.jsonl").read_text().splitlines()]


def append_line(out: Path, row: dict) -> None:
    with open(out / "rows.jsonl", "a") as f:
        f.write(json.dumps(row) + "\n")


def test_every_file_is_recorded_with_its_sha256(swept):
    """Each file a row names has the row's SHA-256 (hashlib on the file's bytes here), in
    rows.jsonl and in the table; rows without a file have no hash."""
    import hashlib

    _, _, out, _ = swept
    table = {r["id"]: r for r in read_table(out)}
    n = 0
    for rec in records(out):
        for kind, sha in zip(FILE_COLUMNS, SHA_COLUMNS, strict=True):
            if rec.get(kind) is None:
                assert rec.get(sha) is None and table[rec["id"]][sha] is None
                continue
            digest = hashlib.sha256((out / rec[kind]).read_bytes()).hexdigest()
            assert rec[sha] == digest == table[rec["id"]][sha]
            n += 1
    assert n >= 21


def test_verify_passes_on_a_clean_study(swept):
    """--verify re-proves every file (as many as the table names) and exits 0 with its
    summary line; --json says the same."""
    _, _, out, _ = swept
    rows = read_table(out)
    n_files = sum(r[k] is not None for r in rows for k in FILE_COLUMNS)
    code, text, err = run("sweep", "--verify", str(out))
    assert code == 0 and err == "", text + err
    assert text.splitlines() == [f"VERIFIED: {out}: 21 rows, {n_files} files re-proved "
                                 "exactly, no mismatch"]
    code, d, _ = run("sweep", "--verify", str(out), "--json")
    d = json.loads(d)
    assert code == 0 and d["ok"] and d["files"] == n_files and d["mismatches"] == []


def test_a_tampered_certificate_is_recomputed_flagged_and_fails_verify(swept, cluster, hooks,
                                                                      tmp_path):
    """A certificate file altered into an invalid proof (lmicons check exits 1 on it): the
    report lists its row (exit 1), --verify names the file and row (exit 1), and a rerun
    computes exactly that row again (its task runs once more), after which the new file
    re-proves, the table holds it and --verify exits 0."""
    study, _, out, _ = swept
    out = copy_of(out, tmp_path)
    row = next(r for r in read_table(out) if r["counterexample"] is not None)
    f = out / row["certificate"]
    d = json.loads(f.read_text())
    d["h"] = fraction_str(Fraction(row["h_fals_exact"]) * 2)  # above the counterexample
    f.write_text(json.dumps(d))
    assert run("check", str(f))[0] == 1
    code, text, err = run("sweep", "--report", str(out))
    assert code == 1 and "untrusted   1 row not trusted" in text
    assert [x for x in err.splitlines() if row["id"] in x] == [
        f"lmicons: row {row['id']} ({row['name']}): {row['certificate']}: certificate: the "
        "file changed since it was written (its SHA-256 is not the one the row recorded): "
        "not trusted"]
    code, text, _ = run("sweep", "--verify", str(out))
    lines = text.splitlines()
    assert code == 1 and lines[-1].startswith("MISMATCH: ") and "in 1 row" in lines[-1]
    assert all(x.startswith(f"{row['certificate']}: row {row['id']}: ") for x in lines[:-1])
    assert any("does not re-prove" in x for x in lines[:-1])
    before = traced(hooks)
    res = run_sweep(study, out, scheduler=cluster.scheduler_address)
    assert res.computed == 1 and traced(hooks) == before + [row["id"]]
    assert len(res.untrusted) == 1 and row["id"] in res.untrusted[0]
    assert run("check", str(f))[0] == 0
    new = next(r for r in read_table(out) if r["id"] == row["id"])
    assert new["verdict"] == "CERTIFIED" and new["h_lo_exact"] == row["h_lo_exact"]
    assert run("sweep", "--verify", str(out))[0] == 0
    assert run("sweep", "--report", str(out))[2] == ""


def test_forged_row_lines_fail_verify(swept, cluster, hooks, tmp_path):
    """Two forged but well-formed rows.jsonl lines. One claims an h_lo above its
    certificate's h and above h_fals (the table would show it): a rerun does not trust it
    and computes the row again. The other claims an h_lo a hair above its certificate's h,
    consistent with itself: a rerun keeps it (the SHA-256 of the file is right), so it lands
    in the table, and --verify finds it (exit 1, naming the file, the row and h_lo_exact)."""
    study, _, out, _ = swept
    out = copy_of(out, tmp_path)
    loud = next(dict(r) for r in records(out) if r.get("counterexample") and r.get("certificate"))
    up = Fraction(loud["h_fals_exact"]) * 2
    loud.update(h_lo_exact=fraction_str(up), h_lo=float_below(up))
    append_line(out, loud)
    code, text, _ = run("sweep", "--verify", str(out))
    assert code == 1 and f"rows.jsonl: row {loud['id']}: h_lo = " in text
    assert f"{loud['certificate']}: row {loud['id']}: h_lo_exact = " in text
    before = traced(hooks)
    res = run_sweep(study, out, scheduler=cluster.scheduler_address)
    assert res.computed == 1 and traced(hooks) == before + [loud["id"]]
    assert "is not below h_fals" in res.untrusted[0]
    assert run("sweep", "--verify", str(out))[0] == 0
    # the quiet forgery, of another row's line as it stands in the record
    last = {r["id"]: r for r in records(out)}
    quiet = next(r for i, r in last.items() if r.get("certificate") and i != loud["id"])
    hi = Fraction(quiet["h_lo_exact"]) + Fraction(1, 10**15)
    quiet = dict(quiet, h_lo_exact=fraction_str(hi), h_lo=float_below(hi))
    append_line(out, quiet)
    res = run_sweep(study, out, scheduler=cluster.scheduler_address)
    assert res.computed == 0 and not res.untrusted  # the cheap checks cannot see it
    table_row = next(r for r in read_table(out) if r["id"] == quiet["id"])
    assert table_row["h_lo_exact"] == fraction_str(hi)
    code, text, _ = run("sweep", "--verify", str(out))
    lines = text.splitlines()
    cert_h = Fraction(json.loads((out / quiet["certificate"]).read_text())["h"])
    assert code == 1 and lines[-1].endswith(" in 1 row") and len(lines) <= 3
    assert (f"{quiet['certificate']}: row {quiet['id']}: h_lo_exact = '{fraction_str(hi)}' is "
            f"not the certificate's h = '{fraction_str(cert_h)}'") in lines


def test_rows_of_an_older_lmicons_are_recomputed_and_verify_reproves_them(
        swept, cluster, hooks, tmp_path):
    """Lines without SHA-256 and a table without its SHA-256 columns (as an older lmicons
    wrote them) are read: --verify re-proves their files anyway (exit 0: no hash is no
    mismatch), --report lists their rows as not trusted (exit 1), and a rerun computes exactly
    the rows whose lines have no SHA-256 again (documented: they are not trusted)."""
    import pyarrow.parquet as pq

    study, _, out, _ = swept
    out = copy_of(out, tmp_path)
    lines = records(out)
    old = [r["id"] for r in lines if r.get("certificate")][:2]
    with open(out / "rows.jsonl", "w") as f:
        for r in lines:
            if r["id"] in old:
                r = {k: v for k, v in r.items() if k not in SHA_COLUMNS}
            f.write(json.dumps(r) + "\n")
    table = pq.read_table(out / "results.parquet")
    pq.write_table(table.drop_columns(list(SHA_COLUMNS)), out / "results.parquet")
    assert not set(SHA_COLUMNS) & set(read_table(out)[0])
    assert run("sweep", "--verify", str(out))[0] == 0
    code, _, err = run("sweep", "--report", str(out))
    assert code == 1 and len(err.splitlines()) == 20
    assert all("no SHA-256 recorded (written by an older lmicons)" in x
               for x in err.splitlines())
    res = run_sweep(study, out, scheduler=cluster.scheduler_address, progress=io.StringIO())
    assert all("no SHA-256 recorded (written by an older lmicons)" in x for x in res.untrusted)
    assert res.computed == 2 and sorted(traced(hooks)[-2:]) == sorted(old)
    assert all(r[SHA_COLUMNS[0]] is not None for r in read_table(out) if r["certificate"])


def test_trust_problems_each_cheap_check(tmp_path):
    """Each cheap check on its own: a file outside certificates/, missing, changed, without
    SHA-256; h_lo not h_lo_exact rounded down; h_lo not below h_fals; CERTIFIED without a
    certificate. A row that passes them all has no problem."""
    import hashlib

    from lmicons.studies.sweep_verify import LEGACY, trust_problems

    (tmp_path / "certificates").mkdir()
    blob = b'{"h": "1/2"}\n'
    (tmp_path / "certificates" / "a.json").write_bytes(blob)
    good = {"id": "a", "status": "ok", "task": "max-h", "verdict": "CERTIFIED",
            "certificate": "certificates/a.json",
            "certificate_sha256": hashlib.sha256(blob).hexdigest(),
            "h_lo": 0.5, "h_lo_exact": "1/2", "h_fals": 0.75, "h_fals_exact": "3/4"}
    assert trust_problems(good, tmp_path) == []
    third = Fraction(1, 3)
    cases = [
        ({"certificate": "../a.json"}, "is not a file under certificates/"),
        ({"certificate": "certificates/b.json"}, "the file is missing"),
        ({"certificate_sha256": "0" * 64}, "the file changed since it was written"),
        ({"certificate_sha256": None}, LEGACY),
        ({"h_lo": 0.4999}, "is not h_lo_exact = '1/2' rounded down"),
        ({"h_lo_exact": "1/3", "h_lo": float(third)}, None),  # to nearest may be above 1/3
        ({"h_fals": 0.5, "h_fals_exact": "1/2"}, "is not below h_fals = 0.5"),
        ({"certificate": None, "certificate_sha256": None}, "names no certificate"),
    ]
    for change, message in cases:
        got = trust_problems({**good, **change}, tmp_path)
        if message is None:  # 1/3 rounded to nearest is below it: that is not rounded down
            assert (float(third) == float_below(third)) == (got == [])
            continue
        assert len(got) == 1 and message in got[0][1], (change, got)


def test_record_fsyncs_the_file_and_its_directory_before_the_line(tmp_path, monkeypatch):
    """_record: the certificate file is fsync-ed, then certificates/, then rows.jsonl (the
    line that names the file); the line carries the file's SHA-256."""
    import hashlib

    if not Path("/proc/self/fd").is_dir():
        pytest.skip("needs /proc/self/fd to name the fsync-ed files")
    (tmp_path / "certificates").mkdir()
    log = _RowLog(tmp_path / "rows.jsonl")
    synced = []
    real = os.fsync

    def spy(fd):
        synced.append(os.readlink(f"/proc/self/fd/{fd}"))
        return real(fd)

    monkeypatch.setattr(os, "fsync", spy)
    study = lmicons.Study.from_dict({"task": "max-h", "graphs": {
        "family": "random-undirected", "n": 3, "m": 1, "p": 1, "seeds": 1}})
    row = study.rows[0]
    rec = _record(tmp_path, log, row, {}, {"fields": {"status": "ok"}, "files": {
        "certificate": {"x": "1"}, "counterexample": {"y": "2"}}})
    log.close()
    cert = str(tmp_path / "certificates" / f"{row.id}.json")
    cex = str(tmp_path / "certificates" / f"{row.id}-counterexample.json")
    # both files (their temporary names, before the rename), the directory, then the line
    assert len(synced) == 4 and all(p.endswith(".tmp") for p in synced[:2])
    assert synced[2:] == [str(tmp_path / "certificates"), str(tmp_path / "rows.jsonl")]
    for kind, path in (("certificate", cert), ("counterexample", cex)):
        assert rec[f"{kind}_sha256"] == hashlib.sha256(Path(path).read_bytes()).hexdigest()
    assert json.loads((tmp_path / "rows.jsonl").read_text())["certificate_sha256"] == \
        rec["certificate_sha256"]


def test_verify_other_tasks_and_disproofs_without_files(cluster, tmp_path):
    """certify (sector and linear) and max-h with a sector, on files: --verify exits 0,
    deriving the disproof of each DISPROVED row without a file again (two-leaders has no
    spanning tree); a row forged from CERTIFIED to DISPROVED without its file fails."""
    (tmp_path / "g").mkdir()
    for name in ("path-3", "paper-example-2", "two-leaders"):
        (tmp_path / "g" / f"{name}.json").write_text(
            json.dumps(GraphSet.example(name).to_dict()))
    cases = {"certify": "task: certify\nh: 0.6\n",
             "sector": "task: certify\nh: 0.45\noptions: {sector: [0.5, 1]}\n",
             "max-h-sector": "task: max-h\noptions: {rtol: 1.0e-3, sector: '1/2,1'}\n"}
    for key, head in cases.items():
        (tmp_path / f"{key}.yaml").write_text(head + "graphs: {files: 'g/*.json'}\n")
        res = run_sweep(tmp_path / f"{key}.yaml", tmp_path / key,
                        scheduler=cluster.scheduler_address)
        assert res.complete and res.failed == 0
        v = verify_sweep(tmp_path / key)
        dis = [r for r in read_table(tmp_path / key)
               if r["verdict"] == "DISPROVED" and r["counterexample"] is None]
        assert v.ok and v.rows == 3 and v.disproofs == len(dis) >= 1, str(v)
    out = tmp_path / "certify"
    row = next(r for r in records(out) if r["verdict"] == "CERTIFIED")
    append_line(out, {**row, "verdict": "DISPROVED", **{k: None for k in FILE_COLUMNS},
                      **{k: None for k in SHA_COLUMNS}})
    code, text, _ = run("sweep", "--verify", str(out))
    assert code == 1 and f"rows.jsonl: row {row['id']}: DISPROVED without a counterexample " \
        "file, but no mode-wise disproof holds: CERTIFIED" in text


def test_verify_a_linear_sector_wrapper_is_a_sector_file(tmp_path):
    """Regression: --verify took a linear-sector wrapper (f(z) = gamma z at h, i.e. the linear
    protocol at gamma h) as the proof of a linear row at h. A forged max-h row of path-3 at
    h_lo = 1 with a wrapper of gain 1/2 around a true polytope certificate at 1/2 passed,
    though the linear protocol diverges at 1 (h_nec = 2/3, numpy); and an honest row of the
    sector (2, 2) with its wrapper was reported as a coupling mismatch. Now the first fails
    and the second passes (rows built by hand, verify_row directly)."""
    import numpy as np

    from lmicons.proofs.linear_sector import LinearSectorCertificate
    from lmicons.proofs.polytope import PolytopeCertificate
    from lmicons.studies.study import row_id
    from lmicons.studies.sweep_verify import sha256_file, verify_row

    F = Fraction
    gs = GraphSet.example("path-3")
    assert max(abs(np.linalg.eigvals(np.eye(3) - gs.laplacians[0]))) > 1
    pol = PolytopeCertificate(gs, F(1, 2), F(1, 2), ((F(1), F(0)), (F(0), F(1)), (F(1), F(1))),
                              (("P3", ((0, 0, F(1, 2)), (0, F(-1, 2), 0), (F(1, 2), 0, 0))),))
    (tmp_path / "certificates").mkdir()

    def row(gain, h, options):
        w = LinearSectorCertificate(lmicons.Sector(gain, gain), h, pol)
        assert w.check().valid
        name = f"certificates/w{len(options)}.json"
        w.save(tmp_path / name)
        return {"id": row_id(gs.to_dict(), "max-h", None, options), "task": "max-h",
                "status": "ok", "verdict": "CERTIFIED", "options": json.dumps(options),
                "certificate": name, "certificate_sha256": sha256_file(tmp_path / name),
                "h_lo": float_below(h), "h_lo_exact": fraction_str(h),
                "degree": None}          # a polytope norm is no polynomial V

    bad, _, _ = verify_row(row(F(1, 2), F(1), {}), tmp_path)
    assert any("coupling is not the row's" in m.what for m in bad), bad
    good, files, _ = verify_row(row(F(2), F(1, 4), {"sector": "2,2"}), tmp_path)
    assert good == [] and files == 1


# ---------------------------------------------------------------------------- faults
KILL_STUDY = """\
name: kill-me
task: max-h
graphs: {family: random-undirected, n: [3, 4, 5], m: [1, 2], p: 0.6, seeds: 2}
"""


def wait_for_lines(path: Path, k: int, proc: subprocess.Popen, limit: float = 60) -> int:
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit:
        if path.exists():
            n = path.read_bytes().count(b"\n")
            if n >= k:
                return n
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    raise AssertionError(f"{path}: fewer than {k} rows after {limit} s")


def _terminal_sigint() -> None:
    """In the child, before exec: Ctrl-C's default action, as in a terminal. A test run that
    was started in the background of a non-interactive shell (``cmd &``) has SIGINT ignored,
    and an ignored signal stays ignored across exec: Python would then not turn Ctrl-C into
    KeyboardInterrupt at all, which is what such a shell asks for, not what this test is about."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_interrupted_and_killed_sweeps_resume_with_every_row_exactly_once(tmp_path):
    """The CLI on its default LocalCluster (1 worker here): Ctrl-C to the whole process group
    after 3 rows stops cleanly (exit 130, no traceback, rows kept); a rerun SIGKILLed after
    more rows, plus a line cut short, loses only rows in flight; the final run computes
    exactly the missing rows and every row is recorded once."""
    (tmp_path / "kill.yaml").write_text(KILL_STUDY)
    study = lmicons.load_study(tmp_path / "kill.yaml")
    out = tmp_path / "out"
    log = out / "rows.jsonl"
    env = dict(os.environ, PYTHONPATH=str(ROOT), **{TEST_HOOK: json.dumps({"delay": 0.25})})
    cmd = [sys.executable, "-m", "lmicons.cli.commands", "sweep", str(tmp_path / "kill.yaml"),
           "--out", str(out), "--workers", "1", "--memory-limit", "2GiB"]

    p = subprocess.Popen(cmd, env=env, start_new_session=True, preexec_fn=_terminal_sigint,
                         stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    wait_for_lines(log, 3, p)
    os.killpg(p.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
    text, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    assert text.startswith("INTERRUPTED") and "rerun the same command" in text
    first = [json.loads(x)["id"] for x in log.read_text().splitlines()]
    assert 3 <= len(first) < 12
    assert [r["id"] for r in read_table(out)] == [r.id for r in study.rows if r.id in first]

    p = subprocess.Popen(cmd, env=env, start_new_session=True, preexec_fn=_terminal_sigint,
                         stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    wait_for_lines(log, len(first) + 2, p)
    os.killpg(p.pid, signal.SIGKILL)  # the sweep process and its workers
    p.wait(timeout=30)
    second = [json.loads(x)["id"] for x in log.read_text().splitlines()]
    assert second[:len(first)] == first and len(set(second)) == len(second) < 12
    with open(log, "ab") as f:  # a line cut short by a kill mid-write
        f.write(b'{"id": "' + study.rows[-1].id.encode() + b'", "stat')

    res = run_sweep(study, out, workers=1, memory_limit="2GiB")
    assert res.complete and res.failed == 0
    assert res.computed == 12 - len(second) and res.skipped == len(second)
    final = [json.loads(x)["id"] for x in log.read_text().splitlines()]
    assert sorted(final) == sorted(r.id for r in study.rows)  # each row exactly once
    assert [r["id"] for r in read_table(out)] == [r.id for r in study.rows]


def test_row_log_drops_a_cut_line_and_keeps_the_rest(tmp_path):
    path = tmp_path / "rows.jsonl"
    path.write_bytes(b'{"id": "a", "status": "ok"}\n{"id": "b", "status": "error"}\n'
                     b'{"id": "a", "status": "ok", "x": 1}\n{"id": "c", "sta')
    log = _RowLog(path)
    assert sorted(log.rows) == ["a", "b"] and log.rows["a"]["x"] == 1 and log.dropped == 1
    log.append({"id": "c", "status": "ok"})
    log.close()
    assert [json.loads(x)["id"] for x in path.read_text().splitlines()] == ["a", "b", "a", "c"]


@pytest.mark.parametrize("name", ["paper-example-2", "directed-switching-pair", "two-leaders",
                                  "leader-chain-4"])
def test_workers_rebuild_graph_sets_exactly(name):
    """The worker's fast rebuild of GraphSet.to_dict() equals the set (weights, names, agent
    labels, directedness, description) and GraphSet.from_dict of the same dictionary."""
    for gs in (GraphSet.example(name),
               random_graph_set("random-undirected", 9, 2, p="1/3", weights=["1/2", 3], seed=4),
               random_graph_set("relabelled-copies", 7, 3, p=0.4, seed=1)):
        back = _rebuild(gs.to_dict())
        assert back == gs == GraphSet.from_dict(gs.to_dict())
        assert (back.directed, back.description) == (gs.directed, gs.description)
        assert all(isinstance(w, Fraction) for A in back.adjacency for r in A for w in r)


# ---------------------------------------------------------------------------- usage
def test_cli_usage_errors_are_one_line_exit_2(tmp_path):
    (tmp_path / "s.yaml").write_text(KILL_STUDY)
    cases = [
        (["sweep"], "give a study file and --out DIR"),
        (["sweep", str(tmp_path / "s.yaml")], "give a study file and --out DIR"),
        (["sweep", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--workers", "2",
          "--scheduler", "tcp://127.0.0.1:1"], "either workers"),
        (["sweep", str(tmp_path / "s.yaml"), "--report", str(tmp_path)], "give no STUDY"),
        (["sweep", "--report", str(tmp_path / "nothing")], "no results table"),
        (["sweep", str(tmp_path / "s.yaml"), "--verify", str(tmp_path)],
         "--verify DIR checks an existing sweep: give no STUDY"),
        (["sweep", "--verify", str(tmp_path), "--workers", "2"], "do not apply"),
        (["sweep", "--verify", str(tmp_path / "nothing")], "no sweep here"),
        (["sweep", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "o")],
         "No such file"),
        (["sweep", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "s.yaml")],
         "exists and is not a directory"),
        (["sweep", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--scheduler",
          "tcp://127.0.0.1:1", "--timeout", "0.5"], "cannot reach the Dask scheduler"),
        (["sweep", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--memory-limit",
          "lots"], "memory limit must be a size such as '2GiB', got 'lots'"),
        (["sweep", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--timeout", "0"],
         "timeout must be a number of seconds > 0"),
    ]
    for argv, message in cases:
        code, out, err = run(*argv)
        assert code == 2 and out == "", (argv, err)
        assert err.count("\n") == 1 and message in err, (argv, err)


def test_a_directory_in_use_by_another_sweep_is_refused(tmp_path):
    import fcntl

    (tmp_path / "s.yaml").write_text(KILL_STUDY)
    (tmp_path / "o").mkdir()
    with open(tmp_path / "o" / ".lock", "a+") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        with pytest.raises(SweepError, match="another lmicons sweep is writing"):
            run_sweep(tmp_path / "s.yaml", tmp_path / "o", workers=1)
