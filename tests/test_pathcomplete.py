"""Path-complete (multiple quadratic) Lyapunov certificates: the graph, the exact check, the
file, tampering, and the searches (Clarabel and first order)."""

from __future__ import annotations

import copy
import itertools
import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from conftest import (
    SDP_EXAMPLES,
    as_fractions,
    graph_set_specs,
    h_nec_oracle,
    is_pd_sylvester,
    laplacian_exact,
    lrat_exact,
    mat_mul,
    rate_limits_oracle,
    switching_products_spectral_radius,
    transpose,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons.model.subspace import orthonormal_reduced
from lmicons.proofs.pathcomplete import (
    LabelledGraph,
    PathCompleteCertificate,
    de_bruijn,
    lift_certificate,
    path_completeness,
    verify_path_complete,
)
from lmicons.search.pathcomplete import (
    certify_path_complete,
    max_h_path_complete,
    min_kappa_path_complete,
)
from lmicons.solvers.firstorder import FirstOrderCQLF, _Smoother
from lmicons.solvers.pcfirstorder import FirstOrderPathComplete
from lmicons.solvers.pclmi import PathCompleteProblem

#: h_fals of directed-switching-pair: the checked counterexample in proofs/
PAIR_FALS = Fraction(806117282263, 10**12)
ROOT = Path(__file__).resolve().parent.parent


# ---------------------------------------------------------------------------- oracles
def independent_check_pc(d: dict) -> bool:
    """Re-prove a path-complete certificate *file* with Fractions only (no lmicons): the
    structure (every node has an out-edge for every graph name), every piece and every edge
    matrix by Sylvester's criterion."""
    graphs = d["graph_set"]["graphs"]
    names = list(graphs)
    h, kappa = Fraction(d["h"]), Fraction(d["kappa"])
    V = len(d["graph"]["nodes"])
    edges = d["graph"]["edges"]
    if any(not any(e[0] == u and e[2] == s for e in edges) for u in range(V) for s in names):
        return False
    pieces = [as_fractions(P) for P in d["pieces"]]
    if not all(is_pd_sylvester(P) for P in pieces):
        return False
    k = len(pieces[0])
    maps = {}
    for s, g in graphs.items():
        Lr = lrat_exact(laplacian_exact(as_fractions(g["adjacency"])))
        maps[s] = [[(Fraction(1) if i == j else Fraction(0)) - h * Lr[i][j] for j in range(k)]
                   for i in range(k)]
    for u, v, s in edges:
        A = maps[s]
        AtPA = mat_mul(mat_mul(transpose(A), pieces[v]), A)
        E = [[kappa * pieces[u][i][j] - AtPA[i][j] for j in range(k)] for i in range(k)]
        if not is_pd_sylvester(E):
            return False
    return True


def words_have_paths(nodes: int, edges, labels, max_len: int) -> bool:
    """Brute force: every word of length <= max_len labels some path (depth-first over
    paths, no subset construction)."""
    out = {(u, s): [v for (a, v, t) in edges if a == u and t == s]
           for u in range(nodes) for s in labels}

    def follows(u: int, word) -> bool:
        if not word:
            return True
        return any(follows(v, word[1:]) for v in out[(u, word[0])])

    return all(any(follows(u, w) for u in range(nodes))
               for L in range(1, max_len + 1) for w in itertools.product(labels, repeat=L))


def word_has_path(u: int, edges, word) -> bool:
    if not word:
        return True
    return any(word_has_path(v, edges, word[1:]) for (a, v, s) in edges
               if a == u and s == word[0])


def float_pieces(cert: PathCompleteCertificate) -> list[np.ndarray]:
    return [np.array([[float(v) for v in r] for r in P]) for P in cert.pieces]


def float_maps(cert: PathCompleteCertificate, h: float | None = None) -> dict[str, np.ndarray]:
    gs = cert.graph_set
    h = float(cert.h) if h is None else h
    out = {}
    for s, A in zip(gs.graph_names, gs.adjacency, strict=True):
        Lr = np.array([[float(v) for v in r] for r in lrat_exact(laplacian_exact(A))])
        out[s] = np.eye(gs.n - 1) - h * Lr
    return out


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def pair():
    return lmicons.GraphSet.example("directed-switching-pair")


@pytest.fixture(scope="module")
def ladder(pair):
    """CQLF, then orders 1, 2, 3 of directed-switching-pair, each started from the last."""
    cqlf = lmicons.max_certified_h(pair, degree=2, falsify=False)
    out = {0: cqlf}
    start, lo = cqlf.certificate, cqlf.h_lo
    for k in (1, 2, 3):
        r = max_h_path_complete(pair, k, lo, float(PAIR_FALS), start=start)
        out[k] = r
        start, lo = r.certificate, r.h_lo
    return out


@pytest.fixture(scope="module")
def cert2(ladder) -> PathCompleteCertificate:
    return ladder[2].certificate


# ---------------------------------------------------------------------------- the graph
@pytest.mark.parametrize("m,k", [(1, 2), (2, 0), (2, 1), (2, 3), (3, 2)])
def test_de_bruijn_graph(m, k):
    """m^k nodes (all words), m^(k+1) edges; each node has one edge per mode, to its shift."""
    names = [f"G{i}" for i in range(m)]
    g = de_bruijn(names, k)
    assert g.order == k
    assert sorted(g.nodes) == sorted(itertools.product(names, repeat=k))
    assert len(g.edges) == m ** (k + 1)
    for u, w in enumerate(g.nodes):
        outs = [(v, s) for (a, v, s) in g.edges if a == u]
        assert sorted(s for _, s in outs) == sorted(names)
        for v, s in outs:
            assert g.nodes[v] == (w + (s,))[1:]
    assert path_completeness(g, names)[0]


@settings(max_examples=60)
@given(st.integers(1, 3), st.data())
def test_path_completeness_matches_brute_force(V, data):
    """The subset construction agrees with brute force over every word of length <= 2^V
    (a shortest word with no path is no longer than the number of subsets)."""
    labels = ["a", "b"]
    all_edges = [(u, v, s) for u in range(V) for v in range(V) for s in labels]
    edges = data.draw(st.lists(st.sampled_from(all_edges), unique=True, max_size=len(all_edges)))
    g = LabelledGraph(tuple((str(u),) for u in range(V)), tuple(edges))
    ok, why = path_completeness(g, labels)
    assert ok == words_have_paths(V, edges, labels, 2 ** V)
    if not ok:   # the word named in the reason labels no path
        word = why.split("'")[1].split()
        assert 1 <= len(word) <= 2 ** V
        assert not any(word_has_path(u, edges, word) for u in range(V))


def test_path_complete_but_not_deterministic():
    """A path-complete graph in which no node has every label (node 0 only 'a', node 1
    only 'b') is proved path-complete by the exact test; a graph missing a word is not."""
    edges = ((0, 0, "a"), (0, 1, "a"), (1, 1, "b"), (1, 0, "b"))
    g = LabelledGraph((("x",), ("y",)), edges)
    ok, why = path_completeness(g, ["a", "b"])
    assert ok and "subset construction" in why
    assert words_have_paths(2, edges, ["a", "b"], 6)
    edges2 = ((0, 0, "a"), (1, 0, "b"))
    ok2, why2 = path_completeness(LabelledGraph(g.nodes, edges2), ["a", "b"])
    word = why2.split("'")[1].split()
    assert not ok2 and len(word) == 2
    assert not any(word_has_path(u, edges2, word) for u in range(2))


def test_lift_is_exact_and_keeps_h(ladder, pair):
    """Lifting a CQLF and an order-1 certificate by copying pieces gives valid certificates
    of higher order at the same h (the ladder never goes down)."""
    cqlf = ladder[0].certificate
    for k in (0, 1, 3):
        up = lift_certificate(cqlf, k)
        assert up.order == k and up.h == cqlf.h and len(up.pieces) == 2 ** k
        assert all(P == cqlf.P for P in up.pieces)
        assert up.check().valid
    c1 = ladder[1].certificate
    up = lift_certificate(c1, 3)
    for w, P in zip(up.graph.nodes, up.pieces, strict=True):
        assert c1.pieces[c1.graph.nodes.index(w[-1:])] == P
    assert up.check().valid and independent_check_pc(up.to_dict())
    with pytest.raises(ValueError, match="cannot lift"):
        lift_certificate(up, 2)


# ---------------------------------------------------------------------------- the file
def test_round_trip_and_independent_check(cert2, tmp_path):
    p = cert2.save(tmp_path / "pc.json")
    d = json.loads(p.read_text())
    assert d["format"] == "lmicons-pathcomplete-certificate/1"
    assert d["graph"]["order"] == 2 and len(d["pieces"]) == 4 and len(d["graph"]["edges"]) == 8
    assert all(isinstance(v, str) for P in d["pieces"] for row in P for v in row)
    assert isinstance(d["h"], str) and isinstance(d["kappa"], str)
    back = lmicons.load_certificate(p)
    assert isinstance(back, PathCompleteCertificate)
    assert back.pieces == cert2.pieces and back.h == cert2.h and back.kappa == cert2.kappa
    assert back.graph == cert2.graph and back.graph_set == cert2.graph_set
    assert back.check().valid and lmicons.check(str(p)).valid
    assert independent_check_pc(d)
    assert "every h' in (0," in back.claim and "no CT rate" not in back.claim
    assert back.rho_c == 0


def test_cli_check(cert2, tmp_path):
    p = cert2.save(tmp_path / "pc.json")
    run = subprocess.run([sys.executable, "-m", "lmicons", "check", str(p)], cwd=ROOT,
                         capture_output=True, text=True, env={"PYTHONPATH": str(ROOT),
                                                              "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.startswith("VALID:") and "every h' in (0," in run.stdout


def _tampered(d: dict, what: str) -> dict:
    d = copy.deepcopy(d)
    if what == "piece":
        P = d["pieces"][1]
        P[0][0] = str(Fraction(P[0][0]) * Fraction(99, 100))
    elif what == "piece-offdiagonal":
        P = d["pieces"][2]
        x = Fraction(P[0][1]) + Fraction(1, 10) * Fraction(P[0][0])
        P[0][1] = P[1][0] = str(x)
    elif what == "asymmetric":
        d["pieces"][0][0][1] = str(Fraction(d["pieces"][0][0][1]) + Fraction(1, 10**9))
    elif what == "h":
        d["h"] = str(Fraction(d["h"]) * Fraction(1001, 1000))
    elif what == "kappa":
        d["kappa"] = "99/100"
    elif what == "weight":
        g = d["graph_set"]["graphs"]["G1"]["adjacency"]
        i, j = next((i, j) for i in range(len(g)) for j in range(len(g)) if g[i][j] != "0")
        g[i][j] = str(Fraction(g[i][j]) * Fraction(11, 10))
    elif what == "drop-edge":
        d["graph"]["edges"].pop(3)
    elif what == "drop-edge-undeclared":
        d["graph"]["edges"].pop(3)
        d["graph"]["order"] = None
    elif what == "endpoint":
        e = d["graph"]["edges"][0]
        e[1] = (e[1] + 1) % len(d["graph"]["nodes"])
    elif what == "label":
        e = d["graph"]["edges"][0]
        e[2] = "G2" if e[2] == "G1" else "G1"
    elif what == "label-undeclared":
        e = d["graph"]["edges"][0]
        e[2] = "G2" if e[2] == "G1" else "G1"
        d["graph"]["order"] = None
    elif what == "unknown-label":
        d["graph"]["edges"][0][2] = "G9"
        d["graph"]["order"] = None
    elif what == "node-index":
        d["graph"]["edges"][0][1] = 17
    elif what == "order":
        d["graph"]["order"] = 1
    elif what == "drop-piece":
        d["pieces"].pop()
    else:  # pragma: no cover
        raise AssertionError(what)
    return d


@pytest.mark.parametrize("what,reason", [
    ("piece", "not positive definite"),
    ("piece-offdiagonal", "not positive definite"),
    ("asymmetric", "not symmetric"),
    ("h", "not positive definite"),
    ("kappa", "not positive definite"),
    ("weight", "not positive definite"),
    ("drop-edge", "not path-complete"),
    ("drop-edge-undeclared", "not path-complete"),
    ("endpoint", "De Bruijn"),
    ("label", "not path-complete"),
    ("label-undeclared", "not path-complete"),
    ("unknown-label", "not a graph of the set"),
    ("node-index", "out of range"),
    ("order", "De Bruijn order 1"),
    ("drop-piece", "pieces for"),
])
def test_tampering_fails(cert2, tmp_path, what, reason):
    """Changing any part of the file makes the check fail, with a reason naming what."""
    d = _tampered(cert2.to_dict(), what)
    p = tmp_path / f"{what}.json"
    p.write_text(json.dumps(d))
    res = lmicons.check(p)
    assert not res.valid
    assert reason in res.reason, res.reason
    if what in ("piece", "h", "kappa", "weight"):
        assert not independent_check_pc(d)


def test_tampered_endpoint_without_declared_order(cert2):
    """With no De Bruijn order declared, a moved endpoint is judged by its LMI: the move
    that a float eigenvalue check says breaks the edge fails the exact check on that edge."""
    P = float_pieces(cert2)
    maps = float_maps(cert2)
    g = cert2.graph
    worst = None
    for i, (u, v, s) in enumerate(g.edges):
        for v2 in range(len(g.nodes)):
            if v2 == v:
                continue
            lam = float(np.linalg.eigvalsh(P[u] - maps[s].T @ P[v2] @ maps[s])[0])
            if worst is None or lam < worst[0]:
                worst = (lam, i, v2)
    assert worst is not None and worst[0] < 0
    _, i, v2 = worst
    u, v, s = g.edges[i]
    edges = list(g.edges)
    edges[i] = (u, v2, s)
    moved = LabelledGraph(g.nodes, tuple(edges), None)
    res = verify_path_complete(cert2.graph_set, cert2.h, cert2.kappa, moved, cert2.pieces)
    assert not res.valid and moved.edge_name(edges[i]) in res.reason


def test_not_path_complete_rejected_although_lmis_hold(ladder, pair):
    """One node with a self-loop for G1 only: its LMIs hold (the CQLF), the graph is not
    path-complete (the word G2 labels no path), so the check fails."""
    P = ladder[0].certificate.P
    g = LabelledGraph(((),), ((0, 0, "G1"),))
    res = verify_path_complete(pair, ladder[0].certificate.h, Fraction(1), g, [P])
    assert not res.valid and "'G2' labels no path" in res.reason
    full = LabelledGraph(((),), ((0, 0, "G1"), (0, 0, "G2")))
    assert verify_path_complete(pair, ladder[0].certificate.h, Fraction(1), full, [P]).valid


def test_malformed_files(cert2, tmp_path):
    d = cert2.to_dict()
    for mutate, msg in [(lambda x: x.pop("pieces"), "missing"),
                        (lambda x: x["graph"].__setitem__("edges", [[0, 1]]), "graph.edges"),
                        (lambda x: x.__setitem__("h", 0.5), "exact rational"),
                        (lambda x: x["pieces"][0].pop(), "pieces[0]")]:
        bad = copy.deepcopy(d)
        mutate(bad)
        p = tmp_path / "bad.json"
        p.write_text(json.dumps(bad))
        res = lmicons.check(p)
        assert not res.valid and msg in res.reason, res.reason


# ---------------------------------------------------------------------------- searches
def test_order_zero_is_the_cqlf(ladder, pair):
    """Order 0 (one node, a self-loop per mode) reaches the CQLF limit within rtol."""
    cqlf = ladder[0]
    r = max_h_path_complete(pair, 0, 0.0, cqlf.h_nec, rtol=1e-4, max_solves=24)
    assert r.certified and r.certificate.check().valid
    assert abs(r.h_lo - cqlf.h_lo) <= 2e-4 * cqlf.h_lo
    # and no order-0 certificate above the CQLF's proved upper end
    assert r.h_lo <= cqlf.h_hi_proved


def test_ladder_goes_up_and_stays_below_the_counterexample(ladder):
    """Each order certifies at least the one below; known values of the pair: the CQLF
    leaves 6.9%, order 3 about 1.5% below h_fals; nothing reaches the counterexample."""
    hs = [ladder[0].h_lo] + [ladder[k].h_lo for k in (1, 2, 3)]
    assert all(b >= a for a, b in zip(hs, hs[1:], strict=False))
    assert hs[1] > hs[0] * 1.03 and hs[3] > hs[1]
    for k in (1, 2, 3):
        c = ladder[k].certificate
        assert c.order == k and c.check().valid
        assert c.h < PAIR_FALS
        assert ladder[k].solves <= 16


@pytest.mark.parametrize("k", [1, 3])
def test_certified_h_has_stable_dt_products(ladder, k):
    """Every DT product of length <= 8 (all words, numpy) at the certified h and at t h
    (t = 0.5, 0.9) has spectral radius < 1 (the JSR claim and the interval claim)."""
    c = ladder[k].certificate
    Ls = c.graph_set.laplacians
    for t in (1.0, 0.9, 0.5):
        assert switching_products_spectral_radius(Ls, t * float(c.h), 8) < 1.0


def test_no_counterexample_at_the_certified_h(ladder, pair):
    """The cycle search at the certified h of order 3 finds nothing to disprove it, while it
    does disprove h_fals (the other side of the bracket)."""
    h = ladder[3].certificate.h
    r = lmicons.find_counterexample(pair, h, max_length=12, max_products=20000)
    assert r.verdict is not lmicons.Verdict.DISPROVED
    assert lmicons.find_counterexample(pair, PAIR_FALS, max_length=14).verdict \
        is lmicons.Verdict.DISPROVED


def test_start_is_never_lost(ladder, pair):
    """A rung with no budget returns the lifted start: never less than the rung below."""
    r = max_h_path_complete(pair, 2, ladder[1].h_lo, float(PAIR_FALS),
                            start=ladder[1].certificate, max_solves=0)
    assert r.certified and r.certificate.h >= ladder[1].certificate.h
    assert r.certificate.order == 2 and r.certificate.check().valid
    with pytest.raises(lmicons.ArgumentError, match="cannot start"):
        max_h_path_complete(pair, 1, 0.0, 1.0, start=ladder[2].certificate)


def test_certify_path_complete(ladder, pair):
    h3 = ladder[3].certificate.h
    r = certify_path_complete(pair, "0.78", 1)                 # CQLF: 0.7507, order 1: 0.7829
    assert r.certified and r.certificate.h == Fraction(78, 100) and r.certificate.check()
    assert r.certificate.order == 1
    no = certify_path_complete(pair, h3 * Fraction(1001, 1000), 1, max_solves=8)
    assert not no.certified
    assert "no certificate" in no.reason or "failed" in no.reason
    assert certify_path_complete(pair, "0.6", 2, start=ladder[0].certificate).solves == 0


def test_rates_kappa(example):
    """Path-3 (undirected) at h = 0.6: the best DT factor is 0.64 (closed form); the
    certified kappa is within 1e-3 above it, and a kappa claim below it is not certified."""
    gs = example("path-3")
    r = min_kappa_path_complete(gs, "0.6", 1)
    _, kap = rate_limits_oracle(gs.laplacians, 0.6)
    assert r.certified and kap <= r.kappa <= kap * (1 + 1e-3)
    assert r.certificate.check().valid and "no CT rate is claimed" in r.certificate.claim
    assert not certify_path_complete(gs, "0.6", 1, kappa="0.6").certified
    assert certify_path_complete(gs, "0.6", 1, kappa="0.65").certified


def test_kappa_bounds_the_jsr(pair):
    """At h = 0.7 on the pair: sqrt(kappa) bounds every DT product's spectral radius per step
    (brute force, length <= 8), and order 2 certifies a factor at least as good as order 0."""
    r0 = min_kappa_path_complete(pair, "0.7", 0)
    r2 = min_kappa_path_complete(pair, "0.7", 2, start=r0.certificate)
    assert r0.certified and r2.certified and r2.kappa <= r0.kappa * (1 + 1e-9)
    maps = float_maps(r2.certificate, 0.7)
    worst = 0.0
    for L in range(1, 9):
        for w in itertools.product(list(maps), repeat=L):
            M = np.eye(pair.n - 1)
            for s in w:
                M = maps[s] @ M
            worst = max(worst, float(np.max(np.abs(np.linalg.eigvals(M)))) ** (1.0 / L))
    assert worst <= r2.kappa ** 0.5


@settings(max_examples=min(SDP_EXAMPLES, 8))
@given(graph_set_specs(min_n=3, max_n=5, max_m=3).filter(lambda s: len(s.mats) >= 2))
def test_random_sets_order_one(spec):
    """Random small directed sets: the order-1 h re-checks, is below h_nec, and its DT
    products (length <= 6) at h and h / 2 converge."""
    gs = spec.graph_set()
    nec = h_nec_oracle(spec.laplacians())
    r = max_h_path_complete(gs, 1, 0.0, nec, rtol=1e-3, max_solves=8)
    if not r.certified:
        return
    c = r.certificate
    assert c.check().valid and float(c.h) < nec
    for t in (1.0, 0.5):
        assert switching_products_spectral_radius(spec.laplacians(), t * float(c.h), 6) < 1


# ---------------------------------------------------------------------------- first order
def _num_edges(gs, k):
    g = de_bruijn(gs.graph_names, k)
    idx = {s: i for i, s in enumerate(gs.graph_names)}
    return g, [(u, v, idx[s]) for u, v, s in g.edges]


def test_first_order_order_zero_is_the_cqlf_solver(pair):
    """At order 0 the first-order path-complete solver runs the CQLF's ascent on the same
    blocks: the same margin and P as FirstOrderCQLF."""
    lb = orthonormal_reduced(pair)
    g, E = _num_edges(pair, 0)
    a = FirstOrderCQLF(lb, ct=False, dt=True).solve(h=0.7)
    b = FirstOrderPathComplete(lb, 1, E).solve(h=0.7)
    assert a.margin > 0 and abs(a.margin - b.margin) <= 1e-9 * abs(a.margin)
    assert np.allclose(a.P, b.P[0], atol=1e-9)


def test_first_order_blocks_and_gradient(pair):
    """The first-order blocks equal the cvxpy model's numeric blocks, and the gradient of the
    smoothed margin matches central finite differences (every edge adds to two pieces)."""
    lb = orthonormal_reduced(pair)
    g, E = _num_edges(pair, 2)
    rng = np.random.default_rng(3)
    Ps = []
    for _ in g.nodes:
        X = rng.standard_normal((4, 4))
        Ps.append(X @ X.T + 4 * np.eye(4))
    Ps = np.stack(Ps)
    fo = FirstOrderPathComplete(lb, len(g.nodes), E)
    ip = PathCompleteProblem(lb, len(g.nodes), E)
    for A, B in zip(fo.blocks(Ps, h=0.7), ip.blocks(Ps, h=0.7), strict=True):
        assert np.allclose(A, B, atol=1e-12)
    blocks = fo._pc_blocks(fo._pc_levels(0.7, 1.0), 1.0, Ps * 1.1, {"h": 1.0}, False)
    fo._smoother = _Smoother(len(blocks), 4)
    mu = 0.05
    _, _, grad, _ = fo._evaluate(blocks, Ps, mu)
    D = rng.standard_normal(Ps.shape)
    D = D + np.swapaxes(D, 1, 2)
    eps = 1e-6
    up = fo._evaluate(blocks, Ps + eps * D, mu)[1]
    down = fo._evaluate(blocks, Ps - eps * D, mu)[1]
    assert abs((up - down) / (2 * eps) - float(np.vdot(grad, D))) <= 1e-5 * (
        1 + abs(float(np.vdot(grad, D))))


def test_first_order_search(ladder, pair):
    """The first-order rung certifies exactly, above the lifted CQLF, and below the level
    Clarabel claims no certificate of that order exists above."""
    r = max_h_path_complete(pair, 1, ladder[0].h_lo, float(PAIR_FALS), solver="first-order",
                            start=ladder[0].certificate, max_solves=10)
    assert r.certified and r.certificate.check().valid and r.iterations > 0
    assert r.h_lo > ladder[0].h_lo
    assert r.h_lo <= (ladder[1].h_hi or ladder[1].h_lo) * (1 + 1e-6)


def test_rates_path_complete_lowers_kappa_and_it_holds_on_every_product():
    """max_decay_rate(method="path-complete"): the DT factor is at most the CQLF's, its
    certificate re-checks, and every DT product of t <= 8 steps at h has spectral radius at
    most kappa^(t/2) (numpy brute force: what a DT factor per step claims); rho_c is the
    CQLF's (a path-complete certificate claims no CT rate)."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    h = Fraction(7, 10)
    a = lmicons.max_decay_rate(gs, h)
    b = lmicons.max_decay_rate(gs, h, method="path-complete", order=2)
    assert b.kappa <= a.kappa and b.rho_c == a.rho_c
    kc = b.kappa_certificate
    assert kc.check().valid and kc.h == h and kc.kappa <= Fraction(a.kappa)
    n = gs.n
    Q = np.linalg.svd(np.ones((1, n)))[2][1:]
    maps = [Q @ (np.eye(n) - float(h) * L) @ Q.T for L in gs.laplacians]
    kap = float(kc.kappa)
    for t in range(1, 9):
        for word in itertools.product(range(len(maps)), repeat=t):
            T = np.eye(n - 1)
            for s in word:
                T = maps[s] @ T
            assert max(abs(np.linalg.eigvals(T))) <= kap ** (t / 2) * (1 + 1e-9)
