"""Review tests of path-complete certificates against oracles that share no code with lmicons.

* :func:`fraction_check_pc` re-proves a path-complete *file* (its JSON alone) with Python
  Fractions: the labels, indices and sizes, path-completeness by its own subset construction
  over sets of nodes, the declared De Bruijn structure, and every piece and edge matrix by
  Sylvester's criterion. It is run over certificates that lmicons finds on random small sets,
  and over single-entry mutations of them, where it must agree with ``lmicons.check``.
* numpy brute force: at the certified ``h`` (and at ``h / 2``) every product of up to 8 DT
  maps has spectral radius < 1.
* forged files (a graph complete for some modes only, a node without its piece, a piece of
  the wrong size, a declared De Bruijn order that does not match, duplicate nodes, a huge
  declared order) fail, and quickly.
"""

from __future__ import annotations

import copy
import itertools
import json
import subprocess
import sys
import textwrap
from fractions import Fraction
from pathlib import Path

import pytest
from conftest import (
    SDP_EXAMPLES,
    graph_set_specs,
    h_nec_oracle,
    is_pd_sylvester,
    laplacian_exact,
    lrat_exact,
    mat_mul,
    switching_products_spectral_radius,
    transpose,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons.proofs.pathcomplete import lift_certificate
from lmicons.search.pathcomplete import (
    certify_path_complete,
    max_h_path_complete,
    min_kappa_path_complete,
)

ROOT = Path(__file__).resolve().parent.parent


# ---------------------------------------------------------------------------- the oracle
def _words_path_complete(V: int, edges: list, labels: list[str]) -> bool:
    """Every finite word labels a path: no word maps the set of all nodes to the empty set
    (own subset construction, depth-first, over frozensets)."""
    succ: dict[tuple[int, str], set[int]] = {}
    for u, v, s in edges:
        succ.setdefault((u, s), set()).add(v)
    start = frozenset(range(V))
    seen, stack = {start}, [start]
    while stack:
        S = stack.pop()
        for s in labels:
            T = frozenset(v for u in S for v in succ.get((u, s), ()))
            if not T:
                return False
            if T not in seen:
                seen.add(T)
                stack.append(T)
    return True


def fraction_check_pc(d: dict) -> bool:
    """Re-prove a ``lmicons-pathcomplete-certificate/1`` dictionary with Fractions only."""
    if d.get("format") != "lmicons-pathcomplete-certificate/1":
        return False
    for key in ("h", "kappa"):
        if not isinstance(d[key], str):
            return False
    h, kappa = Fraction(d["h"]), Fraction(d["kappa"])
    if not (h > 0 and 0 < kappa <= 1):
        return False
    graphs = d["graph_set"]["graphs"]
    labels = list(graphs)
    adj = {s: [[Fraction(w) for w in row] for row in g["adjacency"]] for s, g in graphs.items()}
    n = len(next(iter(adj.values())))
    k = n - 1
    if any(len(A) != n or any(len(r) != n for r in A) for A in adj.values()):
        return False
    if any(A[i][j] < 0 for A in adj.values() for i in range(n) for j in range(n)):
        return False
    if d["graph_set"].get("directed") is False and any(
            A[i][j] != A[j][i] for A in adj.values() for i in range(n) for j in range(n)):
        return False
    nodes = [tuple(w) for w in d["graph"]["nodes"]]
    edges = [tuple(e) for e in d["graph"]["edges"]]
    V = len(nodes)
    if V == 0 or len(d["pieces"]) != V:
        return False
    for u, v, s in edges:
        if not (type(u) is int and type(v) is int and 0 <= u < V and 0 <= v < V):
            return False
        if s not in labels:
            return False
    order = d["graph"].get("order")
    if order is not None:
        words = set(itertools.product(labels, repeat=order))
        if len(nodes) != len(words) or set(nodes) != words:
            return False
        where = {w: i for i, w in enumerate(nodes)}
        want = sorted((where[w], where[(w + (s,))[1:]], s) for w in words for s in labels)
        if sorted(edges) != want:
            return False
    if not _words_path_complete(V, edges, labels):
        return False
    pieces = []
    for P in d["pieces"]:
        if len(P) != k or any(len(r) != k for r in P):
            return False
        if any(not isinstance(x, str) for r in P for x in r):
            return False
        Pf = [[Fraction(x) for x in r] for r in P]
        if any(Pf[i][j] != Pf[j][i] for i in range(k) for j in range(k)):
            return False
        if not is_pd_sylvester(Pf):
            return False
        pieces.append(Pf)
    maps = {}
    for s, A in adj.items():
        Lr = lrat_exact(laplacian_exact(A))
        maps[s] = [[(Fraction(1) if i == j else Fraction(0)) - h * Lr[i][j] for j in range(k)]
                   for i in range(k)]
    for u, v, s in edges:
        A = maps[s]
        AtPA = mat_mul(mat_mul(transpose(A), pieces[v]), A)
        E = [[kappa * pieces[u][i][j] - AtPA[i][j] for j in range(k)] for i in range(k)]
        if not is_pd_sylvester(E):
            return False
    return True


def _as_file(cert) -> dict:
    return json.loads(json.dumps(cert.to_dict()))


def _lmicons_check(d: dict, tmp_path: Path, name: str = "pc.json") -> bool:
    p = tmp_path / name
    p.write_text(json.dumps(d))
    return lmicons.check(p).valid


def _mutations(d: dict, rng) -> list[tuple[str, dict]]:
    """Single changes of a file: an entry of a piece, h, kappa, a weight, an edge dropped or
    moved or relabelled (with and without the declared order), a piece dropped."""
    out = []

    def mut(name, f):
        e = copy.deepcopy(d)
        f(e)
        out.append((name, e))

    u = rng.randrange(len(d["pieces"]))
    i = rng.randrange(len(d["pieces"][u]))

    def piece(e):
        P = e["pieces"][u]
        P[i][i] = str(Fraction(P[i][i]) * Fraction(rng.choice([9, 99, 999]), 1000))
    mut("piece diagonal", piece)

    def piece_sym(e):
        P = e["pieces"][u]
        j = (i + 1) % len(P)
        if j != i:
            x = Fraction(P[i][j]) + Fraction(P[i][i]) / 3
            P[i][j] = P[j][i] = str(x)
    mut("piece off-diagonal", piece_sym)
    mut("h up", lambda e: e.__setitem__("h", str(Fraction(e["h"]) * Fraction(101, 100))))
    mut("kappa down", lambda e: e.__setitem__("kappa", str(Fraction(e["kappa"]) / 2)))

    def weight(e):
        g = next(iter(e["graph_set"]["graphs"].values()))["adjacency"]
        nz = [(a, b) for a in range(len(g)) for b in range(len(g)) if g[a][b] != "0"]
        a, b = rng.choice(nz)
        g[a][b] = str(Fraction(g[a][b]) * 2)
    mut("weight", weight)
    j = rng.randrange(len(d["graph"]["edges"]))
    mut("drop edge", lambda e: e["graph"]["edges"].pop(j))

    def drop_undeclared(e):
        e["graph"]["edges"].pop(j)
        e["graph"]["order"] = None
    mut("drop edge, no order", drop_undeclared)

    def move(e):
        ed = e["graph"]["edges"][j]
        ed[1] = (ed[1] + 1) % len(e["graph"]["nodes"])
        e["graph"]["order"] = None
    mut("move edge, no order", move)

    def relabel(e):
        ed = e["graph"]["edges"][j]
        names = list(e["graph_set"]["graphs"])
        ed[2] = names[(names.index(ed[2]) + 1) % len(names)]
        e["graph"]["order"] = None
    mut("relabel edge, no order", relabel)
    mut("drop piece", lambda e: e["pieces"].pop())
    return out


# ---------------------------------------------------------------------------- random sets
@settings(max_examples=min(SDP_EXAMPLES, 6))
@given(graph_set_specs(min_n=3, max_n=4, max_m=3).filter(lambda s: len(s.mats) >= 2),
       st.sampled_from([1, 2]), st.randoms(use_true_random=False))
def test_random_certificates_pass_the_fraction_oracle(tmp_path_factory, spec, order, rng):
    """Certificates found on random sets pass the Fraction-only oracle; every single
    mutation is judged the same by the oracle and by ``lmicons check``; at the certified h
    and at h / 2 every DT product of up to 8 steps converges (numpy brute force)."""
    gs = spec.graph_set()
    nec = h_nec_oracle(spec.laplacians())
    r = max_h_path_complete(gs, order, 0.0, nec, rtol=1e-3, max_solves=6)
    if not r.certified:
        return
    c = r.certificate
    assert r.h_lo == lmicons.proofs.exact.float_below(c.h) and float(c.h) < nec
    d = _as_file(c)
    tmp = tmp_path_factory.mktemp("pc")
    assert fraction_check_pc(d) and _lmicons_check(d, tmp)
    for name, e in _mutations(d, rng):
        assert fraction_check_pc(e) == _lmicons_check(e, tmp, "m.json"), name
    worst = switching_products_spectral_radius(spec.laplacians(), float(c.h), 8 if gs.m == 2
                                               else 6)
    assert worst < 1
    assert switching_products_spectral_radius(spec.laplacians(), float(c.h) / 2, 6) < 1
    # a DT-factor claim at the certified h: proved, it bounds every product per step
    k = certify_path_complete(gs, c.h / 2, order, kappa="0.999", max_solves=6)
    if k.certified:
        kd = _as_file(k.certificate)
        assert fraction_check_pc(kd) and Fraction(kd["kappa"]) == Fraction(999, 1000)


# ---------------------------------------------------------------------------- forgeries
@pytest.fixture(scope="module")
def pair_cqlf():
    pair = lmicons.GraphSet.example("directed-switching-pair")
    return lmicons.certify(pair, "0.7").certificate


def _pc_file(cert, order: int) -> dict:
    return _as_file(lift_certificate(cert, order))


def test_honest_lift_passes(pair_cqlf, tmp_path):
    for order in (0, 1, 2):
        d = _pc_file(pair_cqlf, order)
        assert fraction_check_pc(d) and _lmicons_check(d, tmp_path)


@pytest.mark.parametrize("forge", [
    "subset-of-modes", "node-without-piece", "piece-too-small", "piece-too-large",
    "asymmetric-piece", "order-mismatch", "duplicate-nodes", "edge-to-nowhere",
    "negative-index", "kappa>1", "h<=0", "float-h", "extra-graph", "bool-index",
])
def test_forged_files_fail(pair_cqlf, tmp_path, forge):
    """Hand-forged files with a false or unproved claim fail both checks."""
    d = _pc_file(pair_cqlf, 1)
    if forge == "subset-of-modes":      # complete for G1 only
        d["graph"]["edges"] = [e for e in d["graph"]["edges"] if e[2] == "G1"]
        d["graph"]["order"] = None
    elif forge == "node-without-piece":
        d["graph"]["nodes"].append(["G3"])
        d["graph"]["order"] = None
    elif forge == "piece-too-small":
        d["pieces"][0] = [r[:-1] for r in d["pieces"][0][:-1]]
    elif forge == "piece-too-large":
        d["pieces"][0] = [r + ["0"] for r in d["pieces"][0]] + [["0"] * 4 + ["1"]]
    elif forge == "asymmetric-piece":
        d["pieces"][1][0][1] = str(Fraction(d["pieces"][1][0][1]) + Fraction(1, 10**12))
    elif forge == "order-mismatch":
        d["graph"]["order"] = 2
    elif forge == "duplicate-nodes":    # the De Bruijn words, one of them twice
        d["graph"]["nodes"][1] = d["graph"]["nodes"][0]
    elif forge == "edge-to-nowhere":
        d["graph"]["edges"][0][1] = 2
        d["graph"]["order"] = None
    elif forge == "negative-index":
        d["graph"]["edges"][0][1] = -1
        d["graph"]["order"] = None
    elif forge == "kappa>1":
        d["kappa"] = "3/2"
    elif forge == "h<=0":
        d["h"] = "0"
    elif forge == "float-h":
        d["h"] = 0.7
    elif forge == "extra-graph":        # a third graph, with no edges of the graph for it
        g = copy.deepcopy(d["graph_set"]["graphs"]["G1"])
        g["adjacency"] = [["0"] * 5 for _ in range(5)]
        g["adjacency"][0][1] = "100"
        d["graph_set"]["graphs"]["G3"] = g
        d["graph"]["order"] = None
    elif forge == "bool-index":
        d["graph"]["edges"][0][0] = True
        d["graph"]["order"] = None
    assert not _lmicons_check(d, tmp_path)
    assert not fraction_check_pc(d)


def test_graph_for_a_subset_of_the_modes_is_not_enough(tmp_path):
    """A CQLF of one graph alone, on a one-node graph with a self-loop for that graph only,
    cannot certify a set whose other graph diverges at h: rejected as not path-complete."""
    pair = lmicons.GraphSet.example("directed-switching-pair")
    c = lmicons.certify(pair, "0.7").certificate
    d = _pc_file(c, 0)
    d["h"] = "0.9"            # above h_nec = 0.8112 of both graphs: the claim is false
    d["graph"]["edges"] = [[0, 0, "G1"]]
    d["graph"]["order"] = None
    p = tmp_path / "x.json"
    p.write_text(json.dumps(d))
    r = lmicons.check(p)
    assert not r.valid and "labels no path" in r.reason


def test_a_huge_declared_order_is_rejected_at_once(pair_cqlf, tmp_path):
    """A file declaring De Bruijn order 40 on two modes (one node) must fail at once: the
    check used to build the 2^40 words of that order first (it hung and ran out of memory).
    Run in a subprocess with a 2 GB address-space limit and a timeout."""
    d = _pc_file(pair_cqlf, 0)
    d["graph"]["order"] = 40
    p = tmp_path / "huge.json"
    p.write_text(json.dumps(d))
    code = textwrap.dedent(f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))
        import lmicons
        r = lmicons.check({str(p)!r})
        print(r.valid, r.reason)
    """)
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=120, env={"PYTHONPATH": str(ROOT),
                                                      "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.startswith("False") and "order 40" in run.stdout


# ---------------------------------------------------------------------------- time limits
def test_time_limit_reaches_the_path_complete_rungs(monkeypatch):
    """max_certified_h(time_limit=...) stops the path-complete rungs once the limit has
    passed (it used to run every rung's whole solve budget, and said nothing): the limit is
    made to pass at the first path-complete solve, deterministically (the Deadline of the
    call is captured and expired by the progress callback)."""
    import math

    import lmicons.search.maxh as search
    from lmicons.solvers.work import Deadline

    made: list[Deadline] = []

    class Captured(Deadline):
        def __init__(self, seconds):
            super().__init__(seconds)
            made.append(self)

    monkeypatch.setattr(search, "Deadline", Captured)
    pc_steps = []

    def progress(step):
        if step.note.startswith("[order") and step.kind != "exact-check":
            pc_steps.append(step)
            made[0].at = -math.inf          # the limit passes during the first pc solve

    pair = lmicons.GraphSet.example("directed-switching-pair")
    r = lmicons.max_certified_h(pair, method="path-complete", order=3, time_limit=3600,
                                progress=progress)
    assert r.time_limited and "time limit" in r.reason
    solves = [st for st in pc_steps if st.kind != "candidate" and st.kind != "start"]
    assert 1 <= len(solves) <= 3, [(s.kind, s.note) for s in solves]
    rungs = [st for st in r.ladder if st.kind == "path-complete"]
    assert sum(st.solves for st in rungs) <= 4
    if r.certificate is not None:
        assert r.certificate.check().valid and r.h_lo == lmicons.proofs.exact.float_below(
            r.certificate.h)


def test_time_limit_reaches_certify_s_path_complete_rungs(monkeypatch):
    """The same for certify(): once the limit has passed, no further path-complete solve."""
    import math

    import lmicons.search.certify as decide
    from lmicons.solvers.work import Deadline

    made: list[Deadline] = []

    class Captured(Deadline):
        def __init__(self, seconds):
            super().__init__(seconds)
            made.append(self)

    monkeypatch.setattr(decide, "Deadline", Captured)
    pc_solves = []

    def count(step):
        if step.kind not in ("candidate", "start", "exact-check"):
            pc_solves.append(step)
        made[0].at = -math.inf

    real = decide.certify_path_complete

    def spy(*args, **kw):
        kw.setdefault("progress", count)
        return real(*args, **kw)

    monkeypatch.setattr(decide, "certify_path_complete", spy)
    pair = lmicons.GraphSet.example("directed-switching-pair")
    r = lmicons.certify(pair, "0.79", method="path-complete", falsify=False, time_limit=3600)
    assert len(pc_solves) <= 2, [(s.kind, s.note) for s in pc_solves]
    assert r.verdict is not lmicons.Verdict.DISPROVED
    if r.verdict is lmicons.Verdict.CERTIFIED:
        assert r.certificate.h == Fraction(79, 100) and r.certificate.check().valid
    else:
        assert r.time_limited


def test_a_start_of_another_kind_is_an_argument_error():
    """A polynomial (SOS) certificate cannot start a path-complete search: a one-line
    ArgumentError (it was an AttributeError deep in the lifting, e.g. from a rates search
    whose kappa certificate had become polynomial)."""
    pair = lmicons.GraphSet.example("directed-switching-pair")
    sos = lmicons.certify(pair, "0.7", degree=4).certificate
    assert type(sos).__name__ == "PolynomialCertificate"
    for call in (lambda: max_h_path_complete(pair, 1, 0.7, 0.8, start=sos),
                 lambda: certify_path_complete(pair, "0.7", 1, start=sos),
                 lambda: min_kappa_path_complete(pair, "0.7", 1, start=sos)):
        with pytest.raises(lmicons.ArgumentError, match="PolynomialCertificate cannot start"):
            call()


def test_min_kappa_stops_at_the_deadline():
    """min_kappa_path_complete takes the caller's Deadline like the other searches: after
    it has passed, no further solve."""
    import math

    from lmicons.solvers.work import Deadline

    d = Deadline(3600)
    solves = []

    def progress(step):
        if step.kind not in ("candidate", "start", "exact-check"):
            solves.append(step)
        d.at = -math.inf

    pair = lmicons.GraphSet.example("directed-switching-pair")
    r = min_kappa_path_complete(pair, "0.7", 1, progress=progress, deadline=d)
    assert len(solves) <= 2 and d.hit
    if r.certified:
        assert r.certificate.check().valid and r.certificate.h == Fraction(7, 10)
