"""Counterexample search (lmicons.counterexamples.falsify) and the rigorous cycle check
(lmicons.counterexamples.cycles).

Oracles used here and built by the tests themselves:

* the joint spectral radius of the classic pair A = [[1, 1], [0, 1]], B = A^T is the golden
  ratio phi, attained by AB (rho(AB) = phi^2), so c {A, B} has a product with spectral radius
  >= 1 iff c >= 1/phi;
* Jury's test for 2 x 2 rational matrices (z^2 - t z + d is Schur iff |d| < 1 and
  |t| < 1 + d), exact, with Fractions;
* exact DT transition matrices prod (I - h Lrat_s) over the rationals (python-flint
  ``fmpq_mat``), built from the exact Laplacians in the basis y_i = x_i - x_n, decided by
  Schur-Cohn (``lmicons.proofs.exact.is_schur_stable``) on their characteristic polynomial;
* floating-point transition matrices in an orthonormal basis of the disagreement subspace
  (QR, not lmicons' Helmert basis) with ``scipy.linalg.expm`` for CT flows;
* brute force over every product of short length (numpy).
"""

from __future__ import annotations

import itertools
import json
import math
from fractions import Fraction

import flint
import numpy as np
import pytest
import scipy.linalg as sla
from conftest import (
    EXAMPLES,
    disagreement_basis,
    laplacian_float,
    lrat_exact,
    undirected_h_star,
)
from hypothesis import given
from hypothesis import strategies as st

import lmicons
from lmicons import (
    ArgumentError,
    Counterexample,
    GraphSet,
    Verdict,
    analytic_bounds,
    check_cycle,
    find_counterexample,
    find_growing_product,
    smallest_falsified_h,
)
from lmicons.counterexamples.disproof import h_nec_upper
from lmicons.proofs.exact import fraction_str, is_schur_stable

PHI = (1 + math.sqrt(5)) / 2
A_GOLD = np.array([[1.0, 1.0], [0.0, 1.0]])
B_GOLD = A_GOLD.T
A_GOLD_Q = ((Fraction(1), Fraction(1)), (Fraction(0), Fraction(1)))
B_GOLD_Q = ((Fraction(1), Fraction(0)), (Fraction(1), Fraction(1)))


# ---------------------------------------------------------------------------- oracles
def rho(M: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(M)))) if M.size else 0.0


def word_product(mats, word) -> np.ndarray:
    """``M[w_last] ... M[w_first]`` (first letter applied first)."""
    T = np.eye(mats[0].shape[0])
    for i in word:
        T = mats[i] @ T
    return T


def brute_growth(mats, max_len: int) -> dict[int, float]:
    """``max rho(product)^(1/l)`` over every word of each length ``l <= max_len``."""
    return {l: max(rho(word_product(mats, w)) ** (1.0 / l)
                   for w in itertools.product(range(len(mats)), repeat=l))
            for l in range(1, max_len + 1)}


def qmul(X, Y):
    return tuple(tuple(sum((X[i][k] * Y[k][j] for k in range(len(Y))), Fraction(0))
                       for j in range(len(Y[0]))) for i in range(len(X)))


def gold_word_exact(c: Fraction, word) -> tuple:
    """Exact product ``c^len * (M[w_last] ... M[w_first])`` of the golden pair."""
    letters = (A_GOLD_Q, B_GOLD_Q)
    T = ((Fraction(1), Fraction(0)), (Fraction(0), Fraction(1)))
    for i in word:
        T = qmul(letters[i], T)
    s = c ** len(word)
    return tuple(tuple(s * v for v in row) for row in T)


def jury_schur_2x2(M) -> bool:
    """Exact: both eigenvalues of the rational 2 x 2 matrix ``M`` have modulus < 1."""
    t = M[0][0] + M[1][1]
    d = M[0][0] * M[1][1] - M[0][1] * M[1][0]
    return abs(d) < 1 and abs(t) < 1 + d


def fmpq_of(rows) -> flint.fmpq_mat:
    return flint.fmpq_mat([[flint.fmpq(Fraction(v).numerator, Fraction(v).denominator)
                            for v in row] for row in rows])


def flint_schur(rows) -> bool:
    """Schur stability of a rational matrix via python-flint's exact charpoly."""
    return is_schur_stable(fmpq_of(rows).charpoly())


def exact_dt_cycle_schur(gs: GraphSet, h, cycle) -> bool:
    """Exact: is ``T = prod (I - h Lrat_g)`` (first step rightmost) Schur stable?

    ``Lrat`` is built here from the exact Laplacians (``(L_ij - L_nj)``), not by lmicons.
    """
    h = Fraction(h)
    k = gs.n - 1
    lap = dict(zip(gs.graph_names, gs.exact_laplacians, strict=True))
    T = fmpq_of([[int(i == j) for j in range(k)] for i in range(k)])
    for step in cycle:
        assert step[0] == "DT"
        Lr = lrat_exact(lap[step[1]])
        T = fmpq_of([[int(i == j) - h * Lr[i][j] for j in range(k)] for i in range(k)]) * T
    return is_schur_stable(T.charpoly())


def float_cycle_rho(gs: GraphSet, h, cycle) -> float:
    """Spectral radius of the cycle on the disagreement subspace, in a QR basis."""
    Q = disagreement_basis(gs.n)
    lbar = {g: Q.T @ laplacian_float(A) @ Q
            for g, A in zip(gs.graph_names, gs.adjacency, strict=True)}
    k = gs.n - 1
    T = np.eye(k)
    for step in cycle:
        Lb = lbar[step[1]]
        if step[0] == "DT":
            A = np.eye(k) - float(Fraction(h)) * Lb
        else:
            A = sla.expm(-float(Fraction(step[2])) * Lb)
        T = A @ T
    return rho(T)


