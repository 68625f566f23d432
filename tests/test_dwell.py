"""Switching with dwell times: the model, the switch graphs, the exact / ball-arithmetic check,
the file and its tampering, the searches, the counterexamples, and the consistency with
arbitrary switching (K = 1)."""

from __future__ import annotations

import copy
import itertools
import json
from fractions import Fraction

import flint
import numpy as np
import pytest
import scipy.linalg
from conftest import (
    as_fractions,
    disagreement_basis,
    graph_set_specs,
    is_pd_sylvester,
    laplacian_exact,
    lrat_exact,
    mat_mul,
    transpose,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons.errors import ArgumentError
from lmicons.model.dwell import (
    Dwell,
    as_dwell,
    cycle_dwell_violation,
    dwell_graph,
    runs_of,
    schedule_dwell_violation,
)
from lmicons.proofs.dwell import DWELL_FORMAT, DwellCertificate, from_cqlf, from_path_complete
from lmicons.proofs.dwellcheck import ball_positive_definite, interval_positive, verify_dwell
from lmicons.proofs.exact import fmpq_matrix

PAIR = "directed-switching-pair"


# ---------------------------------------------------------------------------- oracles
def expected_edges(names, d: dict, variant: str):
    """The switch graph written out independently of lmicons (the proof's construction):
    returns (nodes, edges as (u, v, map tuple), flows)."""
    K, tau = d["K"], Fraction(d["tau"])
    nodes = [["DT", g] for g in names]
    if variant == "runs":
        nodes += [["CT", g] for g in names]
    if variant == "memory":
        nodes += [["CT*", g] for g in names]
    idx = {tuple(w): i for i, w in enumerate(nodes)}
    edges, flows = set(), set()
    for r in names:
        v = idx[("DT", r)]
        for u in range(len(nodes)):
            if u == v:
                edges.add((u, v, ("A", r, 1)))
            else:
                edges.add((u, v, ("A", r, K)))
    if K == 1:
        edges = {(u, v, ("A", M[1], 1)) for u, v, M in edges}
    if variant == "runs":
        for r in names:
            c = idx[("CT", r)]
            edges |= {(u, c, ("E", r, tau)) for u in range(len(nodes)) if u != c}
            flows.add((c, r))
    if variant == "memory":
        for u in names:
            c = idx[("CT*", u)]
            edges.add((idx[("DT", u)], c, ("I",)))
            flows |= {(c, s) for s in names}
    return nodes, edges, flows


def independent_check_dwell(d: dict) -> bool:
    """Re-check a dwell certificate *file* without lmicons: the recorded graph is the proof's
    construction, DT and identity edges and flows by Fractions (Sylvester), CT edges in
    floating point (scipy's expm, smallest eigenvalue > 1e-9 relative)."""
    graphs = d["graph_set"]["graphs"]
    names = list(graphs)
    h = Fraction(d["h"])
    nodes, edges, flows = expected_edges(names, d["dwell"], d["variant"])
    rec = d["graph"]
    got = set()
    for e in rec["edges"]:
        M = ("A", e[3], e[4]) if e[2] == "A" else ("E", e[3], Fraction(e[4])) \
            if e[2] == "E" else ("I",)
        got.add((e[0], e[1], M))
    if rec["nodes"] != nodes or got != edges or {tuple(f) for f in rec["flows"]} != flows:
        return False
    pieces = [as_fractions(P) for P in d["pieces"]]
    if not all(is_pd_sylvester(P) for P in pieces):
        return False
    k = len(pieces[0])
    eye = [[Fraction(int(i == j)) for j in range(k)] for i in range(k)]
    lr = {s: lrat_exact(laplacian_exact(as_fractions(g["adjacency"]))) for s, g in
          graphs.items()}
    for u, v, M in edges:
        if M[0] == "E":
            E = scipy.linalg.expm(-float(M[2]) * np.array(lr[M[1]], dtype=float))
            X = np.array(pieces[u], float) - E.T @ np.array(pieces[v], float) @ E
            w = np.linalg.eigvalsh(0.5 * (X + X.T))
            if not w[0] > 1e-9 * max(1.0, abs(w[-1])):
                return False
            continue
        if M[0] == "I":
            A = eye
        else:
            A1 = [[eye[i][j] - h * lr[M[1]][i][j] for j in range(k)] for i in range(k)]
            A = eye
            for _ in range(M[2]):
                A = mat_mul(A1, A)
        X = mat_mul(mat_mul(transpose(A), pieces[v]), A)
        if not is_pd_sylvester([[pieces[u][i][j] - X[i][j] for j in range(k)]
                                for i in range(k)]):
            return False
    for u, g in flows:
        L = lr[g]
        X = mat_mul(transpose(L), pieces[u])
        Y = mat_mul(pieces[u], L)
        if not is_pd_sylvester([[X[i][j] + Y[i][j] for j in range(k)] for i in range(k)]):
            return False
    return True


def runs_oracle(steps, cyclic):
    """Runs by itertools.groupby (and one rotation for the cyclic case)."""
    if cyclic and steps:
        key0 = steps[0][:2]
        if all(s[:2] == key0 for s in steps):
            return [(key0[0], key0[1], sum(Fraction(1) if s[0] == "DT" else s[2]
                                           for s in steps))]
        # rotate so that the sequence starts at a change of mode
        i = next(i for i in range(len(steps)) if steps[i][:2] != steps[i - 1][:2])
        steps = steps[i:] + steps[:i]
    out = []
    for key, grp in itertools.groupby(steps, key=lambda s: s[:2]):
        g = list(grp)
        out.append((key[0], key[1], sum(Fraction(1) if s[0] == "DT" else s[2] for s in g)))
    return out


@pytest.fixture(scope="module")
def pair():
    return lmicons.GraphSet.example(PAIR)


@pytest.fixture(scope="module")
def cqlf_pair(pair):
    return lmicons.certify(pair, "0.7", degree=2, falsify=False).certificate


# ---------------------------------------------------------------------------- the model
def test_dwell_parsing():
    assert as_dwell(3) == Dwell(3) == as_dwell("3") == as_dwell({"K": 3})
    assert as_dwell({"K": 2, "tau": "0.1", "ct": True}).tau == Fraction(1, 10)
    assert as_dwell(Dwell(2, ct=False)).ct is False
    for bad in (0, -1, True, "x", {"K": 2, "t": 1}, {"K": 1.5}, 2.5, None, {"tau": "-1"}):
        with pytest.raises(ArgumentError):
            as_dwell(bad)
    assert Dwell(3, 1).covers(Dwell(2, "0.5")) and not Dwell(2, 1).covers(Dwell(3))
    assert Dwell(2, ct=False).covers(Dwell(2, 5)) and not Dwell(2).covers(Dwell(2, ct=False))


steps_st = st.lists(st.one_of(
    st.tuples(st.just("DT"), st.sampled_from(["a", "b"])),
    st.tuples(st.just("CT"), st.sampled_from(["a", "b"]),
              st.fractions(min_value=Fraction(1, 8), max_value=2, max_denominator=8))),
    min_size=1, max_size=12)


@settings(max_examples=150, deadline=None)
@given(steps=steps_st, K=st.integers(1, 4),
       tau=st.fractions(min_value=0, max_value=1, max_denominator=4))
def test_runs_and_violations_match_an_oracle(steps, K, tau):
    for cyclic in (False, True):
        assert sorted(runs_of(steps, cyclic=cyclic)) == sorted(runs_oracle(steps, cyclic))
    d = Dwell(K, tau)
    runs = runs_oracle(steps, True)
    ok = len(runs) == 1 or all((k == "DT" and a >= K) or (k == "CT" and a >= tau)
                               for k, _, a in runs)
    assert (cycle_dwell_violation(steps, d) is None) == ok
    lin = runs_oracle(steps, False)
    ok = all((k == "DT" and a >= K) or (k == "CT" and a >= tau) for k, _, a in lin[:-1])
    assert (schedule_dwell_violation(steps, d) is None) == ok
    if any(s[0] == "CT" for s in steps):
        assert cycle_dwell_violation(steps, Dwell(K, tau, ct=False)) is not None


@pytest.mark.parametrize("dw,variant", [(Dwell(1), "dt"), (Dwell(3, ct=False), "dt"),
                                        (Dwell(2), "memory"), (Dwell(2, "1/10"), "runs"),
                                        (Dwell(4, 2), "memory")])
def test_switch_graph_is_the_proofs_construction(dw, variant):
    names = ["G1", "G2", "G3"]
    g = dwell_graph(names, dw, variant)
    nodes, edges, flows = expected_edges(names, dw.to_dict(), variant)
    assert [list(w) for w in g.nodes] == nodes
    assert set(g.edges) == edges and len(g.edges) == len(edges)
    assert set(g.flows) == flows


def test_variant_must_fit_the_model():
    with pytest.raises(ArgumentError):
        dwell_graph(["a", "b"], Dwell(2), "runs")          # tau = 0: P_a > P_b > P_a
    with pytest.raises(ArgumentError):
        dwell_graph(["a", "b"], Dwell(1), "memory")


# ---------------------------------------------------------------------------- rigorous parts
@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(1, 4), shift=st.floats(-1.0, 1.0),
       rad=st.sampled_from([0.0, 1e-12, 1e-6, 1e-2]))
