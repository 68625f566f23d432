"""Agents with dynamics (issue 23): the model, its reduction, and every question on it.

Oracles, computed here independently of lmicons (numpy / scipy on the whole state, the
eigenvalues of ``A - mu B K`` over the Laplacian's eigenvalues, the Jury test of 2 x 2
blocks):

* one graph, Euler: the exact limit ``h* = min 2 Re(-nu) / |nu|^2`` over the eigenvalues
  ``nu`` of the reduced generator (the paper's Theorem 2 with ``nu`` for ``lambda``);
* double integrators on a digraph (Yu, Chen, Cao, Automatica 46, 2010): CT consensus iff
  ``kv^2 / kp > max Im(mu)^2 / (Re(mu) |mu|^2)``;
* general agents on one graph (Li, Duan, Chen, Huang, IEEE TCAS-I 57, 2010): CT consensus
  iff every ``A - mu B K`` is Hurwitz;
* sampled-data double integrators on an undirected graph (Cao and Ren, IJRNC 20, 2010):
  consensus iff ``T < 2 kv / kp`` and ``kv T mu_n < 2`` (the Jury conditions of each block);
* switching: brute-force products of the whole state's maps, never CERTIFIED above a
  checked counterexample.
"""

from __future__ import annotations

import io
import json
import math
from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg as sla
from conftest import laplacian_float
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons import Agent, AgentError, ArgumentError, GraphSet
from lmicons.cli.commands import main
from lmicons.counterexamples.disproof import ct_mode_disproof
from lmicons.proofs.stochastic import stochastic_certificate


# ---------------------------------------------------------------------------- oracles
def _whole(gs: GraphSet, A, BK) -> list[np.ndarray]:
    """The CT generators on the whole state, ``I (x) A - L (x) B K`` (floats)."""
    A, BK = np.asarray(A, float), np.asarray(BK, float)
    return [np.kron(np.eye(gs.n), A) - np.kron(laplacian_float(Ad), BK) for Ad in gs.adjacency]


def _quotient(gs: GraphSet, M: np.ndarray, p: int) -> np.ndarray:
    """``M`` on the quotient by ``span{1} (x) R^p`` (an orthonormal basis from scipy)."""
    Q = sla.null_space(np.ones((1, gs.n))).T            # (n-1) x n, orthonormal rows
    W = np.kron(Q, np.eye(p))
    return W @ M @ W.T


def _euler_limit(gs, A, BK) -> float:
    """``min 2 Re(-nu) / |nu|^2`` over the eigenvalues ``nu`` of the reduced CT generators."""
    p = len(A)
    out = math.inf
    for M in _whole(gs, A, BK):
        for nu in np.linalg.eigvals(_quotient(gs, M, p)):
            assert nu.real < 0
            out = min(out, -2 * nu.real / abs(nu) ** 2)
    return out


def _laplacian_eigs(gs, s=0) -> np.ndarray:
    ev = np.linalg.eigvals(laplacian_float(gs.adjacency[s]))
    return ev[np.argsort(np.abs(ev))][1:]        # without the zero of 1


# ---------------------------------------------------------------------------- the model
def test_the_single_integrator_is_todays_model_bit_for_bit():
    gs = GraphSet.example("directed-switching-pair")
    for ag in (Agent.single_integrator(), Agent([[0]], [[2]], [["1/2"]]),
               "single-integrator"):
        assert gs.with_agent(ag) is gs                       # B K = 1, A = 0: no agent at all
    r0 = lmicons.certify(gs, "0.7")
    r1 = lmicons.certify(gs, "0.7", agent=Agent.single_integrator())
    assert r0.certificate.P == r1.certificate.P and r0.certificate.to_dict()[
        "graph_set"] == r1.certificate.to_dict()["graph_set"]
    m0 = lmicons.max_certified_h(GraphSet.example("paper-example-1"))
    m1 = lmicons.max_certified_h(GraphSet.example("paper-example-1"), agent="single-integrator")
    assert (m0.h_lo, m0.h_fals, m0.certificate.P) == (m1.h_lo, m1.h_fals, m1.certificate.P)
    assert "agent" not in m1.certificate.to_dict()["graph_set"]


