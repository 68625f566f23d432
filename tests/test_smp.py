"""The spectrum-maximizing cycle search (lmicons.counterexamples.smp) and h_fals as its crossing
(lmicons.counterexamples.hfals).

Oracles built here, independent of lmicons:

* numpy brute force over every switching word of DT maps up to length 8-10, in an orthonormal
  basis of the disagreement subspace from QR (conftest.disagreement_basis, not lmicons'
  basis): the largest growth per step ``rho(T)^(1/length)`` at ``h``, and the smallest ``h``
  where some word's spectral radius reaches 1 (a grid on ``h`` for every word at once, then
  bisection);
* exact rational transition matrices ``prod (I - h Lrat_s)`` (python-flint) decided by Jury /
  Schur-Cohn through flint's own polynomial roots;
* a Python canonical form of cycles (all rotations, primitive root);
* the same call run on an idle machine and beside CPU-bound processes.
"""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys
import time
from fractions import Fraction

import flint
import numpy as np
import pytest
from conftest import WEIGHTS, Spec, disagreement_basis, graph_set_specs, h_nec_oracle, lrat_exact
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons import ArgumentError, GraphSet
from lmicons.counterexamples.bestcycle import BestCycle, best_cycle
from lmicons.counterexamples.smp import _class_codes, max_growth_product, product_budget

PAIR_CROSSING = 0.8058592      # G1^8 G2^2 G1 G2^5 (issue 16, brute force over 17 steps)
PAIR_POLYTOPE = 0.8057787      # an invariant polytope shows JSR < 1 there (issue 16, float)


# ---------------------------------------------------------------------------- oracles
def dt_maps(spec_or_gs, h: float) -> list[np.ndarray]:
    """DT maps on the disagreement subspace in the QR basis."""
    Ls = (spec_or_gs.laplacians() if hasattr(spec_or_gs, "laplacians")
          else [np.asarray(L, dtype=float) for L in _laplacians(spec_or_gs)])
    n = Ls[0].shape[0]
    Q = disagreement_basis(n)
    return [Q.T @ (np.eye(n) - h * L) @ Q for L in Ls]


def _laplacians(gs: GraphSet) -> list[np.ndarray]:
    out = []
    for A in gs.adjacency:
        M = np.array([[float(v) for v in row] for row in A])
        out.append(np.diag(M.sum(axis=1)) - M)
    return out


def all_words(m: int, max_len: int) -> list[tuple[int, ...]]:
    return [w for t in range(1, max_len + 1) for w in itertools.product(range(m), repeat=t)]


def brute_growth(maps: list[np.ndarray], max_len: int) -> tuple[float, tuple[int, ...]]:
    """The largest ``rho^(1/t)`` over every word of up to ``max_len`` letters (first applied
    first), and a word attaining it."""
    M = np.stack(maps)
    level = M.copy()
    words = [(i,) for i in range(len(maps))]
    best, arg = -1.0, ()
    for t in range(1, max_len + 1):
        if t > 1:
            level = np.concatenate([A @ level for A in maps])     # letter applied last
            words = [w + (i,) for i in range(len(maps)) for w in words]
        g = np.max(np.abs(np.linalg.eigvals(level)), axis=1) ** (1.0 / t)
        j = int(np.argmax(g))
        if g[j] > best:
            best, arg = float(g[j]), words[j]
    return best, arg


def word_growth(maps: list[np.ndarray], word) -> float:
    T = np.eye(maps[0].shape[0])
    for i in word:
        T = maps[i] @ T
    return float(np.max(np.abs(np.linalg.eigvals(T)))) ** (1.0 / len(word))