def test_ball_pd_is_sound(seed, k, shift, rad):
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(k, k))
    S = B @ B.T / k + shift * np.eye(k)
    X = flint.arb_mat([[flint.arb(float(S[i, j]), rad) for j in range(k)] for i in range(k)])
    ok, _ = ball_positive_definite(X)
    w = np.linalg.eigvalsh(S)[0]
    if ok:  # every symmetric matrix within rad entrywise is PD: the centre's margin > rad
        assert w - k * rad > -1e-12
    if w > 2 * k * rad + 1e-9:
        assert ok


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), K=st.integers(1, 4))
def test_interval_positive_is_sound(seed, K):
    rng = np.random.default_rng(seed)
    k = 2
    Lf = rng.integers(-2, 3, size=(k, k)) + 3 * np.eye(k, dtype=int)
    L = fmpq_matrix([[int(v) for v in r] for r in Lf])
    Pu = fmpq_matrix([[3, 0], [0, 3]])
    Pv = fmpq_matrix([[1, 0], [0, 1]])
    hi = Fraction(int(rng.integers(1, 20)), 40)
    lo = hi * Fraction(int(rng.integers(1, 10)), 10)
    if interval_positive(Pu, Pv, L, K, lo, hi):
        for t in np.linspace(float(lo), float(hi), 41):
            A = np.linalg.matrix_power(np.eye(k) - t * Lf, K)
            X = 3 * np.eye(k) - A.T @ A
            assert np.linalg.eigvalsh(X)[0] > -1e-12


