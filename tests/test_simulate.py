"""Simulation of the switched system (lmicons.simulate) and its figures (lmicons.simulation.plot).

Oracles are independent of the code under test: exact rational products of the DT maps
(python-flint ``fmpq_mat``), python-control's ``initial_response`` for the CT modes, the
symmetric eigendecomposition of undirected Laplacians, conserved quantities (the average for
undirected graphs, the left null vector of a single digraph), and the certificates' own
claims, which must hold along every switching signal.
"""

from __future__ import annotations

import dataclasses
import json
import math
from fractions import Fraction

import control
import flint
import numpy as np
import pytest
import scipy.linalg as sla
from conftest import float_matrix, h_nec_oracle, laplacian_exact, rational_fraction_of
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons.errors import ArgumentError, DimensionError
from lmicons.simulation.plot import panel_count, plot_simulation
from lmicons.simulation.simulate import Schedule, Segment, SimulationResult, simulate

#: Examples with a spanning tree in every graph (consensus holds for small h).
CONNECTED = ("directed-ring-6", "directed-switching-pair", "leader-chain-4",
             "paper-example-1", "paper-example-2", "path-3", "star-5")


def exact_dt_run(gs, h: Fraction, graphs, x0) -> list[list[Fraction]]:
    """States after each DT step, exactly: ``(I - h L_s) x`` over the rationals (flint)."""
    n = gs.n
    x = flint.fmpq_mat(n, 1, [flint.fmpq(int(v)) for v in x0])
    identity = flint.fmpq_mat(n, n, [flint.fmpq(int(i == j)) for i in range(n)
                                     for j in range(n)])
    hq = flint.fmpq(h.numerator, h.denominator)
    maps = {}
    for s, name in enumerate(gs.graph_names):
        L = laplacian_exact(gs.adjacency[s])
        Lq = flint.fmpq_mat(n, n, [flint.fmpq(v.numerator, v.denominator)
                                   for row in L for v in row])
        maps[name] = identity - hq * Lq
    out = [[Fraction(int(v)) for v in x0]]
    for g in graphs:
        x = maps[g] * x
        out.append([Fraction(int(x[i, 0].p), int(x[i, 0].q)) for i in range(n)])
    return out