def brute_crossing(spec, lo: float, hi: float, max_len: int, grid: int = 400) -> float:
    """The smallest ``h`` in ``[lo, hi]`` where some word of up to ``max_len`` DT steps has
    ``rho >= 1`` (every word on a grid, then bisection on the first-crossing words)."""
    m = len(spec.mats)
    words = all_words(m, max_len)

    def radii(h: float) -> np.ndarray:
        maps = dt_maps(spec, h)
        out = []
        level = np.stack(maps)
        for t in range(1, max_len + 1):
            if t > 1:
                level = np.concatenate([A @ level for A in maps])
            out.append(np.max(np.abs(np.linalg.eigvals(level)), axis=1))
        return np.concatenate(out)

    # words in the order radii() lists them
    order = []
    level_w = [(i,) for i in range(m)]
    for t in range(1, max_len + 1):
        if t > 1:
            level_w = [w + (i,) for i in range(m) for w in level_w]
        order.extend(level_w)
    assert sorted(order) == sorted(words)
    hs = np.linspace(lo, hi, grid)
    R = np.stack([radii(h) for h in hs])            # (grid, words)
    above = R >= 1
    if not above.any():
        return math.inf
    first = np.where(above.any(axis=0), np.argmax(above, axis=0), grid)
    j = int(first.min())
    if j == 0:
        return lo
    best = math.inf
    for w in (order[i] for i in np.flatnonzero(first == j)):
        a, b = hs[j - 1], hs[j]
        for _ in range(60):
            mid = 0.5 * (a + b)
            if word_growth(dt_maps(spec, mid), w) >= 1:
                b = mid
            else:
                a = mid
        best = min(best, b)
    return best


def schur_stable(coeffs: list[Fraction]) -> bool:
    """Schur-Cohn-Jury over the rationals: every root of ``sum c_j z^j`` (``c[-1]`` leading)
    has modulus < 1."""
    c = list(coeffs)
    while len(c) > 1:
        if abs(c[0]) >= abs(c[-1]):
            return False
        d = len(c) - 1
        c = [c[d] * c[j + 1] - c[0] * c[d - 1 - j] for j in range(d)]
    return True


def exact_dt_diverges(gs: GraphSet, h: Fraction, cycle) -> bool:
    """Exact: the DT cycle's rational transition matrix (basis y_i = x_i - x_n) has an
    eigenvalue of modulus >= 1 (Schur-Cohn on its exact characteristic polynomial)."""
    index = {g: i for i, g in enumerate(gs.graph_names)}
    k = gs.n - 1
    q = flint.fmpq(h.numerator, h.denominator)
    T = flint.fmpq_mat(k, k, [int(i == j) for i in range(k) for j in range(k)])
    for s in cycle:
        assert s[0] == "DT"
        A = gs.adjacency[index[s[1]]]
        L = [[(sum(A[i]) if i == j else 0) - A[i][j] for j in range(gs.n)] for i in range(gs.n)]
        Lr = lrat_exact(L)
        M = flint.fmpq_mat(k, k, [flint.fmpq(int(i == j)) - q * flint.fmpq(
            Lr[i][j].numerator, Lr[i][j].denominator) for i in range(k) for j in range(k)])
        T = M * T
    coeffs = [Fraction(int(c.p), int(c.q)) for c in T.charpoly().coeffs()]
    return not schur_stable(coeffs)


def jittered(spec: Spec) -> Spec:
    """The same graphs with generic weights: each edge's weight times its own factor in
    [1, 4/3) (fractional parts of multiples of sqrt 2). Laplacians with repeated eigenvalues
    (equal weights along a chain: Jordan blocks) make floating-point spectral radii
    accurate to ~sqrt(eps) only, in any basis; generic weights keep the oracle at 1e-15."""
    out, e = [], 0
    for A in spec.mats:
        rows = []
        for row in A:
            new = []
            for v in row:
                if v:
                    e += 1
                    v = v * (1 + Fraction(math.sqrt(2) * e % 1).limit_denominator(1000) / 3)
                new.append(v)
            rows.append(tuple(new))
        out.append(tuple(rows))
    return Spec(tuple(out), spec.undirected)


