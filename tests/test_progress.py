"""Progress lines, traces and one vocabulary (issue 24, items 2-5).

A trace step states a bracket ``[lo, hi]`` (``lo <= hi``) whose certified end is what exact
checks proved, so it never goes beyond the result; no line prints ``nan``; every command has
``--quiet`` and ``--trace``; the command's names agree with the API's (with the old names kept
as aliases).
"""

from __future__ import annotations

import io
import json
import math
import re
import time
from pathlib import Path

import pytest

import lmicons
from lmicons.cli.commands import build_parser, main
from lmicons.cli.common import _Progress, step_line
from lmicons.counterexamples.cycles import _growth_text
from lmicons.search.ladder import METHODS
from lmicons.stages import stage

EXAMPLES = ("path-3", "directed-switching-pair", "chain-and-ring-6", "leader-chain-4",
            "paper-example-2", "star-5")


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def _lines(steps) -> list[str]:
    return [str(s) for s in steps] + [step_line(s) for s in steps]


# ---------------------------------------------------------------------------- item 2
@pytest.mark.parametrize("name", EXAMPLES)
def test_max_h_trace_brackets_are_ordered_and_never_beyond_the_proof(name):
    """Every step of max-h's trace (and its progress line): no nan, lo <= hi, and the lower
    end, certified or not, never exceeds the result's proved h_lo (the exact check backs off
    below a candidate's float level, so a candidate's level is shown as such, not as the
    bracket). A step that says "certified" has an exact check behind it (lo > 0)."""
    seen = []
    r = lmicons.max_certified_h(lmicons.GraphSet.example(name), progress=seen.append)
    assert [s.index for s in seen] == [s.index for s in r.trace]
    for line in _lines(r.trace):
        assert "nan" not in line, line
    for s in r.trace:
        assert s.lo <= s.hi, s
        assert s.lo <= r.h_lo or (r.certificate is None and s.lo == 0), (s, r.h_lo)
        if s.certified == "lo":
            assert s.lo > 0
    fals = [s for s in r.trace if s.kind == "falsify"]
    if fals and r.counterexample is not None:
        # the last search at h_fals settles it: not "inconclusive" above a disproof
        assert fals[-1].status in ("disproved", "no faster cycle")
        assert fals[-1].hi >= r.h_fals * (1 - 1e-12)


@pytest.mark.parametrize("name", ["path-3", "directed-switching-pair", "chain-and-ring-6"])
def test_rate_trace_brackets_are_ordered_and_never_beyond_the_proof(name):
    """rate at h = 0.5: the DT factor's brackets are [lower end, certified kappa] (smaller
    is better) and never claim a kappa below the result's; rho_c and alpha never claim more
    than the result's; no nan and no reversed bracket anywhere."""
    r = lmicons.max_decay_rate(lmicons.GraphSet.example(name), "0.5")
    for line in _lines(r.trace):
        assert "nan" not in line, line
    for s in r.trace:
        assert s.lo <= s.hi, s
        what = s.note.split("]")[0].lstrip("[")
        if what == "kappa":
            assert s.certified in ("hi", "") and s.hi >= r.kappa * (1 - 1e-12), s
        elif what == "rho_c":
            assert s.lo <= r.rho_c * (1 + 1e-12), s
        elif what == "alpha":
            assert s.lo <= r.alpha * (1 + 1e-12), s


def test_growth_text_shows_what_the_claim_needs():
    """'rho(T) > 1 ... rigorous lower bound 1' contradicted itself: a bound that rounds to 1
    is shown as 1 + d; a trace bound that only proves > 1 says so."""
    from fractions import Fraction
    assert "lower bound 1 + 3e-11" in _growth_text(1.0 + 3e-11, 1 + Fraction(3, 10**11))
    assert "> 1" in _growth_text(1.2, Fraction(1))
    assert "lower bound 1.25" in _growth_text(1.3, Fraction(5, 4))


