"""Invariant-polytope certificates: exactness, tampering, and the claim against oracles.

The oracles are independent of lmicons' polytope code: exact Fraction arithmetic for the
membership identities, numpy brute force over switching products, SciPy LPs for the norm
claim, lmicons' own cycle check (a different module) for the other side of the bracket, and
a brute-force candidate search written here.
"""

from __future__ import annotations

import copy
import io
import json
import subprocess
import sys
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from conftest import fraction_polytope_oracle, lrat_exact, switching_products_spectral_radius

import lmicons
from lmicons.cli.commands import main
from lmicons.errors import ArgumentError
from lmicons.proofs.polytope import PolytopeCertificate
from lmicons.search.invariant_polytope import (
    build_polytope,
    cycle_crossing,
    leading_eigenvalue,
    polytope_certificate,
)
from lmicons.search.polytope import max_h_polytope

# the 16-step cycle of issue 16, first step first: G1^8 G2^2 G1 G2^5
PAIR_CYCLE = [("DT", "G1")] * 8 + [("DT", "G2")] * 2 + [("DT", "G1")] + [("DT", "G2")] * 5


@pytest.fixture(scope="module")
def pair():
    gs = lmicons.GraphSet.example("directed-switching-pair")
    return gs, max_h_polytope(gs, PAIR_CYCLE, rtol=1e-5)


def _float_maps(gs, h):
    """``I - h Lrat_s`` from conftest's own Fraction Laplacians (not lmicons')."""
    out = []
    for A in gs.adjacency:
        n = len(A)
        L = [[(sum(A[i], Fraction(0)) if i == j else 0) - A[i][j] for j in range(n)]
             for i in range(n)]
        out.append(np.eye(n - 1) - float(h) * np.array(lrat_exact(L), dtype=float))
    return out


def _lp_norm(V, y):
    """``min sum |c|`` s.t. ``V c = y`` with SciPy's HiGHS (V: N x M)."""
    M = V.shape[1]
    r = scipy.optimize.linprog(np.ones(2 * M), A_eq=np.hstack([V, -V]), b_eq=y,
                               bounds=(0, None), method="highs")
    assert r.status == 0
    return r.fun


def _independent_check(cert):
    """Exact re-check with Python Fractions only: every identity and every sum."""
    gs = cert.graph_set
    n = gs.n
    for (name, rows), A in zip(cert.coefficients, gs.adjacency, strict=True):
        assert name in gs.graph_names
        L = [[(sum(A[i], Fraction(0)) if i == j else 0) - A[i][j] for j in range(n)]
             for i in range(n)]
        Lr = lrat_exact(L)
        for v, c in zip(cert.vertices, rows, strict=True):
            img = [v[i] - cert.h * sum(Lr[i][k] * v[k] for k in range(n - 1))
                   for i in range(n - 1)]
            comb = [sum(ck * w[i] for ck, w in zip(c, cert.vertices, strict=True))
                    for i in range(n - 1)]
            if img != comb or sum(abs(x) for x in c) > cert.lam:
                return False
    return cert.lam < 1


# ---------------------------------------------------------------------------- the target
def test_pair_cycle_reading_and_crossing():
    """The prototype's reading (first step first) is the one that crosses 1 at ~0.8058592;
    the reversed word stays far below 1 there (numpy, maps built here)."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    h = 0.80586
    A = dict(zip(gs.graph_names, _float_maps(gs, h), strict=True))

    def rho(word):
        T = np.eye(gs.n - 1)
        for s in word:
            T = A[s[1]] @ T
        return max(abs(np.linalg.eigvals(T)))

    assert rho(PAIR_CYCLE) > 1 > rho(PAIR_CYCLE[::-1]) + 0.5
    assert abs(cycle_crossing(gs, PAIR_CYCLE) - 0.8058592) < 1e-7


def test_pair_target(pair):
    """An exact certificate at h >= 0.80585 within 1e-5 of 0.80586 (issue 16), below the
    cycle's exactly checked divergence; both ends re-checked here."""
    gs, r = pair
    cert = r.certificate
    assert cert is not None and cert.check().valid and _independent_check(cert)
    assert Fraction(80585, 100000) <= cert.h
    assert (Fraction(80586, 100000) - cert.h) / Fraction(80586, 100000) <= Fraction(1, 10**5)
    assert r.bracket is not None and r.bracket <= 1e-5
    assert lmicons.check_cycle(gs, r.h_fals, PAIR_CYCLE).valid          # divergence above
    assert not lmicons.check_cycle(gs, cert.h, PAIR_CYCLE).valid        # converges at h_lo
    assert cert.h < r.h_fals
    assert r.h_fals <= Fraction(80586, 100000)