# ---------------------------------------------------------------------------- the file
def _tamper(d: dict, path, value) -> dict:
    e = copy.deepcopy(d)
    obj = e
    for key in path[:-1]:
        obj = obj[key]
    obj[path[-1]] = value(obj[path[-1]]) if callable(value) else value
    return e


def _valid(d: dict) -> bool:
    try:
        return DwellCertificate.from_dict(json.loads(json.dumps(d))).check().valid
    except lmicons.CertificateError:
        return False


@pytest.mark.parametrize("dw", [Dwell(2), Dwell(3, "1/10"), Dwell(2, ct=False)])
def test_cqlf_embeds_checks_and_tampering_fails(pair, cqlf_pair, dw, tmp_path):
    cert = from_cqlf(cqlf_pair, dw)
    assert cert is not None and cert.check().valid
    d = cert.to_dict()
    assert d["format"] == DWELL_FORMAT and independent_check_dwell(d)
    f = cert.save(tmp_path / "c.json")
    assert lmicons.check(f).valid
    loaded = lmicons.load_certificate(f)
    assert isinstance(loaded, DwellCertificate) and loaded.pieces == cert.pieces
    assert _valid(d)
    bad = [
        (("h",), "9/10"),                                        # above h_nec
        (("dwell", "K"), 1),                                     # K = 1: another graph
        (("pieces", 0, 0, 0), lambda v: str(-Fraction(v))),      # a piece
        (("graph_set", "graphs", "G1", "adjacency", 1, 0), 3),   # a weight
        (("graph", "edges", 0, 1), lambda v: (v + 1) % 2),       # an edge's head
        (("breakpoints",), ["1/10"]),                            # a false interval
    ]
    if dw.ct:
        bad.append((("graph", "flows"), lambda f: f[1:]))        # a flow dropped
    if dw.tau > 0:
        bad.append((("dwell", "tau"), "0"))                      # tau = 0: no runs graph
        bad.append((("graph", "edges", -1, 4), "1/20"))          # an edge's map
    for path, value in bad:
        t = _tamper(d, path, value)
        assert not _valid(t), path
        assert not independent_check_dwell(t) or path[0] in ("breakpoints",), path


def test_path_complete_order1_is_dwell_one(pair):
    pc = lmicons.certify_path_complete(pair, "0.78", 1).certificate
    c = from_path_complete(pc)
    assert c.check().valid and c.arbitrary
    assert all(c.proves(d) for d in (Dwell(1), Dwell(5, 2), Dwell(2, ct=False)))
    assert independent_check_dwell(c.to_dict())
    # the same pieces fail as a K = 2 certificate with CT blocks (no CT pieces)
    with pytest.raises(ArgumentError):
        dwell_graph(pair.graph_names, Dwell(2), "dt")
    r = verify_dwell(pair, c.h, Dwell(2), "memory", c.pieces)
    assert not r.valid


