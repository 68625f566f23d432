"""Large inputs, size gates, time limits and Ctrl-C (issue 24, item 1).

Every stage's cost is bounded by a size gate (a count, so the same input is treated the same
everywhere) or cut by an explicit time limit; beyond the gates the answer is a stated
INCONCLUSIVE, never a hang. The 2000-agent ring with chords of the issue is timed by
benchmarks/bench_large_input.py; here the smallest sizes that cross the gates.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import lmicons
from lmicons.counterexamples.disproof import dt_mode_status, rayleigh_lower
from lmicons.model.subspace import (
    BALL_ENCLOSURE_MAX_DIM,
    helmert_basis,
    orthonormal_reduced,
    rational_reduced,
)
from lmicons.proofs.exact import fmpq_matrix
from lmicons.search.quadratic import CQLF_MAX_DIM

ROOT = Path(__file__).resolve().parents[1]


def ring_with_chords(n: int, m: int = 3, directed: bool = True) -> lmicons.GraphSet:
    """A ring 1 -> 2 -> ... -> n -> 1 with n // 10 chords i -> i + n // 3 (deterministic),
    and m - 1 copies relabelled by the rotations k -> k + s n // m (the graphs differ)."""
    edges = [(i, (i + 1) % n) for i in range(n)]
    edges += [(i, (i + n // 3) % n) for i in range(0, n, 10)]
    mats = []
    for s in range(m):
        shift = s * (n // m) + s
        A = np.zeros((n, n))
        for u, v in edges:
            A[(v + shift) % n, (u + shift) % n] = 1.0     # v listens to u
            if not directed:
                A[(u + shift) % n, (v + shift) % n] = 1.0
        mats.append(A)
    return lmicons.GraphSet.from_adjacency(mats, name=f"ring-chords-{n}",
                                           directed=directed)


def write(gs: lmicons.GraphSet, path: Path) -> Path:
    path.write_text(json.dumps(gs.to_dict()))
    return path


def cli(*args: str, timeout: float = 120.0) -> tuple[int, str, str, float]:
    """The installed command as a user runs it (a fresh process, start-up included)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "lmicons", *args], capture_output=True,
                       text=True, timeout=timeout, env=env, check=False)
    return p.returncode, p.stdout, p.stderr, time.perf_counter() - t0


# ---------------------------------------------------------------------------- fast paths
@pytest.mark.parametrize("name", ["directed-switching-pair", "paper-example-2",
                                  "leader-chain-4", "two-leaders", "relabelled-ring-100"])
def test_sparse_reduced_matrices_equal_the_dense_definitions(name):
    """rational_reduced (built from the nonzero weights) is (L_ij - L_nj) entry by entry;
    the O(n^2) Helmert product equals Q X; edge_lists lists exactly the nonzero weights."""
    gs = lmicons.GraphSet.example(name)
    n = gs.n
    dense = []
    for A in gs.adjacency:
        L = [[(sum(A[i]) if i == j else 0) - A[i][j] for j in range(n)] for i in range(n)]
        dense.append(fmpq_matrix([[L[i][j] - L[n - 1][j] for j in range(n - 1)]
                                  for i in range(n - 1)]))
    assert all(a == b for a, b in zip(rational_reduced(gs), dense, strict=True))
    for A, edges in zip(gs.adjacency, gs.edge_lists, strict=True):
        assert {(i, j): w for i, j, w in edges} == {
            (i, j): A[i][j] for i in range(n) for j in range(n) if A[i][j] != 0}
    from lmicons.model.subspace import _helmert_apply
    X = np.asarray(gs.laplacians[0])
    assert np.allclose(_helmert_apply(X), helmert_basis(n) @ X, atol=1e-12)


def test_loading_a_large_file_is_fast(tmp_path):
    """A 1200-agent file (4.3 million weights) loads in seconds (the dense Fraction loops
    took minutes), with the same graphs as from_adjacency of the arrays."""
    gs = ring_with_chords(1200)
    f = write(gs, tmp_path / "big.json")
    t0 = time.perf_counter()
    back = lmicons.GraphSet.load(f)
    assert time.perf_counter() - t0 < 30.0
    assert back.adjacency == gs.adjacency and back.has_spanning_trees
    assert len(back.edge_lists[0]) == 1200 + 120


# ---------------------------------------------------------------------------- DT modes
def test_dt_modes_decided_on_enclosures_agree_with_floating_point():
    """Between Schur-Cohn's gate (20) and the enclosures' gate the DT-mode disproof decides
    on the ball enclosures: 2% above the float h_nec it disproves, 2% below it does not;
    the oracle is numpy's eigenvalues (far from the boundary, floating point is right)."""
    gs = ring_with_chords(60)
    hn = min(min(2 * z.real / abs(z) ** 2 for z in np.linalg.eigvals(L))
             for L in orthonormal_reduced(gs))
    dis, notes = dt_mode_status(gs, Fraction(hn * 1.02).limit_denominator(10**6))
    assert dis is not None and dis.method == "arb root enclosure" and not notes
    dis, notes = dt_mode_status(gs, Fraction(hn * 0.98).limit_denominator(10**6))
    assert dis is None and not notes


def test_beyond_the_enclosure_gate_modes_are_not_decided_but_said_so():
    gs = ring_with_chords(BALL_ENCLOSURE_MAX_DIM + 2)
    dis, notes = dt_mode_status(gs, Fraction(9, 10))
    assert dis is None
    assert len(notes) == 1 and "not decided" in notes[0] and "size gate" in notes[0]
    assert "G1, G2, G3" in notes[0]


def test_rayleigh_quotient_proves_large_undirected_dt_modes():
    """Undirected graphs of any size: an exact Rayleigh quotient R <= lambda_max (numpy's
    eigvalsh is the oracle, R within 1e-6 of it) disproves every h >= 2 / R, beyond the
    enclosures' gate; just below 2 / lambda_max nothing is disproved."""
    gs = ring_with_chords(BALL_ENCLOSURE_MAX_DIM + 50, m=1, directed=False)
    lam = float(np.linalg.eigvalsh(gs.laplacians[0])[-1])
    R, lam_f = rayleigh_lower(gs, 0)
    assert R is not None and lam * (1 - 1e-6) <= float(R) <= lam * (1 + 1e-12)
    assert abs(lam_f - lam) < 1e-8 * lam
    dis, _ = dt_mode_status(gs, Fraction(2) / R)
    assert dis is not None and dis.method.startswith("exact Rayleigh")
    dis, _ = dt_mode_status(gs, Fraction(2 / lam * (1 - 1e-3)).limit_denominator(10**9))
    assert dis is None


# ---------------------------------------------------------------------------- certify
def test_certify_beyond_every_gate_answers_inconclusive_quickly(tmp_path):
    """The smallest size that crosses the CQLF gate (and so every other one): the command
    returns under --time-limit 20 within 40 s (start-up included), with INCONCLUSIVE and
    the gates it met (d_max = 2: at h = 0.55 no stochastic bound); at h d_max < 1 the
    stochastic bound certifies it instead."""
    n = CQLF_MAX_DIM + 2
    f = write(ring_with_chords(n), tmp_path / "big.json")
    code, out, err, secs = cli("certify", str(f), "--h", "0.55", "--time-limit", "20")
    assert code == 3 and secs < 40, (code, secs, err)
    assert out.startswith("INCONCLUSIVE") and "Traceback" not in err
    for said in ("not decided", "CQLF_MAX_DIM", "switching-cycle search is not run"):
        assert said in out
    code, out, err, secs = cli("certify", str(f), "--h", "0.3", "--json")
    d = json.loads(out)
    assert code == 0 and d["verdict"] == "CERTIFIED" and d["kind"] == "stochastic"
    assert lmicons.check(_save(d, tmp_path)).valid


def _save(d: dict, tmp: Path) -> Path:
    p = tmp / "cert.json"
    p.write_text(json.dumps(d["certificate"]))
    return p


# ---------------------------------------------------------------------------- time limits
def test_time_limit_bounds_the_whole_max_h_run():
    """max-h of relabelled-ring-100 with time_limit=6: the result says time_limited and the
    call returns within the limit plus the final exact checks (the dual proofs, which took
    25 s after a 30-s limit before, now stop with it)."""
    gs = lmicons.GraphSet.example("relabelled-ring-100")
    t0 = time.perf_counter()
    r = lmicons.max_certified_h(gs, time_limit=6)
    secs = time.perf_counter() - t0
    assert r.time_limited and "time limit" in r.reason
    assert secs < 6 + 12, secs
    assert r.certificate is None or r.certificate.check().valid


# ---------------------------------------------------------------------------- Ctrl-C
def _interrupt(args: list[str], after: float) -> tuple[int, str, float]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-m", "lmicons", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env)
    time.sleep(after)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    return p.returncode, err, time.perf_counter() - t0


def test_ctrl_c_stops_a_search_within_a_second_with_exit_130():
    """SIGINT in the middle of a long search (the first-order CQLF of relabelled-ring-100,
    once its progress line says so): the process ends within a second (1.5 s allowed on the
    loaded CI machine), exit code 130, one line 'interrupted', no traceback."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), LMICONS_PROGRESS_INTERVAL="0.5")
    p = subprocess.Popen([sys.executable, "-m", "lmicons", "max-h", "relabelled-ring-100"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    assert p.stderr is not None
    seen = []
    for line in p.stderr:            # wait until the search runs
        seen.append(line)
        if "CQLF search" in line and "step" in line:
            break
    time.sleep(1.0)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    secs = time.perf_counter() - t0
    assert p.returncode == 130, (p.returncode, seen, err)
    assert secs < 1.5, secs
    assert "Traceback" not in err and err.strip().endswith("lmicons: interrupted")


def test_ctrl_c_during_start_up_prints_no_traceback():
    """During the imports SIGINT keeps its default action: the process ends at once, killed
    by the signal (a shell shows 130), with no traceback."""
    code, err, secs = _interrupt(["max-h", "relabelled-ring-100"], 0.3)
    assert code in (130, -signal.SIGINT), (code, err)
    assert secs < 1.5 and "Traceback" not in err


def test_dwell_searches_stop_at_the_quadratic_gate():
    """The dwell certificates are quadratic pieces: beyond the CQLF gate the dwell questions
    answer INCONCLUSIVE at once (before, the SDP models of a 500-agent set were built)."""
    gs = ring_with_chords(CQLF_MAX_DIM + 2)
    t0 = time.perf_counter()
    r = lmicons.certify(gs, "0.55", dwell=2)
    assert r.verdict is lmicons.Verdict.INCONCLUSIVE and "CQLF_MAX_DIM" in r.reason
    m = lmicons.max_certified_h(gs, dwell=2, falsify=False)
    assert m.verdict is lmicons.Verdict.INCONCLUSIVE and m.certificate is None
    assert time.perf_counter() - t0 < 60