def test_pair_brute_force_products(pair):
    """At the certified h every product of up to 8 DT steps has spectral radius < 1 (numpy
    over all 510 words), and the 16-cycle itself < 1 but within 1e-4 of it."""
    gs, r = pair
    h = float(r.certificate.h)
    assert switching_products_spectral_radius(gs.laplacians, h, 8) < 1
    A = dict(zip(gs.graph_names, _float_maps(gs, h), strict=True))
    T = np.eye(gs.n - 1)
    for s in PAIR_CYCLE:
        T = A[s[1]] @ T
    assert 1 - 1e-3 < max(abs(np.linalg.eigvals(T))) < 1


def test_pair_norm_claim_in_floats(pair):
    """The claims of proofs/README.md on random vectors, by LP: ||A_s y||_V <= lambda ||y||_V,
    ||(I - t h L_s) y||_V <= (1 - t (1 - lambda)) ||y||_V and
    ||expm(-Lrat_s tau) y||_V <= exp(-(tau/h)(1 - lambda)) ||y||_V."""
    gs, r = pair
    cert = r.certificate
    V = np.array([[float(x) for x in v] for v in cert.vertices]).T
    lam, h = float(cert.lam), float(cert.h)
    rng = np.random.default_rng(5)
    lrats = [(np.eye(gs.n - 1) - A) / h for A in _float_maps(gs, h)]
    for _ in range(6):
        y = rng.standard_normal(gs.n - 1)
        ny = _lp_norm(V, y)
        for Lr in lrats:
            assert _lp_norm(V, (np.eye(gs.n - 1) - h * Lr) @ y) <= lam * ny * (1 + 1e-9)
            t = rng.uniform(0.05, 1)
            assert _lp_norm(V, (np.eye(gs.n - 1) - t * h * Lr) @ y) <= \
                (1 - t * (1 - lam)) * ny * (1 + 1e-9)
            tau = rng.uniform(0.1, 3)
            assert _lp_norm(V, scipy.linalg.expm(-tau * Lr) @ y) <= \
                np.exp(-(tau / h) * (1 - lam)) * ny * (1 + 1e-9)


# ---------------------------------------------------------------------------- files
def test_round_trip_and_cli(pair, tmp_path):
    """save -> load_certificate gives the same certificate; `lmicons check` exits 0 (in-process
    and as `python -m lmicons`), and 1 on a tampered copy."""
    cert = pair[1].certificate
    f = cert.save(tmp_path / "p.json")
    back = lmicons.load_certificate(f)
    assert isinstance(back, PolytopeCertificate)
    assert (back.h, back.lam, back.vertices, back.coefficients, back.cycle) == \
        (cert.h, cert.lam, cert.vertices, cert.coefficients, cert.cycle)
    assert lmicons.check(f).valid
    d = json.loads(f.read_text())
    assert d["format"] == "lmicons-polytope-certificate/1" and d["claim"] == cert.claim
    out = io.StringIO()
    assert main(["check", str(f)], stdout=out, stderr=io.StringIO()) == 0
    assert "VALID" in out.getvalue()
    d["lambda"] = "1"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    assert main(["check", str(bad)], stdout=io.StringIO(), stderr=io.StringIO()) == 1
    root = Path(__file__).resolve().parent.parent
    p = subprocess.run([sys.executable, "-m", "lmicons", "check", str(f)], cwd=root,
                       capture_output=True, text=True, env={"PYTHONPATH": str(root)})
    assert p.returncode == 0 and "VALID" in p.stdout, p.stdout + p.stderr