def test_agent_errors_are_one_line_and_precise():
    with pytest.raises(AgentError, match="A is 2 x 3"):
        Agent([[0, 1, 0], [0, 0, 1]], [[0], [1]], [[1, 1]])
    with pytest.raises(AgentError, match="B has 1 row"):
        Agent([[0, 1], [0, 0]], [[1]], [[1, 1]])
    with pytest.raises(AgentError, match=r"K must be q x p = 1 x 2"):
        Agent([[0, 1], [0, 0]], [[0], [1]], [[1, 1, 1]])
    with pytest.raises(AgentError, match=r"K entry \(1, 2\) must be finite"):
        Agent([[0, 1], [0, 0]], [[0], [1]], [[1, float("nan")]])
    with pytest.raises(AgentError, match="entries must be real"):
        Agent([[0, 1j], [0, 0]], [[0], [1]], [[1, 1]])
    with pytest.raises(AgentError, match="discretization must be one of euler, zoh"):
        Agent([[0]], [[1]], [[1]], discretization="tustin")
    with pytest.raises(AgentError, match="unknown gain"):
        lmicons.model.agent.as_agent("double-integrator:kq=1")
    with pytest.raises(ArgumentError, match="not covered"):
        lmicons.certify(GraphSet.example("path-3"), "0.1", agent="double-integrator",
                        sector=(1, 2))


def test_presets_statespace_and_the_file_layout_agree():
    control = pytest.importorskip("control")
    di = Agent.double_integrator("1/2", 3)
    sys = control.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], [[0]])
    assert Agent.from_statespace(sys, [["1/2", 3]]) == di
    assert Agent.from_dict(di.to_dict()) == di and Agent.from_dict(di.to_dict()).name == di.name
    gs = GraphSet.example("path-3").with_agent(di)
    back = GraphSet.from_dict(json.loads(json.dumps(gs.to_dict())))
    assert back == gs and back.agent == di and back.dim == 4
    with pytest.raises(AgentError, match="discrete time"):
        Agent.from_statespace(control.ss([[1]], [[1]], [[1]], [[0]], 0.1), [[1]])


def test_lqr_coupling_is_the_riccati_gain_and_reaches_consensus():
    A = np.array([[0.0, 1.0], [-2.0, 0.5]])            # unstable open loop
    B = np.array([[0.0], [1.0]])
    gs = GraphSet.example("paper-example-1")           # one digraph
    mu = _laplacian_eigs(gs)
    c = 1 / (2 * min(mu.real)) * 1.01                  # Zhang-Lewis-Das: c Re(mu) >= 1/2
    ag = Agent.lqr_coupling(A, B, coupling=c)
    P = sla.solve_continuous_are(A, B, np.eye(2), np.eye(1))
    assert np.allclose([[float(v) for v in ag.K[0]]], c * (B.T @ P), rtol=1e-8)
    for m in mu:
        assert max(np.linalg.eigvals(A - m * B @ np.array(ag.K, float)).real) < 0
    assert ct_mode_disproof(gs.with_agent(ag)) is None


