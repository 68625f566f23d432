"""Certificate files: round trip, re-check, tampering and malformed input."""

from __future__ import annotations

import copy
import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from conftest import h_nec_oracle, independent_check, independent_check_certificate

import lmicons
from lmicons import CertificateError, check, load_certificate


def write(tmp_path: Path, data, name: str = "cert.json") -> Path:
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
    return p


def independent_check_dict(d) -> bool:
    """Independent Fraction-only check of a certificate *dictionary* (as in the file)."""
    gs = d["graph_set"]["graphs"]
    mats = [[[Fraction(v) for v in row] for row in g["adjacency"]] for g in gs.values()]
    P = [[Fraction(v) for v in row] for row in d["P"]]
    return independent_check(mats, Fraction(d["h"]), Fraction(d["rho_c"]),
                             Fraction(d["kappa"]), P)


# ---------------------------------------------------------------------------- round trip
def test_save_load_round_trip_is_exact(tmp_path, paper1_certificate):
    """save then load_certificate gives the same exact h, rates, P and graph set."""
    cert = paper1_certificate
    p = cert.save(tmp_path / "ex1.json")
    back = load_certificate(p)
    assert back.h == cert.h == Fraction(4056, 10000)
    assert back.rho_c == cert.rho_c and back.kappa == cert.kappa
    assert back.P == cert.P
    assert back.graph_set == cert.graph_set
    assert back.method == cert.method


def test_file_numbers_are_exact_strings(tmp_path, paper1_certificate):
    """Every number the check needs is an exact rational string in the file."""
    d = json.loads(paper1_certificate.save(tmp_path / "c.json").read_text())
    assert d["format"] == "lmicons-certificate/1"
    assert d["h"] == "507/1250"
    assert d["rho_c"] == "0" and d["kappa"] == "1"
    assert all(isinstance(v, str) for row in d["P"] for v in row)
    assert all(Fraction(v) == q for row, qrow in zip(d["P"], paper1_certificate.P, strict=True)
               for v, q in zip(row, qrow, strict=True))
    for key in ("claim", "basis", "lmis", "graph_set", "provenance", "alpha_lower_bound"):
        assert key in d


def test_check_accepts_certificate_str_and_path(tmp_path, paper1_certificate):
    """lmicons.check works on a Certificate, a str path and a Path, and the file also
    passes the independent Fraction-only check."""
    p = paper1_certificate.save(tmp_path / "c.json")
    for arg in (paper1_certificate, str(p), p):
        res = check(arg)
        assert res.valid and bool(res)
        assert "proved" in res.reason
    assert independent_check_dict(json.loads(p.read_text()))


def test_p_identity_certificate_is_the_centred_norm(example):
    """A certificate from P = I (orthonormal basis) is V(y) = sum_i (x_i - mean x)^2 in the
    rational basis y_i = x_i - x_n (checked on random x)."""
    r = lmicons.certify(example("path-3"), "0.6")
    assert r.certificate.method == "P = I"
    P = np.array([[float(v) for v in row] for row in r.certificate.P])
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = rng.standard_normal(3)
        y = x[:-1] - x[-1]
        assert y @ P @ y == pytest.approx(float(np.sum((x - x.mean()) ** 2)), rel=1e-12)
    np.testing.assert_allclose(r.certificate.P_orthonormal(), np.eye(2), atol=1e-12)


def test_claim_and_alpha(path3_kappa_certificate):
    """The claim names h and kappa; alpha is a lower bound of min(rho_c, -ln(kappa)/2)."""
    cert = path3_kappa_certificate
    assert "3/5" in cert.claim and "13/20" in cert.claim
    exact_alpha = min(float(cert.rho_c), -0.5 * math.log(float(cert.kappa)))
    assert cert.alpha <= exact_alpha
    assert cert.alpha == pytest.approx(exact_alpha, rel=1e-12, abs=1e-15)