def graph_h_nec(gs: GraphSet) -> dict[str, float]:
    """Each graph's own DT limit (lmicons' rigorous per-graph values)."""
    return {g.graph: g.h_nec for g in analytic_bounds(gs).graphs}


# ---------------------------------------------------------------------------- 1. matrices
@pytest.mark.parametrize("c", [0.6181, 0.61804, 0.65])
def test_golden_pair_above_threshold_is_found(c):
    """c > 1/phi: the search finds a product with rho >= 1; AB itself is among them; every
    reported word is exactly unstable (Jury's test and flint's Schur-Cohn agree)."""
    assert c > 1 / PHI
    r = find_growing_product([c * A_GOLD, c * B_GOLD], max_length=8)
    assert r.words
    assert {(0, 1), (1, 0)} <= set(r.words)
    assert len(r.words[0]) == 2            # shortest first: no single letter has rho >= 1
    cq = Fraction(str(c))
    for w, rad in zip(r.words, r.radii, strict=True):
        assert abs(rad - rho(word_product([c * A_GOLD, c * B_GOLD], w))) <= 1e-12 * rad
        M = gold_word_exact(cq, w)
        assert not jury_schur_2x2(M)
        assert not flint_schur(M)
    # the JSR c*phi bounds every product's growth and AB attains it
    assert abs(r.best_growth - c * PHI) <= 1e-12 * c * PHI
    assert r.exhaustive and r.growth_upper >= c * PHI * (1 - 1e-12)


@pytest.mark.parametrize("c", [Fraction(6181, 10000), Fraction(618034, 1000000),
                               Fraction(5, 8), Fraction(618033, 1000000), Fraction(618, 1000)])
def test_golden_pair_rational_c_exact_decision(c):
    """Rational c on both sides of 1/phi (618034/10^6 is 1.1e-8 above, 618033/10^6 1.0e-6
    below): c >= 1/phi iff c^2 + c - 1 >= 0 (1/phi is the positive root), decided over the
    rationals; the search finds AB exactly then, and the exact decision on AB agrees."""
    above = c * c + c - 1 >= 0
    cf = float(c)
    r = find_growing_product([cf * A_GOLD, cf * B_GOLD], max_length=6)
    assert bool(r.words) is above
    if above:
        assert (0, 1) in r.words
    else:
        assert r.exhaustive and r.growth_upper <= 1.0
    AB = gold_word_exact(c, (0, 1))
    assert flint_schur(AB) is (not above)
    assert jury_schur_2x2(AB) is (not above)
    # the char poly of c^2 AB is z^2 - 3 c^2 z + c^4 (AB has eigenvalues phi^2, phi^-2)
    coeffs = [Fraction(int(x.p), int(x.q)) for x in fmpq_of(AB).charpoly().coeffs()]
    assert coeffs == [c ** 4, -3 * c ** 2, 1]


@pytest.mark.parametrize("c", [0.618, 0.6, 0.5])
def test_golden_pair_below_threshold_none_found(c):
    """c < 1/phi: no product found, the search is exhaustive with growth_upper <= 1
    (Gripenberg), and every product of length <= 8 is Schur stable exactly."""
    assert c < 1 / PHI
    r = find_growing_product([c * A_GOLD, c * B_GOLD], max_length=12)
    assert r.words == () and r.radii == ()
    assert r.exhaustive and r.growth_upper is not None and r.growth_upper <= 1.0
    cq = Fraction(str(c))
    for length in range(1, 9):
        for w in itertools.product((0, 1), repeat=length):
            assert jury_schur_2x2(gold_word_exact(cq, w))


def test_golden_pair_best_growth_approaches_jsr_from_below():
    """With a target below the JSR (0.6 phi = 0.9708) the search runs long; its best growth
    is rho(cA) = c at length 1, then c phi (attained by AB), never above c phi, and the
    Gripenberg bound stays >= c phi."""
    c, jsr = 0.6, 0.6 * PHI
    prev = 0.0
    for L in (1, 2, 4, 8, 12):
        r = find_growing_product([c * A_GOLD, c * B_GOLD], max_length=L, target=0.9)
        assert r.best_growth >= prev
        assert r.best_growth <= jsr * (1 + 1e-12)
        if L == 1:
            assert abs(r.best_growth - c) <= 1e-12
        else:
            assert abs(r.best_growth - jsr) <= 1e-12
        assert r.exhaustive and r.growth_upper >= jsr * (1 - 1e-12)
        for w in r.words:                    # reported: rho >= 0.9 (found: AB, BA)
            assert rho(word_product([c * A_GOLD, c * B_GOLD], w)) >= 0.9 * (1 - 1e-12)
        prev = r.best_growth


@st.composite
def letter_sets(draw):
    k = draw(st.integers(1, 3))
    N = draw(st.integers(1, 3))
    scale = draw(st.sampled_from([0.3, 0.45, 0.6, 0.8]))
    ints = st.lists(st.lists(st.integers(-3, 3), min_size=k, max_size=k), min_size=k,
                    max_size=k)
    return [scale * np.array(draw(ints), dtype=float) for _ in range(N)]


@st.composite
def spd_matrices(draw, k: int):
    R = np.array(draw(st.lists(st.lists(st.integers(-2, 2), min_size=k, max_size=k),
                               min_size=k, max_size=k)), dtype=float)
    return R.T @ R + np.eye(k)


@pytest.mark.parametrize("target", [0.5, 0.8, 1.0, 1.5])
@given(data=st.data(), mats=letter_sets(), max_length=st.integers(1, 5),
       use_p=st.booleans())
