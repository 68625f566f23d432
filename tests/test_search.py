"""max_certified_h and max_decay_rate against closed forms and independent checks."""

from __future__ import annotations

import math
from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
from conftest import (
    h_nec_oracle,
    independent_check,
    independent_check_certificate,
    rate_limits_oracle,
    reduced_eigenvalues,
    switching_products_spectral_radius,
    undirected_h_star,
)

import lmicons
from lmicons import ArgumentError, GraphSet, Verdict, max_certified_h, max_decay_rate
from lmicons.proofs.verify import verify_lmis

RTOL = 1e-6


def weighted(g: nx.Graph, seed: int) -> nx.Graph:
    """A copy of g with random weights from {1, 2, 1/2, 3/2}."""
    rng = np.random.default_rng(seed)
    g = g.copy()
    for u, v in g.edges:
        g.edges[u, v]["weight"] = float(rng.choice([1.0, 2.0, 0.5, 1.5]))
    return g


def connected_gnp(n: int, p: float, seed: int) -> nx.Graph:
    for k in range(100):
        g = nx.gnp_random_graph(n, p, seed=seed * 1000 + k)
        if nx.is_connected(g):
            return g
    raise AssertionError("no connected graph drawn")  # pragma: no cover


UNDIRECTED_SETS = {
    "gnp-6": [connected_gnp(6, 0.5, 1)],
    "gnp-weighted-pair": [weighted(connected_gnp(7, 0.4, 2), 2), connected_gnp(7, 0.5, 3)],
    "tree-cycle-complete": [nx.random_labeled_tree(8, seed=4), nx.cycle_graph(8),
                            nx.complete_graph(8)],
    "petersen-weighted": [weighted(nx.petersen_graph(), 5)],
    "wheel-ladder": [nx.wheel_graph(6), weighted(nx.ladder_graph(3), 6)],
}


def chord_ring(n: int, chords: list[tuple[int, int, float]]) -> np.ndarray:
    """Directed ring 0 -> 1 -> ... -> n-1 -> 0 (agent i+1 listens to i) plus chords
    (i listens to j with weight w)."""
    A = np.zeros((n, n))
    for i in range(n):
        A[(i + 1) % n, i] = 1.0
    for i, j, w in chords:
        A[i, j] = w
    return A


SINGLE_DIGRAPHS = {
    "ring-4": chord_ring(4, []),
    "ring-5-chord": chord_ring(5, [(0, 2, 1.0)]),
    "ring-5-two-chords": chord_ring(5, [(0, 2, 2.0), (3, 1, 0.5)]),
    "ring-6-chords": chord_ring(6, [(2, 5, 1.5), (4, 0, 1.0), (1, 3, 0.5)]),
    "ring-7-chord": chord_ring(7, [(3, 6, 2.0)]),
}


def assert_valid_certificate(cert):
    assert cert is not None
    assert lmicons.check(cert).valid
    assert independent_check_certificate(cert)


# ---------------------------------------------------------------------------- max h
@pytest.mark.parametrize("key", sorted(UNDIRECTED_SETS))
def test_max_h_undirected_equals_two_over_lambda_max(key):
    """Undirected sets: h_lo within rtol of min_s 2/lambda_n(L_s) (numpy), h_hi above it,
    no SDP solved, and the certificate is valid."""
    gs = GraphSet.from_networkx(UNDIRECTED_SETS[key])
    oracle = undirected_h_star(gs.laplacians)
    r = max_certified_h(gs, rtol=RTOL)
    assert r.verdict is Verdict.CERTIFIED
    assert r.h_lo <= oracle * (1 + 1e-12)
    assert r.h_lo >= oracle * (1 - RTOL)
    assert r.h_hi >= oracle * (1 - 1e-12)
    assert r.h_hi_basis == "h_nec"
    assert r.sdp_solves == 0
    assert r.paper_bound == pytest.approx(oracle, rel=1e-9)
    assert_valid_certificate(r.certificate)
    assert Fraction(r.h_lo) <= r.certificate.h
    assert float(r.certificate.h) == pytest.approx(r.h_lo, rel=1e-15)


