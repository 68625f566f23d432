"""Longer candidate cycles from a repeated block (lmicons.counterexamples.powers) and the
polytope rung's use of them (lmicons.search.ladder._longer_powers).

Oracles built here, independent of the code under test: Python rotations of words; numpy
products of the letters word by word (no powers, no rescaling); the exact divergence check
(lmicons.counterexamples.cycles.check_cycle, rational arithmetic / ball enclosures) of every
counterexample returned.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons.counterexamples.cycles import check_cycle
from lmicons.counterexamples.powers import block_decompositions, power_variants
from lmicons.search.invariant_polytope import cycle_crossing
from lmicons.search.ladder import _longer_powers
from lmicons.search.polytope import _counterexample_above


def _rotations(w: tuple[int, ...]) -> set[tuple[int, ...]]:
    return {w[i:] + w[:i] for i in range(len(w))}


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 2), min_size=1, max_size=4),
       st.integers(2, 6), st.lists(st.integers(0, 2), min_size=1, max_size=5),
       st.integers(0, 40))
def test_every_decomposition_rebuilds_the_cycle(Q, k, X, rot):
    w = tuple(Q * k + X)
    w = w[rot % len(w):] + w[:rot % len(w)]
    got = block_decompositions(w)
    for Qd, kd, Xd in got:
        assert kd >= 2 and Xd
        assert tuple(Qd) * kd + tuple(Xd) in _rotations(w)
    primitive = not any(len(w) % d == 0 and w == w[:d] * (len(w) // d)
                        for d in range(1, len(w)))
    if primitive:
        # Q^k X itself is a candidate (or Q's primitive root, which covers as much)
        assert got and len(got[0][0]) * got[0][1] >= k * len(Q)
    else:
        # a power of a block: that block (whose powers are the word itself) gives nothing
        root = next(w[:d] for d in range(1, len(w)) if w == w[:d] * (len(w) // d))
        assert all(tuple(Qd) not in _rotations(root) for Qd, _, _ in got)


def test_growths_agree_with_plain_products():
    rng = np.random.default_rng(3)
    letters = [rng.normal(size=(3, 3)) for _ in range(2)]
    word = [0, 1, 1, 0, 1, 1, 0, 1, 1, 0]
    top = power_variants(letters, word, max_length=40)
    assert top and [g for g, _ in top] == sorted((g for g, _ in top), reverse=True)
    for g, w in top:
        T = np.eye(3)
        for i in w:
            T = letters[i] @ T
        assert np.isclose(g, max(abs(np.linalg.eigvals(T))) ** (1 / len(w)), rtol=1e-9)
        assert len(w) <= 40


def test_the_rung_finds_the_longer_fastest_cycle():
    # a 5-agent double-integrator pair: the 32-step search ends at G1 (G1 G2)^15, the
    # fastest cycle is G1 (G1 G2)^17 (35 steps, float brute force over j in the design notes)
    gs = lmicons.random_graph_set("random-directed", 5, 2, p="0.3", weights=[1, 2],
                                  seed=10).with_agent(lmicons.Agent.double_integrator(1, 2))
    steps = tuple(("DT", g) for g in ["G1"] + ["G1", "G2"] * 15)
    cex = _counterexample_above(gs, steps, cycle_crossing(gs, steps))
    assert cex is not None and check_cycle(gs, cex.h, cex.cycle).valid
    better = _longer_powers(gs, cex)
    assert better.h < cex.h and len(better.cycle) > 32
    assert check_cycle(gs, better.h, better.cycle).valid          # exactly re-checked
    # the oracle: at the old h_fals the new cycle grows (plain float product)
    mats = {g: np.eye(gs.dim) + float(cex.h) * np.array(
        [[float(v) for v in row] for row in M], dtype=float)
        for g, M in zip(gs.graph_names, _generators(gs), strict=True)}
    T = np.eye(gs.dim)
    for _, g in better.cycle:
        T = mats[g] @ T
    assert max(abs(np.linalg.eigvals(T))) > 1
    # nothing to gain on a cycle without a repeated block
    single = tuple(("DT", g) for g in ["G1", "G2"])
    c2 = _counterexample_above(gs, single, cycle_crossing(gs, single))
    assert c2 is None or _longer_powers(gs, c2) is c2


def _generators(gs):
    """The reduced generators M_s (dx/dt = M_s x on the disagreement subspace), exactly."""
    from lmicons.model.subspace import rational_reduced

    N = gs.dim
    return [[[-v for v in list(L.entries())[i * N:(i + 1) * N]] for i in range(N)]
            for L in rational_reduced(gs)]