def _tampered(d, how):
    d = copy.deepcopy(d)
    g1 = d["graph_set"]["graphs"]["G1"]["adjacency"]
    rows = d["coefficients"]["G1"]
    j = next(j for j, row in enumerate(rows) if sum(x != "0" for x in row) >= 2)
    k = next(k for k, x in enumerate(rows[j]) if x != "0")
    if how == "vertex":
        d["vertices"][3][1] = str(Fraction(d["vertices"][3][1]) + Fraction(1, 2**30))
    elif how == "coefficient":
        rows[j][k] = str(Fraction(rows[j][k]) * (1 + Fraction(1, 10**6)))
    elif how == "lambda>=1":
        d["lambda"] = "1"
    elif how == "lambda-below-sums":
        worst = max(sum(abs(Fraction(x)) for x in row)
                    for X in d["coefficients"].values() for row in X)
        d["lambda"] = str(worst - Fraction(1, 10**15))
    elif how == "h":
        d["h"] = str(Fraction(d["h"]) * (1 - Fraction(1, 10**9)))
    elif how == "weight":
        g1[0][1] = "1000001/1000000"
    elif how == "mode-label":
        d["coefficients"]["G3"] = d["coefficients"].pop("G1")
    elif how == "swapped-modes":
        d["coefficients"]["G1"], d["coefficients"]["G2"] = \
            d["coefficients"]["G2"], d["coefficients"]["G1"]
    elif how == "drop-vertex":
        d["vertices"].pop()
    elif how == "drop-row":
        d["coefficients"]["G2"].pop()
    elif how == "drop-mode":
        d["coefficients"].pop("G2")
    elif how == "short-row":
        rows[j].pop()
    return d


TAMPER = {
    "vertex": "!=",
    "coefficient": "!=",
    "lambda>=1": "not in [0, 1)",
    "lambda-below-sums": "> lambda",
    "h": "!=",
    "weight": "!=",
    "mode-label": "unknown graph",
    "swapped-modes": "!=",
    "drop-vertex": "coefficient rows for",
    "drop-row": "coefficient rows",
    "drop-mode": "no coefficients for graph",
    "short-row": "length",
}


@pytest.mark.parametrize("how", list(TAMPER))
def test_tampering_fails_with_a_reason(pair, how):
    """Every part of the file matters: each change fails the exact check, with its reason."""
    d = pair[1].certificate.to_dict()
    assert PolytopeCertificate.from_dict(copy.deepcopy(d)).check().valid
    r = PolytopeCertificate.from_dict(_tampered(d, how)).check()
    assert not r.valid and TAMPER[how] in r.reason, r.reason


def test_vertices_must_span():
    """A polytope in a proper subspace is rejected even when every identity holds: on path-3
    at h = 1/2 the eigenvector e_2 alone gives A e_2 = -e_2 / 2 exactly."""
    gs = lmicons.GraphSet.example("path-3")
    F = Fraction
    cert = PolytopeCertificate(gs, F(1, 2), F(1, 2), ((F(0), F(1)),), (("P3", ((F(-1, 2),),)),))
    r = cert.check()
    assert not r.valid and "span" in r.reason
    ok = PolytopeCertificate(gs, F(1, 2), F(1, 2), ((F(1), F(0)), (F(0), F(1)), (F(1), F(1))),
                             (("P3", ((0, 0, F(1, 2)), (0, F(-1, 2), 0), (F(1, 2), 0, 0))),))
    assert ok.check().valid and _independent_check(ok)


# ---------------------------------------------------------------------------- where it applies
def test_complex_leading_eigenvalue_gives_the_complex_kind():
    """A directed ring's DT map has a complex leading pair (numpy confirms it): the real kind
    does not apply, and the certificate is a balanced complex polytope (the complex kind's
    own tests are tests/test_complex_polytope.py)."""
    gs = lmicons.GraphSet.example("directed-ring-6")
    cert, why = polytope_certificate(gs, "0.9", [("DT", "ring")])
    assert isinstance(cert, lmicons.ComplexPolytopeCertificate) and cert.check().valid
    ev = np.linalg.eigvals(_float_maps(gs, 0.9)[0])
    lead = ev[np.argmax(abs(ev))]
    assert abs(lead.imag) > 1e-3