def test_growing_product_properties(target, data, mats, max_length, use_p):
    """Random letters: reported words really reach target (numpy, recomputed here); the
    best growth lies between the letters' radii and the brute-force maximum; when the
    search is exhaustive, its Gripenberg bound is above every product's growth and every
    product reaching target (brute force) has a reported word at most as long."""
    k = mats[0].shape[0]
    P = data.draw(spd_matrices(k)) if use_p else None
    r = find_growing_product(mats, max_length=max_length, target=target, norm_P=P)
    assert len(r.words) == len(r.radii)
    for w, rad in zip(r.words, r.radii, strict=True):
        assert 1 <= len(w) <= max_length and all(0 <= i < len(mats) for i in w)
        mine = rho(word_product(mats, w))
        assert mine >= target * (1 - 1e-9)
        assert abs(mine - rad) <= 1e-9 * max(1.0, mine)
    brute = brute_growth(mats, 5)
    assert r.best_growth >= brute[1] * (1 - 1e-12)
    assert r.best_growth <= max(brute[l] for l in range(1, max_length + 1)) * (1 + 1e-9)
    if r.exhaustive:
        assert r.growth_upper is not None
        assert r.best_growth <= r.growth_upper
        assert max(brute.values()) <= r.growth_upper * (1 + 1e-9)        # Gripenberg
        for l in range(1, max_length + 1):
            if any(rho(word_product(mats, w)) >= target * (1 + 1e-6)
                   for w in itertools.product(range(len(mats)), repeat=l)):
                assert r.words and len(r.words[0]) <= l, (l, r)
                break


@given(data=st.data(), others=st.lists(
    st.lists(st.lists(st.integers(-2, 2), min_size=2, max_size=2), min_size=2, max_size=2),
    max_size=2), modulus=st.floats(1.01, 2.0), theta=st.floats(0.1, 3.0),
       use_p=st.booleans())
def test_planted_rotation_found_at_length_one(data, others, modulus, theta, use_p):
    """A letter r R(theta) with r > 1 has rho = r >= 1: it is reported as a word of length 1
    (and the shortest words come first)."""
    rot = modulus * np.array([[math.cos(theta), -math.sin(theta)],
                              [math.sin(theta), math.cos(theta)]])
    mats = [0.4 * np.array(m, dtype=float) for m in others]
    pos = data.draw(st.integers(0, len(mats)))
    mats.insert(pos, rot)
    P = data.draw(spd_matrices(2)) if use_p else None
    r = find_growing_product(mats, max_length=3, norm_P=P)
    assert (pos,) in r.words
    assert len(r.words[0]) == 1
    assert r.radii[r.words.index((pos,))] == pytest.approx(modulus, rel=1e-12)


@given(modulus=st.floats(0.5, 1 - 1e-9), theta=st.floats(0.0, 3.0),
       max_length=st.integers(1, 6))
def test_near_miss_letter_is_not_reported(modulus, theta, max_length):
    """One normal letter r R(theta) with r < 1: every product has rho = r^l < 1, so nothing
    is reported, and the exhaustive Gripenberg bound is <= 1 (it is a contraction)."""
    rot = modulus * np.array([[math.cos(theta), -math.sin(theta)],
                              [math.sin(theta), math.cos(theta)]])
    r = find_growing_product([rot], max_length=max_length)
    assert r.words == ()
    assert r.exhaustive and r.growth_upper <= 1.0
    assert r.best_growth == pytest.approx(modulus, rel=1e-12)


def test_target_above_one_is_complete():
    """target > 1: a product of length 3 with rho = 1.2^3 = 1.728 >= 1.5 exists; the
    exhaustive search must report it (pruning per letter at 1.5 would wrongly discard the
    letter 1.2 at length 1)."""
    r = find_growing_product([np.array([[1.2]])], max_length=3, target=1.5)
    assert r.exhaustive
    assert (0, 0, 0) in r.words
    assert r.radii[r.words.index((0, 0, 0))] == pytest.approx(1.728)
    assert r.growth_upper >= 1.2


@pytest.mark.parametrize("mats, kw, needle", [
    ([], {}, "no matrices"),
    ([np.eye(2), np.eye(3)], {}, "matrix 1"),
    ([np.ones((2, 3))], {}, "matrix 0"),
    ([np.eye(2), np.array([[1.0, np.nan], [0.0, 1.0]])], {}, "non-finite"),
    ([np.eye(2), np.array([[1.0, np.inf], [0.0, 1.0]])], {}, "non-finite"),
    ([np.eye(2)], {"max_length": 0}, "max_length"),
    ([np.eye(2)], {"target": 0.0}, "target"),
    ([np.eye(2)], {"target": -1.0}, "target"),
])
def test_growing_product_input_errors(mats, kw, needle):
    with pytest.raises(ArgumentError, match=needle):
        find_growing_product(mats, **kw)


# ---------------------------------------------------------------------------- 2. check_cycle
SPANNING = [name for name in EXAMPLES if name != "two-leaders"]


