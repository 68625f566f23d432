"""Balanced complex polytope certificates: exactness, tampering, and the claim against oracles.

The oracles are independent of lmicons' polytope code: a Fraction-only re-check of the file
over Q[i] (conftest.fraction_complex_polytope_oracle: its own parser, elimination and
decimal square roots), numpy brute force over switching products, cvxpy's own complex model
of the gauge (not lmicons' Clarabel calls), closed forms (a single digraph: the JSR is its
spectral radius; a mode behind h_nec: the limit is h_nec), and lmicons' cycle check for the
other side of the bracket.
"""

from __future__ import annotations

import copy
import io
import json
from fractions import Fraction

import cvxpy as cp
import numpy as np
import pytest
import scipy.linalg
from conftest import fraction_complex_polytope_oracle, switching_products_spectral_radius
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons.cli.commands import main
from lmicons.errors import CertificateError
from lmicons.model.subspace import rational_reduced
from lmicons.proofs.absco import gauss_str, modulus_upper
from lmicons.proofs.complex_polytope import ComplexPolytopeCertificate, parse_gauss
from lmicons.proofs.polytope import PolytopeCertificate
from lmicons.search.invariant_polytope import build_polytope
from lmicons.search.polytope import max_h_polytope
from lmicons.solvers.polytope_socp import ComplexAbscoNorm

F = Fraction


def four_agents():
    """Four agents, three random digraphs; the limit is h_nec, where the DT mode G2 (a
    complex pair) fails: a CQLF leaves 8.4e-5, SOS degree 4 3.2e-5."""
    return lmicons.random_graph_set("random-directed", 4, 3, p="0.3", weights=[1, 2],
                                    seed=14)


@pytest.fixture(scope="module")
def limit():
    gs = four_agents()
    return gs, max_h_polytope(gs, [("DT", "G2")], rtol=1e-6)


def _maps(gs, h):
    return [np.eye(gs.dim) - float(h) * np.array(F_.tolist(), dtype=float)
            for F_ in rational_reduced(gs)]


def _cvx_gauge(V, y):
    """``min sum |c|`` s.t. ``V c = y`` over C, cvxpy's own complex model."""
    c = cp.Variable(V.shape[1], complex=True)
    prob = cp.Problem(cp.Minimize(cp.sum(cp.abs(c))), [V @ c == y])
    prob.solve(solver=cp.CLARABEL)
    assert prob.status == "optimal"
    return prob.value


def _float_vertices(cert):
    return np.array([[float(a) + 1j * float(b) for a, b in v] for v in cert.vertices]).T


# ---------------------------------------------------------------------------- the limit
def test_limit_is_h_nec_of_one_complex_mode(limit):
    """The 4-agent set's bracket closes on h_nec (a closed form: G2's own DT limit) to 5e-7
    with a complex certificate; the file passes the Fraction oracle, numpy sees every DT
    product of up to 8 steps converge at h_lo, and G2 alone diverges at h_fals (its
    leading pair is complex)."""
    gs, r = limit
    cert = r.certificate
    assert isinstance(cert, ComplexPolytopeCertificate) and cert.check().valid
    assert fraction_complex_polytope_oracle(json.loads(json.dumps(cert.to_dict())))
    h_nec = lmicons.analytic_bounds(gs).h_nec
    assert r.bracket <= 1e-6 and float(cert.h) < h_nec <= float(r.h_fals) * (1 + 1e-12)
    assert switching_products_spectral_radius(gs.laplacians, float(cert.h), 8) < 1
    ev = np.linalg.eigvals(_maps(gs, r.h_fals)[1])
    lead = ev[np.argmax(abs(ev))]
    assert abs(lead) >= 1 - 1e-12 and abs(lead.imag) > 1e-3


def test_single_digraph_closed_form():
    """One directed ring: the JSR is the spectral radius of its DT map (cos(pi/6) at h = 1/2
    on 6 agents), so the certificate's lambda lies between it and 1, and a lambda below it
    fails the check."""
    ring = lmicons.GraphSet.example("directed-ring-6")
    a = build_polytope(ring, "1/2", [("DT", "ring")])
    cert = a.certificate
    assert isinstance(cert, ComplexPolytopeCertificate) and cert.check().valid
    rho = np.cos(np.pi / 6)
    assert rho < float(cert.lam) < 1
    low = ComplexPolytopeCertificate(ring, cert.h, F(rho).limit_denominator(10**6) - F(1, 10**6),
                                     cert.vertices, cert.coefficients)
    assert not low.check().valid and "> lambda" in low.check().reason


