"""The lmicons command (lmicons.cli.commands.main): exit codes, --json output, files, errors."""

from __future__ import annotations

import io
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import EXAMPLES, LARGE_EXAMPLES, undirected_h_star

import lmicons
from lmicons.cli.commands import main


def run(*argv):
    """Run the CLI in-process; return (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def run_json(*argv):
    code, out, err = run(*argv, "--json")
    return code, json.loads(out), err


# ---------------------------------------------------------------------------- exit codes
def test_certify_exit_code_0_when_certified():
    """certify path-3 --h 0.6: exit 0, first line names the verdict and exact h."""
    code, out, err = run("certify", "path-3", "--h", "0.6")
    assert code == 0
    assert out.splitlines()[0] == "CERTIFIED: path-3 at h = 3/5"
    assert "Traceback" not in err


@pytest.mark.parametrize(("argv", "kind"), [
    (["certify", "two-leaders", "--h", "0.1"], "no-spanning-tree"),
    (["certify", "path-3", "--h", "2/3"], "dt-mode-not-converging"),
    (["certify", "path-3", "--h", "0.6", "--kappa", "0.16"], "dt-factor-too-low"),
])
def test_certify_exit_code_1_when_disproved(argv, kind):
    """Disproved claims exit 1 and say why in the JSON output."""
    code, out, _ = run(*argv)
    assert code == 1 and out.startswith("DISPROVED")
    code, d, _ = run_json(*argv)
    assert code == 1 and d["verdict"] == "DISPROVED" and d["disproof"]["kind"] == kind


def test_certify_exit_code_3_when_inconclusive():
    """--no-sdp on the directed switching pair at h = 0.7 is INCONCLUSIVE (exit 3), while
    the same claim with the SDP is certified (exit 0)."""
    code, out, _ = run("certify", "directed-switching-pair", "--h", "0.7", "--no-sdp")
    assert code == 3 and out.startswith("INCONCLUSIVE")
    code, _, _ = run("certify", "directed-switching-pair", "--h", "0.7")
    assert code == 0


def test_certify_json_has_documented_keys():
    """--json output parses and holds the verdict, exact numbers and the certificate."""
    code, d, _ = run_json("certify", "paper-example-1", "--h", "0.4056")
    assert code == 0
    for key in ("verdict", "reason", "graph_set", "h", "rho_c", "kappa", "margins", "method",
                "sdp_solves", "disproof", "check", "certificate"):
        assert key in d
    assert d["verdict"] == "CERTIFIED" and d["h"] == "507/1250"
    assert d["check"]["valid"] is True
    assert d["certificate"]["format"] == "lmicons-certificate/1"


# ---------------------------------------------------------------------------- save/check
def test_certify_save_then_check(tmp_path):
    """certify --save F writes a certificate; check F exits 0 and re-proves it."""
    f = tmp_path / "ex1.json"
    code, _, err = run("certify", "paper-example-1", "--h", "0.4056", "--save", str(f))
    assert code == 0 and f.exists() and str(f) in err
    code, out, _ = run("check", str(f))
    assert code == 0 and out.startswith("VALID")
    code, d, _ = run_json("check", str(f))
    assert code == 0
    assert d["valid"] is True and d["checks"] and "claim" in d
    assert lmicons.check(f).valid


def test_check_tampered_file_exits_1(tmp_path):
    """A certificate whose h was raised above h_nec fails check with exit 1."""
    f = tmp_path / "c.json"
    assert run("certify", "paper-example-1", "--h", "0.4056", "--save", str(f))[0] == 0
    d = json.loads(f.read_text())
    d["h"] = "9/10"
    f.write_text(json.dumps(d))
    code, out, _ = run("check", str(f))
    assert code == 1 and out.startswith("INVALID")
    code, d, _ = run_json("check", str(f))
    assert code == 1 and d["valid"] is False and d["reason"]


NOT_PROOF_FILES = {
    "invalid JSON": (b"{not json", "not valid JSON"),
    "not UTF-8": (b"\xff\xfe\x00\x01", "not a UTF-8 text file"),
    "a JSON list": (b"[]", "not a JSON object"),
    "a JSON string": (b'"lmicons-certificate/1"', "not a JSON object"),
    "no format, no certificate entries": (b'{"h": "1"}', "not a proof file"),
    "a graph-set file": (json.dumps(lmicons.GraphSet.example("path-3").to_dict()).encode(),
                         "a graph-set file, not a proof file"),
    "an unknown format": (b'{"format": "lmicons-nonsense/1", "h": "1", "P": [["1"]]}',
                          "unknown format 'lmicons-nonsense/1', not a proof file"),
    "a non-string format": (b'{"format": 3, "P": [["1"]]}', "unknown format 3"),
    "an integer too long for Python": (b'{"P": ' + b"7" * 5000 + b"}", "not valid JSON"),
}


@pytest.mark.parametrize("case", sorted(NOT_PROOF_FILES))
def test_check_of_a_file_that_is_not_a_proof_file_exits_2(tmp_path, case):
    """Not a proof file at all: an input error, exit 2, one line on stderr naming the file
    and what it is, nothing on stdout (also with --json); lmicons.check(path) still returns an
    invalid result with the same reason (the API's documented behaviour), not an exception."""
    text, message = NOT_PROOF_FILES[case]
    f = tmp_path / "bad.json"
    f.write_bytes(text)
    for argv in (("check", str(f)), ("check", str(f), "--json")):
        code, out, err = run(*argv)
        assert code == 2 and out == "", (case, out, err)
        assert err.startswith(f"lmicons: error: {f}: ") and err.count("\n") == 1, err
        assert message in err and "Traceback" not in err, err
    res = lmicons.check(f)
    assert res.valid is False and message in res.reason
    with pytest.raises(lmicons.CertificateError, match="bad.json"):
        lmicons.load_certificate(f)


def test_check_of_a_directory_exits_2(tmp_path):
    code, out, err = run("check", str(tmp_path))
    assert code == 2 and out == "" and str(tmp_path) in err and err.count("\n") == 1


def _saved(tmp_path, *argv):
    f = tmp_path / "proof.json"
    code, _, _ = run(*argv, "--save", str(f))
    assert f.exists(), argv
    return f, json.loads(f.read_text())


@pytest.mark.parametrize(("tamper", "why"), [
    ("drop P", "missing key(s) P"), ("drop h", "missing key(s) h"), ("P not a matrix", "P"),
    ("h not a number", "three fifths"), ("graph set with a negative weight", "must be >= 0"),
    ("drop the format", "")])
def test_check_of_a_malformed_certificate_exits_1(tmp_path, tamper, why):
    """A proof file (its format is known) whose entries do not parse is an invalid proof:
    exit 1, INVALID with the reason (also with --json), never exit 0; without its "format"
    a certificate is read in the first format lmicons wrote and still re-proves (exit 0)."""
    f, d = _saved(tmp_path, "certify", "path-3", "--h", "0.6")
    if tamper == "drop P":
        del d["P"]
    elif tamper == "drop h":
        del d["h"]
    elif tamper == "P not a matrix":
        d["P"] = "identity"
    elif tamper == "h not a number":
        d["h"] = "three fifths"
    elif tamper == "graph set with a negative weight":
        g = next(iter(d["graph_set"]["graphs"].values()))
        g["adjacency"][0][1] = "-1"
    else:
        del d["format"]
    f.write_text(json.dumps(d))
    code, out, err = run("check", str(f))
    if tamper == "drop the format":
        assert code == 0 and out.startswith("VALID"), out
        return
    assert code == 1 and out.startswith("INVALID: ") and err == "", (out, err)
    assert why in out
    code, j, _ = run_json("check", str(f))
    assert code == 1 and j["valid"] is False and j["reason"]


def test_check_of_a_counterexample_with_an_unknown_step_exits_1(tmp_path):
    """A counterexample whose cycle names a graph the set does not have: invalid (exit 1)."""
    f = tmp_path / "cex.json"
    assert run("falsify", "directed-switching-pair", "--h", "0.81", "--save", str(f))[0] == 1
    d = json.loads(f.read_text())
    assert run("check", str(f))[0] == 0
    d["cycle"][0] = ["DT", "G9"]
    f.write_text(json.dumps(d))
    code, out, err = run("check", str(f))
    assert code == 1 and out.startswith("INVALID: ") and "G9" in out and err == ""


def test_save_without_certificate_writes_nothing(tmp_path):
    """--save on a disproved claim writes no file and says so on stderr."""
    f = tmp_path / "none.json"
    code, _, err = run("certify", "two-leaders", "--h", "0.1", "--save", str(f))
    assert code == 1 and not f.exists()
    assert "no certificate" in err


@pytest.mark.parametrize("argv", [
    ["max-h", "star-5", "--quiet"],
    ["max-h", "directed-switching-pair", "--quiet", "--rtol", "1e-4"],
    ["rate", "path-3", "--h", "0.6", "--quiet"],
])
def test_search_save_then_check(tmp_path, argv):
    """max-h / rate --save F then check F exits 0; the file holds the reported h."""
    f = tmp_path / "cert.json"
    code, _, _ = run(*argv, "--save", str(f))
    assert code == 0
    assert run("check", str(f))[0] == 0
    if argv[0] == "rate":
        assert json.loads(f.read_text())["h"] == "3/5"


# ---------------------------------------------------------------------------- searches
def test_max_h_json_matches_oracle():
    """max-h path-3 --json: h_lo within 1e-6 of 2/lambda_n = 2/3 (numpy), documented keys."""
    code, d, _ = run_json("max-h", "path-3", "--quiet")
    assert code == 0
    for key in ("verdict", "h_lo", "h_lo_exact", "h_hi", "h_hi_basis", "gap", "h_nec",
                "paper_bound", "sdp_solves", "trace", "certificate"):
        assert key in d
    oracle = undirected_h_star(lmicons.GraphSet.example("path-3").laplacians)
    assert oracle * (1 - 1e-6) <= d["h_lo"] <= oracle
    assert d["h_hi"] >= oracle * (1 - 1e-12)


def test_max_h_progress_and_trace(monkeypatch):
    """A fast run prints no progress (the first line comes after the interval); with
    LMICONS_PROGRESS_INTERVAL=0 a line per step goes to stderr; --trace prints the trace."""
    code, out, err = run("max-h", "directed-switching-pair", "--trace", "--rtol", "1e-4")
    assert code == 0 and "step" not in err
    assert "search trace" in out and "exact-check" in out
    monkeypatch.setenv("LMICONS_PROGRESS_INTERVAL", "0")
    code, out, err = run("max-h", "directed-switching-pair", "--rtol", "1e-4")
    assert code == 0
    assert "step" in err and "bracket" in err
    code, _, err = run("max-h", "path-3", "--quiet")
    assert code == 0 and err == ""


def test_max_h_disproved_exits_1():
    """max-h on a set without spanning tree exits 1."""
    assert run("max-h", "two-leaders", "--quiet")[0] == 1


def test_rate_json():
    """rate path-3 --h 0.6 --json: kappa is the true 0.64 and rho_c = lambda_2 = 1."""
    code, d, _ = run_json("rate", "path-3", "--h", "0.6", "--quiet")
    assert code == 0
    for key in ("verdict", "rho_c", "kappa", "alpha", "rho_c_limit", "kappa_limit",
                "certificate", "rho_c_certificate", "kappa_certificate"):
        assert key in d
    assert d["kappa"] == pytest.approx(0.64, rel=1e-6)
    assert d["rho_c"] == pytest.approx(1.0, rel=1e-6)


def test_bounds_text_and_json():
    """bounds prints h_nec; --json holds the documented keys and the h = 0.6 rate limits."""
    code, out, _ = run("bounds", "paper-example-1")
    assert code == 0 and "h_nec" in out and "Theorem 2" in out
    code, d, _ = run_json("bounds", "path-3", "--h", "0.6")
    assert code == 0
    assert d["h_nec"] == pytest.approx(2 / 3)
    assert d["kappa_limit"] == pytest.approx(0.64)
    assert d["paper_rates"]["kappa"] == pytest.approx(0.16)


def _reject_constant(name):
    raise ValueError(f"non-standard JSON constant {name}")


@pytest.mark.parametrize("argv", [
    ["certify", "two-leaders", "--h", "0.1"],
    ["certify", "directed-switching-pair", "--h", "0.7", "--no-sdp"],
    ["bounds", "two-leaders", "--h", "0.1"],
    ["max-h", "path-3", "--quiet"],
    ["rate", "path-3", "--h", "2/3", "--quiet"],
])
def test_json_output_is_standard_json(argv):
    """--json output has no NaN/Infinity (strict JSON parsers reject them)."""
    _, out, _ = run(*argv, "--json")
    json.loads(out, parse_constant=_reject_constant)


@pytest.mark.parametrize("argv", [
    ["max-h", "leader-chain-4", "--quiet"],
    ["rate", "leader-chain-4", "--h", "0.3", "--quiet"],
])
def test_json_output_of_searches_is_standard_json(argv):
    """--json output of the searches parses with a strict JSON parser."""
    _, out, _ = run(*argv, "--json")
    json.loads(out, parse_constant=_reject_constant)


# ---------------------------------------------------------------------------- examples
def test_examples_lists_every_builtin():
    """examples prints every built-in example; --json gives them with sizes."""
    code, out, _ = run("examples")
    assert code == 0
    for name in EXAMPLES:
        assert name in out
    code, rows, _ = run_json("examples")
    assert code == 0
    assert sorted(r["name"] for r in rows) == sorted(EXAMPLES + LARGE_EXAMPLES)
    by_name = {r["name"]: r for r in rows}
    assert by_name["paper-example-2"]["agents"] == 6
    assert by_name["paper-example-2"]["graphs"] == 3
    assert by_name["paper-example-2"]["kind"] == "undirected"


# ---------------------------------------------------------------------------- input errors
def test_unknown_example_exits_2_with_message():
    """An unknown graph-set name: exit 2, one-line message naming it, no traceback."""
    code, out, err = run("certify", "no-such-set", "--h", "0.1")
    assert code == 2
    assert out == ""
    assert "no-such-set" in err and "paper-example-1" in err
    assert "Traceback" not in err
    assert err.startswith("lmicons: error:")


@pytest.mark.parametrize("argv", [
    ["certify", "path-3", "--h", "abc"],
    ["certify", "path-3", "--h", "0"],
    ["certify", "path-3", "--h", "-1"],
    ["certify", "path-3", "--h", "nan"],
    ["certify", "path-3", "--h", "0.1", "--kappa", "2"],
    ["certify", "path-3", "--h", "0.1", "--rho-c", "-1"],
    ["max-h", "path-3", "--rtol", "0"],
    ["rate", "path-3", "--h", "0"],
    ["bounds", "path-3", "--h", "-2"],
])
def test_bad_numbers_exit_2(argv):
    """Out-of-range or non-numeric arguments exit 2 with an error message."""
    code, out, err = run(*argv)
    assert code == 2
    assert err.startswith("lmicons: error:") and "Traceback" not in err


def test_missing_file_exits_2(tmp_path):
    """check on a file that does not exist exits 2 with the path in the message."""
    code, _, err = run("check", str(tmp_path / "missing.json"))
    assert code == 2 and "missing.json" in err


def test_usage_error_exits_2():
    """A missing required option is a usage error: exit 2."""
    assert run("certify", "path-3")[0] == 2
    assert run("no-such-command")[0] == 2


def test_usage_error_message_goes_to_the_given_stderr():
    """main(stderr=...) receives the usage message of a usage error."""
    code, _, err = run("certify", "path-3")
    assert code == 2 and "--h" in err


def test_version():
    """--version exits 0 and prints the version to the given stdout."""
    out = io.StringIO()
    code = main(["--version"], stdout=out, stderr=io.StringIO())
    assert code == 0
    assert lmicons.__version__ in out.getvalue()


def test_graph_file_argument_and_diagonal_warning(tmp_path):
    """A JSON graph-set file works as GRAPHS; a diagonal entry is reported as a warning."""
    f = tmp_path / "k3.json"
    f.write_text(json.dumps({"directed": False, "graphs": {
        "K3": {"adjacency": [[5, 1, 1], [1, 0, 1], [1, 1, 0]]}}}))
    code, out, err = run("certify", str(f), "--h", "0.5")
    assert code == 0 and out.startswith("CERTIFIED: k3")
    assert "lmicons: warning:" in err and "diagonal" in err


def test_invalid_graph_file_exits_2(tmp_path):
    """A graph file with a negative weight exits 2, naming the graph and entry."""
    f = tmp_path / "neg.yaml"
    f.write_text("nodes: [a, b]\ngraphs:\n  G:\n    edges:\n      - [a, b, -1]\n")
    code, _, err = run("certify", str(f), "--h", "0.1")
    assert code == 2 and "'G'" in err and ">= 0" in err and "Traceback" not in err


@pytest.mark.parametrize("command", ["check", "certify"])
def test_binary_file_does_not_crash_the_cli(tmp_path, command):
    """A binary file is an input error, reported without a traceback."""
    f = tmp_path / "binary.json"
    f.write_bytes(b"\xff\xfe\x00\x01")
    argv = ["check", str(f)] if command == "check" else ["certify", str(f), "--h", "0.1"]
    code, _, err = run(*argv)
    assert code in (1, 2) and "Traceback" not in err


def test_huge_h_does_not_crash_the_cli():
    """--h 1e400 is far above h_nec: DISPROVED (1) or rejected (2), no exception."""
    code, _, _ = run("certify", "path-3", "--h", "1e400")
    assert code in (1, 2)


@pytest.mark.skipif(shutil.which("lmicons") is None, reason="console script not on PATH")
def test_console_script_runs():
    """The installed `lmicons` console script runs and lists the examples (exit 0)."""
    proc = subprocess.run(["lmicons", "examples"], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0
    assert "paper-example-1" in proc.stdout


@pytest.mark.parametrize("module", ["lmicons.cli.commands", "lmicons"])
def test_module_main_is_the_cli(module):
    """python -m lmicons(.cli) behaves like the console script (unknown example: exit 2)."""
    proc = subprocess.run([sys.executable, "-m", module, "certify", "nope", "--h", "1"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2
    assert "nope" in proc.stderr and "Traceback" not in proc.stderr


def test_the_readme_test_command_prints_its_closing_summary_line(tmp_path):
    """`python -m pytest -q` with the project's configuration (pyproject.toml's addopts)
    ends with the "N passed in ..." line: addopts must not add a second -q, which silences
    it. Run on two trivial tests in a temporary directory, with the project's ini file."""
    root = Path(__file__).resolve().parents[1]
    (tmp_path / "test_trivial.py").write_text("def test_a():\n    assert 1\n\n"
                                              "def test_b():\n    assert 2\n")
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "-c", str(root / "pyproject.toml"), "--rootdir", str(tmp_path),
                           str(tmp_path / "test_trivial.py")],
                          capture_output=True, text=True, timeout=120, check=False,
                          cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    assert re.fullmatch(r"2 passed in [0-9.]+s", last), proc.stdout
    assert re.search(r'^addopts = ".*--doctest-modules', (root / "pyproject.toml").read_text(),
                     re.M)


@pytest.mark.parametrize(("args", "kwargs", "given"), [
    ((1,), {}, "gamma1 = 1"), ((), {}, "nothing"), ((), {"gamma2": "1/2"}, "gamma2 = '1/2'"),
])
def test_a_sector_with_one_number_is_a_one_line_argument_error(args, kwargs, given):
    """Sector(g) is not a shorthand: a one-line ArgumentError (a ValueError, not Python's
    TypeError for a missing argument) naming what is expected and the linear form
    Sector(g, g); the CLI's --sector with one number is an input error (exit 2, one line)."""
    with pytest.raises(lmicons.ArgumentError) as info:
        lmicons.Sector(*args, **kwargs)
    msg = str(info.value)
    assert "\n" not in msg and not isinstance(info.value, TypeError)
    assert "expected Sector(gamma1, gamma2)" in msg and "Sector(g, g)" in msg
    assert msg.endswith(f"got {given}")
    assert lmicons.Sector(2, 2) == lmicons.Sector("2", "2.0") and lmicons.Sector(2, 2).is_linear
    code, out, err = run("certify", "path-3", "--h", "0.5", "--sector", "1")
    assert code == 2 and out == "" and err.count("\n") == 1 and "G1,G2" in err


# ---------------------------------------------------------------------------- falsify / simulate
def test_falsify_above_h_nec_exits_1_with_the_single_mode():
    """Above h_nec = 2/3 the counterexample is the DT mode itself (exit 1, DISPROVED)."""
    code, data, _ = run_json("falsify", "path-3", "--h", "0.7")
    assert code == 1
    assert data["verdict"] == "DISPROVED"
    assert data["cycle"] == [["DT", "P3"]]
    assert data["check"]["valid"] is True
    assert data["counterexample"]["format"] == "lmicons-counterexample/1"


def test_falsify_certified_set_is_inconclusive_exit_3():
    """At a certified h no cycle can diverge: exit 3 and the search's statistics."""
    code, out, _ = run("falsify", "directed-switching-pair", "--h", "0.7")
    assert code == 3
    assert out.startswith("INCONCLUSIVE: counterexample search for directed-switching-pair")
    assert "cycles examined" in out
    assert lmicons.certify(lmicons.GraphSet.example("directed-switching-pair"),
                           "0.7").verdict is lmicons.Verdict.CERTIFIED


def test_falsify_save_then_check_and_tamper(tmp_path):
    """A saved counterexample re-checks (exit 0); moving h below the bracket breaks it
    (exit 1, INVALID/NOT PROVED)."""
    path = tmp_path / "cex.json"
    code, _, err = run("falsify", "directed-switching-pair", "--h", "0.81", "--save", str(path))
    assert code == 1 and "counterexample written" in err
    code, out, _ = run("check", str(path))
    assert code == 0 and out.startswith("PROVED")
    data = json.loads(path.read_text())
    data["h"] = "7/10"
    path.write_text(json.dumps(data))
    code, out, _ = run("check", str(path))
    assert code == 1 and out.startswith("NOT PROVED")


def test_falsify_dt_only_and_bad_tau():
    code, data, _ = run_json("falsify", "directed-switching-pair", "--h", "0.81", "--tau", "")
    assert code == 1 and data["taus"] == [] and all(s[0] == "DT" for s in data["cycle"])
    code, _, err = run("falsify", "path-3", "--h", "0.5", "--tau", "-1")
    assert code == 2 and "taus[0]" in err


def test_max_h_reports_h_fals_and_saves_the_counterexample(tmp_path):
    """The max-h table shows h_fals; --json carries it exactly; --no-falsify drops it."""
    path = tmp_path / "cex.json"
    code, out, _ = run("max-h", "directed-switching-pair", "--quiet",
                       "--save-counterexample", str(path))
    assert code == 0
    assert "h_fals (disproved)" in out and "true limit in" in out
    assert lmicons.check(path).valid
    code, data, _ = run_json("max-h", "directed-switching-pair", "--quiet")
    assert data["h_lo"] < data["h_fals"] < data["h_nec"]
    assert data["h_fals_exact"] == data["counterexample"]["h"]
    code, data, _ = run_json("max-h", "directed-switching-pair", "--quiet", "--no-falsify",
                             "--degree", "2")
    assert data["h_fals"] is None and data["counterexample"] is None


def test_simulate_random_schedule_plot_and_json(tmp_path):
    """simulate writes the figure and the schedule; the run respects the certified bound;
    the saved schedule reproduces the same run."""
    fig, sched = tmp_path / "run.png", tmp_path / "s.json"
    code, out, err = run("simulate", "paper-example-2", "--h", "0.01", "--random", "4",
                         "--segments", "8", "--plot", str(fig), "--save-schedule", str(sched))
    assert code == 0, err
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "respected" in out
    code, a, _ = run_json("simulate", "paper-example-2", "--h", "0.01", "--random", "4",
                          "--segments", "8")
    code2, b, _ = run_json("simulate", "paper-example-2", "--h", "0.01", "--schedule",
                           str(sched))
    assert code == code2 == 0
    assert a["segment_states"] == b["segment_states"]


def test_simulate_x0_and_errors(tmp_path):
    code, data, _ = run_json("simulate", "path-3", "--h", "0.5", "--x0", "0,0,3",
                             "--segments", "3", "--no-bound")
    assert code == 0
    assert [row[0] for row in data["states"]] == [0.0, 0.0, 3.0]
    assert data.get("V") is None
    code, _, err = run("simulate", "path-3", "--h", "0.5", "--x0", "1,2")
    assert code == 2 and "error" in err
    code, _, err = run("simulate", "path-3", "--h", "0.5", "--x0", "a,b,c")
    assert code == 2 and "--x0" in err
    code, _, err = run("simulate", "path-3", "--h", "0.5", "--schedule", str(tmp_path / "no"),
                       "--random", "1")
    assert code == 2 and "not both" in err


def test_max_h_solver_option():
    """--solver reaches the search (the certificate names the solver); a bad one is a usage
    error (exit 2)."""
    code, data, _ = run_json("max-h", "directed-switching-pair", "--quiet", "--no-falsify",
                             "--solver", "clarabel", "--rtol", "1e-3", "--degree", "2")
    assert code == 0 and "Clarabel" in data["certificate"]["provenance"]["method"]
    code, _, err = run("max-h", "directed-switching-pair", "--solver", "mosek")
    assert code == 2 and "solver" in err