@pytest.mark.parametrize("name", SPANNING)
def test_single_dt_mode_around_h_nec(example, name):
    """Each graph's DT mode alone: proved not to converge just above its own limit, not
    proved just below; at h below the set's h_nec no single mode is proved."""
    gs = example(name)
    b = analytic_bounds(gs)
    if gs.undirected:                               # independent oracle for the limit
        assert b.h_nec == pytest.approx(undirected_h_star(gs.laplacians), rel=1e-12)
    for g, hg in graph_h_nec(gs).items():
        above = Fraction(hg) * (1 + Fraction(1, 10**6))
        below = Fraction(hg) * (1 - Fraction(1, 10**6))
        up = check_cycle(gs, above, [("DT", g)])
        assert up.valid and bool(up)
        assert 1.0 <= up.rho_lower <= up.rho * (1 + 1e-9)
        assert float_cycle_rho(gs, above, [("DT", g)]) >= 1 - 1e-9
        down = check_cycle(gs, below, [("DT", g)])
        assert not down.valid and not bool(down)
        assert check_cycle(gs, below, [("DT", g)] * 3).valid is False
    low = Fraction(b.h_nec) * Fraction(99, 100)
    for g in gs.graph_names:
        assert not check_cycle(gs, low, [("DT", g)]).valid


def test_path3_exactly_on_the_unit_circle(example):
    """path-3 at h = 2/3: 1 - (2/3) 3 = -1, an eigenvalue exactly on the unit circle:
    proved (a repeated mode does not converge); just below it is not."""
    gs = example("path-3")
    c = check_cycle(gs, "2/3", [("DT", "P3")])
    assert c.valid and c.rho_lower <= 1.0 <= c.rho * (1 + 1e-12)
    assert check_cycle(gs, "2/3", [("DT", "P3"), ("DT", "P3")]).valid
    assert not check_cycle(gs, Fraction(2, 3) - Fraction(1, 10**15), [("DT", "P3")]).valid
    # the independent exact oracle agrees on both sides
    assert not exact_dt_cycle_schur(gs, Fraction(2, 3), [("DT", "P3")])
    assert exact_dt_cycle_schur(gs, Fraction(2, 3) - Fraction(1, 10**15), [("DT", "P3")])


def test_graph_without_spanning_tree_never_converges(example):
    """two-leaders' G2 has no spanning tree: its DT map keeps eigenvalue 1 at every h."""
    gs = example("two-leaders")
    for h in ("1/100", "1/2", "3"):
        assert check_cycle(gs, h, [("DT", "G2")]).valid
        assert not exact_dt_cycle_schur(gs, h, [("DT", "G2")])


SWITCHING_HS = [Fraction(80, 100), Fraction(805, 1000), Fraction(8065, 10000),
                Fraction(81, 100), Fraction(8105, 10000)]
# a 6-step cycle of directed-switching-pair that diverges from about h = 0.8086 on
KNOWN_CYCLE = ("G1", "G2", "G2", "G1", "G1", "G1")


@st.composite
def switching_words(draw):
    """Random words over G1, G2, or a (mutated, repeated) rotation of KNOWN_CYCLE."""
    if draw(st.booleans()):
        return tuple(draw(st.lists(st.sampled_from(["G1", "G2"]), min_size=1, max_size=10)))
    k = draw(st.integers(0, 5))
    w = list(KNOWN_CYCLE[k:] + KNOWN_CYCLE[:k]) * draw(st.integers(1, 2))
    if draw(st.booleans()):
        i = draw(st.integers(0, len(w) - 1))
        w[i] = "G1" if w[i] == "G2" else "G2"
    return tuple(w)


@given(word=switching_words(), h=st.sampled_from(SWITCHING_HS))
def test_dt_cycles_agree_with_exact_oracle(example, word, h):
    """DT-only cycles on directed-switching-pair near the true limit: validity is exactly
    'T not Schur stable' (independent exact product), and the float radius matches ours."""
    gs = example("directed-switching-pair")
    cycle = [("DT", g) for g in word]
    c = check_cycle(gs, h, cycle)
    assert c.valid is (not exact_dt_cycle_schur(gs, h, cycle))
    mine = float_cycle_rho(gs, h, cycle)
    assert c.rho == pytest.approx(mine, rel=1e-9)
    if c.valid:
        assert c.rho_lower == pytest.approx(mine, rel=1e-9) and mine >= 1 - 1e-9
    else:
        assert c.rho_lower == 0.0


def test_known_switching_cycle_crosses_between_080_and_081(example):
    """The exact oracle: KNOWN_CYCLE converges at h = 0.80 and diverges at 0.81, and the
    check agrees on both (so the hypothesis test above sees both outcomes)."""
    gs = example("directed-switching-pair")
    cycle = [("DT", g) for g in KNOWN_CYCLE]
    assert exact_dt_cycle_schur(gs, "0.80", cycle)
    assert not exact_dt_cycle_schur(gs, "0.81", cycle)
    assert not check_cycle(gs, "0.80", cycle).valid
    assert check_cycle(gs, "0.81", cycle).valid


# Two digraphs on 3 agents (a_ij = weight with which agent i listens to agent j).
# Found offline by a seeded random search (numpy default_rng(7); 30000 pairs of digraphs on
# 3-4 agents, weights in {1, 2}, each reduced Laplacian with distinct eigenvalues; h =
# 0.9 h_nec rounded down to 2 decimals; kept when rho((I - h L2)(I - h L1)) > 1 while both
# single modes have rho < 0.99), the pair with the largest product growth.
# G1 is the chain 3 -> 1 -> 2 (weights 1, 2), G2 the chain 3 -> 2 -> 1 (weights 1, 2); each
# reduced Laplacian has eigenvalues {1, 2}, so h_nec = 1. Float radii on the disagreement
# subspace: at h = 3/5 each mode alone 0.4, the product 1.274980315; at h = 9/10 (the search's
# h) 0.8 and 3.077920674. The product's radius is exactly 1 at h = 1/2 and < 1 below.
DIV_G1 = [[0, 0, 1], [2, 0, 0], [0, 0, 0]]
DIV_G2 = [[0, 2, 0], [0, 0, 1], [0, 0, 0]]
DIV_H = Fraction(3, 5)