def segment_samples(r: SimulationResult, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Times (relative to the segment start) and states of the samples inside segment k
    (its start, which belongs to the previous segment, excluded)."""
    t0 = r.segment_times[k]
    mask = (r.modes == k) & (r.times > t0)
    return r.times[mask] - t0, r.states[:, mask]


# ---------------------------------------------------------------------------- DT modes
@given(st.sampled_from(CONNECTED), st.integers(1, 9), st.data())
@settings(max_examples=12)
def test_dt_steps_are_exact_products(name, denominator, data):
    """A run of DT steps gives (I - h L_{s_k}) ... (I - h L_{s_1}) x0, compared with the
    exact rational product for rational h and integer x0; the dense samples hold each
    state over its step and then jump."""
    gs = lmicons.GraphSet.example(name)
    h = Fraction(1, denominator + 1)
    graphs = data.draw(st.lists(st.sampled_from(gs.graph_names), min_size=1, max_size=10))
    x0 = data.draw(st.lists(st.integers(-50, 50), min_size=gs.n, max_size=gs.n))
    r = simulate(gs, h, [("DT", g) for g in graphs], x0)
    exact = np.array([[float(v) for v in x] for x in exact_dt_run(gs, h, graphs, x0)]).T
    scale = max(1.0, float(np.max(np.abs(x0))))
    np.testing.assert_allclose(r.segment_states, exact, rtol=1e-12, atol=1e-12 * scale)
    # samples: x0, then (held, new) per step at t = k + 1
    assert len(r.times) == 1 + 2 * len(graphs)
    np.testing.assert_array_equal(r.times, [0.0] + [float(k) for k in range(1, len(graphs) + 1)
                                                     for _ in range(2)])
    np.testing.assert_allclose(r.states[:, 1::2], exact[:, :-1], rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(r.states[:, 2::2], exact[:, 1:], rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_array_equal(r.dt_steps, [0] + [k + d for k in range(len(graphs))
                                                     for d in (0, 1)])
    assert not np.any(r.ct_time)


def test_dt_duration_scales_the_time_axis_only():
    """dt_duration changes the times of DT steps, not the states or the step counts."""
    gs = lmicons.GraphSet.example("path-3")
    sched = [("DT", "P3"), ("CT", "P3", "1/4"), ("DT", "P3")]
    a = simulate(gs, "0.5", sched)
    b = simulate(gs, "0.5", sched, dt_duration=0.5)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.dt_steps, b.dt_steps)
    assert a.segment_times.tolist() == [0.0, 1.0, 1.25, 2.25]
    assert b.segment_times.tolist() == [0.0, 0.5, 0.75, 1.25]


# ---------------------------------------------------------------------------- CT modes
@given(st.sampled_from(CONNECTED), st.integers(0, 2**31 - 1))
@settings(max_examples=7)
def test_ct_segments_match_python_control(name, seed):
    """Every CT sample equals python-control's initial_response of dx/dt = -L x (C = I),
    run segment by segment from the previous segment's end (chained in the oracle)."""
    gs = lmicons.GraphSet.example(name)
    rng = np.random.default_rng(seed)
    sched = Schedule.random(gs, seed, segments=6, p_dt=0.0, dwell=(0.05, 2.0))
    x0 = rng.standard_normal(gs.n)
    r = simulate(gs, "0.1", sched, x0, samples_per_unit=13)
    x = x0
    for k, seg in enumerate(sched):
        L = gs.laplacians[gs.graph_names.index(seg.graph)]
        sys = control.ss(-L, np.zeros((gs.n, 1)), np.eye(gs.n), np.zeros((gs.n, 1)))
        t, states = segment_samples(r, k)
        tau = float(seg.duration)
        T = np.linspace(0.0, tau, len(t) + 1)
        np.testing.assert_allclose(t, T[1:], rtol=1e-12, atol=1e-12)
        assert len(t) >= max(2, math.ceil(13 * tau))
        resp = control.initial_response(sys, T, x)
        np.testing.assert_allclose(states, resp.outputs[:, 1:], rtol=1e-9, atol=1e-11)
        np.testing.assert_allclose(r.segment_states[:, k + 1], resp.outputs[:, -1],
                                   rtol=1e-9, atol=1e-11)
        x = resp.outputs[:, -1]


@pytest.mark.parametrize("name", ["paper-example-2", "star-5", "path-3"])
def test_ct_undirected_decays_along_eigenvectors(name):
    """Undirected L = V diag(lambda) V^T: along a CT segment the component of x along v_i
    is exp(-lambda_i t) times its value at the segment start (numpy eigh)."""
    gs = lmicons.GraphSet.example(name)
    sched = Schedule.periodic([("CT", g, "0.7") for g in gs.graph_names], 2)
    x0 = np.random.default_rng(5).standard_normal(gs.n) * 10
    r = simulate(gs, "0.1", sched, x0)
    coeff = None
    for k, seg in enumerate(sched):
        lam, V = np.linalg.eigh(float_matrix(laplacian_exact(gs.adjacency[
            gs.graph_names.index(seg.graph)])))
        start = x0 if k == 0 else r.segment_states[:, k]
        coeff = V.T @ start
        t, states = segment_samples(r, k)
        expected = V @ (np.exp(-np.outer(lam, t)) * coeff[:, None])
        np.testing.assert_allclose(states, expected, rtol=1e-10, atol=1e-10)
    assert coeff is not None


@given(st.sampled_from(["paper-example-2", "star-5", "path-3"]), st.integers(0, 2**31 - 1))
@settings(max_examples=5)
def test_average_is_preserved_for_undirected_sets(name, seed):
    """1^T L = 0 for undirected graphs: the mean of x is constant along CT and DT modes."""
    gs = lmicons.GraphSet.example(name)
    x0 = np.random.default_rng(seed).uniform(-5, 5, gs.n)
    r = simulate(gs, "0.1", Schedule.random(gs, seed, segments=16), x0, samples_per_unit=10)
    np.testing.assert_allclose(r.states.mean(axis=0), x0.mean(), rtol=0, atol=1e-12)


def test_left_null_vector_is_conserved_for_a_single_digraph():
    """For one digraph, w^T x is conserved when w^T L = 0 (scipy null_space of L^T); the
    agents converge to w^T x0 / w^T 1."""
    gs = lmicons.GraphSet.example("paper-example-1")
    L = gs.laplacians[0]
    w = sla.null_space(L.T)[:, 0]
    x0 = np.arange(gs.n, dtype=float) ** 2
    sched = Schedule.periodic([("CT", "G", 2), ("DT", "G"), ("DT", "G")], 20)
    r = simulate(gs, "0.4056", sched, x0)
    np.testing.assert_allclose(w @ r.states, w @ x0, rtol=1e-12)
    np.testing.assert_allclose(r.states[:, -1], (w @ x0) / w.sum(), rtol=1e-8)


def test_segment_boundaries_and_sample_bookkeeping():
    """Boundary samples equal segment_states; times are non-decreasing; elapsed t_c and t_d
    at every sample agree with the schedule's exact durations; the default x0 is 1..n."""
    gs = lmicons.GraphSet.example("directed-switching-pair")
    sched = Schedule.random(gs, 11, segments=25)
    r = simulate(gs, "0.3", sched, samples_per_unit=7)
    np.testing.assert_array_equal(r.states[:, 0], np.arange(1, gs.n + 1))
    assert np.all(np.diff(r.times) >= 0)
    assert r.states.shape == (gs.n, len(r.times))
    assert r.segment_states.shape == (gs.n, len(sched) + 1)
    t_c, t_d = Fraction(0), 0
    for k, seg in enumerate(sched):
        if seg.kind == "CT":
            t_c += seg.duration
        else:
            t_d += 1
        assert r.segment_times[k + 1] == pytest.approx(float(t_c) + t_d, rel=1e-15)
        last = np.flatnonzero(r.modes == k)[-1]
        np.testing.assert_array_equal(r.states[:, last], r.segment_states[:, k + 1])
        assert r.ct_time[last] == pytest.approx(float(t_c), rel=1e-15)
        assert r.dt_steps[last] == t_d
    # t = t_c + t_d, except the held sample of a DT step, drawn at the step's end time
    held = np.zeros(len(r.times), dtype=bool)
    for k, seg in enumerate(sched):
        if seg.kind == "DT":
            held[np.flatnonzero(r.modes == k)[0] + (k == 0)] = True
    np.testing.assert_allclose(r.times, r.ct_time + r.dt_steps + held, rtol=1e-14)
    np.testing.assert_array_equal(r.states[:, held], r.states[:, np.flatnonzero(held) - 1])
    assert r.final_time == pytest.approx(float(sched.ct_time) + sched.dt_steps)
    dis = np.linalg.norm(r.states - r.states.mean(axis=0), axis=0)
    np.testing.assert_allclose(r.disagreement, dis, rtol=1e-9, atol=1e-13)
    json.dumps(r.to_dict())  # JSON-ready
    assert "segment(s)" in str(r) and r.V is None and r.bound_respected is None


# ---------------------------------------------------------------------------- certified bound
@pytest.fixture(scope="module")
def certified_runs():
    """Per example: (graph set, h = about h_nec / 2, rational) and the certificates of
    max_decay_rate (combined, rho_c, kappa) and of certify (rho_c = 0, kappa = 1)."""
    out = []
    for name in CONNECTED:
        gs = lmicons.GraphSet.example(name)
        h = rational_fraction_of(h_nec_oracle(gs.laplacians), Fraction(1, 2))
        rates = lmicons.max_decay_rate(gs, h)
        plain = lmicons.certify(gs, h)
        certs = [rates.certificate, rates.rho_c_certificate, rates.kappa_certificate,
                 plain.certificate]
        assert all(c is not None for c in certs), name
        out.append((gs, h, certs))
    return out


@given(st.integers(0, 2**31 - 1))
@settings(max_examples=3)
def test_certified_decay_bound_holds_along_random_runs(certified_runs, seed):
    """V = y^T P y <= V(0) exp(-2 rho_c t_c) kappa^t_d (1 + 1e-9) at every sample along
    seeded random schedules, for every certificate; V and the bound are recomputed here
    from the states, the certificate and the schedule."""
    rng = np.random.default_rng(seed)
    for gs, h, certs in certified_runs:
        sched = Schedule.random(gs, seed, segments=20)
        x0 = rng.standard_normal(gs.n)
        for cert in certs:
            r = simulate(gs, h, sched, x0, samples_per_unit=8, certificate=cert)
            assert np.all(r.V_bound * (1 + 1e-9) >= r.V), (gs.name, str(cert))
            assert r.bound_respected
            # independent recomputation (where cancellation against the mean is harmless)
            P = float_matrix(cert.P)
            Y = r.states[:-1] - r.states[-1]
            V = np.einsum("ik,ij,jk->k", Y, P, Y)
            big = r.disagreement > 1e-5 * np.max(np.abs(r.states))
            np.testing.assert_allclose(r.V[big], V[big], rtol=1e-6)
            bound = V[0] * np.exp(-2 * float(cert.rho_c) * r.ct_time) \
                * float(cert.kappa) ** r.dt_steps
            np.testing.assert_allclose(r.V_bound, bound, rtol=1e-9, atol=0)
            assert r.dt_steps[-1] == sched.dt_steps
            assert r.ct_time[-1] == pytest.approx(float(sched.ct_time), rel=1e-14)


def test_a_false_rate_claim_violates_the_bound():
    """The bound check can fail: path-3 at h = 0.6 has DT factor 0.64 along the eigenvector
    (1, -2, 1) (lambda = 3); an unchecked certificate claiming kappa = 0.5 is violated."""
    gs = lmicons.GraphSet.example("path-3")
    good = lmicons.certify(gs, "0.6", kappa="0.65").certificate
    bad = dataclasses.replace(good, kappa=Fraction(1, 2))
    sched = [("DT", "P3")] * 3
    x0 = [1, -2, 1]
    assert simulate(gs, "0.6", sched, x0, certificate=good).bound_respected
    with pytest.raises(ArgumentError, match="exact check"):
        simulate(gs, "0.6", sched, x0, certificate=bad)     # refused: not a proof
    r = simulate(gs, "0.6", sched, x0, certificate=bad, check_certificate=False)
    assert not r.bound_respected
    assert r.bound_ratio == pytest.approx((0.64 / 0.5) ** 3, rel=1e-9)
    assert "VIOLATED" in str(r)


def test_certificate_must_match_the_graph_set_and_h(example):
    """A certificate for another set or another h is refused; a plain consensus certificate
    (rho_c = 0, kappa = 1) at a larger h covers a smaller h."""
    gs = example("path-3")
    plain = lmicons.certify(gs, "0.6").certificate
    rated = lmicons.certify(gs, "0.6", kappa="0.65").certificate
    sched = [("DT", "P3"), ("CT", "P3", "1/2")]
    r = simulate(gs, "0.3", sched, certificate=plain)
    assert r.bound_respected
    with pytest.raises(ArgumentError, match=r"h = 3/5.*h = 3/10"):
        simulate(gs, "0.3", sched, certificate=rated)
    with pytest.raises(ArgumentError, match="h = 3/5"):
        simulate(gs, "0.65", sched, certificate=plain)
    other = example("star-5")
    with pytest.raises(ArgumentError, match="path-3"):
        simulate(other, "0.1", [("DT", "star")], certificate=plain)
    with pytest.raises(ArgumentError, match="Certificate"):
        simulate(gs, "0.6", sched, certificate="cert.json")


# ---------------------------------------------------------------------------- validation
@pytest.mark.parametrize("items, fragments", [
    ([("DT", "P3"), ("CT", "G9", 1)], ["schedule[1]", "unknown graph 'G9'", "P3"]),
    ([("CT", "P3", 0)], ["schedule[0]", "duration must be > 0"]),
    ([("DT", "P3"), ("CT", "P3", "-1/2")], ["schedule[1]", "duration must be > 0"]),
    ([("CT", "P3", float("inf"))], ["schedule[0]", "finite"]),
    ([("CT", "P3", float("nan"))], ["schedule[0]", "finite"]),
    ([("CT", "P3", "soon")], ["schedule[0]", "not a number"]),
    ([("CT", "P3")], ["schedule[0]", "needs a duration"]),
    ([{"mode": "CT", "graph": "P3"}], ["schedule[0]", "needs a duration"]),
    ([("DT", "P3"), ("XT", "P3")], ["schedule[1]", "kind must be 'CT' or 'DT'", "XT"]),
    ([("DT", "P3", 2)], ["schedule[0]", "takes no duration"]),
    ([{"mode": "DT", "graph": "P3", "steps": 2}], ["schedule[0]", "unknown key", "steps"]),
    ([("DT",)], ["schedule[0]", "a segment is"]),
    ([], ["empty"]),
])
def test_schedule_errors_name_the_index_and_entry(items, fragments):
    """Bad schedules raise ArgumentError naming the segment index and the bad entry."""
    gs = lmicons.GraphSet.example("path-3")
    with pytest.raises(ArgumentError) as info:
        simulate(gs, "0.5", items)
    for f in fragments:
        assert f in str(info.value)


@pytest.mark.parametrize("x0, error, fragment", [
    ([1, 2], DimensionError, "3 agents"),
    ([1, 2, 3, 4], DimensionError, "3 agents"),
    ([[1, 2, 3]], DimensionError, "3 agents"),
    ([1, float("nan"), 3], ArgumentError, "x0[1]"),
    ([1, 2, float("inf")], ArgumentError, "x0[2]"),
    (["a", "b", "c"], ArgumentError, "x0"),
])
def test_bad_initial_state(x0, error, fragment):
    """x0 of the wrong shape is a DimensionError; a non-finite or non-numeric entry an
    ArgumentError naming it."""
    gs = lmicons.GraphSet.example("path-3")
    with pytest.raises(error) as info:
        simulate(gs, "0.5", [("DT", "P3")], x0)
    assert fragment in str(info.value)


@pytest.mark.parametrize("kwargs, fragment", [
    ({"h": "-1"}, "h must be > 0"),
    ({"h": "x"}, "h"),
    ({"samples_per_unit": 0}, "samples_per_unit"),
    ({"dt_duration": float("nan")}, "dt_duration"),
    ({"samples_per_unit": 1e9}, "samples"),
])
def test_bad_numeric_arguments(kwargs, fragment):
    """h, samples_per_unit, dt_duration out of range, or a run too dense, are refused."""
    gs = lmicons.GraphSet.example("path-3")
    args = {"h": "0.5", **kwargs}
    h = args.pop("h")
    with pytest.raises(ArgumentError, match=fragment):
        simulate(gs, h, [("CT", "P3", 1)], **args)


def test_errors_are_value_errors():
    """The errors are ValueErrors; bad periodic / random arguments are refused."""
    assert issubclass(ArgumentError, ValueError) and issubclass(DimensionError, ValueError)
    with pytest.raises(ArgumentError, match="repeats"):
        Schedule.periodic([("DT", "a")], 0)
    gs = lmicons.GraphSet.example("path-3")
    for bad in ({"p_dt": 1.5}, {"dwell": (0, 1)}, {"dwell": (2, 1)}, {"segments": 0},
                {"max_dt_steps": 0}):
        with pytest.raises(ArgumentError):
            Schedule.random(gs, 0, **bad)


# ---------------------------------------------------------------------------- schedules
def test_schedule_round_trips_through_save_and_load(tmp_path):
    """save/load keeps every segment exactly (durations as p/q strings), and the
    description; files may give floats (read exactly), dicts and bare lists."""
    gs = lmicons.GraphSet.example("paper-example-2")
    s = Schedule.random(gs, 3, segments=15)
    path = s.save(tmp_path / "sched.json")
    back = Schedule.load(path)
    assert back == s and back.description == s.description
    assert json.loads(path.read_text())["schedule"][0] == s[0].to_list()
    (tmp_path / "bare.json").write_text(
        '[["CT", "a", 0.1], {"mode": "DT", "graph": "b"}, {"kind": "ct", "graph": "c", '
        '"duration": "1/3"}]')
    bare = Schedule.load(tmp_path / "bare.json")
    assert bare.segments == (Segment("CT", "a", Fraction(1, 10)), Segment("DT", "b"),
                             Segment("CT", "c", Fraction(1, 3)))
    (tmp_path / "bad.json").write_text('{"schedule": [["CT", "a", -0.1]]}')
    with pytest.raises(ArgumentError, match=r"bad\.json: schedule\[0\]"):
        Schedule.load(tmp_path / "bad.json")
    (tmp_path / "broken.json").write_text("[[")
    with pytest.raises(ArgumentError, match="not valid JSON"):
        Schedule.load(tmp_path / "broken.json")
    with pytest.raises(ArgumentError, match="'schedule'"):
        Schedule.from_dict({"segments": []})


def test_periodic_and_random_schedules_are_reproducible():
    gs = lmicons.GraphSet.example("directed-switching-pair")
    pattern = [("CT", "G1", "0.2"), ("DT", "G2"), ("DT", "G1")]
    p = Schedule.periodic(pattern, 4)
    assert p.segments == Schedule.from_list(pattern).segments * 4
    assert (p.ct_time, p.dt_steps) == (Fraction(4, 5), 8)
    a, b = Schedule.random(gs, 42), Schedule.random(gs, 42)
    assert a == b and a.to_dict() == b.to_dict()
    assert Schedule.random(gs, 43) != a
    s = Schedule.random(gs, 42, segments=200, dwell=(0.25, 0.5), max_dt_steps=3)
    kinds = {seg.kind for seg in s}
    assert kinds == {"CT", "DT"} and {seg.graph for seg in s} == set(gs.graph_names)
    assert all(Fraction(1, 4) <= seg.duration <= Fraction(1, 2) for seg in s if seg.kind == "CT")
    assert len(s) >= 200
    r1 = simulate(gs, "0.3", a, samples_per_unit=5)
    r2 = simulate(gs, "0.3", b, samples_per_unit=5)
    np.testing.assert_array_equal(r1.states, r2.states)


# ---------------------------------------------------------------------------- plots
def test_plot_simulation_writes_a_png(tmp_path, example):
    """One graph, no certificate: switching law and trajectories (2 panels); several graphs
    with a certificate: also the active graph and V against its bound (4 panels)."""
    gs = example("path-3")
    r = simulate(gs, "0.5", Schedule.random(gs, 1, segments=10))
    fig = plot_simulation(r, path=tmp_path / "one.png", title="path-3")
    assert len(fig.axes) == panel_count(r) == 2
    assert fig.axes[-1].get_xlabel() == "t = t_c + t_d"
    data = (tmp_path / "one.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000

    gs = example("paper-example-2")
    cert = lmicons.certify(gs, "0.2").certificate
    r = simulate(gs, "0.2", Schedule.random(gs, 2, segments=12), certificate=cert)
    fig = plot_simulation(r, path=tmp_path / "many.png", figsize=(6, 8))
    assert len(fig.axes) == panel_count(r) == 4
    assert [t.get_text() for t in fig.axes[1].get_yticklabels()] == list(gs.graph_names)
    assert fig.axes[3].get_yscale() == "log"
    assert fig.axes[3].get_title() == "V(t) = y^T P y and the certified bound"
    assert len(fig.axes[2].get_lines()) == gs.n
    assert (tmp_path / "many.png").stat().st_size > 1000
    with pytest.raises(ArgumentError):
        plot_simulation("not a result")