# ---------------------------------------------------------------------------- oracles, CT
def test_double_integrators_ct_consensus_on_a_digraph_yu_chen_cao():
    ring = GraphSet.from_adjacency([np.roll(np.eye(4), 1, axis=1)], names=["ring"])
    mu = _laplacian_eigs(ring)
    thr = max(m.imag ** 2 / (m.real * abs(m) ** 2) for m in mu)      # kv^2/kp must exceed
    assert thr == pytest.approx(0.5)
    for kv, holds in ((0.6, False), (0.8, True)):
        # the independent check: s^2 + kv mu s + mu Hurwitz for every mu
        hurwitz = all(max(np.roots([1, kv * m, m]).real) < 0 for m in mu)
        assert hurwitz == holds == (kv ** 2 > thr)
        gs = ring.with_agent(Agent.double_integrator(1, kv))
        for h in ("0.01", "0.3"):
            r = lmicons.certify(gs, h)
            if holds:
                assert r.verdict is not lmicons.Verdict.DISPROVED or r.disproof.mode == "DT"
            else:
                assert r.verdict is lmicons.Verdict.DISPROVED
                assert r.disproof.kind == "ct-mode-not-converging" and r.disproof.mode == "CT"
        if holds:
            m = lmicons.max_certified_h(gs, rtol=1e-6)
            assert m.verdict is lmicons.Verdict.CERTIFIED and m.certificate.check().valid


@given(st.lists(st.integers(-3, 3), min_size=4, max_size=4), st.integers(0, 3),
       st.integers(-2, 3), st.integers(-2, 3))
@settings(max_examples=30)
def test_general_agents_ct_consensus_iff_every_block_is_hurwitz_li_et_al(a, b, k1, k2):
    A = np.array(a, float).reshape(2, 2)
    B = np.array([[b % 2], [1]], float)
    K = np.array([[k1, k2]], float)
    gs = GraphSet.example("paper-example-1").with_agent(Agent(A, B, K))
    worst = max(max(np.linalg.eigvals(A - m * B @ K).real) for m in _laplacian_eigs(gs))
    if abs(worst) < 1e-6:
        return                                   # on the boundary: nothing to compare
    assert (ct_mode_disproof(gs) is None) == (worst < 0)


# ---------------------------------------------------------------------------- oracles, DT
@pytest.mark.parametrize("name,agent", [
    ("paper-example-1", Agent.double_integrator(1, 2)),
    ("path-3", Agent.double_integrator("1/2", 3)),
    ("paper-example-1", Agent([[0, 1], [-1, 0]], [[0], [1]], [[1, 2]], name="oscillator")),
])
def test_one_graph_euler_limit_is_theorem_2_with_nu(name, agent):
    gs = GraphSet.example(name).with_agent(agent)
    h_star = _euler_limit(gs, agent.A, agent.BK)
    r = lmicons.max_certified_h(gs, rtol=1e-6)
    assert r.verdict is lmicons.Verdict.CERTIFIED and r.certificate.check().valid
    top = r.h_fals if r.h_fals is not None else r.h_hi
    assert r.h_lo <= h_star * (1 + 1e-12) and h_star <= top * (1 + 1e-12)
    assert (h_star - r.h_lo) / h_star < 2e-5
    assert lmicons.certify(gs, Fraction(h_star) * Fraction(1001, 1000)).verdict is \
        lmicons.Verdict.DISPROVED


def _cao_ren_limit(gs, kp, kv) -> float:
    """``min(2 kv / kp, 2 / (kv mu_n))``: the Jury conditions of every ZOH block."""
    mu_n = max(_laplacian_eigs(gs).real)
    return min(2 * kv / kp, 2 / (kv * mu_n))


def _zoh_block_stable(T, m, kp, kv) -> bool:
    Phi = np.array([[1 - m * kp * T * T / 2, T - m * kv * T * T / 2],
                    [-m * kp * T, 1 - m * kv * T]])
    return max(abs(np.linalg.eigvals(Phi))) < 1


@pytest.mark.parametrize("kp,kv", [(1, 1), (4, "1/2")])
def test_sampled_data_double_integrators_cao_ren(kp, kv):
    base = GraphSet.example("path-3")                   # undirected, mu = 1, 3
    T = _cao_ren_limit(base, kp, float(Fraction(kv)))
    for m in _laplacian_eigs(base).real:                # the formula against the blocks
        assert _zoh_block_stable(T * 0.999, m, kp, float(Fraction(kv)))
    assert not all(_zoh_block_stable(T * 1.001, m, kp, float(Fraction(kv)))
                   for m in _laplacian_eigs(base).real)
    ag = Agent.double_integrator(kp, kv, discretization="zoh")
    r = lmicons.max_certified_h(base, agent=ag, rtol=1e-5)
    assert r.pointwise and r.verdict is lmicons.Verdict.CERTIFIED
    assert r.h_lo <= T <= r.h_fals and (r.h_fals - r.h_lo) / r.h_fals < 5e-5
    assert r.certificate.check().valid and r.counterexample.check().valid
    assert "alone" in r.certificate.claim and "every h'" not in r.certificate.claim