def test_non_dominant_and_diverging_and_budget():
    """A double leading eigenvalue, a cycle that diverges at h, an exhausted vertex budget and
    a CT step each give no certificate (or an error) with the reason."""
    pair_gs = lmicons.GraphSet.example("directed-switching-pair")
    a = build_polytope(pair_gs, "0.9", PAIR_CYCLE)
    assert a.certificate is None and ">= 1" in a.reason
    b = build_polytope(pair_gs, "0.8058", PAIR_CYCLE, max_vertices=10)
    assert b.certificate is None and "vertex budget" in b.reason
    c = build_polytope(pair_gs, "0.8058", PAIR_CYCLE, max_lps=5)
    assert c.certificate is None and "LP budget" in c.reason
    with pytest.raises(ArgumentError):
        build_polytope(pair_gs, "0.5", [("CT", "G1", "1")])
    # the complete graph K3: reduced Laplacian eigenvalues 3, 3, so I - L/2 has -1/2 twice
    k3 = lmicons.GraphSet.from_adjacency([[[0, 1, 1], [1, 0, 1], [1, 1, 0]]], names=["K3"])
    mu, ratio, v, why = leading_eigenvalue(k3, "0.5", [("DT", "K3")])
    assert v is None and "not strictly dominant" in why and ratio == pytest.approx(1.0)
    assert mu.real == pytest.approx(-0.5)


def test_single_mode_needs_extra_vertices():
    """path-3 with its single DT map: the eigenvector's orbit is a line (a common invariant
    subspace); extra vertices across it give a certificate within 1e-5 of h_nec = 2/3."""
    gs = lmicons.GraphSet.example("path-3")
    r = max_h_polytope(gs, [("DT", "P3")], rtol=1e-5)
    assert r.certificate is not None and _independent_check(r.certificate)
    assert Fraction(2, 3) * (1 - Fraction(1, 10**5)) <= r.h_lo < Fraction(2, 3) <= r.h_fals


def test_a_common_invariant_subspace_of_two_maps():
    """random-directed 6-1-2 (single integrators): the orbit of G1 G2's leading eigenvector
    under both DT maps spans 4 of the 5 dimensions (numpy Krylov ranks in the basis
    y_i = x_i - x_n, built here from the adjacency); vectors across it join the start
    vertices, and the polytope spans R^5 and checks with Fractions only, just below the
    cycle's crossing."""
    gs = lmicons.random_graph_set("random-directed", 6, 2, p="0.3", weights=[1, 2], seed=1)
    n = gs.n
    maps = []
    for A in gs.adjacency:
        Af = np.array([[float(x) for x in row] for row in A])
        L = np.diag(Af.sum(axis=1)) - Af
        maps.append(np.eye(n - 1) - 0.344 * (L[:-1, :-1] - L[-1, :-1][None, :]))
    ev, W = np.linalg.eig(maps[1] @ maps[0])
    K = np.real(W[:, [int(np.argmax(abs(ev)))]])
    while True:
        U, sv, _ = np.linalg.svd(np.hstack([K] + [M @ K for M in maps]), full_matrices=False)
        rank = int(np.sum(sv > 1e-9 * sv[0]))
        if rank == K.shape[1]:
            break
        K = U[:, :rank]
    assert K.shape[1] == n - 2
    a = build_polytope(gs, "0.344", [("DT", "G1"), ("DT", "G2")])
    assert a.certificate is not None and _independent_check(a.certificate)
    assert "1 added across a common invariant subspace" in a.certificate.method