# ---------------------------------------------------------------------------- tampering
def _tamper_p_diagonal_zero(d):
    d["P"][0][0] = "0"            # e_1^T P e_1 = 0: P is not positive definite


def _tamper_p_diagonal_negative(d):
    d["P"][1][1] = "-1/2"


def _tamper_p_asymmetric(d):
    d["P"][0][1] = str(Fraction(d["P"][0][1]) + 1)


def _tamper_weight_huge(d):
    g = next(iter(d["graph_set"]["graphs"].values()))
    g["adjacency"][1][0] = "1000"  # lambda ~ 1000: |1 - h lambda| > 1, the DT mode diverges


def _tamper_h_above_h_nec(d):
    d["h"] = "9/10"               # above h_nec = 0.811171 (numpy): no P can work


def _tamper_rho_above_lambda(d):
    d["rho_c"] = "5"              # above every Re(lambda) of the graph


TAMPERINGS = {
    "P-diagonal-zero": _tamper_p_diagonal_zero,
    "P-diagonal-negative": _tamper_p_diagonal_negative,
    "P-asymmetric": _tamper_p_asymmetric,
    "weight-huge": _tamper_weight_huge,
    "h-above-h_nec": _tamper_h_above_h_nec,
    "rho_c-too-large": _tamper_rho_above_lambda,
}


@pytest.mark.parametrize("key", sorted(TAMPERINGS))
def test_tampered_paper1_certificate_fails_check(tmp_path, paper1_certificate, example, key):
    """Each tampering of a valid certificate file makes lmicons.check(path) invalid with a
    reason, in agreement with the independent Fraction-only check."""
    assert h_nec_oracle(example("paper-example-1").laplacians) < 0.9
    d = json.loads(paper1_certificate.save(tmp_path / "orig.json").read_text())
    assert independent_check_dict(d)
    bad = copy.deepcopy(d)
    TAMPERINGS[key](bad)
    p = write(tmp_path, bad, "tampered.json")
    res = check(p)
    assert not res.valid
    assert res.reason
    assert not independent_check_dict(bad)


def test_removing_an_edge_breaks_the_certificate(tmp_path, example):
    """Removing edge 1-2 of path-3 isolates agent 1 (no spanning tree): check fails."""
    cert = lmicons.certify(example("path-3"), "0.6").certificate
    d = json.loads(cert.save(tmp_path / "p3.json").read_text())
    adj = d["graph_set"]["graphs"]["P3"]["adjacency"]
    adj[0][1] = adj[1][0] = "0"
    res = check(write(tmp_path, d, "cut.json"))
    assert not res.valid and "CT P3" in res.reason
    assert not independent_check_dict(d)


def test_smaller_kappa_breaks_the_certificate(tmp_path, path3_kappa_certificate):
    """The path-3 certificate for kappa = 0.65 fails with kappa = 0.63 (true factor 0.64)."""
    d = json.loads(path3_kappa_certificate.save(tmp_path / "k.json").read_text())
    assert check(write(tmp_path, d, "k-ok.json")).valid
    d["kappa"] = "63/100"
    res = check(write(tmp_path, d, "k-bad.json"))
    assert not res.valid and "DT P3" in res.reason
    assert not independent_check_dict(d)


def test_tampering_in_memory_is_caught(paper1_certificate):
    """A Certificate object with h changed to 9/10 does not check."""
    forged = lmicons.Certificate(paper1_certificate.graph_set, Fraction(9, 10), Fraction(0),
                                 Fraction(1), paper1_certificate.P)
    assert not forged.check().valid
    assert not independent_check_certificate(forged)


# ---------------------------------------------------------------------------- malformed
def _valid_dict(cert):
    return json.loads(json.dumps(cert.to_dict()))


def _set(path, value):
    """A mutator that sets d[path[0]][path[1]]... = value."""
    def apply(d):
        target = d
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
        return d
    return apply


def _delete(key):
    def apply(d):
        del d[key]
        return d
    return apply


