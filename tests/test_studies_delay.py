"""Studies with communication delays (issue 26): the ``delay:`` key and the task ``max-delay``.

Every study runs through ``lmicons sweep`` (the CLI) on one in-process Dask cluster, on tiny
sets (n = 3-4). Oracles: Levin and May's limit ``h* = 2 cos(d pi / (2d + 1)) / lambda_max``
for one undirected graph with a DT delay of ``d`` steps (so the largest ``d`` at ``h`` too);
``tau* = pi / (2 lambda_max)`` for CT relative delays (the switched limit is at most the
smallest mode's: ``tau_lo <= min_s tau*_s <= tau_fals``); direct API calls on each row's graph
set; ``sweep --verify`` on tampered files and rows.
"""

from __future__ import annotations

import io
import json
import logging
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import lmicons
from lmicons import GraphSet, StudyError, read_table
from lmicons.cli.commands import main
from lmicons.proofs.exact import float_above, float_below, fraction_str
from lmicons.studies.sweep_verify import trust_problems

distributed = pytest.importorskip("distributed")

DIRECTED = "graphs: {family: random-directed, n: 4, m: 2, p: 0.5, seeds: 2}\n"
UNDIRECTED_1 = ("graphs: {family: random-undirected, n: [3, 4], m: 1, p: 0.5, weights: [1, 2], "
                "seeds: 2}\n")
UNDIRECTED_2 = "graphs: {family: random-undirected, n: [3, 4], m: 2, p: 0.5, seeds: 2}\n"
AT_H = {"certify": "task: certify\nh: 0.1\n", "rate": "task: rate\nh: 0.1\n",
        "falsify": "task: falsify\nh: 1\n"}


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    code = main([str(a) for a in argv], stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def cluster():
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                 dashboard_address=None, silence_logs=logging.ERROR)
    yield c
    c.close()


def sweep(cluster, path: Path, text: str):
    """Write the study, run ``lmicons sweep`` on it; (study, rows, out, stdout)."""
    path.write_text(text)
    out = path.with_suffix("")
    code, text_out, err = run("sweep", path, "--out", out, "--scheduler",
                              cluster.scheduler_address, "--quiet")
    assert code == 0, err
    return lmicons.load_study(path), read_table(out), out, text_out


def verify(out: Path):
    code, text, _ = run("sweep", "--verify", out)
    return code, text


def lam_max(gs: GraphSet) -> list[float]:
    """lambda_max of each graph's Laplacian (undirected: numpy's symmetric eigensolver)."""
    return [float(np.linalg.eigvalsh(np.diag(A.sum(axis=1)) - A).max())
            for A in gs.adjacency_arrays]


def levin_may(d: int) -> float:
    return 2 * math.cos(d * math.pi / (2 * d + 1))


def records(out: Path) -> list[dict]:
    return [json.loads(x) for x in (out / "rows.jsonl").read_text().splitlines()]


def append_line(out: Path, row: dict) -> None:
    with open(out / "rows.jsonl", "a") as f:
        f.write(json.dumps(row) + "\n")


# ---------------------------------------------------------------------------- delay: key
@pytest.fixture(scope="module")
def at_h(cluster, tmp_path_factory):
    d = tmp_path_factory.mktemp("at-h")
    return {task: sweep(cluster, d / f"{task}.yaml",
                        f"name: {task}\n{head}delay: [d=1, d=2]\n{DIRECTED}")
            for task, head in AT_H.items()}