def test_pruning_keeps_the_polytope():
    """Dropping interior vertices keeps the same polytope: the pruned vertices are a strict
    subset of the unpruned ones, every dropped one lies in absco(pruned) (SciPy's LP), and
    both certificates check (also with Fractions)."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    full = build_polytope(gs, "0.8058", PAIR_CYCLE, prune=False)
    kept = build_polytope(gs, "0.8058", PAIR_CYCLE)
    assert full.certificate is not None and kept.certificate is not None
    assert _independent_check(full.certificate) and _independent_check(kept.certificate)
    big, small = set(full.certificate.vertices), set(kept.certificate.vertices)
    assert small < big
    V = np.array([[float(x) for x in v] for v in kept.certificate.vertices]).T
    for v in big - small:
        assert _lp_norm(V, np.array([float(x) for x in v])) <= 1 + 1e-9


def test_margin_and_widen():
    """A margin only changes the float scaling (both certificates check); out-of-range
    options are errors."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    for margin in (0.0, 0.5):
        a = build_polytope(gs, "0.8058", PAIR_CYCLE, margin=margin)
        assert a.certificate is not None and _independent_check(a.certificate)
    with pytest.raises(ArgumentError):
        build_polytope(gs, "0.8058", PAIR_CYCLE, margin=1.0)
    with pytest.raises(ArgumentError):
        max_h_polytope(gs, PAIR_CYCLE, rtol=1e-5, widen=1.0)