# ---------------------------------------------------------------------------- the searches
@pytest.fixture(scope="module")
def searched(pair):
    """The searches the tests below share (one run each)."""
    out = {}
    for key, d in {"k1": Dwell(1), "k2dt": Dwell(2, ct=False), "k3dt": Dwell(3, ct=False),
                   "k2mix": Dwell(2), "k2tau": Dwell(2, "1/10"), "k2tau1": Dwell(2, 1)}.items():
        out[key] = lmicons.max_certified_h(pair, dwell=d)
    return out


@pytest.fixture(scope="module")
def own(pair):
    """The dwell searches alone (max_h_dwell with no certificate of another kind passed in):
    their certificates are dwell certificates even where the default max-h answer (a polytope
    on this set) proves more, which the public answers then hold."""
    from lmicons.search.dwell import max_h_dwell

    return {key: max_h_dwell(pair, d) for key, d in
            {"k2dt": Dwell(2, ct=False), "k2mix": Dwell(2), "k2tau": Dwell(2, "1/10"),
             "k2tau1": Dwell(2, 1)}.items()}


def test_k1_gives_at_least_arbitrary_switching(pair, searched):
    """One answer per question: K = 1 is arbitrary switching, so its answer is the default
    max-h answer (of any kind: here the polytope), at least the CQLF and path-complete ones;
    every longer dwell's answer is at least that."""
    from lmicons.proofs.dwell import proves_dwell

    cq = lmicons.max_certified_h(pair, degree=2, falsify=False)
    h_nec = lmicons.analytic_bounds(pair).h_nec
    pc = lmicons.max_h_path_complete(pair, 1, cq.h_lo, h_nec, start=cq.certificate)
    default = lmicons.max_certified_h(pair)
    r1 = searched["k1"]
    assert r1.verdict is lmicons.Verdict.CERTIFIED and r1.certificate.check().valid
    assert r1.h_lo >= cq.h_lo and r1.h_lo >= pc.h_lo and r1.h_lo >= default.h_lo
    assert r1.kind == default.kind == "polytope"
    assert all(proves_dwell(r1.certificate, d) for d in (Dwell(1), Dwell(3, ct=False),
                                                          Dwell(2, "1/10")))
    assert r1.h_cover == r1.h_lo
    # every longer dwell certifies at least as much (a K = 1 proof covers every model)
    for key in ("k2dt", "k3dt", "k2mix", "k2tau", "k2tau1"):
        assert searched[key].h_lo >= r1.h_lo, key
    # K = 1 is arbitrary switching: its upper end is the arbitrary h_fals (the 16-cycle)
    assert abs(r1.h_fals - 0.8058592) < 1e-6


def test_pair_targets_of_the_issue(searched):
    k2, k3 = searched["k2dt"], searched["k3dt"]
    assert k2.h_lo >= 0.7983 and k2.gap <= 0.015
    assert k3.h_lo >= 0.8068
    assert k2.h_cover == k2.h_lo and k3.h_cover == k3.h_lo        # all of (0, h_lo] proved
    r5 = lmicons.max_certified_h(lmicons.GraphSet.example(PAIR), dwell=Dwell(5, ct=False))
    assert r5.h_lo >= r5.h_nec * (1 - 1e-4)


def test_never_certified_above_a_counterexample(pair, searched):
    for key, r in searched.items():
        cex = r.counterexample
        assert cex is not None and cex.check().valid, key
        assert cycle_dwell_violation(cex.cycle, r.dwell) is None
        assert r.h_lo < r.h_fals, key
        c = lmicons.certify(pair, cex.h, dwell=r.dwell)
        assert c.verdict is not lmicons.Verdict.CERTIFIED, key
    # the K = 2 counterexample is not one for K = 3 (a run of 2 steps)
    c2 = searched["k2dt"].counterexample
    assert cycle_dwell_violation(c2.cycle, Dwell(3)) is not None