@pytest.mark.parametrize("task", list(AT_H))
def test_each_task_at_h_runs_a_row_per_delay_and_verifies(at_h, task):
    """certify / rate / falsify with delay: [d=1, d=2]: one row per (graph set, delay), the
    model column names the delay, the ids differ, the summary has a line per model, the rows
    are a direct API call on the row's graph set, and --verify re-proves every file."""
    study, rows, out, text = at_h[task]
    assert len(rows) == len(study.rows) == 4
    assert len({r["id"] for r in rows}) == 4
    want = {f"single integrator, DT delay d = {d} (relative), DT only" for d in (1, 2)}
    assert {r["model"] for r in rows} == want
    assert all(r["status"] == "ok" for r in rows)
    for model in want:
        assert model in text                   # the summary groups by model
    for row, srow in zip(rows, study.rows, strict=True):
        assert srow.graph_set.model == row["model"] and srow.id == row["id"]
        base = srow.graph_set.with_delay(None)
        delay = srow.graph_set.delay
        assert base.name == row["name"] and delay.d in (1, 2)
        fn = {"certify": lmicons.certify, "rate": lmicons.max_decay_rate,
              "falsify": lmicons.find_counterexample}[task]
        r = fn(base, study.h, delay=f"d={delay.d}")
        assert row["verdict"] == r.verdict.name
        if task == "certify":
            assert row["kind"] == (None if r.certificate is None else
                                   lmicons.search.ladder.certificate_rung(r.certificate)[0])
        if task == "rate":
            assert row["kappa"] == pytest.approx(r.kappa, rel=1e-6)
            assert row["alpha"] == pytest.approx(r.alpha, rel=1e-6) and row["rho_c"] == 0
        if task == "falsify":
            assert row["cycle_length"] == len(r.cycle)
            cex = lmicons.load_certificate(out / row["counterexample"])
            assert cex.check().valid and cex.graph_set.delay == delay
            assert cex.h == study.h
    code, text = verify(out)
    assert code == 0 and text.startswith("VERIFIED") and " 4 rows" in text, text


def test_max_h_with_dt_delays_brackets_levin_may(cluster, tmp_path):
    """One undirected graph with a DT delay of d steps: h_lo <= 2 cos(d pi/(2d+1)) /
    lambda_max <= h_fals, within rtol, each claimed at its own h (the certificate's h)."""
    study, rows, out, _ = sweep(cluster, tmp_path / "maxh.yaml",
                                "task: max-h\noptions: {rtol: 1.0e-3}\ndelay: [d=1, d=2]\n"
                                + UNDIRECTED_1)
    assert len(rows) == 8 and all(r["verdict"] == "CERTIFIED" for r in rows)
    for row, srow in zip(rows, study.rows, strict=True):
        d = srow.graph_set.delay.d
        (lam,) = lam_max(srow.graph_set)
        star = levin_may(d) / lam
        assert row["h_lo"] <= star <= row["h_fals"], (row["name"], d)
        assert (row["h_fals"] - row["h_lo"]) / row["h_fals"] <= 1e-3
        cert = lmicons.load_certificate(out / row["certificate"])
        assert cert.h == Fraction(row["h_lo_exact"]) and row["h_lo"] == float_below(cert.h)
        assert cert.graph_set.bound_h == cert.h and cert.graph_set.delay.d == d
    code, text = verify(out)
    assert code == 0, text


# ---------------------------------------------------------------------------- max-delay
def test_max_delay_ct_rows_bracket_the_smallest_mode_limit(cluster, tmp_path):
    """max-delay without h: tau_lo <= min_s pi / (2 lambda_max(L_s)) <= tau_fals on undirected
    switching sets (relative); the row is max_delay called here; the files re-prove."""
    study, rows, out, text = sweep(cluster, tmp_path / "tau.yaml",
                                   "task: max-delay\n" + UNDIRECTED_2)
    assert len(rows) == 4 and "tau_lo/tau_nec median" in text
    for row, srow in zip(rows, study.rows, strict=True):
        star = min(math.pi / (2 * lam) for lam in lam_max(srow.graph_set))
        assert row["verdict"] == "CERTIFIED" and row["model"] == "single integrator"
        assert row["tau_lo"] <= star <= row["tau_fals"]
        assert row["tau_nec"] == pytest.approx(star, rel=1e-9)
        assert row["tau_lo_over_tau_nec"] == pytest.approx(row["tau_lo"] / row["tau_nec"])
        assert row["tau_lo_over_tau_nec"] > 0.8       # the Wirtinger functional's reach
        r = lmicons.max_delay(srow.graph_set)
        assert row["tau_lo_exact"] == fraction_str(r.certificate.tau)
        assert row["tau_fals_exact"] == fraction_str(r.counterexample.tau)
        assert row["tau_lo"] == float_below(r.certificate.tau)
        assert row["tau_fals"] == float_above(r.counterexample.tau)
        assert row["kind"] == "lyapunov-krasovskii" and row["order"] == r.order
        cert = lmicons.load_certificate(out / row["certificate"])
        assert lmicons.check(out / row["certificate"]).valid and cert.tau_from == 0
        assert lmicons.check(out / row["counterexample"]).valid
    summary = {(s["n"], s["m"]): s for s in lmicons.sweep_report(out).summary}
    for n in (3, 4):
        mine = [r["tau_lo"] for r in rows if r["n"] == n]
        assert summary[(n, 2)]["tau_lo_median"] == pytest.approx(float(np.median(mine)))
        assert summary[(n, 2)]["tau_lo_worst"] == min(mine)
    code, text = verify(out)
    assert code == 0 and "8 files re-proved" in text, text