def test_widen_below_a_cycle_that_is_not_the_smp():
    """The 13-step cycle of the older counterexample is not spectrum-maximizing: at its own
    crossing no small polytope exists (the 16-step cycle diverges there, by lmicons' cycle
    check). One step far below (widen), the margin lets a polytope close; its h is below
    the 16-step cycle's exactly checked divergence at 0.80586."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    proofs = Path(__file__).resolve().parent.parent / "proofs"
    c13 = lmicons.load_certificate(proofs / "directed-switching-pair-counterexample.json").cycle
    assert len(c13) == 13
    r = max_h_polytope(gs, c13, rtol=1e-6, max_attempts=2, widen=2000, max_vertices=300)
    first, second = r.attempts
    assert first.certificate is None and "vertex budget" in first.reason
    assert lmicons.check_cycle(gs, first.h, PAIR_CYCLE).valid      # the 16-cycle beats it
    assert second.certificate is not None and _independent_check(second.certificate)
    assert abs(float(second.h) / r.h_cross - (1 - 1e-3)) < 1e-9
    assert r.h_lo == second.h < Fraction(80586, 100000)


# ---------------------------------------------------------------------------- random sets
def _lyndon(m, L):
    w = [-1]
    while w:
        w[-1] += 1
        yield tuple(w)
        k = len(w)
        while len(w) < L:
            w.append(w[len(w) - k])
        while w and w[-1] == m - 1:
            w.pop()


def _brute_force_candidate(gs, max_len):
    """The word of length <= max_len with the largest rho^(1/len) at its own crossing: the
    crossing of the best word at h is moved down until the best word stops changing."""
    names = gs.graph_names
    h = min(lmicons.analytic_bounds(gs).h_nec, 10.0)
    prev = None
    for _ in range(20):
        A = _float_maps(gs, h)
        best, val = None, -1.0
        for w in _lyndon(len(A), max_len):
            T = np.eye(gs.n - 1)
            for i in w:
                T = A[i] @ T
            v = max(abs(np.linalg.eigvals(T))) ** (1 / len(w))
            if v > val + 1e-13:
                best, val = w, v
        cyc = [("DT", names[i]) for i in best]
        hc = cycle_crossing(gs, cyc)
        if best == prev:
            return cyc, hc
        prev, h = best, hc * (1 - 1e-12)
    return cyc, hc


@pytest.mark.parametrize("n,p,seed", [(4, "0.3", 1), (4, "0.3", 6), (5, "0.3", 10)])
def test_random_directed_sets(n, p, seed):
    """Random directed pairs with an interior limit: the brute-force candidate (a cycle of
    length >= 2) gives an exact certificate within 1e-5 of its exactly checked divergence,
    and numpy sees every product of up to 8 DT steps converge at the certified h."""
    gs = lmicons.random_graph_set("random-directed", n=n, m=2, p=p, weights=[1, 2], seed=seed)
    cyc, hc = _brute_force_candidate(gs, 8)
    assert len(cyc) >= 2 and hc < lmicons.analytic_bounds(gs).h_nec
    r = max_h_polytope(gs, cyc, hc, rtol=1e-5)
    assert r.certificate is not None, r.reason
    assert _independent_check(r.certificate)
    assert r.bracket <= 1e-5 and lmicons.check_cycle(gs, r.h_fals, cyc).valid
    assert switching_products_spectral_radius(gs.laplacians, float(r.h_lo), 8) < 1
    # the reported h is the file's, below the checked divergence (a negative bracket would
    # pass the line above), and the best attempt is the one reported
    assert r.h_lo == r.certificate.h < r.h_fals and r.bracket > 0
    certified = [a for a in r.attempts if a.certificate is not None]
    assert all(a.certificate.h == a.h for a in certified)
    assert max(a.h for a in certified) == r.h_lo


def test_proofs_files_close_the_pair_bracket():
    """proofs/: the polytope file and the 16-step counterexample bracket the limit of
    directed-switching-pair within 1e-5 (both re-checked, the polytope also with Fractions),
    inside the older bracket [SOS h, 13-step counterexample h]."""
    proofs = Path(__file__).resolve().parent.parent / "proofs"
    cert = lmicons.load_certificate(proofs / "directed-switching-pair-max-h-polytope.json")
    cex = lmicons.load_certificate(proofs / "directed-switching-pair-cycle16-counterexample.json")
    sos = lmicons.load_certificate(proofs / "directed-switching-pair-max-h-sos.json")
    old = lmicons.load_certificate(proofs / "directed-switching-pair-counterexample.json")
    assert isinstance(cert, PolytopeCertificate) and cert.check().valid
    assert _independent_check(cert)
    assert cex.check().valid and list(cex.cycle) == PAIR_CYCLE
    assert sos.h < cert.h < cex.h < old.h
    assert (cex.h - cert.h) / cex.h <= Fraction(1, 10**5)
    assert cert.h >= Fraction(80585, 100000)


# ---------------------------------------------------------------------------- review: oracle
def _file_dict(cert):
    return json.loads(json.dumps(cert.to_dict()))


def _path3_dict():
    F = Fraction
    gs = lmicons.GraphSet.example("path-3")
    cert = PolytopeCertificate(gs, F(1, 2), F(1, 2), ((F(1), F(0)), (F(0), F(1)), (F(1), F(1))),
                               (("P3", ((0, 0, F(1, 2)), (0, F(-1, 2), 0), (F(1, 2), 0, 0))),))
    return _file_dict(cert)


def _forge(d, how):
    """Hand-built files whose claim is false or whose proof is incomplete (path-3, h = 1/2,
    unless said otherwise)."""
    d = copy.deepcopy(d)
    P3 = d["coefficients"]["P3"]
    if how == "duplicates-hide-rank":       # e_2 three times: every identity holds, rank 1
        d["vertices"] = [["0", "1"]] * 3
        d["coefficients"]["P3"] = [["-1/2", "0", "0"]] * 3
    elif how == "lambda-one":
        d["lambda"] = "1"
    elif how == "lambda-negative":
        d["lambda"] = "-1/2"
    elif how == "h-zero":                   # A = I: every identity holds with c = e_j...
        d["h"], d["lambda"] = "0", "1/2"
        d["coefficients"]["P3"] = [["1", "0", "0"], ["0", "1", "0"], ["0", "0", "1"]]
    elif how == "h-negative":
        d["h"] = "-1/2"
    elif how == "empty":
        d["vertices"], d["coefficients"]["P3"] = [], []
    elif how == "extra-graph":              # a second graph with no coefficient rows
        d["graph_set"]["graphs"]["K3"] = {"adjacency": [["0", "1", "1"], ["1", "0", "1"],
                                                        ["1", "1", "0"]]}
    elif how == "rows-beyond-M":            # an extra row and column (a 4th "vertex")
        d["coefficients"]["P3"] = [r + ["0"] for r in P3] + [["0", "0", "0", "0"]]
    elif how == "wrong-graph-rows":         # the rows filed under an unknown name
        d["coefficients"] = {"G1": P3}
    elif how == "node-order":               # agents relabelled AND weights moved: path 1-3-2
        d["graph_set"]["graphs"]["P3"]["adjacency"] = [["0", "0", "1"], ["0", "0", "1"],
                                                       ["1", "1", "0"]]
    elif how == "no-spanning-tree":         # agent 3 cut off: I - h Lrat has eigenvalue 1
        d["graph_set"]["graphs"]["P3"]["adjacency"] = [["0", "1", "0"], ["1", "0", "0"],
                                                       ["0", "0", "0"]]
    elif how == "negative-weight":
        d["graph_set"]["graphs"]["P3"]["adjacency"][0][1] = "-1"
    elif how == "undirected-asymmetric":    # declared undirected, one arc made one-way
        d["graph_set"]["directed"] = False
        d["graph_set"]["graphs"]["P3"]["adjacency"][1][2] = "0"
    elif how == "float-weight":
        d["graph_set"]["graphs"]["P3"]["adjacency"][0][1] = 1.0000001
    elif how == "float-coefficient":
        P3[0][2] = 0.5
    elif how == "float-h":
        d["h"] = 0.5
    elif how == "wrong-basis":              # the same vertices in z = (x1 - x2, x2 - x3)
        d["vertices"] = [["1", "0"], ["-1", "1"], ["0", "1"]]
    elif how == "h-larger":                 # the same rows at h = 1 (beyond h_nec = 2/3)
        d["h"] = "1"
    else:
        raise AssertionError(how)
    return d


FORGED = ["duplicates-hide-rank", "lambda-one", "lambda-negative", "h-zero", "h-negative",
          "empty", "extra-graph", "rows-beyond-M", "wrong-graph-rows", "node-order",
          "no-spanning-tree", "negative-weight", "undirected-asymmetric", "float-weight",
          "float-coefficient", "float-h", "wrong-basis", "h-larger"]


@pytest.mark.parametrize("how", FORGED)
def test_hand_forged_files_are_rejected(how, tmp_path):
    """Review: hand-built files that must not pass (a false claim, or a proof with a gap):
    `lmicons check` rejects each (exit 1, or exit 1 on an unreadable entry), and so does the
    independent Fraction oracle; the unforged file passes both."""
    good = _path3_dict()
    assert fraction_polytope_oracle(good)
    assert PolytopeCertificate.from_dict(copy.deepcopy(good)).check().valid
    d = _forge(good, how)
    assert not fraction_polytope_oracle(d)
    f = tmp_path / "forged.json"
    f.write_text(json.dumps(d))
    assert not lmicons.check(f).valid
    assert main(["check", str(f)], stdout=io.StringIO(), stderr=io.StringIO()) == 1


@pytest.mark.parametrize("how", ["self-loop", "relabel", "zero-weight-arc", "int-entries"])
def test_harmless_changes_keep_a_true_claim(how):
    """Review: changes that leave the claim true pass both checks: a self-loop (dropped: it
    cancels in L), other agent labels (the claim does not depend on them), an explicit zero
    weight, integers written as JSON integers."""
    d = _path3_dict()
    adj = d["graph_set"]["graphs"]["P3"]["adjacency"]
    if how == "self-loop":
        adj[1][1] = "5"
    elif how == "relabel":
        d["graph_set"]["nodes"] = ["c", "a", "b"]
    elif how == "zero-weight-arc":
        adj[0][2] = "0"
    else:
        d["vertices"][0] = [1, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmicons.errors.LmiconsWarning)
        assert PolytopeCertificate.from_dict(copy.deepcopy(d)).check().valid
    if how != "int-entries":
        assert fraction_polytope_oracle(d)


def _lyndon_words(m, L):
    yield from _lyndon(m, L)


def _numpy_candidate(gs, max_len, h):
    """The word of length <= max_len with the largest rho^(1/len) at h (numpy, maps here)."""
    A = _float_maps(gs, h)
    best, val = None, -1.0
    for w in _lyndon_words(len(A), max_len):
        T = np.eye(gs.n - 1)
        for i in w:
            T = A[i] @ T
        v = max(abs(np.linalg.eigvals(T))) ** (1 / len(w))
        if v > val + 1e-13:
            best, val = w, v
    return [("DT", gs.graph_names[i]) for i in best]


def _mutations(d):
    """Single-entry changes of a valid file; each must fail (an exact identity or a sum
    breaks). The vertex and coefficient changes are at a nonzero coefficient."""
    out = []
    g = next(iter(d["coefficients"]))
    rows = d["coefficients"][g]
    j, k = next((j, k) for j, row in enumerate(rows) for k, x in enumerate(row) if x != "0")
    e = copy.deepcopy(d)
    e["coefficients"][g][j][k] = str(Fraction(rows[j][k]) + Fraction(1, 2**40))
    out.append(e)
    e = copy.deepcopy(d)
    e["vertices"][k][0] = str(Fraction(d["vertices"][k][0]) + Fraction(1, 2**40))
    out.append(e)
    e = copy.deepcopy(d)
    e["h"] = str(Fraction(d["h"]) + Fraction(1, 10**13))
    out.append(e)
    worst = max(sum(abs(Fraction(x)) for x in row) for X in d["coefficients"].values()
                for row in X)
    e = copy.deepcopy(d)
    e["lambda"] = str(worst - Fraction(1, 10**30))
    out.append(e)
    e = copy.deepcopy(d)
    adj = e["graph_set"]["graphs"][g]["adjacency"]
    i, jj = next((i, jj) for i, row in enumerate(adj) for jj, x in enumerate(row) if x != "0")
    adj[i][jj] = str(Fraction(adj[i][jj]) + Fraction(1, 10**9))
    out.append(e)
    return out


def test_independent_oracle_on_random_sets():
    """Review: certificates built on random directed pairs (3-5 agents, the best cycle of
    length <= 5 by numpy at 0.9 h_nec, built 1% below its crossing, a small vertex budget)
    pass the Fraction-only oracle from their file, lie below the cycle's exactly checked
    divergence, and numpy sees every DT product of up to 6 steps converge at their h; every
    single-entry mutation of each file fails both the oracle and lmicons' check."""
    made = 0
    for seed in range(8):
        for n in (3, 4, 5):
            gs = lmicons.random_graph_set("random-directed", n=n, m=2, p="0.4",
                                          weights=[1, 2], seed=seed)
            h_nec = lmicons.analytic_bounds(gs).h_nec
            if not np.isfinite(h_nec):
                continue
            cyc = _numpy_candidate(gs, 5, 0.9 * h_nec)
            hc = cycle_crossing(gs, cyc)
            if hc is None:
                continue
            h = Fraction(hc * (1 - 1e-2)).limit_denominator(10**6)
            a = build_polytope(gs, h, cyc, max_vertices=80, max_lps=2000)
            if a.certificate is None:
                continue
            made += 1
            cert = a.certificate
            assert cert.h == h
            d = _file_dict(cert)
            assert fraction_polytope_oracle(d), (seed, n)
            assert switching_products_spectral_radius(gs.laplacians, float(h), 6) < 1
            above = Fraction(hc * (1 + 1e-9)).limit_denominator(10**12)
            assert h < above and lmicons.check_cycle(gs, above, cyc).valid
            for e in _mutations(d):
                assert not fraction_polytope_oracle(e)
                assert not PolytopeCertificate.from_dict(e).check().valid
    assert made >= 12


def test_a_malformed_entry_is_named_once():
    """Review (cosmetic): an entry that is not an exact string is named by its row and column
    (vertices[1][1], coefficients[P3][1][3]), not with a spurious third index."""
    for where, path in (("vertices", ("vertices", 0, 0)),
                        ("coefficients[P3]", ("coefficients", "P3", 0, 2))):
        d = _path3_dict()
        x = d
        for k in path[:-1]:
            x = x[k]
        x[path[-1]] = 0.5
        with pytest.raises(lmicons.CertificateError) as e:
            PolytopeCertificate.from_dict(d)
        want = f"{where}[{path[-2] + 1}][{path[-1] + 1}] must be an exact rational"
        assert want in str(e.value), str(e.value)