def test_zoh_certificates_claim_their_h_alone():
    gs = GraphSet.example("path-3")
    ag = Agent.double_integrator(1, 1, discretization="zoh")
    r = lmicons.certify(gs, "1/2", agent=ag)
    assert r.verdict is lmicons.Verdict.CERTIFIED
    d = r.certificate.to_dict()
    assert d["graph_set"]["h"] == "1/2" and d["graph_set"]["agent"]["discretization"] == "zoh"
    for edit in ({"h": "1/4"}, {"set_h": "1/4"}, {"set_h": None}):
        t = json.loads(json.dumps(d))
        if "h" in edit:
            t["h"] = edit["h"]
        elif edit["set_h"] is None:
            del t["graph_set"]["h"]
        else:
            t["graph_set"]["h"] = edit["set_h"]
        assert not type(r.certificate).from_dict(t).check().valid, edit
    with pytest.raises(ArgumentError, match="no CT rate"):
        lmicons.certify(gs, "1/2", agent=ag, rho_c="0.1")
    bound = gs.with_agent(ag).at("1/2")
    assert not lmicons.check_cycle(bound, "1/2", [("CT", "P3", 1)]).valid
    f = lmicons.find_counterexample(gs, "0.7", agent=ag)
    assert f.verdict is lmicons.Verdict.DISPROVED and all(s[0] == "DT" for s in f.cycle)
    k = lmicons.max_decay_rate(gs, "1/2", agent=ag)
    assert k.verdict is lmicons.Verdict.CERTIFIED and k.rho_c == 0.0
    assert k.kappa >= k.kappa_limit * (1 - 1e-9)


# ---------------------------------------------------------------------------- switching
def _dt_maps(gs, agent, h) -> list[np.ndarray]:
    return [np.eye(gs.n * agent.p) + h * M for M in _whole(gs, agent.A, agent.BK)]


def _products_radius(gs, agent, h, length) -> float:
    """Largest ``rho(T)^(1/k)`` over DT products of length ``k <= length`` on the quotient."""
    maps = [_quotient(gs, M, agent.p) for M in _dt_maps(gs, agent, h)]
    best, level = 0.0, [np.eye(maps[0].shape[0])]
    for k in range(1, length + 1):
        level = [M @ T for T in level for M in maps]
        best = max(best, max(max(abs(np.linalg.eigvals(T))) ** (1 / k) for T in level))
    return best


@given(st.integers(0, 10 ** 6), st.sampled_from([(1, 2), (1, 3), ("1/2", 2)]))
@settings(max_examples=6)
def test_switching_double_integrators_are_bracketed_soundly(seed, gains):
    gs = lmicons.random_graph_set("random-directed", 3, 2, p=0.7, seed=seed)
    if not gs.has_spanning_trees:
        return
    ag = Agent.double_integrator(*gains)
    r = lmicons.max_certified_h(gs, agent=ag, rtol=1e-4, degree=2)
    if r.verdict is lmicons.Verdict.DISPROVED:
        assert ct_mode_disproof(gs.with_agent(ag)) is not None
        return
    assert r.verdict is lmicons.Verdict.CERTIFIED and r.certificate.check().valid
    assert _products_radius(gs, ag, r.h_lo, 5) < 1 + 1e-9
    if r.h_fals is not None:
        assert r.h_lo <= r.h_fals and r.counterexample.check().valid
        T = np.eye(gs.n * 2)
        maps = dict(zip(gs.graph_names, _dt_maps(gs, ag, float(r.counterexample.h)),
                        strict=True))
        for step in r.counterexample.cycle:
            T = maps[step[1]] @ T
        assert max(abs(np.linalg.eigvals(_quotient(gs, T, 2)))) >= 1 - 1e-9
        assert lmicons.certify(gs, r.counterexample.h, agent=ag).verdict is not \
            lmicons.Verdict.CERTIFIED