@pytest.fixture(scope="module")
def diverging_pair():
    return GraphSet.from_adjacency([DIV_G1, DIV_G2], names=["G1", "G2"], name="diverging-pair")


@st.composite
def mixed_cycles(draw):
    dt = st.tuples(st.just("DT"), st.sampled_from(["G1", "G2"]))
    ct = st.tuples(st.just("CT"), st.sampled_from(["G1", "G2"]),
                   st.sampled_from([Fraction(1, 100), Fraction(1, 20), Fraction(1, 2)]))
    if draw(st.booleans()):
        cycle = draw(st.lists(st.one_of(dt, dt, ct), min_size=1, max_size=5))
    else:                           # the diverging DT skeleton, with short flows inserted
        cycle = [("DT", "G1"), ("DT", "G2")] * draw(st.integers(1, 2))
    for _ in range(draw(st.integers(0 if any(s[0] == "CT" for s in cycle) else 1, 2))):
        cycle.insert(draw(st.integers(0, len(cycle))), draw(ct))
    return cycle


@given(cycle=mixed_cycles(), which=st.sampled_from(
    [("pair", Fraction(11, 20)), ("pair", Fraction(3, 5)), ("pair", Fraction(9, 10)),
     ("switching", Fraction(81, 100))]))
def test_cycles_with_ct_flows_are_sound(example, diverging_pair, cycle, which):
    """Cycles with CT flows: a valid check means rho > 1 in floating point (expm in our own
    basis) with rho_lower between 1 and it; a clearly convergent cycle is never valid."""
    kind, h = which
    gs = diverging_pair if kind == "pair" else example("directed-switching-pair")
    c = check_cycle(gs, h, cycle)
    mine = float_cycle_rho(gs, h, cycle)
    assert c.rho == pytest.approx(mine, rel=1e-8, abs=1e-12)
    assert any(s[0] == "CT" for s in cycle)
    if c.valid:
        assert mine > 1
        assert 1.0 <= c.rho_lower <= mine * (1 + 1e-9)
    if mine < 1 - 1e-9:
        assert not c.valid


def test_ct_cycle_proved_in_ball_arithmetic(diverging_pair):
    """A CT flow inside the diverging 2-cycle keeps it diverging: proved with arb."""
    cyc = [("DT", "G1"), ("CT", "G1", "1/100"), ("DT", "G2")]
    c = check_cycle(diverging_pair, DIV_H, cyc)
    mine = float_cycle_rho(diverging_pair, DIV_H, cyc)
    assert mine > 1.2
    assert c.valid and c.method.startswith("arb")
    assert 1.0 < c.rho_lower <= mine * (1 + 1e-9)
    # a long flow makes it converge: not proved
    slow = [("DT", "G1"), ("DT", "G2"), ("CT", "G2", 1)]
    assert float_cycle_rho(diverging_pair, DIV_H, slow) < 1
    assert not check_cycle(diverging_pair, DIV_H, slow).valid


# Three digraphs on 3 agents where the order of the steps decides (found offline by a seeded
# random search, numpy default_rng(3), over triples with h = 0.7 h_nec rounded): at h = 7/10
# the cycle H1, H2, H3 (H1 applied first) has rho ~ 2.0589, the reversed cycle ~ 0.6806.
ORDER_GRAPHS = ([[0, 2, 0], [0, 0, 0], [2, 0, 0]], DIV_G1, DIV_G2)


def test_step_order_first_applied_first():
    """T = A_k ... A_1: the cycle and its reversal have different fates, and the check
    follows the exact oracle (first step rightmost) and our float radius on both."""
    gs = GraphSet.from_adjacency(list(ORDER_GRAPHS), names=["H1", "H2", "H3"])
    h = Fraction(7, 10)
    fwd = [("DT", "H1"), ("DT", "H2"), ("DT", "H3")]
    rev = fwd[::-1]
    assert not exact_dt_cycle_schur(gs, h, fwd) and exact_dt_cycle_schur(gs, h, rev)
    assert float_cycle_rho(gs, h, fwd) == pytest.approx(2.058880945, rel=1e-8)
    assert float_cycle_rho(gs, h, rev) == pytest.approx(0.680614825, rel=1e-8)
    cf, cr = check_cycle(gs, h, fwd), check_cycle(gs, h, rev)
    assert cf.valid and not cr.valid
    assert cf.rho == pytest.approx(float_cycle_rho(gs, h, fwd), rel=1e-9)
    assert cr.rho == pytest.approx(float_cycle_rho(gs, h, rev), rel=1e-9)
    assert cf.rho_lower == pytest.approx(cf.rho, rel=1e-9)
    r = find_counterexample(gs, h, modes="DT")
    assert r.verdict is Verdict.DISPROVED
    assert not exact_dt_cycle_schur(gs, h, r.cycle)


@pytest.mark.parametrize("cycle, needle", [
    ([], "empty"),
    ([("DT", "G9")], r"cycle\[0\] \['DT', 'G9'\]: unknown graph 'G9'; graphs of 'path-3': P3"),
    ([("DT", "P3"), ("XT", "P3")], r"cycle\[1\] .*: kind must be 'CT' or 'DT'"),
    ([("DT", "P3"), ("CT", "P3")], r"cycle\[1\] .*: a CT segment needs a duration"),
    ([{"mode": "CT", "graph": "P3"}], r"cycle\[0\] .*: a CT segment needs a duration"),
    ([("CT", "P3", -1)], r"cycle\[0\] .*: duration must be > 0"),
    ([("DT", "P3"), ("DT", "P3"), ("CT", "P3", "0")], r"cycle\[2\] .*: duration must be > 0"),
    ([("CT", "P3", "x")], r"cycle\[0\] .*: duration: 'x' is not a number"),
    ([("DT", "P3", 1)], r"cycle\[0\] .*: a DT segment is one step"),
    (["DT"], r"cycle\[0\] 'DT': a segment is"),
    ([("DT",)], r"cycle\[0\] .*: a segment is"),
])
def test_cycle_parsing_errors(example, cycle, needle):
    with pytest.raises(ArgumentError, match=needle):
        check_cycle(example("path-3"), "0.5", cycle)


