"""analytic_bounds: h_nec, the paper's bounds and the mode-wise rate limits vs. numpy."""

from __future__ import annotations

import json
import math

import networkx as nx
import numpy as np
import pytest
from conftest import (
    graph_set_specs,
    h_nec_oracle,
    rate_limits_oracle,
    reduced_eigenvalues,
    undirected_h_star,
)
from hypothesis import given

import lmicons
from lmicons import ArgumentError, GraphSet, analytic_bounds, nonlinear_protocol_bound


def test_paper_example_bounds_round_to_the_paper():
    """Example 1: h < 0.8112 (Theorem 2); Example 2: h < 0.4155 (Theorem 3)."""
    b1 = analytic_bounds(GraphSet.example("paper-example-1"))
    b2 = analytic_bounds(GraphSet.example("paper-example-2"))
    assert round(b1.h_nec, 4) == 0.8112 and round(b1.paper_bound, 4) == 0.8112
    assert b1.paper_theorem == "Theorem 2"
    assert round(b2.h_nec, 4) == 0.4155 and round(b2.paper_bound, 4) == 0.4155
    assert b2.paper_theorem == "Theorem 3"


@pytest.mark.parametrize("name", ["paper-example-1", "paper-example-2", "path-3", "star-5",
                                  "directed-ring-6", "directed-switching-pair"])
def test_h_nec_of_examples_matches_numpy(example, name):
    """h_nec equals min_s min_i 2 Re(l)/|l|^2 of the reduced spectra (numpy)."""
    gs = example(name)
    assert analytic_bounds(gs).h_nec == pytest.approx(h_nec_oracle(gs.laplacians), rel=1e-9)


@pytest.mark.parametrize(("name", "exact"), [
    ("path-3", 2 / 3), ("star-5", 0.4), ("directed-ring-6", 1.0), ("leader-chain-4", 2.0),
])
def test_h_nec_closed_forms(example, name, exact):
    """Closed forms: path 2/3, star 2/5, directed ring 1 (every eigenvalue 1 - e^{i t} has
    2 Re/|.|^2 = 1) and the leader chain 2 (Jordan block at eigenvalue 1, exact spectrum)."""
    assert analytic_bounds(example(name)).h_nec == pytest.approx(exact, rel=1e-12)


def test_no_spanning_tree_gives_zero_h_nec(example):
    """two-leaders: consensus is impossible, h_nec = 0, no paper theorem applies."""
    b = analytic_bounds(example("two-leaders"))
    assert not b.consensus_possible
    assert b.h_nec == 0.0
    assert b.paper_bound is None and b.paper_theorem is None
    assert "G2" in b.paper_note


def test_theorem_labels(example):
    """Theorem 1 for one undirected graph, none for a directed switching set."""
    assert analytic_bounds(example("path-3")).paper_theorem == "Theorem 1"
    b = analytic_bounds(example("directed-switching-pair"))
    assert b.paper_theorem is None and b.paper_bound is None


@given(graph_set_specs(min_n=3, max_n=7, max_m=3, trees=True, undirected=True))
def test_undirected_bounds_match_laplacian_spectra(spec):
    """Undirected sets: paper bound = h_nec = min_s 2/lambda_n (numpy eigvalsh), Gershgorin
    bound = 1/max weighted degree, and it is below h_nec."""
    gs = spec.graph_set()
    b = analytic_bounds(gs)
    oracle = undirected_h_star(spec.laplacians())
    assert b.h_nec == pytest.approx(oracle, rel=1e-9)
    assert b.paper_bound == pytest.approx(oracle, rel=1e-9)
    dmax = max(float(np.max(np.diag(L))) for L in spec.laplacians())
    assert b.gershgorin_bound == pytest.approx(1 / dmax)
    assert b.gershgorin_bound <= b.h_nec * (1 + 1e-12)


@given(graph_set_specs(min_n=3, max_n=6, max_m=3, trees=True))
def test_rate_limits_match_numpy(spec):
    """At h = h_nec / 2 the limits are min Re(lambda) and max |1 - h lambda|^2 (numpy), and
    alpha_limit = min(rho, -ln(kappa)/2)."""
    gs = spec.graph_set()
    h_nec = analytic_bounds(gs).h_nec
    h = h_nec / 2
    b = analytic_bounds(gs, h)
    rho, kap = rate_limits_oracle(spec.laplacians(), h)
    # defective spectra are computed in floating point: allow their eps^(1/k) error
    assert b.rho_c_limit == pytest.approx(rho, rel=1e-4, abs=1e-6)
    assert b.kappa_limit == pytest.approx(kap, rel=1e-4, abs=1e-6)
    # kappa_limit = 0 happens exactly (e.g. K3 at h = 1/3: I - hL vanishes on the subspace)
    dt_exponent = math.inf if b.kappa_limit == 0 else -0.5 * math.log(b.kappa_limit)
    assert b.alpha_limit == pytest.approx(min(b.rho_c_limit, dt_exponent))
    assert b.rates_closed_form == (spec.undirected or gs.undirected or gs.m == 1)


def test_path3_rates_true_versus_paper(example):
    """path-3 at h = 0.6: true DT factor max(0.16, 0.64) = 0.64; the paper's k is 0.16."""
    b = analytic_bounds(example("path-3"), "0.6")
    lam = np.linalg.eigvalsh(example("path-3").laplacians[0])[1:]
    assert b.kappa_limit == pytest.approx(max((1 - 0.6 * lam) ** 2), rel=1e-12)
    assert b.kappa_limit == pytest.approx(0.64, rel=1e-12)
    assert b.rho_c_limit == pytest.approx(1.0)
    assert b.paper_rates.theorem == "Theorem 1"
    assert b.paper_rates.kappa == pytest.approx((1 - 0.6 * lam[0]) ** 2)  # 0.16
    assert b.paper_rates.kappa < b.kappa_limit
    assert b.alpha_limit == pytest.approx(min(1.0, -0.5 * math.log(0.64)))