@pytest.mark.parametrize("key", sorted(SINGLE_DIGRAPHS))
def test_max_h_single_digraph_equals_h_nec(key):
    """One digraph with complex eigenvalues (diagonalizable): h_lo within rtol of
    h_nec = min 2 Re(l)/|l|^2 (numpy), h_lo <= h_hi, valid certificate."""
    A = SINGLE_DIGRAPHS[key]
    gs = GraphSet.from_adjacency([A])
    ev = reduced_eigenvalues(gs.laplacians[0])
    assert np.any(np.abs(ev.imag) > 1e-6)  # complex spectrum
    gaps = [abs(a - b) for i, a in enumerate(ev) for b in ev[i + 1:]]
    assert min(gaps) > 1e-3  # distinct eigenvalues: diagonalizable
    oracle = h_nec_oracle(gs.laplacians)
    r = max_certified_h(gs, rtol=RTOL)
    assert r.verdict is Verdict.CERTIFIED
    assert oracle * (1 - RTOL) <= r.h_lo <= oracle * (1 + 1e-12)
    assert r.h_lo <= r.h_hi
    assert r.h_hi >= oracle * (1 - 1e-12)
    assert_valid_certificate(r.certificate)


@pytest.mark.parametrize(("name", "rounded"), [("paper-example-1", 0.8112),
                                               ("paper-example-2", 0.4155)])
def test_max_h_paper_examples_round_to_the_paper(example, name, rounded):
    """The paper's bounds 0.8112 and 0.4155 come out (to 4 digits), certified, matching
    numpy's h_nec within rtol."""
    gs = example(name)
    r = max_certified_h(gs)
    assert round(r.h_lo, 4) == rounded
    assert r.h_lo == pytest.approx(h_nec_oracle(gs.laplacians), rel=RTOL)
    assert round(r.paper_bound, 4) == rounded
    assert_valid_certificate(r.certificate)


def test_max_h_directed_switching_pair_bracket(switching_pair_max_h, example):
    """The switching pair's CQLF limit is about 0.7507, strictly below each mode's
    h_nec = 0.811171: h_lo in [0.750, 0.7508], h_lo <= h_hi <= h_nec (numpy)."""
    r = switching_pair_max_h
    gs = example("directed-switching-pair")
    h_nec = h_nec_oracle(gs.laplacians)
    assert r.verdict is Verdict.CERTIFIED
    assert 0.750 <= r.h_lo <= 0.7508
    assert r.h_lo <= r.h_hi <= h_nec * (1 + 1e-12)
    assert r.h_nec == pytest.approx(h_nec, rel=1e-9)
    assert r.h_hi_basis == "solver"
    assert r.gap <= 10 * RTOL
    assert r.sdp_solves > 0
    assert_valid_certificate(r.certificate)


def test_switching_pair_certificate_fails_just_above_h_hi(switching_pair_max_h):
    """The same P does not certify h slightly above h_hi (lmicons' exact check and the
    independent Fraction check agree), and it does certify a smaller h."""
    cert = switching_pair_max_h.certificate
    above = Fraction(switching_pair_max_h.h_hi) * (1 + Fraction(1, 10**4))
    res = verify_lmis(cert.graph_set, above, Fraction(0), Fraction(1), cert.P)
    assert not res.valid
    assert "DT" in res.reason
    assert not independent_check(cert.graph_set.adjacency, above, 0, 1, cert.P)
    below = cert.h / 2
    assert verify_lmis(cert.graph_set, below, Fraction(0), Fraction(1), cert.P).valid