def test_max_delay_neighbours_has_no_single_mode_limit(cluster, tmp_path):
    """The neighbours structure: every mode with a spanning tree converges at every tau, so
    there is no tau_fals and no tau_nec; the certificate claims tau_lo itself."""
    _, rows, out, text = sweep(cluster, tmp_path / "nb.yaml",
                               "task: max-delay\noptions: {structure: neighbours}\n"
                               "graphs: {family: random-undirected, n: 3, m: 2, p: 0.5}\n")
    (row,) = rows
    assert row["verdict"] == "CERTIFIED" and row["tau_lo"] > 0
    assert row["tau_fals"] is None and row["tau_nec"] is None and row["counterexample"] is None
    cert = lmicons.load_certificate(out / row["certificate"])
    assert cert.structure == "neighbours" and cert.tau == Fraction(row["tau_lo_exact"])
    assert verify(out)[0] == 0


def test_max_delay_at_h_is_the_levin_may_steps(cluster, tmp_path):
    """max-delay with h on one undirected graph: d_lo is the largest d with
    h lambda_max < 2 cos(d pi / (2d + 1)), d_fals = d_lo + 1; the certificate of d_lo."""
    h = Fraction(1, 10)
    study, rows, out, text = sweep(cluster, tmp_path / "steps.yaml",
                                   "task: max-delay\nh: 0.1\n" + UNDIRECTED_1)
    assert "d_lo median" in text and len(rows) == 4
    for row, srow in zip(rows, study.rows, strict=True):
        (lam,) = lam_max(srow.graph_set)
        assert all(abs(float(h) * lam - levin_may(d)) > 1e-9 for d in range(40))
        star = max(d for d in range(40) if float(h) * lam < levin_may(d))
        assert (row["d_lo"], row["d_fals"]) == (star, star + 1)
        r = lmicons.max_delay(srow.graph_set, h=h)
        assert (r.d_lo, r.d_fals) == (row["d_lo"], row["d_fals"])
        cert = lmicons.load_certificate(out / row["certificate"])
        assert cert.h == h and cert.check().valid
        assert (cert.graph_set.delay is None and star == 0) or cert.graph_set.delay.d == star
        if row["counterexample"] is not None:    # a switching cycle of the lifted maps
            cex = lmicons.load_certificate(out / row["counterexample"])
            assert cex.check().valid and cex.graph_set.delay.d == star + 1
        else:                                     # one lifted mode: derived again by --verify
            assert r.counterexample is None
    summary = lmicons.sweep_report(out).summary
    assert [s["d_lo_median"] for s in summary] == [
        float(np.median([r["d_lo"] for r in rows if r["n"] == n])) for n in (3, 4)]
    code, text = verify(out)
    without = sum(r["counterexample"] is None for r in rows)
    assert code == 0 and (without == 0 or f"{without} disproof" in text), text


# ---------------------------------------------------------------------------- tampering
def _edit(path: Path, change) -> None:
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