@st.composite
def relabelled_rings(draw) -> Spec:
    """A directed ring with random chords and a relabelled copy (generic weights): the limit
    is usually a switching cycle's crossing, below both modes' h_nec."""
    n = draw(st.integers(3, 5))
    A = [[Fraction(0)] * n for _ in range(n)]
    for i in range(n):
        A[i][(i - 1) % n] = Fraction(1)
    for i, j, w in draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1),
                                           st.sampled_from(WEIGHTS)), max_size=n)):
        if i != j:
            A[i][j] = w
    p = draw(st.permutations(range(n)))
    B = [[A[p[i]][p[j]] for j in range(n)] for i in range(n)]
    return jittered(Spec((tuple(map(tuple, A)), tuple(map(tuple, B))), False))


directed_specs = graph_set_specs(min_n=3, max_n=5, max_m=3, undirected=False).filter(
    lambda s: len(s.mats) >= 2).map(jittered)


# ---------------------------------------------------------------------------- the search
@settings(max_examples=25)
@given(spec=directed_specs, t=st.floats(0.6, 1.05), use_p=st.booleans(), data=st.data())
def test_best_cycle_matches_brute_force(spec, t, use_p, data):
    """Exhaustive to L: the best cycle's growth is the brute-force maximum over all words of
    up to L steps (1e-9); always: it is a real word's growth and below Gripenberg's bound."""
    m = len(spec.mats)
    L = {2: 10, 3: 8}[m]
    gs = spec.graph_set()
    h = Fraction(t * h_nec_oracle(spec.laplacians())).limit_denominator(10**9)
    maps = dt_maps(spec, float(h))
    brute, _ = brute_growth(maps, L)
    norm = "identity"
    if use_p:
        k = gs.n - 1
        X = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=k * k, max_size=k * k)))
        norm = X.reshape(k, k) @ X.reshape(k, k).T + 0.5 * np.eye(k)
    r = best_cycle(gs, h, max_length=L, norm=norm)
    assert r.cycles and all(s[0] == "DT" for s in r.best)
    index = {g: i for i, g in enumerate(gs.graph_names)}
    own = word_growth(maps, [index[s[1]] for s in r.best])       # in the oracle's basis
    assert own == pytest.approx(r.growth, rel=1e-9)
    assert own <= brute * (1 + 1e-9)
    if r.exhaustive:
        assert r.growth == pytest.approx(brute, rel=1e-9)
        assert r.growth_upper is not None and r.growth_upper >= brute * (1 - 1e-9)
        assert r.searched_length == L
    # growths are sorted and belong to distinct cycles up to rotation
    assert list(r.growths) == sorted(r.growths, reverse=True)
    keys = {min(c[i:] + c[:i] for i in range(len(c))) for c in r.cycles}
    assert len(keys) == len(r.cycles)


@settings(max_examples=15)
@given(spec=directed_specs, t=st.floats(0.7, 1.0), above=st.booleans())
def test_lower_bound_prunes_without_losing_the_best(spec, t, above):
    """With ``lower`` just below the brute-force maximum the best is still found; just above
    it nothing is reported (and, exhaustive, nothing beats it)."""
    m = len(spec.mats)
    L = {2: 9, 3: 6}[m]
    gs = spec.graph_set()
    h = Fraction(t * h_nec_oracle(spec.laplacians())).limit_denominator(10**9)
    brute, _ = brute_growth(dt_maps(spec, float(h)), L)
    lower = brute * (1 + 1e-6 if above else 1 - 1e-6)
    r = best_cycle(gs, h, max_length=L, lower=lower)
    assert r.exhaustive
    if above:
        assert not r.beats_lower and not r.cycles
    else:
        assert r.beats_lower and r.growth == pytest.approx(brute, rel=1e-9)


@settings(max_examples=30)
@given(N=st.integers(2, 4), t=st.integers(1, 9), data=st.data())
def test_rotation_codes_match_python_canonical_form(N, t, data):
    words = np.array(data.draw(st.lists(st.lists(st.integers(0, N - 1), min_size=t, max_size=t),
                                        min_size=1, max_size=30)), dtype=np.int8)
    best, primitive = _class_codes(words, N)

    def rotations(w):
        return [w[i:] + w[:i] for i in range(len(w))]

    for i, w in enumerate(map(tuple, words.tolist())):
        assert primitive[i] == (len(set(rotations(w))) == len(w))
        for j, v in enumerate(map(tuple, words.tolist())):
            assert (best[i] == best[j]) == (v in rotations(w))