def test_every_file_records_the_agent_and_tampering_fails(tmp_path):
    gs = GraphSet.example("directed-switching-pair").with_agent(Agent.double_integrator(1, 2))
    r = lmicons.max_certified_h(gs, degree=2)            # the CQLF at its limit
    path = tmp_path / "c.json"
    r.certificate.save(path)
    assert lmicons.check(path).valid
    d = json.loads(path.read_text())
    assert d["graph_set"]["agent"]["K"] == [["1", "2"]]
    tampered = {
        "A": lambda a: a["A"][0].__setitem__(1, "11/10"),
        "B": lambda a: a["B"][1].__setitem__(0, "11/10"),
        "K": lambda a: a["K"][0].__setitem__(1, "19/10"),
        "discretization": lambda a: a.update(discretization="zoh"),
        "dropped": None,
    }
    for what, edit in tampered.items():
        t = json.loads(json.dumps(d))
        if edit is None:
            del t["graph_set"]["agent"]
        else:
            edit(t["graph_set"]["agent"])
        if what == "discretization":
            t["graph_set"]["h"] = d["h"]       # the ZOH maps at the file's h
        (tmp_path / f"{what}.json").write_text(json.dumps(t))
        assert not lmicons.check(tmp_path / f"{what}.json").valid, what
    cex = r.counterexample
    t = cex.to_dict()
    t["graph_set"]["agent"]["K"] = [["1/2", "1"]]     # half the gain: it converges
    (tmp_path / "cx.json").write_text(json.dumps(t))
    cex.save(tmp_path / "cx-ok.json")
    assert main(["check", str(tmp_path / "cx-ok.json")], stdout=io.StringIO(),
                stderr=io.StringIO()) == 0
    assert main(["check", str(tmp_path / "cx.json")], stdout=io.StringIO(),
                stderr=io.StringIO()) == 1


def test_the_stochastic_kind_does_not_apply_to_agents():
    gs = GraphSet.example("chain-and-ring-6").with_agent(Agent.double_integrator(1, 2))
    cert, why = stochastic_certificate(gs)
    assert cert is None and "does not apply to agents" in why
    ok, _ = stochastic_certificate(GraphSet.example("chain-and-ring-6"))
    d = ok.to_dict()
    d["graph_set"]["agent"] = Agent.double_integrator(1, 2).to_dict()
    assert not type(ok).from_dict(d).check().valid


# ---------------------------------------------------------------------------- simulation, CLI
def test_simulation_of_agents_follows_the_whole_state(tmp_path):
    gs = GraphSet.example("directed-switching-pair").with_agent(Agent.double_integrator(1, 2))
    cert = lmicons.certify(gs, "0.3").certificate
    sched = lmicons.Schedule.random(gs, 5, segments=16)
    r = lmicons.simulate(gs, "0.3", sched, certificate=cert)
    Ms = dict(zip(gs.graph_names, _whole(gs, gs.agent.A, gs.agent.BK), strict=True))
    x = np.zeros(10)
    x[0::2] = np.arange(1, 6)
    for seg in sched:
        M = Ms[seg.graph]
        x = (sla.expm(float(seg.duration) * M) if seg.kind == "CT" else np.eye(10) + 0.3 * M) @ x
    assert np.allclose(r.segment_states[:, -1], x, atol=1e-12)
    assert r.bound_respected and r.states.shape[0] == 10 and r.p == 2
    assert np.allclose(r.component(1), r.states[1::2])
    fig = lmicons.plot_simulation(r, path=tmp_path / "f.png")
    assert [a.get_ylabel() for a in fig.axes] == ["mode", "graph", "r_i(t)", "v_i(t)", "V(t)"]