def test_check_of_a_counterexample_states_a_bound_above_one(tmp_path):
    """lmicons check of the main job's counterexample (rho(T) barely above 1 at h_fals):
    every 'rigorous lower bound' it prints is > 1 (or 1 + d), as its claim says."""
    f = tmp_path / "cex.json"
    code, _, err = run("max-h", "directed-switching-pair", "--quiet",
                       "--save-counterexample", str(f))
    assert code == 0
    code, out, _ = run("check", str(f))
    assert code == 0
    for m in re.finditer(r"rigorous lower bound (1 \+ [0-9.e-]+|[0-9.e+-]+)", out):
        text = m.group(1)
        assert text.startswith("1 + ") or float(text) > 1, out


# ---------------------------------------------------------------------------- item 3
def test_the_progress_ticker_writes_a_line_every_interval_and_none_when_quiet():
    buf = io.StringIO()
    with _Progress(buf, True, command="x", interval=0.05), stage("working"):
        time.sleep(0.4)
    lines = buf.getvalue().splitlines()
    assert 2 <= len(lines) <= 12 and all(ln.startswith("lmicons x ") for ln in lines)
    assert all(ln.endswith("working") for ln in lines)
    buf = io.StringIO()
    with _Progress(buf, False, command="x", interval=0.05), stage("working"):
        time.sleep(0.2)
    assert buf.getvalue() == ""
    buf = io.StringIO()                       # the default interval: nothing in 0.2 s
    with _Progress(buf, True, command="x"), stage("working"):
        time.sleep(0.2)
    assert buf.getvalue() == ""


def test_commands_print_progress_from_the_ticker(monkeypatch):
    monkeypatch.setenv("LMICONS_PROGRESS_INTERVAL", "0.02")
    code, _, err = run("max-h", "directed-switching-pair")
    assert code == 0 and err.startswith("lmicons max-h ")
    code, _, err = run("certify", "directed-switching-pair", "--h", "0.79")
    assert code == 0 and "lmicons certify" in err
    code, _, err = run("certify", "directed-switching-pair", "--h", "0.79", "--quiet")
    assert code == 0 and err == ""


def test_every_command_takes_quiet_and_trace():
    p = build_parser()
    sub = next(a for a in p._actions if a.dest == "command")
    for name, sp in sub.choices.items():
        opts = {o for a in sp._actions for o in a.option_strings}
        assert {"--quiet", "--trace", "--json"} <= opts, name
        graphs = [a for a in sp._actions if a.dest == "graphs"]
        assert all(a.help for a in graphs), name


def test_trace_prints_the_stages_of_certify():
    code, out, _ = run("certify", "directed-switching-pair", "--h", "0.79", "--trace")
    assert code == 0
    stages = out.split("stages (wall clock):")[1]
    assert "quadratic certificate (CQLF)" in stages and "mode disproofs" in stages
    assert all(re.search(r": \d+\.\d\d s$", ln) for ln in stages.strip().splitlines())


# ---------------------------------------------------------------------------- item 4
def _strip(d):
    """A result's JSON without what depends on the clock (seconds, creation times)."""
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items()
                if k not in ("seconds", "falsify_seconds", "created", "trace")}
    if isinstance(d, list):
        return [_strip(v) for v in d]
    return d


def _json(*argv: str) -> dict:
    code, out, _ = run(*argv, "--json")
    return _strip(json.loads(out))


@pytest.mark.parametrize("old, new, rest", [
    ("falsify", "find-counterexample", ["path-3", "--h", "0.7"]),
    ("rate", "max-decay-rate", ["path-3", "--h", "0.6"]),
    ("max-h", "max-certified-h", ["paper-example-2"]),
    ("bounds", "analytic-bounds", ["paper-example-2"]),
])
def test_the_api_names_are_aliases_of_the_commands(old, new, rest):
    assert _json(old, *rest) == _json(new, *rest)


def test_dwell_takes_dwell_like_max_h_and_keeps_K():
    p = build_parser()
    a = p.parse_args(["dwell", "path-3", "--dwell", "1,3"])
    b = p.parse_args(["dwell", "path-3", "--K", "1,3"])
    assert a.K == b.K == [1, 3]