def test_golden_pair_growth_and_bound():
    """JSR of {A, A^T}, A = [[1, 1], [0, 1]], is the golden ratio (attained by A A^T)."""
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    phi = (1 + math.sqrt(5)) / 2
    r = max_growth_product([A, A.T], max_length=12)
    assert r.best_word == (0, 1) and r.best_growth == pytest.approx(phi, rel=1e-12)
    assert r.exhaustive and phi * (1 - 1e-12) <= r.growth_upper <= 2.0


def test_work_budget_is_exact_and_reported():
    rng = np.random.default_rng(1)
    mats = [rng.standard_normal((4, 4)) for _ in range(3)]
    r = max_growth_product(mats, max_length=30, max_products=500)
    assert r.products <= 500 and r.budget_hit and not r.exhaustive and r.growth_upper is None
    assert r.covered < 30
    assert product_budget(4) > product_budget(19) > product_budget(99) >= 200
    assert max_growth_product(mats, max_length=30).products <= product_budget(4)


@pytest.mark.parametrize("kw, needle", [
    (dict(max_length=0), "max_length"), (dict(max_products=0), "max_products"),
    (dict(lower=-1.0), "lower"), (dict(lower=math.nan), "lower"),
    (dict(time_limit=0), "time_limit"), (dict(max_level=0), "max_level"),
    (dict(norm_P=-np.eye(2)), "positive definite"), (dict(norm_P=np.eye(3)), "2 x 2"),
])
def test_max_growth_product_input_errors(kw, needle):
    with pytest.raises(ArgumentError, match=needle):
        max_growth_product([np.eye(2)], **kw)
    with pytest.raises(ArgumentError):
        max_growth_product([])
    with pytest.raises(ArgumentError, match="non-finite"):
        max_growth_product([np.array([[np.inf]])])


def test_best_cycle_result_serializes(example):
    r = best_cycle(example("directed-switching-pair"), "0.806", max_length=8)
    assert isinstance(r, BestCycle)
    d = json.loads(json.dumps(r.to_dict()))
    assert d["h"] == "403/500" and d["cycles"][0] and d["searched_length"] == 8
    assert "examined" in r.reason


# ---------------------------------------------------------------------------- h_fals
def test_directed_switching_pair_h_fals(example):
    """issue 16: h_fals <= 0.80586 from the 16-step cycle G1^8 G2^2 G1 G2^5, checked exactly;
    it cannot be below the float polytope's 0.8057787."""
    gs = example("directed-switching-pair")
    res = lmicons.smallest_falsified_h(gs, "0.75", "0.9")
    cex = res.counterexample
    assert cex is not None and cex.check().valid
    assert PAIR_POLYTOPE < float(cex.h) <= 0.80586
    assert float(cex.h) == pytest.approx(PAIR_CROSSING, rel=1e-6)
    assert exact_dt_diverges(gs, cex.h, cex.cycle)
    assert not exact_dt_diverges(gs, cex.h * (1 - Fraction(1, 10**5)), cex.cycle)
    word = "".join(s[1][-1] for s in cex.cycle)
    assert word in {(("1" * 8 + "22" + "1" + "2" * 5) * 2)[i:i + 16] for i in range(16)}
    assert res.settled and res.exhaustive and res.settled_length == 16
    r = lmicons.max_certified_h(gs, degree=2)
    assert r.h_fals is not None and PAIR_POLYTOPE < r.h_fals <= 0.80586
    assert r.counterexample.check().valid