def test_switching_pair_no_cqlf_above_h_hi(switching_pair_max_h, example):
    """certify() agrees with the bracket: just above h_hi (0.1% above) no CQLF is found."""
    h = round(switching_pair_max_h.h_hi * 1.001, 6)
    r = lmicons.certify(example("directed-switching-pair"), h, degree=2)
    assert r.verdict is Verdict.INCONCLUSIVE


def test_switching_pair_products_are_stable_at_h_lo(switching_pair_max_h, example):
    """A CQLF at h_lo implies every DT switching product is a contraction: brute force
    over all words of length <= 8 gives spectral radius < 1 at h_lo, while some cycle
    already diverges at h = 0.81 < h_nec."""
    Ls = example("directed-switching-pair").laplacians
    assert switching_products_spectral_radius(Ls, switching_pair_max_h.h_lo, 8) < 1
    assert switching_products_spectral_radius(Ls, 0.81, 6) > 1


def test_max_h_jordan_block(example):
    """leader-chain-4 (Jordan block, h_nec = 2 exactly): every h < 2 admits a CQLF; the
    search certifies a large h below 2 and brackets with a proved h_hi >= 2."""
    r = max_certified_h(example("leader-chain-4"))
    assert r.verdict is Verdict.CERTIFIED
    assert 1.9 <= r.h_lo < 2
    assert r.h_hi >= 2 and r.h_hi_basis == "h_nec"
    assert_valid_certificate(r.certificate)


def test_max_h_disproved_without_spanning_tree(example):
    """two-leaders: no h works; DISPROVED with the spanning-tree disproof, no certificate."""
    r = max_certified_h(example("two-leaders"))
    assert r.verdict is Verdict.DISPROVED
    assert r.h_lo == 0.0 and r.certificate is None
    assert r.disproof.kind == "no-spanning-tree"


def test_max_h_progress_reports_every_step(example):
    """The progress callback sees exactly the steps of the trace, in order."""
    seen = []
    r = max_certified_h(example("directed-switching-pair"), rtol=1e-4, progress=seen.append,
                          degree=2)
    assert [s.index for s in seen] == [s.index for s in r.trace]
    assert all(isinstance(s, lmicons.SearchStep) for s in seen)
    assert any(s.kind == "exact-check" and s.status == "valid" for s in r.trace)


def test_max_h_looser_rtol_still_within_tolerance():
    """rtol = 1e-3 on an undirected set gives h_lo within 1e-3 of 2/lambda_n."""
    gs = GraphSet.from_networkx([nx.path_graph(6), nx.star_graph(5)])
    oracle = undirected_h_star(gs.laplacians)
    r = max_certified_h(gs, rtol=1e-3)
    assert oracle * (1 - 1e-3) <= r.h_lo <= oracle


@pytest.mark.parametrize("rtol", [0, -1e-6, float("nan"), float("inf"), 1.0, 1e-13, "abc",
                                  None])
def test_max_h_bad_rtol_raises(example, rtol):
    """rtol must be a number in [1e-12, 0.5]."""
    with pytest.raises(ArgumentError, match="rtol"):
        max_certified_h(example("path-3"), rtol=rtol)


@pytest.mark.parametrize("max_solves", [-1, 1.5, "10"])
def test_max_h_bad_max_solves_raises(example, max_solves):
    """max_solves must be a non-negative integer."""
    with pytest.raises(ArgumentError, match="max_solves"):
        max_certified_h(example("path-3"), max_solves=max_solves)


# A directed switching set (5 agents, 2 graphs) found by a random search: certify() proves
# h = 0.62 but max_certified_h stops at h_lo = 0.5918 with h_hi = h_nec = 2/3.
UNDER_REACH = [
    [[0, 0, 0, 2, 1], [0, 0, 0, 2, 1], [0, 1, 0, 0, 0], [0, 0, 0, 0, 0], [0, 0, 0, 2, 0]],
    [[0, "3/2", 1, 0, 0], [0, 0, 1, 0, 0], [0, 0, 0, 0, 0], [0, 0, 1, 0, 0],
     [0, 1, 0, 0, 0]],
]