def test_tampered_delay_files_and_rows_fail_verify(cluster, tmp_path):
    """A Lyapunov-Krasovskii certificate with one entry changed, a counterexample moved
    below the certificate, the certificate of d_lo relabelled to another d, and a row whose
    tau_lo_exact claims more than its file: each fails sweep --verify (exit 1)."""
    _, rows, tau_out, _ = sweep(cluster, tmp_path / "tau.yaml",
                                "task: max-delay\ngraphs: {family: random-undirected, n: 3, "
                                "m: 2, p: 0.5}\n")
    _, srows, steps_out, _ = sweep(cluster, tmp_path / "steps.yaml",
                                   "task: max-delay\nh: 0.1\ngraphs: {family: "
                                   "random-undirected, n: 3, m: 1, p: 0.5}\n")
    assert verify(tau_out)[0] == 0 and verify(steps_out)[0] == 0
    (row,) = rows
    cert_file = tau_out / row["certificate"]
    good = cert_file.read_text()

    def negate_p(d):
        d["P"][0][0] = "-" + d["P"][0][0]
    _edit(cert_file, negate_p)
    code, text = verify(tau_out)
    assert code == 1 and f"{row['certificate']}: row {row['id']}: certificate: does not " \
        "re-prove" in text, text
    cert_file.write_text(good)
    cex_file = tau_out / row["counterexample"]

    def lower_tau(d):
        d["tau"] = "1/1000"
    _edit(cex_file, lower_tau)
    code, text = verify(tau_out)
    assert code == 1 and row["counterexample"] in text, text
    (srow,) = srows
    steps_cert = steps_out / srow["certificate"]

    def relabel(d):
        d["graph_set"]["delay"] = {"d": srow["d_lo"] + 1, "tau": None,
                                   "structure": "relative", "ct": False}
    _edit(steps_cert, relabel)
    code, text = verify(steps_out)
    assert code == 1 and srow["certificate"] in text, text
    # a row line that claims more than its (intact) certificate
    cert_file.write_text(good)
    cex_file.unlink()
    rec = next(r for r in records(tau_out) if r["id"] == row["id"])
    append_line(tau_out, {**rec, "tau_lo_exact": "1", "tau_lo": 1.0,
                          "counterexample": None, "counterexample_sha256": None,
                          "tau_fals": None, "tau_fals_exact": None})
    code, text = verify(tau_out)
    assert code == 1 and "tau_lo_exact = '1' is not the certificate's tau" in text, text


def test_disproofs_without_files_are_derived_again_over_the_delays(cluster, tmp_path):
    """A graph without a spanning tree: certify with delay [d=1, d=2] and max-delay at h are
    DISPROVED by a mode alone (no file); --verify rebuilds each row's graph set with its own
    delay (from study.json) and derives the disproof again; without the study's delays it
    cannot."""
    (tmp_path / "g").mkdir()
    (tmp_path / "g" / "two-leaders.json").write_text(
        json.dumps(GraphSet.example("two-leaders").to_dict()))
    files = "graphs: {files: 'g/*.json'}\n"
    _, rows, out, _ = sweep(cluster, tmp_path / "dis.yaml",
                            "task: certify\nh: 0.1\ndelay: [d=1, d=2]\n" + files)
    assert [r["verdict"] for r in rows] == ["DISPROVED", "DISPROVED"]
    assert all(r["counterexample"] is None for r in rows)
    code, text = verify(out)
    assert code == 0 and "2 disproofs derived again" in text, text
    _, srows, sout, _ = sweep(cluster, tmp_path / "dis-steps.yaml",
                              "task: max-delay\nh: 0.1\n" + files)
    (srow,) = srows
    assert srow["verdict"] == "DISPROVED" and (srow["d_lo"], srow["d_fals"]) == (-1, 0)
    assert verify(sout)[0] == 0
    _edit(out / "study.json", lambda d: d.update(delay=None))
    code, text = verify(out)
    assert code == 1 and "rebuilt from the row's parameters is not the row's" in text, text


def test_trust_problems_check_the_delay_columns(tmp_path):
    base = {"id": "x", "status": "ok", "verdict": "INCONCLUSIVE", "task": "max-delay"}
    assert trust_problems({**base, "tau_lo": 0.5, "tau_lo_exact": "1/3"}, tmp_path) == [
        ("", "tau_lo = 0.5 is not tau_lo_exact = '1/3' rounded down")]
    assert trust_problems({**base, "tau_lo": 0.5, "tau_fals": 0.5}, tmp_path) == [
        ("", "tau_lo = 0.5 is not below tau_fals = 0.5")]
    assert trust_problems({**base, "d_lo": 2, "d_fals": 2}, tmp_path) == [
        ("", "d_lo = 2 is not below d_fals = 2")]
    assert trust_problems({**base, "d_lo": 1, "d_fals": 2, "tau_fals": float_above(
        Fraction(1, 3)), "tau_fals_exact": "1/3"}, tmp_path) == []


