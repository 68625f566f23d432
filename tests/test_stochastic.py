"""The stochastic certificate (h d_max < 1, spanning trees) against independent oracles.

Oracles: numpy eigenvalues (h_nec, the undirected limit 2 / lambda_max), networkx
reachability, brute force over all products of n - 1 DT maps (scrambling: the lemma the
proof rests on), numpy spectral radii of switching products, and exact Fractions.
"""

from __future__ import annotations

import copy
import io
import itertools
import json
import time
import warnings
from fractions import Fraction

import numpy as np
import pytest
from conftest import (
    graph_set_specs,
    h_nec_oracle,
    has_spanning_tree_oracle,
    switching_products_spectral_radius,
    undirected_h_star,
)
from hypothesis import given
from hypothesis import strategies as st

import lmicons
from lmicons.cli.commands import main
from lmicons.proofs.stochastic import (
    StochasticCertificate,
    max_in_degree,
    stochastic_certificate,
    verify_stochastic,
)


def chain_and_ring(n: int = 6) -> lmicons.GraphSet:
    """A directed chain 1 -> 2 -> ... -> n and a directed ring 1 -> ... -> n -> 1, unit weights
    (built here from edges, agent i listens to agent i - 1)."""
    chain = [[0] * n for _ in range(n)]
    ring = [[0] * n for _ in range(n)]
    for i in range(1, n):
        chain[i][i - 1] = ring[i][i - 1] = 1
    ring[0][n - 1] = 1
    return lmicons.GraphSet.from_adjacency([chain, ring], names=["chain", "ring"],
                                           name=f"chain-and-ring-{n}")


def _d_max_oracle(mats) -> Fraction:
    return max(sum((Fraction(w) for w in row), Fraction(0)) for A in mats for row in A)


def test_chain_and_ring_target(tmp_path):
    """h_lo >= 1 - 1e-6 in < 10 s on the chain-and-ring set, where h_nec = 1 (the ring at
    h = 1 is the cyclic shift: numpy sees |eigenvalues| = 1), and the file re-checks."""
    gs = chain_and_ring(6)
    t0 = time.perf_counter()
    cert, why = stochastic_certificate(gs)
    assert time.perf_counter() - t0 < 10
    assert cert is not None and cert.check().valid, why
    assert 1 - Fraction(1, 10**6) <= cert.h < 1
    assert h_nec_oracle(gs.laplacians) == pytest.approx(1.0)
    W = np.eye(6) - gs.laplacians[1]                   # the ring at h = 1
    assert np.allclose(np.abs(np.linalg.eigvals(W)), 1.0)
    f = cert.save(tmp_path / "s.json")
    back = lmicons.load_certificate(f)
    assert isinstance(back, StochasticCertificate) and back.h == cert.h
    assert back.graph_set == gs and lmicons.check(f).valid
    assert main(["check", str(f)], stdout=io.StringIO(), stderr=io.StringIO()) == 0


def test_below_the_limit_brute_force():
    """At the chain-and-ring certificate's h every product of up to 7 DT steps converges
    (numpy over all 254 words); at h = 1 the ring alone does not."""
    gs = chain_and_ring(6)
    cert, _ = stochastic_certificate(gs, "0.99")
    assert switching_products_spectral_radius(gs.laplacians, float(cert.h), 7) < 1
    assert switching_products_spectral_radius(gs.laplacians, 1.0, 1) >= 1 - 1e-12


def _tamper(d, how):
    d = copy.deepcopy(d)
    adj = d["graph_set"]["graphs"]["ring"]["adjacency"]
    if how == "h-at-limit":
        d["h"] = "1"
    elif how == "h-above":
        d["h"] = "11/10"
    elif how == "weight":
        adj[1][0] = "2"                        # agent 2 now has in-degree 2 > 1/h
    elif how == "no-spanning-tree":
        for row in d["graph_set"]["graphs"]["chain"]["adjacency"]:
            row[:] = ["0"] * len(row)
        d["graph_set"]["graphs"]["chain"]["adjacency"][1][0] = "1"
    elif how == "h-zero":
        d["h"] = "0"
    return d