def _dwell_cycles_rho(pair, h: float, K: int, max_runs: int, longest: int) -> float:
    """numpy brute force: the largest spectral radius over DT cycles whose runs (read
    cyclically) alternate between the two graphs and last K..longest steps."""
    L = [np.array(M, dtype=float) for M in
         (lrat_exact(laplacian_exact(as_fractions(g["adjacency"])))
          for g in pair.to_dict()["graphs"].values())]
    k = L[0].shape[0]
    A = [[np.linalg.matrix_power(np.eye(k) - h * Ls, j) for j in range(K, longest + 1)]
         for Ls in L]
    best = max(max(abs(np.linalg.eigvals(A[s][0]))) for s in range(2))
    for r in range(2, max_runs + 1, 2):
        for lens in itertools.product(range(longest - K + 1), repeat=r):
            T = np.eye(k)
            for i, j in enumerate(lens):
                T = A[i % 2][j] @ T
            best = max(best, max(abs(np.linalg.eigvals(T))))
    return best


def test_certified_h_beats_arbitrary_switching_and_cycles_converge(pair, searched):
    r = searched["k3dt"]
    h = float(r.certificate.h)
    assert h > 0.80586                      # above the arbitrary limit of this set
    assert _dwell_cycles_rho(pair, h, 3, 6, 6) < 1
    # the spectrum-maximizing cycle of arbitrary switching diverges there, and breaks K = 3
    cyc = [("DT", "G1")] * 8 + [("DT", "G2")] * 2 + [("DT", "G1")] + [("DT", "G2")] * 5
    assert cycle_dwell_violation(cyc, Dwell(3)) is not None
    assert lmicons.check_cycle(pair, r.certificate.h, cyc).valid


def test_the_interval_below_h_holds(pair, searched, own):
    for key in ("k2dt", "k2tau"):
        # the public answer is the polytope of arbitrary switching (it proves every h' <= its
        # h itself); the dwell search's own certificate holds on an interval below its h
        assert not isinstance(searched[key].certificate, lmicons.DwellCertificate)
        assert searched[key].h_cover == searched[key].h_lo >= own[key].h_lo
        cert = own[key].certificate
        assert cert.breakpoints and cert.h_from < cert.h
        d = cert.to_dict()
        for t in np.linspace(float(cert.h_from), float(cert.h), 25):
            hq = Fraction(t).limit_denominator(10**12)
            if not cert.h_from <= hq <= cert.h:
                continue
            e = copy.deepcopy(d)
            e["h"], e["breakpoints"] = str(hq), []
            assert independent_check_dwell(e), (key, t)
        assert _dwell_cycles_rho(pair, float(cert.h_from), 2, 4, 4) < 1


def _node_values(cert, steps, y0):
    """V_node at the end of every complete run (node: the mode just held; CT* after the
    DT run before a CT block), floating point, rational basis."""
    gs, h = cert.graph_set, float(cert.h)
    lr = {g: np.array([[float(x.p) / float(x.q) for x in row] for row in L.tolist()])
          for g, L in zip(gs.graph_names, lmicons.model.subspace.rational_reduced(gs),
                          strict=True)}
    P = [np.array([[float(v) for v in r] for r in M]) for M in cert.pieces]
    nodes = [tuple(w) for w in dwell_graph(gs.graph_names, cert.dwell, cert.variant).nodes]
    y, out, last_dt = np.array(y0, float), [], None
    for kind, g, amount in runs_of(steps, cyclic=False):
        if kind == "DT":
            y = np.linalg.matrix_power(np.eye(len(y)) - h * lr[g], int(amount)) @ y
            node, last_dt = ("DT", g), g
        else:
            y = scipy.linalg.expm(-float(amount) * lr[g]) @ y
            node = ("CT", g) if cert.variant == "runs" else ("CT*", last_dt)
        if node in nodes:
            out.append(float(y @ P[nodes.index(node)] @ y))
    return out


@pytest.mark.parametrize("key", ["k2dt", "k2mix", "k2tau"])
def test_piece_values_decrease_along_dwell_signals(pair, own, key):
    cert = own[key].certificate
    d = cert.dwell
    rng = np.random.default_rng(7)
    for trial in range(20):
        steps, prev = [], None
        # start with a DT run (the memory variant's CT* node needs one before a CT block)
        for i in range(12):
            kind = "DT" if i == 0 or not d.ct or rng.random() < 0.5 else "CT"
            g = str(rng.choice(pair.graph_names))
            if (kind, g) == prev:
                continue
            prev = (kind, g)
            if kind == "DT":
                steps += [("DT", g)] * int(rng.integers(d.K, d.K + 3))
            else:
                steps.append(("CT", g, d.tau + Fraction(int(rng.integers(0, 4)), 4)
                              + Fraction(1, 8)))
        assert schedule_dwell_violation(steps, d) is None
        vals = _node_values(cert, steps, rng.normal(size=pair.n - 1))
        assert all(b < a * (1 + 1e-9) for a, b in zip(vals, vals[1:], strict=False)), trial