@settings(max_examples=12)
@given(spec=relabelled_rings())
def test_h_fals_at_most_the_brute_force_crossing(spec):
    """The walk down through crossings ends at or below the smallest h where some word of up
    to 8 DT steps reaches rho = 1 (brute force), whenever it settled exhaustively; and every
    h_fals is a checked counterexample (exact for DT cycles)."""
    gs = spec.graph_set()
    h_nec = h_nec_oracle(spec.laplacians())
    hi = Fraction(h_nec * (1 + 1e-6)).limit_denominator(10**12)
    lo = hi / 100
    L = 8
    res = lmicons.smallest_falsified_h(gs, lo, hi, max_length=L, norm="identity", rtol=1e-12,
                                       max_searches=40)
    cex = res.counterexample
    assert cex is not None and lo < cex.h <= hi                  # a single mode fails at hi
    assert exact_dt_diverges(gs, cex.h, cex.cycle)
    h_b = brute_crossing(spec, float(lo), float(hi), L)
    assert h_b <= h_nec * (1 + 1e-9)
    if res.settled and res.exhaustive:
        assert float(cex.h) <= h_b * (1 + 1e-6)
    # never below a word's crossing by more than rounding: the checked cycle grows there
    index = {g: i for i, g in enumerate(gs.graph_names)}
    assert word_growth(dt_maps(spec, float(cex.h)), [index[s[1]] for s in cex.cycle]) >= \
        1 - 1e-9


def test_options_and_deprecated_budget(example):
    gs = example("path-3")
    with pytest.raises(ArgumentError, match="unknown option"):
        lmicons.smallest_falsified_h(gs, "0.6", "0.7", max_lenght=4)
    with pytest.raises(ArgumentError, match="time_limit"):
        lmicons.smallest_falsified_h(gs, "0.6", "0.7", time_limit=-1)
    with pytest.raises(ArgumentError, match="max_checks"):
        lmicons.smallest_falsified_h(gs, "0.6", "0.7", max_checks=0)
    with pytest.warns(DeprecationWarning, match="time_limit"):
        cex, runs = lmicons.smallest_falsified_h(gs, "0.6", "0.7", budget=30)
    assert abs(float(cex.h) - 2 / 3) < 1e-9 and cex.check().valid


# ---------------------------------------------------------------------------- time limits
def test_time_limit_is_reported_when_it_cuts(example):
    gs = example("directed-switching-pair")
    res = lmicons.smallest_falsified_h(gs, "0.75", "0.9", time_limit=1e-9)
    assert res.time_limited and "time limit" in res.reason and not res.settled
    if res.counterexample is not None:        # the single-mode check at hi needs no search
        assert res.counterexample.check().valid
    r = lmicons.find_counterexample(gs, "0.8", time_limit=1e-9)
    assert r.time_limited and "time limit" in r.reason and not r.exhaustive
    assert r.to_dict()["time_limited"] is True
    free = lmicons.find_counterexample(gs, "0.8")
    assert not free.time_limited and "time limit" not in free.reason
    r = best_cycle(gs, "0.806", max_length=40, time_limit=1e-9)
    assert r.time_limited and not r.exhaustive and "time limit" in r.reason
    r = lmicons.max_certified_h(gs, degree=2, falsify_options={"time_limit": 1e-9})
    assert "time limit" in r.reason


# ---------------------------------------------------------------------------- reproducible
def _scrub(x):
    """Every field but the times."""
    if isinstance(x, dict):
        return {k: _scrub(v) for k, v in x.items()
                if not (k.endswith("seconds") or k in ("created", "provenance"))}
    if isinstance(x, list):
        return [_scrub(v) for v in x]
    return x


def _falsified(res) -> dict:
    return {"h": None if res.h_fals is None else str(res.h_fals),
            "cycle": None if res.counterexample is None else res.counterexample.cycle,
            "runs": [_scrub(r.to_dict()) for r in res.runs],
            **{k: getattr(res, k) for k in ("checks", "products", "settled", "settled_length",
                                            "exhaustive", "time_limited", "budget_hit",
                                            "reason")}}