TAMPER = {"h-at-limit": "<= 0", "h-above": "<= 0", "weight": "<= 0",
          "no-spanning-tree": "no directed spanning tree", "h-zero": "not > 0"}


@pytest.mark.parametrize("how", list(TAMPER))
def test_tampering_fails(how, tmp_path):
    """h too large (at or above 1/d_max), a weight raised, a graph without spanning tree:
    each fails the exact check with its reason (and `lmicons check` exits 1)."""
    cert, _ = stochastic_certificate(chain_and_ring(6))
    d = cert.to_dict()
    assert StochasticCertificate.from_dict(copy.deepcopy(d)).check().valid
    bad = StochasticCertificate.from_dict(_tamper(d, how))
    r = bad.check()
    assert not r.valid and TAMPER[how] in r.reason, r.reason
    f = bad.save(tmp_path / "bad.json")
    assert main(["check", str(f)], stdout=io.StringIO(), stderr=io.StringIO()) == 1


def test_refusals_say_why():
    gs = chain_and_ring(6)
    cert, why = stochastic_certificate(gs, 1)
    assert cert is None and ">= 1" in why
    cut = lmicons.GraphSet.from_adjacency([[[0, 0, 0], [1, 0, 0], [0, 0, 0]]])
    cert, why = stochastic_certificate(cut)
    assert cert is None and "spanning tree" in why
    with pytest.raises(ValueError):
        stochastic_certificate(gs, gap=0)


@given(graph_set_specs(min_n=3, max_n=5, max_m=2, trees=True), st.sampled_from([0.5, 0.9, 1]))
def test_random_sets_against_oracles(spec, t):
    """On random sets with spanning trees: h < 1/d_max exactly (d_max from the matrices),
    h <= h_nec (numpy), every product of n - 1 DT maps at h is scrambling (any two rows share
    a positive column: brute force over all m^(n-1) words, Fractions), and every switching
    product of up to 5 steps converges (numpy)."""
    gs = spec.graph_set()
    d = _d_max_oracle(spec.mats)
    cert, why = stochastic_certificate(gs) if t == 1 else \
        stochastic_certificate(gs, Fraction(t).limit_denominator(10) / d)
    assert cert is not None, why
    assert 0 < cert.h * d < 1 and max_in_degree(gs) == d
    assert float(cert.h) <= h_nec_oracle(spec.laplacians()) * (1 + 1e-9)
    n = spec.n
    Ws = []
    for A in spec.mats:
        W = [[(Fraction(1) if i == j else Fraction(0)) + cert.h * Fraction(A[i][j])
              - (cert.h * sum(A[i], Fraction(0)) if i == j else 0) for j in range(n)]
             for i in range(n)]
        Ws.append([[w > 0 for w in row] for row in W])          # the pattern is what matters
    for word in itertools.product(range(len(Ws)), repeat=n - 1):
        P = np.eye(n, dtype=bool)
        for s in word:
            P = (np.array(Ws[s], dtype=int) @ P.astype(int)) > 0
        assert all((P[i] & P[k]).any() for i in range(n) for k in range(i))
    if t < 1:
        assert switching_products_spectral_radius(spec.laplacians(), float(cert.h), 5) < 1


@given(graph_set_specs(min_n=3, max_n=6, max_m=3, trees=True, undirected=True))
def test_undirected_below_exact_limit(spec):
    """Undirected sets: 1/d_max <= 2/lambda_max = h* (Gershgorin), so the stochastic h is
    below the exact limit, never above (numpy's symmetric eigensolver)."""
    cert, _ = stochastic_certificate(spec.graph_set())
    assert cert is not None
    assert float(cert.h) < undirected_h_star(spec.laplacians()) * (1 + 1e-12)