def test_tampering_with_the_model_of_a_tight_certificate_fails(searched, own):
    k3 = searched["k3dt"].certificate.to_dict()
    assert _valid(k3)
    assert not _valid(_tamper(k3, ("dwell", "K"), 2))
    t1 = own["k2tau1"].certificate
    assert t1.variant == "runs" and t1.h > own["k2tau"].certificate.h
    d = t1.to_dict()
    assert _valid(d)
    bad = _tamper(d, ("dwell", "tau"), "1/10")
    for e in bad["graph"]["edges"]:
        if e[2] == "E":
            e[4] = "1/10"
    assert not _valid(bad)
    assert not _valid(_tamper(d, ("h",), lambda v: str(Fraction(v) * (1 + Fraction(1, 1000)))))


def test_certify_and_min_dwell(pair):
    r = lmicons.certify(pair, "0.79", dwell=Dwell(2, ct=False))
    assert r.verdict is lmicons.Verdict.CERTIFIED and r.certificate.check().valid
    r = lmicons.certify(pair, "0.85", dwell=7)                  # above h_nec: one mode
    assert r.verdict is lmicons.Verdict.DISPROVED and len(r.counterexample.cycle) == 1
    # at 0.805 arbitrary switching is certified (the polytope up to 0.805859): K = 1; just
    # above that limit (0.8062, below K = 3's 0.8068) a dwell of 3 is the smallest
    from lmicons.proofs.dwell import proves_dwell

    m = lmicons.min_dwell(pair, "0.805", ct=False, falsify=False)
    assert m.K_certified == 1 and proves_dwell(m.certificate, Dwell(1))
    m = lmicons.min_dwell(pair, "0.8062", ct=False, falsify=False)
    assert m.K_certified == 3 and m.certificate.proves(Dwell(3, ct=False))


def test_undirected_sets_reach_h_nec_for_every_dwell():
    gs = lmicons.GraphSet.example("paper-example-2")            # undirected: h* = h_nec
    for d in (Dwell(2, ct=False), Dwell(3, "1/2")):
        r = lmicons.max_certified_h(gs, dwell=d, falsify=False)
        assert r.h_lo >= r.h_nec * (1 - 1e-5) and r.certificate.check().valid


def test_a_study_passes_dwell_through(tmp_path):
    from lmicons.studies.sweep import run_task

    p = tmp_path / "s.yaml"
    p.write_text("name: dw\ntask: max-h\noptions: {dwell: 2, rtol: 1.0e-4, "
                 "falsify_options: {max_length: 8}}\ngraphs:\n  family: relabelled-copies\n"
                 "  n: [4]\n  m: [2]\n  p: 0.5\n  seeds: 1\n")
    study = lmicons.load_study(p)
    out = run_task(study.spec(study.rows[0]))
    f = out["fields"]
    assert f["status"] == "ok" and f["verdict"] == "CERTIFIED"
    assert f["h_lo"] <= (f["h_fals"] or f["h_nec"])
    # a dwell certificate, or the arbitrary-switching answer of any kind where it is better
    # (it proves every dwell); either re-checks from its file
    fmt = out["files"]["certificate"]["format"]
    assert fmt == DWELL_FORMAT or fmt in lmicons.proofs.registry.KINDS
    assert lmicons.proofs.registry.KINDS[fmt].from_dict(
        out["files"]["certificate"]).check().valid


# ---------------------------------------------------------------------------- counterexamples
def test_dwell_counterexample_file_and_tampering(pair, searched, tmp_path):
    cex = searched["k2dt"].counterexample
    f = cex.save(tmp_path / "x.json")
    assert lmicons.check(f).valid
    d = json.loads(f.read_text())
    assert d["format"] == "lmicons-dwell-counterexample/1"
    # independent: numpy sees rho >= 1 for the cycle, and its cyclic runs are >= K
    T = lmicons.counterexamples.cycles.transition_matrix(pair, cex.h, cex.cycle)
    assert max(abs(np.linalg.eigvals(T))) >= 1 - 1e-12
    assert all(a >= 2 for _, _, a in runs_oracle(list(cex.cycle), True))
    for path, value in [(("dwell", "K"), 5), (("h",), "4/5"),
                        (("cycle",), lambda c: c[:-1]),
                        (("graph_set", "graphs", "G2", "adjacency", 0, 2), "1/2")]:
        t = _tamper(d, path, value)
        try:
            ok = lmicons.DwellCounterexample.from_dict(json.loads(json.dumps(t))).check().valid
        except lmicons.CertificateError:
            ok = False
        assert not ok, path