# ---------------------------------------------------------------------------- bad input
BAD = [
    ("task: certify\nh: 0.1\ndelay: tau=0.1\n",
     "delay: CT delay tau = 1/10 (relative) is not answered by task certify: mixed CT/DT "
     "switching with a delay is not covered by lmicons; CT switching with a CT delay is the "
     "task max-delay"),
    ("task: max-h\ndelay: [d=1, 'd=1,ct=true']\n", "delay[1]: DT delay d = 1 (relative) is "
     "not answered by task max-h: mixed CT/DT"),
    ("task: falsify\nh: 1\ndelay: {tau: 0.2, structure: neighbours}\n",
     "delay: CT delay tau = 1/5 (neighbours) is not answered by task falsify"),
    ("task: rate\nh: 0.1\ndelay: d=1,structure=neighbours\n"
     "agent: double-integrator:kp=1,kv=2\n", "delay: DT delay d = 1 (neighbours), DT only "
     "with the agent double integrator (kp=1, kv=2), euler is not answered by task rate: the "
     "'neighbours' delay structure with agents with dynamics is not covered"),
    ("task: max-h\noptions: {sector: [1, 2]}\ndelay: d=1\n", "delay: DT delay d = 1 "
     "(relative), DT only is not answered by task max-h: sector= (the nonlinear protocol)"),
    ("task: certify\nh: 0.1\ndelay: [d=1, d=1]\n", "delay: ['d=1', 'd=1'] repeats a delay"),
    ("task: certify\nh: 0.1\ndelay: d=-1\n", "delay: delay d must be an integer >= 0"),
    ("task: max-delay\ndelay: d=1\n", "delay: not used by task max-delay (it searches the "
     "delay"),
    ("task: max-delay\nagent: double-integrator:kp=1,kv=2\n", "agent: double integrator "
     "(kp=1, kv=2), euler is not answered by task max-delay for CT delays (without h): CT "
     "delays are covered for single integrators only"),
    ("task: max-delay\nh: 0.1\noptions: {structure: neighbours}\n"
     "agent: double-integrator:kp=1,kv=2\n", "agent: double integrator (kp=1, kv=2), euler "
     "is not answered by task max-delay for DT delays at h = 1/10: the 'neighbours'"),
    ("task: max-delay\nh: 0.1\noptions: {rtol: 1.0e-3}\n", "options.rtol: not used by task "
     "max-delay with h"),
    ("task: max-delay\noptions: {max_steps: 3}\n", "options.max_steps: not used by task "
     "max-delay without h"),
    ("task: max-delay\noptions: {structure: neighbors}\n", "options: structure must be one of "
     "relative, neighbours, got 'neighbors'"),
    ("task: max-delay\nh: 0.1\noptions: {max_steps: -1}\n", "options: max_steps must be an "
     "integer >= 0, got -1"),
    ("task: max-delay\nh: -1\n", "h: -1 is not > 0"),
]


@pytest.mark.parametrize(("head", "message"), BAD)
def test_bad_delay_studies_are_one_line_errors_exit_2(tmp_path, head, message):
    path = tmp_path / "s.yaml"
    path.write_text(head + "graphs: {family: random-undirected, n: 3, m: 2, p: 0.5}\n")
    with pytest.raises(StudyError) as exc:
        lmicons.load_study(path)
    assert str(exc.value) == f"{path}: {message}" or str(exc.value).startswith(
        f"{path}: {message}"), str(exc.value)
    code, out, err = run("sweep", path, "--out", tmp_path / "o")
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "o").exists()


def test_a_graph_set_files_own_delay_is_checked_against_the_task(tmp_path):
    """A graph-set file that states a delay: a CT delay is refused by certify (mixed
    switching), any delay by max-delay (which searches it), naming the file."""
    (tmp_path / "g").mkdir()
    for spec in ("tau=0.1", "d=1"):
        gs = GraphSet.example("path-3").with_delay(spec)
        (tmp_path / "g" / "p.json").write_text(json.dumps(gs.to_dict()))
        for head, what in (("task: certify\nh: 0.1\n", "mixed CT/DT switching with a delay "
                            "is not covered"),
                           ("task: max-delay\n", "the file states a delay, and max-delay "
                            "searches it")):
            path = tmp_path / "s.yaml"
            path.write_text(head + "graphs: {files: 'g/*.json'}\n")
            if spec == "d=1" and head.startswith("task: certify"):
                assert lmicons.load_study(path).rows[0].graph_set.delay.d == 1
                continue
            with pytest.raises(StudyError, match=what) as exc:
                lmicons.load_study(path)
            assert str(exc.value).startswith(f"{path}: graphs.files: g/p.json: ")