def _first_graph_weight(value):
    def apply(d):
        next(iter(d["graph_set"]["graphs"].values()))["adjacency"][0][1] = value
        return d
    return apply


MALFORMED = {
    "not-json": lambda d: "{this is not json",
    "empty-file": lambda d: "",
    "json-array": lambda d: "[1, 2, 3]",
    **{f"missing-{k}": _delete(k) for k in ("h", "rho_c", "kappa", "P", "graph_set")},
    "float-h": _set(["h"], 0.4056),
    "float-P-entry": lambda d: _set(["P", 0, 0], float(Fraction(d["P"][0][0])))(d),
    "P-missing-row": lambda d: _set(["P"], d["P"][:-1])(d),
    "P-short-row": lambda d: _set(["P", 0], d["P"][0][:-1])(d),
    "P-not-list": _set(["P"], "not a matrix"),
    "P-entry-not-rational": _set(["P", 0, 0], "abc"),
    "kappa-division-by-zero": _set(["kappa"], "1/0"),
    "bool-h": _set(["h"], True),
    "unknown-format": _set(["format"], "something-else/9"),
    "negative-weight": _first_graph_weight("-1"),
    "graph-set-not-object": _set(["graph_set"], "paper-example-1"),
}


@pytest.mark.parametrize("key", sorted(MALFORMED))
def test_malformed_file_raises_certificate_error_and_checks_invalid(tmp_path,
                                                                    paper1_certificate, key):
    """Malformed files raise CertificateError (naming the file, or the graph and entry for
    a bad weight) from load_certificate; lmicons.check(path) returns an invalid result with
    a reason instead of raising."""
    data = MALFORMED[key](_valid_dict(paper1_certificate))
    p = write(tmp_path, data, f"{key}.json")
    with pytest.raises(CertificateError) as info:
        load_certificate(p)
    if key == "negative-weight":
        assert "'G'" in str(info.value) and "(1, 2)" in str(info.value)
    else:
        assert str(p) in str(info.value)
    res = check(p)
    assert not res.valid
    assert res.reason


def test_binary_file_is_a_certificate_error(tmp_path):
    """A file that is not text is malformed: CertificateError, and check() is invalid."""
    p = tmp_path / "binary.json"
    p.write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(CertificateError):
        load_certificate(p)
    assert not check(p).valid


def test_decimal_weights_in_certificate_file_are_exact(tmp_path):
    """A weight written as the JSON number 0.1 means 1/10 in a certificate file too, as in
    a graph-set file: the certificate is about the same graph."""
    gs = lmicons.GraphSet.from_adjacency([[[0, "1/10", 0], ["1/10", 0, 1], [0, 1, 0]]])
    cert = lmicons.certify(gs, "0.5").certificate
    d = _valid_dict(cert)
    adj = d["graph_set"]["graphs"]["G1"]["adjacency"]
    adj[0][1] = adj[1][0] = "@"
    p = write(tmp_path, json.dumps(d).replace('"@"', "0.1"))
    graph_file = write(tmp_path, json.dumps(d["graph_set"]).replace('"@"', "0.1"), "g.json")
    assert lmicons.GraphSet.load(graph_file).adjacency[0][0][1] == Fraction(1, 10)
    assert load_certificate(p).graph_set.adjacency[0][0][1] == Fraction(1, 10)


def test_missing_file_is_an_os_error(tmp_path):
    """A path that does not exist raises FileNotFoundError (documented)."""
    with pytest.raises(FileNotFoundError):
        load_certificate(tmp_path / "nope.json")


def test_integer_entries_are_accepted(tmp_path, example):
    """JSON integers are exact, so they are accepted where rational strings are expected."""
    cert = lmicons.certify(example("path-3"), "0.6").certificate
    d = _valid_dict(cert)
    d["P"] = [[2, -1], [-1, 2]]   # 3 (I - J/3): a positive multiple of the P = I certificate
    d["h"] = "3/5"
    assert check(write(tmp_path, d)).valid
    assert independent_check_dict(d)