@given(graph_set_specs(min_n=3, max_n=5, max_m=2, trees=False))
def test_no_spanning_tree_never_certified(spec):
    """A graph without a spanning tree (networkx says so) is never certified, at any h."""
    assert not spec.all_spanning_trees()
    gs = spec.graph_set()
    assert stochastic_certificate(gs)[0] is None
    assert not verify_stochastic(gs, Fraction(1, 10**6)).valid
    assert not all(has_spanning_tree_oracle(A) for A in spec.mats)


# ---------------------------------------------------------------------------- review: tampering
def _more_tamper(d, how):
    d = copy.deepcopy(d)
    graphs = d["graph_set"]["graphs"]
    n = len(d["graph_set"]["nodes"])
    if how == "h-negative":
        d["h"] = "-1/2"
    elif how == "h-float":
        d["h"] = 0.5
    elif how == "negative-weight":
        graphs["ring"]["adjacency"][2][0] = "-1"
    elif how == "undirected-asymmetric":
        d["graph_set"]["directed"] = False
    elif how == "only-self-loops":          # a graph whose only arcs are self-loops (dropped)
        graphs["loops"] = {"adjacency": [["1" if i == j else "0" for j in range(n)]
                                         for i in range(n)]}
    elif how == "extra-graph-no-tree":      # the chain with one arc removed: two roots' halves
        adj = copy.deepcopy(graphs["chain"]["adjacency"])
        adj[3][2] = "0"
        graphs["cut"] = {"adjacency": adj}
    elif how == "extra-graph-heavier":      # a graph with in-degree 2 > 1/h
        adj = copy.deepcopy(graphs["ring"]["adjacency"])
        adj[0][1] = "1"
        graphs["heavy"] = {"adjacency": adj}
    elif how == "no-graph-set":
        del d["graph_set"]
    elif how == "format":
        d["format"] = "lmicons-polytope-certificate/1"
    return d


MORE_TAMPER = ["h-negative", "h-float", "negative-weight", "undirected-asymmetric",
               "only-self-loops", "extra-graph-no-tree", "extra-graph-heavier", "no-graph-set",
               "format"]


@pytest.mark.parametrize("how", MORE_TAMPER)
def test_more_tampering_fails(how, tmp_path):
    """Review: the remaining parts of the file. A negative or float h, a negative weight, an
    asymmetric set declared undirected, a graph whose only arcs are self-loops (they do not
    make a spanning tree), an extra graph without a spanning tree or with a larger in-degree,
    a missing graph set, another format: `lmicons check` exits 1 on each."""
    cert, _ = stochastic_certificate(chain_and_ring(6), "0.9")
    d = json.loads(json.dumps(cert.to_dict()))
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(_more_tamper(d, how)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmicons.errors.LmiconsWarning)
        assert not lmicons.check(f).valid
        assert main(["check", str(f)], stdout=io.StringIO(), stderr=io.StringIO()) == 1


def test_positive_diagonal_is_needed():
    """At h = 1/d_max exactly the 2-agent one-way graph's DT map sends agent 1 to agent 2's
    value in one step (consensus holds there), but the directed 3-ring at h = 1 is the cyclic
    shift and never converges (numpy): the check rejects h d_max = 1 for both, since the
    scrambling lemma needs the self-weights."""
    one_way = lmicons.GraphSet.from_adjacency([[[0, 1], [0, 0]]])
    ring = lmicons.GraphSet.from_adjacency([[[0, 0, 1], [1, 0, 0], [0, 1, 0]]])
    W = np.eye(3) - ring.laplacians[0]
    assert np.allclose(abs(np.linalg.eigvals(W)), 1)
    for gs in (one_way, ring):
        r = verify_stochastic(gs, Fraction(1) / max_in_degree(gs))
        assert not r.valid and "<= 0" in r.reason
        assert verify_stochastic(gs, Fraction(99, 100) / max_in_degree(gs)).valid