def test_cycle_bad_h(example):
    for h in (0, -1, "abc"):
        with pytest.raises(ArgumentError):
            check_cycle(example("path-3"), h, [("DT", "P3")])


# ---------------------------------------------------------------------------- 3. diverging pair
def test_diverging_pair_data(diverging_pair):
    """The data are what the comment says, by the exact oracle: each DT mode alone is Schur
    at 3/5 (h_nec = 1), their product is not; at 1/2 the product is exactly marginal."""
    gs = diverging_pair
    assert analytic_bounds(gs).h_nec == pytest.approx(1.0, rel=1e-12)
    for g in ("G1", "G2"):
        assert exact_dt_cycle_schur(gs, DIV_H, [("DT", g)])
        assert float_cycle_rho(gs, DIV_H, [("DT", g)]) == pytest.approx(0.4)
    pair = [("DT", "G1"), ("DT", "G2")]
    assert not exact_dt_cycle_schur(gs, DIV_H, pair)
    assert float_cycle_rho(gs, DIV_H, pair) == pytest.approx(1.274980315, rel=1e-9)
    assert not exact_dt_cycle_schur(gs, Fraction(1, 2), pair)
    assert exact_dt_cycle_schur(gs, Fraction(1, 2) - Fraction(1, 10**9), pair)


def test_diverging_pair_is_disproved_and_never_certified(diverging_pair):
    gs = diverging_pair
    r = find_counterexample(gs, DIV_H)
    assert r.verdict is Verdict.DISPROVED
    cex = r.counterexample
    assert {s[1] for s in cex.cycle} == {"G1", "G2"}
    assert r.cycle == cex.cycle and cex.h == DIV_H
    assert cex.check().valid and r.check.valid
    if all(s[0] == "DT" for s in cex.cycle):
        assert not exact_dt_cycle_schur(gs, DIV_H, cex.cycle)
    assert float_cycle_rho(gs, DIV_H, cex.cycle) > 1
    # soundness: no certificate at an h where a cycle diverges (1/2: exactly marginal)
    for h in (DIV_H, Fraction(1, 2), Fraction(51, 100)):
        assert lmicons.certify(gs, h).verdict is not Verdict.CERTIFIED


def test_altered_counterexamples_fail(diverging_pair):
    """Dropping a step, a single-mode cycle, or an h where the product is Schur (exact
    oracle): the re-check fails."""
    gs = diverging_pair
    cex = find_counterexample(gs, DIV_H, modes="DT").counterexample
    assert cex is not None and cex.check().valid
    altered = [(DIV_H, cex.cycle[:-1]), (DIV_H, cex.cycle[1:]),
               (DIV_H, (("DT", "G1"), ("DT", "G1"))), (DIV_H, (("DT", "G2"),)),
               (Fraction(2, 5), cex.cycle), (Fraction(49, 100), cex.cycle)]
    for h, cyc in altered:
        if not cyc:
            continue
        assert exact_dt_cycle_schur(gs, h, cyc)             # the oracle: it converges
        assert Counterexample(gs, h, cyc, cex.evidence).check().valid is False


def test_counterexample_file_round_trip_and_tampering(diverging_pair, tmp_path):
    gs = diverging_pair
    cex = find_counterexample(gs, DIV_H).counterexample
    path = cex.save(tmp_path / "cex.json")
    assert lmicons.check(path).valid
    back = lmicons.load_certificate(path)
    assert isinstance(back, Counterexample)
    assert back.h == DIV_H and back.cycle == cex.cycle
    assert back.check().valid and back.evidence.valid
    assert back.graph_set.adjacency == gs.adjacency
    data = json.loads(path.read_text(encoding="utf-8"))
    assert Fraction(data["h"]) == DIV_H

    def tampered(name: str, **changes) -> lmicons.CycleCheck:
        d = json.loads(json.dumps(data))
        d.update(changes)
        p = tmp_path / name
        p.write_text(json.dumps(d), encoding="utf-8")
        return lmicons.check(p)

    assert not tampered("small-h.json", h="1/10").valid
    assert exact_dt_cycle_schur(gs, Fraction(1, 10), [("DT", "G1"), ("DT", "G2")])
    assert not tampered("h-0.4.json", h="2/5").valid
    assert tampered("h-half.json", h="1/2").valid            # exactly marginal: still true
    assert not tampered("one-step.json", cycle=data["cycle"][:1]).valid
    same = json.loads(json.dumps(data["graph_set"]))
    names = list(same["graphs"])
    same["graphs"][names[1]] = same["graphs"][names[0]]
    assert not tampered("same-graphs.json", graph_set=same).valid
    bad = tampered("bad-h.json", h="zero")
    assert not bad.valid


# ---------------------------------------------------------------------------- 4. soundness
CERTIFIABLE = [name for name in EXAMPLES if name != "two-leaders"]