def test_max_h_is_at_least_any_h_certify_proves():
    """h_lo from max_certified_h is not below an h that certify() proves exactly."""
    gs = GraphSet.from_adjacency(UNDER_REACH)
    proved = lmicons.certify(gs, "0.62")
    assert proved.verdict is Verdict.CERTIFIED
    assert proved.certificate.check().valid
    r = max_certified_h(gs)
    assert r.h_lo >= 0.62 * (1 - RTOL)


def test_max_solves_zero_means_no_sdp(example):
    """With a budget of 0 SDP solves, none is solved (the result may be less tight)."""
    gs = example("directed-switching-pair")
    assert max_certified_h(gs, max_solves=0).sdp_solves == 0
    assert max_decay_rate(gs, "0.5", max_solves=0).sdp_solves == 0


@pytest.mark.parametrize("budget", [1, 2, 5])
def test_max_certified_h_respects_a_positive_budget(example, budget):
    """A positive budget bounds the number of SDP solves of max_certified_h."""
    r = max_certified_h(example("directed-switching-pair"), max_solves=budget, degree=2)
    assert r.sdp_solves <= budget
    assert r.verdict is Verdict.CERTIFIED
    assert_valid_certificate(r.certificate)


# ---------------------------------------------------------------------------- decay rates
def assert_rates_equal_closed_form(r, laplacians, h):
    """rho_c and kappa (via its exponent -ln kappa) equal the mode-wise limits within
    1e-6 relative, never better than the limits; all three certificates valid."""
    rho, kap = rate_limits_oracle(laplacians, h)
    assert r.verdict is Verdict.CERTIFIED
    assert r.rho_c <= rho * (1 + 1e-12)
    assert r.rho_c == pytest.approx(rho, rel=1e-6)
    assert r.kappa >= kap * (1 - 1e-12)
    assert -math.log(r.kappa) == pytest.approx(-math.log(kap), rel=1e-6)
    alpha = min(rho, -0.5 * math.log(kap))
    assert r.alpha <= alpha * (1 + 1e-12)
    assert r.alpha == pytest.approx(alpha, rel=1e-6)
    hq = lmicons.proofs.exact.to_fraction(h)
    for cert in (r.certificate, r.rho_c_certificate, r.kappa_certificate):
        assert_valid_certificate(cert)
        assert cert.h == hq
    assert r.rho_c_certificate.kappa == 1 and r.kappa_certificate.rho_c == 0
    assert float(r.rho_c_certificate.rho_c) == pytest.approx(r.rho_c, rel=1e-12)
    assert float(r.kappa_certificate.kappa) == pytest.approx(r.kappa, rel=1e-12)


@pytest.mark.parametrize("key", sorted(UNDIRECTED_SETS))
@pytest.mark.parametrize("t", [0.3, 0.8])
def test_decay_rates_undirected_closed_forms(key, t):
    """Undirected sets: rho_c = min_s lambda_2, kappa = max_s max_i (1 - h lambda_i)^2."""
    gs = GraphSet.from_networkx(UNDIRECTED_SETS[key])
    h = round(t * undirected_h_star(gs.laplacians), 6)
    r = max_decay_rate(gs, h)
    assert_rates_equal_closed_form(r, gs.laplacians, h)
    lam2 = min(sorted(np.linalg.eigvalsh(L))[1] for L in gs.laplacians)
    assert r.rho_c == pytest.approx(lam2, rel=1e-6)
    assert r.sdp_solves == 0


@pytest.mark.parametrize("key", sorted(SINGLE_DIGRAPHS) + ["paper-example-1"])
@pytest.mark.parametrize("t", [0.25, 0.75])
def test_decay_rates_single_digraph_closed_forms(example, key, t):
    """One diagonalizable digraph: rho_c = min Re(l), kappa = max |1 - h l|^2 (numpy)."""
    gs = (example(key) if key == "paper-example-1"
          else GraphSet.from_adjacency([SINGLE_DIGRAPHS[key]]))
    h = round(t * h_nec_oracle(gs.laplacians), 6)
    r = max_decay_rate(gs, h)
    assert_rates_equal_closed_form(r, gs.laplacians, h)