def test_theorem3_paper_rates_formula(example):
    """Example 2 at h = 0.01: the paper's Theorem 3 rates use lambda_2 of each graph."""
    gs = example("paper-example-2")
    h = 0.01
    b = analytic_bounds(gs, h)
    lam2 = [sorted(np.linalg.eigvalsh(L))[1] for L in gs.laplacians]
    assert b.paper_rates.theorem == "Theorem 3"
    assert b.paper_rates.rho_c == pytest.approx(min(lam2))
    assert b.paper_rates.kappa == pytest.approx(1 + min(-2 * h * l + h * h * l * l
                                                        for l in lam2))
    rho, kap = rate_limits_oracle(gs.laplacians, h)
    assert b.rho_c_limit == pytest.approx(rho) and b.kappa_limit == pytest.approx(kap)


def test_directed_ring_rates(example):
    """Directed 6-ring: eigenvalues 1 - exp(2 pi i k/6); min Re = 1/2 and, at h = 1/2,
    max |1 - h lambda|^2 = 3/4."""
    b = analytic_bounds(example("directed-ring-6"), 0.5)
    lam = 1 - np.exp(2j * np.pi * np.arange(1, 6) / 6)
    assert b.rho_c_limit == pytest.approx(float(np.min(lam.real)))
    assert b.kappa_limit == pytest.approx(float(np.max(np.abs(1 - 0.5 * lam) ** 2)))
    assert b.kappa_limit == pytest.approx(0.75)


def test_graph_bounds_report_reduced_spectra(example):
    """Per-graph eigenvalues are the reduced spectra (numpy), with spanning-tree flags."""
    gs = example("directed-switching-pair")
    b = analytic_bounds(gs)
    for g, L in zip(b.graphs, gs.laplacians, strict=True):
        ours = np.sort_complex(np.array(g.eigenvalues))
        ref = np.sort_complex(reduced_eigenvalues(L))
        np.testing.assert_allclose(ours, ref, atol=1e-9)
        assert g.has_spanning_tree
        assert g.max_degree == pytest.approx(float(np.max(np.diag(L))))


def test_star_gershgorin(example):
    """star-5: Remark 1 gives 1/max d_ii = 1/4 < h_nec = 2/5."""
    b = analytic_bounds(example("star-5"))
    assert b.gershgorin_bound == pytest.approx(0.25)
    assert b.h_nec == pytest.approx(0.4)


@pytest.mark.parametrize("h", [0, -1, "nan", "abc", float("inf")])
def test_bad_h_raises_argument_error(example, h):
    """h must be a positive finite number."""
    with pytest.raises(ArgumentError):
        analytic_bounds(example("path-3"), h)


def test_to_dict_is_json_and_str_is_readable(example):
    """to_dict is JSON-serializable with the documented keys; str names h_nec."""
    b = analytic_bounds(example("path-3"), 0.6)
    d = json.loads(json.dumps(b.to_dict()))
    for key in ("h_nec", "paper_bound", "gershgorin_bound", "rho_c_limit", "kappa_limit",
                "paper_rates", "graphs"):
        assert key in d
    assert "h_nec" in str(b) and "paper" in str(b)


def test_nonlinear_protocol_bound_scales_the_undirected_bound():
    """Corollary 1: (gamma1 / gamma2^2) min_s 2/lambda_n, checked with networkx spectra."""
    graphs = [nx.path_graph(5), nx.cycle_graph(5)]
    gs = GraphSet.from_networkx(graphs)
    lam_n = [max(nx.laplacian_spectrum(g)) for g in graphs]
    assert nonlinear_protocol_bound(gs, 0.5, 2.0) == pytest.approx(
        0.5 / 4.0 * min(2 / x for x in lam_n))


@pytest.mark.parametrize(("g1", "g2"), [(0, 1), (2, 1), (-1, 1), (float("nan"), 1)])
def test_nonlinear_protocol_bound_rejects_bad_sectors(example, g1, g2):
    """Sector bounds must satisfy 0 < gamma1 <= gamma2."""
    with pytest.raises(ArgumentError):
        nonlinear_protocol_bound(example("path-3"), g1, g2)


def test_nonlinear_protocol_bound_rejects_directed_and_disconnected(example):
    """Corollary 1 needs undirected connected graphs."""
    with pytest.raises(ArgumentError):
        nonlinear_protocol_bound(example("paper-example-1"), 1, 1)
    disconnected = GraphSet.from_adjacency([[[0, 1, 0], [1, 0, 0], [0, 0, 0]]])
    with pytest.raises(ArgumentError):
        nonlinear_protocol_bound(disconnected, 1, 1)


def test_jordan_block_rate_limits_are_exact(example):
    """leader-chain-4 (L triangular, eigenvalues 1, 1, 1): at h = 1, min Re = 1 exactly and
    max |1 - h lambda|^2 = 0 exactly."""
    b = analytic_bounds(example("leader-chain-4"), 1)
    assert b.rho_c_limit == pytest.approx(1.0, rel=1e-9)
    assert b.kappa_limit == pytest.approx(0.0, abs=1e-15)


def test_analytic_bounds_exported_names():
    """The public API exposes analytic_bounds and AnalyticBounds."""
    assert isinstance(analytic_bounds(GraphSet.example("path-3")), lmicons.AnalyticBounds)