@pytest.fixture(scope="module")
def certified_h(example, diverging_pair):
    """Exact certified h_lo per example (max_certified_h without falsification)."""
    out = {}
    for name in [*CERTIFIABLE, "diverging-pair"]:
        gs = diverging_pair if name == "diverging-pair" else example(name)
        r = lmicons.max_certified_h(gs, falsify=False, degree=2)
        assert r.verdict is Verdict.CERTIFIED and r.h_fals is None and r.counterexample is None
        out[name] = (gs, r.certificate.h, r.h_lo)
    return out


@pytest.mark.parametrize("name", [*CERTIFIABLE, "diverging-pair"])
def test_no_counterexample_at_certified_h(certified_h, name):
    """A certified h (and every smaller one) admits no diverging cycle: the search must not
    report DISPROVED (whatever norm it prunes with)."""
    gs, h_cert, h_lo = certified_h[name]
    assert lmicons.check(lmicons.certify(gs, h_cert).certificate).valid
    for h in (h_cert, Fraction(h_lo) * Fraction(99, 100), h_cert / 2):
        r = find_counterexample(gs, h)
        assert r.verdict is not Verdict.DISPROVED and r.counterexample is None
    r = find_counterexample(gs, h_cert, norm="identity", modes="DT", max_length=6)
    assert r.verdict is not Verdict.DISPROVED


@pytest.mark.parametrize("name", [*EXAMPLES, "diverging-pair"])
def test_above_h_nec_the_single_unstable_mode(example, diverging_pair, name):
    gs = diverging_pair if name == "diverging-pair" else example(name)
    b = analytic_bounds(gs)
    h = Fraction(b.h_nec) * (1 + Fraction(1, 10**4)) if b.h_nec > 0 else Fraction(1, 2)
    r = find_counterexample(gs, h)
    assert r.verdict is Verdict.DISPROVED
    assert len(r.cycle) == 1 and r.cycle[0][0] == "DT"
    g = r.cycle[0][1]
    own = graph_h_nec(gs)
    ties = {x for x, v in own.items() if v <= b.h_nec * (1 + 1e-9)}
    assert b.h_nec_graph in ties and g in ties
    assert r.counterexample.check().valid
    assert not exact_dt_cycle_schur(gs, h, r.cycle)


def test_unprovable_float_growth_is_only_a_candidate(example):
    """two-leaders' G2 flow expm(-Lbar tau) keeps eigenvalue exactly 1: floating point sees
    rho ~ 1, but strict growth cannot be proved for a CT cycle, so the search must report a
    candidate, never a DISPROVED without a valid check."""
    gs = example("two-leaders")
    assert float_cycle_rho(gs, "1/2", [("CT", "G2", "1/4")]) == pytest.approx(1.0, abs=1e-12)
    r = find_counterexample(gs, "1/2", modes="CT", max_checks=5)
    assert r.verdict is Verdict.INCONCLUSIVE and r.counterexample is None
    assert r.candidate is not None and all(s[0] == "CT" for s in r.candidate)
    assert r.check is not None and r.check.valid is False
    assert 1 <= r.checks <= 5


# ---------------------------------------------------------------------------- 5. h_fals
SINGLE_OR_UNDIRECTED = ["path-3", "star-5", "paper-example-1", "paper-example-2",
                        "directed-ring-6", "leader-chain-4"]


@pytest.mark.parametrize("name", SINGLE_OR_UNDIRECTED)
def test_h_fals_equals_h_nec_when_the_cqlf_is_tight(example, name):
    gs = example(name)
    assert gs.undirected or gs.m == 1
    b = analytic_bounds(gs)
    r = lmicons.max_certified_h(gs)
    assert r.h_fals is not None
    assert abs(r.h_fals - b.h_nec) <= 1e-9 * b.h_nec
    cex = r.counterexample
    assert len(cex.cycle) == 1 and cex.cycle[0][0] == "DT"
    assert cex.cycle[0][1] in {x for x, v in graph_h_nec(gs).items()
                               if v <= b.h_nec * (1 + 1e-9)}
    assert cex.check().valid
    assert not exact_dt_cycle_schur(gs, cex.h, cex.cycle)
    assert r.certificate.h <= cex.h and r.h_lo <= r.h_fals
    assert float(cex.h) <= r.h_fals                         # rounded up
    off = lmicons.max_certified_h(gs, falsify=False)
    assert off.h_fals is None and off.counterexample is None and off.falsify_searches == 0


def test_h_fals_directed_switching_pair(switching_pair_max_h, example):
    gs = example("directed-switching-pair")
    r = switching_pair_max_h
    cex = r.counterexample
    assert r.h_fals is not None and cex is not None
    assert r.h_lo <= r.h_fals <= h_nec_upper(gs)
    assert r.certificate.h < cex.h
    assert cex.check().valid
    if all(s[0] == "DT" for s in cex.cycle):
        assert not exact_dt_cycle_schur(gs, cex.h, cex.cycle)
    assert float_cycle_rho(gs, cex.h, cex.cycle) >= 1 - 1e-9
    assert lmicons.certify(gs, cex.h).verdict is not Verdict.CERTIFIED
    assert r.falsify_searches >= 1 and r.falsify_products > 0
    d = r.to_dict()
    json.dumps(d)
    assert d["h_fals"] == r.h_fals
    assert d["h_fals_exact"] == fraction_str(cex.h)
    assert Fraction(d["h_fals_exact"]) == cex.h
    assert d["counterexample"]["h"] == fraction_str(cex.h)
    assert "h_fals" in str(r)


def test_h_fals_off_is_serializable(example):
    r = lmicons.max_certified_h(example("directed-switching-pair"), falsify=False, degree=2)
    assert r.h_fals is None and r.counterexample is None
    d = r.to_dict()
    json.dumps(d)
    assert d["h_fals"] is None and d["h_fals_exact"] is None