def test_decay_rate_path3_is_0_64_not_0_16(example):
    """path-3 at h = 0.6: the certified DT factor is the true 0.64, not the paper's 0.16;
    rho_c = lambda_2 = 1; alpha = min(1, -ln(0.64)/2)."""
    gs = example("path-3")
    r = max_decay_rate(gs, "0.6")
    assert_rates_equal_closed_form(r, gs.laplacians, 0.6)
    assert r.kappa == pytest.approx(0.64, rel=1e-6)
    assert r.paper_rates.kappa == pytest.approx(0.16)
    assert r.alpha == pytest.approx(-0.5 * math.log(0.64), rel=1e-6)


def test_decay_rate_directed_switching_pair_is_sound(example):
    """Directed switching set: rates are only bounded by the mode-wise limits; each
    certificate is valid and none beats the limits."""
    gs = example("directed-switching-pair")
    r = max_decay_rate(gs, "0.5")
    rho, kap = rate_limits_oracle(gs.laplacians, 0.5)
    assert r.verdict is Verdict.CERTIFIED
    assert 0 < r.rho_c <= rho * (1 + 1e-12)
    assert kap * (1 - 1e-12) <= r.kappa < 1
    assert 0 < r.alpha <= min(rho, -0.5 * math.log(kap)) * (1 + 1e-12)
    for cert in (r.certificate, r.rho_c_certificate, r.kappa_certificate):
        assert_valid_certificate(cert)


def test_decay_rate_disproved_cases(example):
    """No spanning tree, or h >= h_nec (path-3 at exactly 2/3): DISPROVED, no certificate."""
    for gs, h in ((example("two-leaders"), "0.1"), (example("path-3"), Fraction(2, 3))):
        r = max_decay_rate(gs, h)
        assert r.verdict is Verdict.DISPROVED
        assert r.certificate is None and r.disproof is not None


@pytest.mark.parametrize(("h", "rtol"), [(0, 1e-6), (-1, 1e-6), ("nan", 1e-6), (0.1, 0),
                                         (0.1, 2.0)])
def test_decay_rate_bad_arguments(example, h, rtol):
    """h must be > 0 and finite, rtol in [1e-12, 0.5]."""
    with pytest.raises(ArgumentError):
        max_decay_rate(example("path-3"), h, rtol=rtol)


# A directed switching set (6 agents, 2 graphs, found by hypothesis): the probe's SDP P is
# nearly singular (it cannot start a Dinkelbach chain nor survive rounding), P = I certifies
# nothing, yet a CT common Lyapunov function exists: the search must still certify some h.
ILL_CONDITIONED_PROBE = [
    [[0, 0, 0, 0, 0, 0], [1, 0, 0, 2, 0, 1], ["1/2", 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0],
     [1, 0, 0, 0, 0, 0], ["3/2", 0, 0, 2, 0, 0]],
    [[0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], ["3/2", 0, 0, 0, 0, 0], [0, 2, 0, 0, 0, 0],
     [0, 0, 0, "1/2", 0, 0], [0, 0, 0, 2, "3/2", 0]],
]


def test_search_recovers_from_an_ill_conditioned_probe():
    """max_certified_h certifies an h when certify() does at a small h (here h = 0.01)."""
    gs = GraphSet.from_adjacency(ILL_CONDITIONED_PROBE)
    assert lmicons.certify(gs, "0.01").verdict is Verdict.CERTIFIED
    r = max_certified_h(gs, degree=2)
    assert r.verdict is Verdict.CERTIFIED
    assert r.certificate.check().valid
    assert r.h_lo >= 0.01