def test_find_counterexample_with_dwell(pair):
    r = lmicons.find_counterexample(pair, "0.81", dwell=Dwell(2, ct=False))
    assert r.verdict is lmicons.Verdict.DISPROVED
    assert cycle_dwell_violation(r.cycle, Dwell(2)) is None and r.counterexample.check().valid
    r = lmicons.find_counterexample(pair, "0.8059", dwell=1)       # arbitrary: the 16-cycle
    assert r.verdict is lmicons.Verdict.DISPROVED and len(r.cycle) == 16
    r = lmicons.find_counterexample(pair, "0.8059", dwell=Dwell(3, ct=False))
    if r.verdict is lmicons.Verdict.DISPROVED:          # (none is known there)
        assert cycle_dwell_violation(r.cycle, Dwell(3)) is None


def test_simulate_with_dwell(pair):
    with pytest.raises(ArgumentError, match="breaks the dwell"):
        lmicons.simulate(pair, "0.79", [("DT", "G1"), ("DT", "G2"), ("DT", "G2")], dwell=2)
    r = lmicons.simulate(pair, "0.79", 5, dwell=Dwell(3, "1/2"))
    steps = [("DT", s.graph) if s.kind == "DT" else ("CT", s.graph, s.duration)
             for s in r.schedule]
    assert schedule_dwell_violation(steps, Dwell(3, "1/2")) is None
    assert any(s[0] == "CT" for s in steps) and any(s[0] == "DT" for s in steps)
    assert r.disagreement[-1] < r.disagreement[0]


# ---------------------------------------------------------------------------- CLI, figure
def test_cli_dwell(tmp_path):
    import io

    from lmicons.cli.commands import main

    out, err = io.StringIO(), io.StringIO()
    f = tmp_path / "c.json"
    code = main(["max-h", PAIR, "--dwell", "3,dt", "--quiet", "--no-falsify", "--json",
                 "--save", str(f)], stdout=out, stderr=err)
    assert code == 0
    d = json.loads(out.getvalue())
    assert d["verdict"] == "CERTIFIED" and d["h_lo"] >= 0.8068 and d["dwell"]["K"] == 3
    assert main(["check", str(f)], stdout=io.StringIO(), stderr=io.StringIO()) == 0
    bad = json.loads(f.read_text())
    bad["dwell"]["K"] = 2
    g = tmp_path / "bad.json"
    g.write_text(json.dumps(bad))
    assert main(["check", str(g)], stdout=io.StringIO(), stderr=io.StringIO()) == 1
    out = io.StringIO()
    assert main(["dwell", "path-3", "--K", "1,2", "--json", "--plot", str(tmp_path / "f.png")],
                stdout=out, stderr=io.StringIO()) == 0
    rows = json.loads(out.getvalue())["rows"]
    assert [r["K"] for r in rows] == [1, 2] and (tmp_path / "f.png").stat().st_size > 1000
    h_nec = lmicons.analytic_bounds(lmicons.GraphSet.example("path-3")).h_nec
    assert all(abs(r["h_lo"] - h_nec) <= 1e-5 * h_nec for r in rows)   # undirected: h_nec
    out = io.StringIO()
    assert main(["dwell", PAIR, "--h", "0.79", "--dt-only", "--no-falsify", "--json"],
                stdout=out, stderr=io.StringIO()) == 0
    # arbitrary switching is certified at 0.79 (the polytope): K = 1, so every dwell
    assert json.loads(out.getvalue())["K_certified"] == 1
    assert main(["max-h", PAIR, "--dwell", "0"], stdout=io.StringIO(),
                stderr=io.StringIO()) == 2
    assert main(["dwell", PAIR, "--K", "0,2"], stdout=io.StringIO(),
                stderr=io.StringIO()) == 2