def test_certify_json_names_the_kind_as_max_h_does():
    assert _json("certify", "path-3", "--h", "0.6")["kind"] == "cqlf"
    d = _json("certify", "directed-switching-pair", "--h", "0.79")
    assert d["kind"] == "polytope" == _json("max-h", "directed-switching-pair")["kind"]
    assert _json("certify", "path-3", "--h", "0.7")["kind"] is None     # disproved


def test_rate_offers_the_ladder_s_methods():
    p = build_parser()
    rate = p._subparsers._group_actions[0].choices["rate"]
    method = next(a for a in rate._actions if a.dest == "method")
    assert tuple(method.choices) == METHODS
    # the polytope's own rates (issue 25: every kind that certifies consensus gives a rate):
    # certified, and never beyond the mode-wise limits (suprema over every certificate)
    p = _json("rate", "directed-switching-pair", "--h", "0.5", "--method", "polytope")
    assert p["verdict"] == "CERTIFIED"
    assert 0 < p["rho_c"] <= p["rho_c_limit"] and p["kappa_limit"] <= p["kappa"] < 1
    a = _json("rate", "directed-switching-pair", "--h", "0.5", "--method", "cqlf")
    b = _json("rate", "directed-switching-pair", "--h", "0.5")
    assert (a["rho_c"], a["kappa"], a["alpha"]) == (b["rho_c"], b["kappa"], b["alpha"])


def test_rate_save_says_what_the_combined_certificate_certifies(tmp_path):
    """The combined (alpha) certificate certifies one V's own rho_c and kappa, weaker than
    the table's best ones: --save says so, --save-rho-c writes the table's rho_c."""
    f, g = tmp_path / "alpha.json", tmp_path / "rho.json"
    code, out, err = run("rate", "directed-switching-pair", "--h", "0.5", "--save", str(f),
                         "--save-rho-c", str(g))
    assert code == 0 and "one V certifying" in err and "alpha's certificate" in out
    rho_table = float(re.search(r"rho_c \(CT rate\)\s+([0-9.]+)", out).group(1))
    cert_alpha = lmicons.load_certificate(f)
    cert_rho = lmicons.load_certificate(g)
    assert cert_rho.check().valid and cert_alpha.check().valid
    assert math.isclose(float(cert_rho.rho_c), rho_table, rel_tol=1e-9)
    assert float(cert_alpha.rho_c) < rho_table       # the alpha V is weaker in rho_c


def test_study_tasks_take_the_api_names(tmp_path):
    from lmicons.studies.study import load_study
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"name": "t", "task": "max-decay-rate", "h": "0.5",
                             "graphs": {"files": str(lmicons.model.graphs.example_path(
                                 "path-3"))}}))
    assert load_study(f).task == "rate"


# ---------------------------------------------------------------------------- item 5
def test_a_one_row_study_runs_in_this_process_with_the_worker_s_numbers(tmp_path):
    from lmicons.studies.study import load_study
    from lmicons.studies.worker import run_task
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"name": "one", "task": "max-h", "options": {"degree": 2},
                             "graphs": {"files": str(lmicons.model.graphs.example_path(
                                 "directed-switching-pair"))}}))
    res = lmicons.run_sweep(f, tmp_path / "out")
    assert "this process" in res.cluster and res.computed == 1
    row = lmicons.read_table(tmp_path / "out")[0]
    study = load_study(f)
    fields = run_task(study.spec(study.rows[0]))["fields"]
    for k in ("h_lo", "h_hi", "h_fals", "h_nec", "verdict", "sdp_solves", "kind"):
        assert row[k] == fields[k], k


def test_importing_lmicons_does_not_import_python_control_or_pyplot():
    import subprocess
    import sys
    code = ("import sys, lmicons; print('control' in sys.modules, "
            "'matplotlib.pyplot' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[1]).stdout
    assert out.split() == ["False", "False"]