# ---------------------------------------------------------------------------- 6. bisection
def test_smallest_falsified_h_path3(example):
    gs = example("path-3")
    cex, runs = smallest_falsified_h(gs, "0.6", "0.7", rtol=1e-6)
    assert cex is not None
    assert Fraction(3, 5) < cex.h <= Fraction(7, 10)
    assert abs(float(cex.h) - 2 / 3) < 1e-9
    assert cex.h >= Fraction(2, 3)          # below 2/3 path-3 provably reaches consensus
    assert cex.check().valid
    for run in runs:
        assert Fraction(3, 5) < run.h_exact <= Fraction(7, 10)


def test_smallest_falsified_h_diverging_pair(diverging_pair, certified_h):
    """The pair's true limit is in [h_lo, 1/2]: the answer lies in (lo, hi], not below the
    certified h, and near 1/2."""
    gs = diverging_pair
    _, h_cert, _ = certified_h["diverging-pair"]
    cex, runs = smallest_falsified_h(gs, "0.3", "0.9", rtol=1e-4)
    assert cex is not None and cex.check().valid
    assert Fraction(3, 10) < cex.h <= Fraction(9, 10)
    assert cex.h > h_cert
    assert cex.h <= Fraction(1, 2) * (1 + Fraction(1, 10**3))
    assert {s[1] for s in cex.cycle} == {"G1", "G2"}
    assert runs and all(Fraction(3, 10) < run.h_exact <= Fraction(9, 10) for run in runs)


@pytest.mark.parametrize("lo, hi", [("0.7", "0.6"), ("0.6", "0.6"), ("2/3", "0.6")])
def test_smallest_falsified_h_bad_bracket(example, lo, hi):
    with pytest.raises(ArgumentError, match="must be below"):
        smallest_falsified_h(example("path-3"), lo, hi)


# ---------------------------------------------------------------------------- review regressions
def test_check_cycle_survives_float_overflow(example):
    """Huge h: the float radius overflows, the rigorous decision still stands."""
    gs = example("path-3")
    c = check_cycle(gs, "1e200", [("DT", "P3"), ("DT", "P3")])
    assert c.valid and c.rho_lower >= 1
    c = check_cycle(gs, "1e200", [("DT", "P3"), ("CT", "P3", "1")])
    assert c.valid and c.rho_lower > 1


def test_check_cycle_refuses_huge_ct_durations_quickly(example):
    """tau * ||L|| beyond the ball-arithmetic limit: not checked (never proved), no hang."""
    c = check_cycle(example("path-3"), "0.5", [("CT", "P3", "1e15"), ("DT", "P3")])
    assert not c.valid and c.method == "none" and "too long" in c.reason
    assert c.seconds < 5


def test_ct_cycle_with_repeated_eigenvalues_is_proved(example):
    """star-5: the DT map has a repeated eigenvalue; cluster enclosures prove rho > 1 where
    isolating ones cannot (independent float radius > 1)."""
    gs = example("star-5")
    g = gs.graph_names[0]
    cyc = [("DT", g), ("CT", g, "1e-6")]
    h = Fraction(4005, 10000)
    c = check_cycle(gs, h, cyc)
    assert float_cycle_rho(gs, h, cyc) > 1.001
    assert c.valid and 1 < c.rho_lower <= c.rho * (1 + 1e-12)


def test_check_budget_is_not_exhaustive(example):
    """When the rigorous-check budget stops the search, it is not called exhaustive."""
    r = find_counterexample(example("path-3"), "1e-300", max_checks=3)
    assert r.verdict is Verdict.INCONCLUSIVE
    assert not r.exhaustive and r.checks <= 3 and "budget" in r.reason
    with pytest.raises(ArgumentError):
        find_counterexample(example("path-3"), "0.5", max_checks=0)
    with pytest.raises(ArgumentError):
        find_counterexample(example("path-3"), "0.5", max_level=-1)


def test_max_certified_h_rejects_bad_falsify_options_up_front(example):
    for bad in ({"max_length": 0}, {"max_searches": -1}, {"max_length": 2.5}):
        with pytest.raises(ArgumentError):
            lmicons.max_certified_h(example("path-3"), falsify_options=bad)


def test_counterexample_file_errors_name_the_problem(tmp_path, example):
    """Bad fields give a CertificateError-backed invalid result with the real reason."""
    r = find_counterexample(example("directed-switching-pair"), "0.81")
    base = r.counterexample.to_dict()
    cases = [("h", "0", "h must be > 0"), ("h", "1e400", "too large"),
             ("cycle", None, "cycle must be a list"), ("cycle", 5, "cycle must be a list"),
             ("cycle", [["CT", "G1", "1e300"], ["DT", "G1"]], "too long")]
    for key, value, needle in cases:
        data = dict(base)
        data[key] = value
        path = tmp_path / "c.json"
        path.write_text(json.dumps(data))
        res = lmicons.check(path)
        assert not res.valid and needle in res.reason, (key, value, res.reason)


def test_printed_bracket_rounds_outwards(example):
    """The printed h_lo is <= the certified h and the printed h_fals >= the disproved h."""
    r = lmicons.max_certified_h(example("directed-switching-pair"))
    rows = [ln.split() for ln in str(r).splitlines()]
    h_lo = next(row for row in rows if row[:3] == ["h_lo", "(certified,", "exact)"])
    h_fals = next(row for row in rows if row[:2] == ["h_fals", "(disproved)"])
    assert Fraction(h_lo[3]) <= r.certificate.h
    assert Fraction(h_fals[2]) >= r.counterexample.h