def test_cli_takes_agents_as_presets_and_files(tmp_path):
    f = tmp_path / "robot.yaml"
    f.write_text("A: [[0, 1], [0, 0]]\nB: [[0], [1]]\nK: [[1, 2]]\n")
    outs = []
    for spec in ("double-integrator:kp=1,kv=2", str(f)):
        out = io.StringIO()
        code = main(["certify", "directed-switching-pair", "--h", "0.3", "--agent", spec,
                     "--json"], stdout=out, stderr=io.StringIO())
        assert code == 0
        outs.append(json.loads(out.getvalue()))
    assert outs[0]["certificate"]["P"] == outs[1]["certificate"]["P"]
    assert "double integrator" in outs[0]["model"] and "robot" in outs[1]["model"]
    err = io.StringIO()
    assert main(["max-h", "path-3", "--agent", "double-integrator:kp=1,kv"], stdout=io.StringIO(),
                stderr=err) == 2
    assert err.getvalue().count("\n") == 1 and "--agent" in err.getvalue()


# ---------------------------------------------------------------------------- ZOH, any A
def _zoh_whole(gs, agent, h) -> list[np.ndarray]:
    """The sampled-data maps on the whole state by scipy (Van Loan), independent of lmicons."""
    A = np.array(agent.A, float)
    B = np.array(agent.B, float)
    K = np.array(agent.K, float)
    p, q = B.shape
    big = np.zeros((p + q, p + q))
    big[:p, :p], big[:p, p:] = A, B
    ex = sla.expm(h * big)
    return [np.kron(np.eye(gs.n), ex[:p, :p]) - np.kron(laplacian_float(Ad), ex[:p, p:] @ K)
            for Ad in gs.adjacency]


def test_sampled_data_agents_with_any_a_are_proved_in_ball_arithmetic(tmp_path):
    osc = Agent([[0, 1], [-1, 0]], [[0], [1]], [[1, 1]], discretization="zoh",
                name="oscillator")
    gs = GraphSet.example("directed-switching-pair")
    assert not osc.nilpotent
    r = lmicons.max_certified_h(gs, agent=osc, rtol=1e-4)
    assert r.pointwise and r.verdict is lmicons.Verdict.CERTIFIED
    net = gs.with_agent(osc)
    # the independent side: products of the whole state's maps on the quotient
    maps = [_quotient(net, M, 2) for M in _zoh_whole(gs, osc, r.h_lo)]
    best, level = 0.0, [np.eye(8)]
    for k in range(1, 5):
        level = [M @ T for T in level for M in maps]
        best = max(best, max(max(abs(np.linalg.eigvals(T))) ** (1 / k) for T in level))
    assert best < 1
    cex = r.counterexample
    T = np.eye(8)
    big = dict(zip(gs.graph_names, (_quotient(net, M, 2) for M in _zoh_whole(
        gs, osc, float(cex.h))), strict=True))
    for step in cex.cycle:
        T = big[step[1]] @ T
    assert max(abs(np.linalg.eigvals(T))) > 1 and "ball" in cex.check().method
    # the certificate is checked for every map in the balls; tampering with A fails
    cert = r.certificate
    assert cert.check().valid and "ball" in cert.check().reason
    d = cert.to_dict()
    d["graph_set"]["agent"]["A"][1][0] = "-2"
    assert not type(cert).from_dict(d).check().valid
    # the kinds that need exact maps say so, and are skipped
    rungs, _ = lmicons.search.ladder.plan_ladder(net.at(r.certificate.h))
    assert all(("exact maps" in (x.skip or "")) for x in rungs if x.kind in ("polytope", "sos"))
    with pytest.raises(ArgumentError, match="not rational"):
        lmicons.model.subspace.rational_reduced(net.at("1/3"))