def _three_graph_set() -> GraphSet:
    rng = np.random.default_rng(7)
    mats = []
    for _ in range(3):
        A = np.zeros((5, 5))
        for i in range(5):
            A[i, (i - 1) % 5] = 1.0
        for _ in range(2):
            u, v = rng.choice(5, 2, replace=False)
            A[v, u] = float(rng.choice([0.5, 1.0, 2.0]))
        mats.append(A)
    return GraphSet.from_adjacency(mats, name="repro-5-3")


def test_same_answer_idle_and_under_load(example):
    """The same calls, idle and beside CPU-bound processes, agree in every field but the
    times (the budgets count work, not seconds)."""
    sets = [example("directed-switching-pair"), _three_graph_set()]

    deep = {"max_length": 40, "max_products": 20000}     # searches the work budget ends

    def run():
        out = [_falsified(lmicons.smallest_falsified_h(gs, "0.05", Fraction(
            lmicons.analytic_bounds(gs).h_nec * (1 + 1e-9)), norm="identity", **kw))
            for gs in sets for kw in ({}, deep)]
        out.append(_scrub(lmicons.max_certified_h(sets[0], degree=2).to_dict()))
        out.append(_scrub(lmicons.max_certified_h(sets[1], degree=2,
                                                  falsify_options=deep).to_dict()))
        # the defaults as users run them: the whole ladder (polytope, SOS, path-complete)
        out.append(_scrub(lmicons.max_certified_h(sets[0]).to_dict()))
        out.append(_scrub(lmicons.max_certified_h(sets[0], method="sos", degree=4).to_dict()))
        out.append(_scrub(lmicons.max_certified_h(sets[1], method="path-complete",
                                                  order=2).to_dict()))
        out.append(_scrub(lmicons.certify(sets[0], "0.79").to_dict()))
        return out

    idle = run()
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(3)]
    try:
        time.sleep(0.2)
        loaded = run()
    finally:
        for p in busy:
            p.kill()
            p.wait()
    assert loaded == idle
    assert idle[0]["h"] is not None and idle[2]["runs"]
    assert any(r["budget_hit"] for r in idle[3]["runs"])       # the budget did end a search


def test_a_search_step_dictionary_has_no_nan():
    """A step that certifies nothing has ``lo = nan``; its dictionary says None (strict JSON,
    and two equal results compare equal: NaN != NaN made the n = 20-100 reproducibility
    benchmark report a difference where there was none)."""
    step = lmicons.SearchStep(1, "candidate", 0.5, "no-sdp", None, math.nan, math.nan, 0.9,
                              0.0, "")
    d = step.to_dict()
    assert d["lo"] is None and d["own_level"] is None and d["hi"] == 0.9
    assert d == step.to_dict()
    json.dumps(d, allow_nan=False)


def test_level_cap_makes_a_beam_search_and_says_so():
    """Truncated lengths: not exhaustive, no Gripenberg bound, and ``covered`` stops at the
    last length whose every product was examined (brute force: 3 letters, 2 per length)."""
    rng = np.random.default_rng(3)
    # rotations: every product has norm and spectral radius 1, so nothing is ever pruned
    mats = [np.linalg.qr(rng.standard_normal((3, 3)))[0] for _ in range(3)]
    r = max_growth_product(mats, max_length=7, max_level=5, max_products=10**6)
    assert r.truncated and not r.exhaustive and r.growth_upper is None
    assert r.covered == 2        # lengths 1, 2 complete; their 9 survivors are cut to 5
    assert r.best_growth == pytest.approx(brute_growth(mats, 7)[0], rel=1e-12)
    full = max_growth_product(mats, max_length=7, max_products=10**6)
    assert full.exhaustive and full.products == sum(3 ** t for t in range(1, 8))


def test_overflowing_products_are_candidates_not_a_bound():
    big = [np.array([[1e200, 0.0], [0.0, 1.0]]), np.array([[1.0, 1e200], [0.0, 1.0]])]
    r = max_growth_product(big, max_length=4)
    assert r.best_growth == math.inf or r.best_growth > 1e100
    assert not r.exhaustive and r.growth_upper is None