def test_plot_dwell(pair, searched):
    from lmicons.dwellresults import DwellRow, DwellTable

    rows = tuple(DwellRow(searched[k].dwell, searched[k].h_lo, searched[k].h_cover,
                          searched[k].h_fals, searched[k].h_nec, 0, 0.0, "CERTIFIED",
                          searched[k]) for k in ("k1", "k2dt", "k3dt"))
    t = DwellTable(PAIR, rows, rows[0].h_nec, 0.0)
    fig = lmicons.plot_dwell(t)
    ax = fig.axes[0]
    assert [x.get_text()[:5] for x in ax.get_xticklabels()] == ["K = 1", "K = 2", "K = 3"]
    lo, hi = ax.get_ylim()
    assert lo < rows[0].h_lo and hi > rows[0].h_nec
    assert str(t).splitlines()[4].split()[0] == "3" and t.to_dict()["rows"][2]["K"] == 3
    # the legend fits in the figure (it was cut on both sides), the set is named once
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    box = fig.legends[0].get_window_extent(canvas.get_renderer())
    assert fig.bbox.x0 <= box.x0 and box.x1 <= fig.bbox.x1 and box.y0 >= fig.bbox.y0
    titles = [a.get_title() for a in fig.axes] + [fig.get_suptitle()]
    assert sum(PAIR in text for text in titles) == 1, titles
    with pytest.raises(ArgumentError):
        lmicons.plot_dwell("not a table")


# ---------------------------------------------------------------------------- random sets
def _brute_rho(gs, h: float, K: int, max_runs: int) -> float:
    """numpy: the largest spectral radius over DT cycles of up to max_runs runs, each of
    K..K+1 steps, consecutive runs of different graphs (read cyclically)."""
    L = list(lmicons.model.subspace.orthonormal_reduced(gs))
    k = L[0].shape[0]
    m = len(L)
    powers = [[np.linalg.matrix_power(np.eye(k) - h * Ls, j) for j in (K, K + 1)] for Ls in L]
    best = max(max(abs(np.linalg.eigvals(np.eye(k) - h * Ls))) for Ls in L)
    for r in range(2, max_runs + 1):
        for graphs in itertools.product(range(m), repeat=r):
            if any(graphs[i] == graphs[(i + 1) % r] for i in range(r)):
                continue
            for lens in itertools.product((0, 1), repeat=r):
                T = np.eye(k)
                for g, j in zip(graphs, lens, strict=True):
                    T = powers[g][j] @ T
                best = max(best, max(abs(np.linalg.eigvals(T))))
    return best


@settings(max_examples=4, deadline=None)
@given(spec=graph_set_specs(min_n=3, max_n=4, max_m=2, undirected=False))
def test_random_directed_sets(spec):
    gs = spec.graph_set()
    r = lmicons.max_certified_h(gs, dwell=Dwell(2, ct=False), max_solves=12,
                                falsify_options={"max_products": 20_000})
    r1 = lmicons.max_certified_h(gs, dwell=1, falsify=False, max_solves=12)
    cq = lmicons.max_certified_h(gs, degree=2, falsify=False)
    assert r1.h_lo >= cq.h_lo and r.h_lo >= r1.h_lo
    assert r.certificate is not None and r.certificate.check().valid
    assert r.h_cover <= r.h_lo and r.h_lo <= r.h_nec * (1 + 1e-12)
    assert _brute_rho(gs, float(r.certificate.h), 2, 4) < 1
    if r.counterexample is not None:
        assert r.counterexample.check().valid and r.h_lo < r.h_fals
        assert cycle_dwell_violation(r.counterexample.cycle, Dwell(2)) is None


@pytest.mark.parametrize("seed", [0, 2, 7])
def test_relabelled_copies_where_the_dwell_matters(seed):
    gs = lmicons.random_graph_set("relabelled-copies", n=5, m=2, p="0.4", seed=seed)
    r = lmicons.max_certified_h(gs, dwell=Dwell(2, ct=False), max_solves=12,
                                falsify_options={"max_products": 20_000})
    r1 = lmicons.max_certified_h(gs, dwell=1, falsify=False, max_solves=12)
    assert r.h_lo > r1.h_lo * (1 + 1e-3)          # the dwell raises the certified h here
    assert r.certificate.check().valid and not r.certificate.arbitrary
    assert r.h_cover == r.h_lo                     # and every h below it is proved
    assert _brute_rho(gs, float(r.certificate.h), 2, 5) < 1
    assert _brute_rho(gs, float(r.certificate.h_from), 2, 5) < 1
    if r.counterexample is not None:
        assert r.counterexample.check().valid and r.h_lo < r.h_fals
        assert cycle_dwell_violation(r.counterexample.cycle, Dwell(2)) is None
        Q = disagreement_basis(gs.n)                 # numpy: rho(T) >= 1 at h_fals
        T = np.eye(gs.n - 1)
        for step in r.counterexample.cycle:
            L = dict(zip(gs.graph_names, gs.laplacians, strict=True))[step[1]]
            T = (np.eye(gs.n - 1) - float(r.counterexample.h) * Q.T @ L @ Q) @ T
        assert max(abs(np.linalg.eigvals(T))) >= 1 - 1e-9