def test_the_norm_claim_in_floats(limit):
    """What the file claims, measured with cvxpy's own gauge on random real vectors: every DT
    map at h' = t h contracts by 1 - t (1 - lambda), every CT flow of duration tau by
    exp(-(tau/h)(1 - lambda))."""
    gs, r = limit
    cert = r.certificate
    V = _float_vertices(cert)
    lam, h = float(cert.lam), float(cert.h)
    rng = np.random.default_rng(0)
    Fs = [np.array(F_.tolist(), dtype=float) for F_ in rational_reduced(gs)]
    for _ in range(3):
        y = rng.standard_normal(gs.dim)
        ny = _cvx_gauge(V, y)
        for Fm in Fs:
            t = rng.uniform(0.2, 1.0)
            assert _cvx_gauge(V, (np.eye(gs.dim) - t * h * Fm) @ y) <= \
                (1 - t * (1 - lam)) * ny * (1 + 1e-6)
            tau = rng.uniform(0.1, 2.0)
            assert _cvx_gauge(V, scipy.linalg.expm(-tau * Fm) @ y) <= \
                np.exp(-(tau / h) * (1 - lam)) * ny * (1 + 1e-6)


# ---------------------------------------------------------------------------- the file
def test_round_trip_cli_and_old_reader(limit, tmp_path):
    """save -> load gives the same certificate; `lmicons check` exits 0, and 1 on a tampered
    copy; the real kind's reader refuses the file by its format."""
    cert = limit[1].certificate
    f = cert.save(tmp_path / "c.json")
    back = lmicons.load_certificate(f)
    assert isinstance(back, ComplexPolytopeCertificate)
    assert (back.h, back.lam, back.vertices, back.coefficients, back.cycle) == \
        (cert.h, cert.lam, cert.vertices, cert.coefficients, cert.cycle)
    out = io.StringIO()
    assert main(["check", str(f)], stdout=out, stderr=io.StringIO()) == 0
    assert "VALID" in out.getvalue()
    d = json.loads(f.read_text())
    assert d["format"] == "lmicons-complex-polytope-certificate/1"
    with pytest.raises(CertificateError, match="unknown format"):
        PolytopeCertificate.from_dict(d)
    d["lambda"] = "1"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    assert main(["check", str(bad)], stdout=io.StringIO(), stderr=io.StringIO()) == 1


def _tampered(d, how):
    d = copy.deepcopy(d)
    g = "G2"
    rows = d["coefficients"][g]
    j = next(j for j, row in enumerate(rows) if len(row) >= 2)
    k, c = rows[j][0]
    if how == "vertex-real":
        re, im = parse_gauss(d["vertices"][0][0], "", "")
        d["vertices"][0][0] = gauss_str((re + F(1, 2**30), im))
    elif how == "vertex-imaginary":
        v = next(i for i, row in enumerate(d["vertices"]) if "i" in row[0])
        re, im = parse_gauss(d["vertices"][v][0], "", "")
        d["vertices"][v][0] = gauss_str((re, im + F(1, 2**30)))
    elif how == "conjugate-vertex":
        v = next(i for i, row in enumerate(d["vertices"]) if any("i" in x for x in row))
        d["vertices"][v] = [gauss_str((a, -b)) for a, b in
                            (parse_gauss(x, "", "") for x in d["vertices"][v])]
    elif how == "coefficient":
        re, im = parse_gauss(c, "", "")
        rows[j][0][1] = gauss_str((re, im + F(1, 10**6)))
    elif how == "index":
        rows[j][0][0] = rows[j][1][0]
    elif how == "index-range":
        rows[j][0][0] = len(d["vertices"]) + 1
    elif how == "lambda>=1":
        d["lambda"] = "1"
    elif how == "lambda-below-sums":
        d["lambda"] = str(F(d["lambda"]) * (1 - F(1, 10**4)))
    elif how == "h":
        d["h"] = str(F(d["h"]) * (1 - F(1, 10**9)))
    elif how == "weight":
        adj = d["graph_set"]["graphs"][g]["adjacency"]
        i, jj = next((i, jj) for i, row in enumerate(adj) for jj, x in enumerate(row)
                     if x != "0")
        adj[i][jj] = str(F(adj[i][jj]) + F(1, 10**6))
    elif how == "mode-label":
        d["coefficients"]["G9"] = d["coefficients"].pop(g)
    elif how == "swapped-modes":
        d["coefficients"]["G1"], d["coefficients"]["G2"] = \
            d["coefficients"]["G2"], d["coefficients"]["G1"]
    elif how == "drop-vertex":
        d["vertices"].pop()
    elif how == "drop-row":
        rows.pop()
    elif how == "drop-mode":
        d["coefficients"].pop(g)
    elif how == "drop-term":
        rows[j].pop()
    return d


TAMPER = {"vertex-real": "!=", "vertex-imaginary": "!=", "conjugate-vertex": "!=",
          "coefficient": "!=", "index": "twice", "index-range": "not one of",
          "lambda>=1": "not in [0, 1)", "lambda-below-sums": "> lambda", "h": "!=",
          "weight": "!=", "mode-label": "unknown graph", "swapped-modes": "!=",
          "drop-vertex": "coefficient rows", "drop-row": "coefficient rows",
          "drop-mode": "no coefficients for graph", "drop-term": "!="}


@pytest.mark.parametrize("how", list(TAMPER))
def test_tampering_fails_with_a_reason(limit, how):
    """Every part of the file matters: each change fails lmicons' check with its reason, and
    the independent oracle rejects it too."""
    d = json.loads(json.dumps(limit[1].certificate.to_dict()))
    assert ComplexPolytopeCertificate.from_dict(copy.deepcopy(d)).check().valid
    e = _tampered(d, how)
    r = ComplexPolytopeCertificate.from_dict(e).check()
    assert not r.valid and TAMPER[how] in r.reason, r.reason
    assert not fraction_complex_polytope_oracle(e)


def _weighted_ring3():
    # 1 listens to 3 (weight 2), 2 to 1, 3 to 2: Lrat = [[2, 1], [-1, 2]], eigenvector (1, i)
    return lmicons.GraphSet.from_adjacency([[[0, 0, 2], [1, 0, 0], [0, 1, 0]]], names=["R"],
                                           name="ring-3-weighted")


def test_the_vertices_must_span_c_n():
    """A single vertex v = (1, i) with A v = (-i/2) v at h = 1/2: every identity holds and
    Re v, Im v span R^2, but v spans one complex line, which holds no real vector but 0 (the
    gauge is infinite on R^2): rejected. With conj(v) added the same claim passes."""
    gs = _weighted_ring3()
    one, i, mi = (F(1), F(0)), (F(0), F(1)), (F(0), F(-1))
    thin = ComplexPolytopeCertificate(gs, F(1, 2), F(1, 2), ((one, i),),
                                      (("R", (((0, (F(0), F(-1, 2))),),)),))
    r = thin.check()
    assert not r.valid and "complex subspace of dimension 1" in r.reason
    full = ComplexPolytopeCertificate(gs, F(1, 2), F(1, 2), ((one, i), (one, mi)),
                                      (("R", (((0, (F(0), F(-1, 2))),),
                                              ((1, (F(0), F(1, 2))),))),))
    assert full.check().valid
    assert fraction_complex_polytope_oracle(json.loads(json.dumps(full.to_dict())))
    assert not fraction_complex_polytope_oracle(json.loads(json.dumps(thin.to_dict())))


def test_a_malformed_entry_is_named():
    d = _weighted_ring3()
    one, i, mi = (F(1), F(0)), (F(0), F(1)), (F(0), F(-1))
    cert = ComplexPolytopeCertificate(d, F(1, 2), F(1, 2), ((one, i), (one, mi)),
                                      (("R", (((0, (F(0), F(-1, 2))),),
                                              ((1, (F(0), F(1, 2))),))),))
    for path, value, what in ((("vertices", 1, 0), 0.5, "vertices[2][1]"),
                              (("coefficients", "R", 0, 0, 1), "1/2+xi", "coefficients[R][1][1]"),
                              (("coefficients", "R", 0, 0), [1], "coefficients[R][1][1]")):
        e = json.loads(json.dumps(cert.to_dict()))
        x = e
        for key in path[:-1]:
            x = x[key]
        x[path[-1]] = value
        with pytest.raises(CertificateError, match=what.replace("[", r"\[")):
            ComplexPolytopeCertificate.from_dict(e, source="c.json")


# ---------------------------------------------------------------------------- the pieces
@given(st.fractions(max_denominator=10**6), st.fractions(max_denominator=10**6))
def test_gauss_text_and_modulus_bound(a, b):
    """gauss_str / parse_gauss round-trip; the modulus bound is above |z| (u^2 >= a^2 + b^2)
    and within 1e-18 relative of it."""
    assert parse_gauss(gauss_str((a, b)), "z", "t") == (a, b)
    u = modulus_upper(a, b)
    assert u * u >= a * a + b * b
    assert float(u) <= abs(complex(float(a), float(b))) * (1 + 1e-15) + 1e-300


def test_socp_engine_against_cvxpy():
    """ComplexAbscoNorm's gauge (active set, stored duals) equals cvxpy's on random complex
    vertices; its lower bounds never exceed it; a point outside the span is infinite; the
    excluded vertices are not used."""
    rng = np.random.default_rng(3)
    N, M = 4, 14
    V = rng.standard_normal((N, M)) + 1j * rng.standard_normal((N, M))
    P = ComplexAbscoNorm(N)
    for j in range(M):
        P.add(V[:, j])
    for _ in range(6):
        w = rng.standard_normal(N) + 1j * rng.standard_normal(N)
        ref = _cvx_gauge(V, w)
        m = P.norm(w)
        assert abs(m.value - ref) <= 1e-7 * ref
        assert np.allclose(V[:, m.cols] @ m.coef, w, atol=1e-8)
        assert float(P.lower(w[:, None])[0]) <= ref * (1 + 1e-8)
    ex = np.zeros(M, dtype=bool)
    ex[:5] = True
    w = V[:, 0] + 0.1 * V[:, 7]
    m = P.norm(w, exclude=ex)
    assert not set(m.cols.tolist()) & set(range(5))
    assert abs(m.value - _cvx_gauge(V[:, 5:], w)) <= 1e-7 * m.value
    Q = ComplexAbscoNorm(3)
    Q.add(np.array([1.0, 1j, 0.0]))
    assert Q.norm(np.array([0.0, 0.0, 1.0])).value == np.inf


def test_agents_with_dynamics_use_the_same_kind():
    """Double integrators on a directed ring (F_s = Lrat_s (x) BK - I (x) A, dimension
    gs.dim = 2 (n - 1)): the complex certificate is built and checked in that reduced space,
    and the Fraction oracle (which knows only single integrators) is not needed: numpy's
    spectral radius of the DT map at h bounds lambda from below."""
    ring = lmicons.GraphSet.from_adjacency([[[0, 0, 1], [1, 0, 0], [0, 1, 0]]], names=["R"])
    gs = ring.with_agent(lmicons.Agent.double_integrator(1, 2))
    h = F(1, 4)
    a = build_polytope(gs, h, [("DT", "R")])
    cert = a.certificate
    assert cert is not None and cert.check().valid and len(cert.vertices[0]) == gs.dim == 4
    A = np.eye(gs.dim) - float(h) * np.array(rational_reduced(gs)[0].tolist(), dtype=float)
    ev = np.linalg.eigvals(A)
    assert abs(ev).max() < float(cert.lam) < 1 and abs(ev[np.argmax(abs(ev))].imag) > 1e-6


@st.composite
def ring_and_tree(draw):
    """A weighted directed ring (weights 1-3: complex eigenvalues) and a random tree rooted at
    agent 1 with weak weights (1/4, 1/2): the ring is usually the mode behind h_nec."""
    n = draw(st.integers(3, 5))
    w = draw(st.lists(st.sampled_from([1, 2, 3]), min_size=n, max_size=n))
    ring = [[F(w[i]) if j == (i - 1) % n else F(0) for j in range(n)] for i in range(n)]
    tree = [[F(0)] * n for _ in range(n)]
    for i in range(1, n):
        tree[i][draw(st.integers(0, i - 1))] = draw(st.sampled_from([F(1, 4), F(1, 2)]))
    return lmicons.GraphSet.from_adjacency([ring, tree], names=["ring", "tree"])


@settings(max_examples=8, deadline=None)
@given(ring_and_tree())
def test_random_sets_with_a_complex_critical_mode(gs):
    """Random ring-and-tree sets: where the mode behind h_nec fails through a complex pair, a
    certificate grown from that mode at 0.98 h_nec (when the growth closes: most do) passes
    the Fraction-only oracle from its file, numpy sees every DT product of up to 6 steps
    converge at its h, and the mode alone diverges just above h_nec (lmicons' cycle check)."""
    b = lmicons.analytic_bounds(gs)
    g = b.h_nec_graph
    A = _maps(gs, b.h_nec)[gs.graph_names.index(g)]
    ev = np.linalg.eigvals(A)
    lead = ev[np.argmax(abs(ev))]
    if abs(lead.imag) < 1e-6:
        return                                              # a real critical eigenvalue
    h = F(b.h_nec * 0.98).limit_denominator(10**6)
    a = build_polytope(gs, h, [("DT", g)], max_vertices=200, max_lps=2000)
    if a.certificate is None:
        return                                              # the other mode matters
    assert isinstance(a.certificate, ComplexPolytopeCertificate)
    assert fraction_complex_polytope_oracle(json.loads(json.dumps(a.certificate.to_dict())))
    assert switching_products_spectral_radius(gs.laplacians, float(h), 6) < 1
    above = F(b.h_nec * (1 + 1e-9)).limit_denominator(10**12)
    assert lmicons.check_cycle(gs, above, [("DT", g)]).valid
