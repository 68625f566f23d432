"""Issue 25: the default reaches the exact limit where it is cheap, and one answer per question.

Oracles: exact cycle checks (lmicons' counterexample module, a different one from the
certificates'), numpy brute force over switching products, the other side of each bracket,
and the certificates' own numbers (the rate result must equal what its certificate proves).
"""

from __future__ import annotations

import json
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from conftest import switching_products_spectral_radius

import lmicons
from lmicons.search import ladder_plan

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from bench_exact_limit import graph_set  # noqa: E402  - the benchmark's sets


@pytest.fixture(scope="module")
def ring6():
    """A weighted directed 6-ring with one random digraph: the CQLF leaves 9.5e-4, inside the
    ladder's target of 0.5%, and the limit is an interior cycle crossing."""
    return graph_set("ringw-6-1-0")


def test_the_default_reaches_the_exact_limit_where_it_is_cheap(ring6):
    r = lmicons.max_certified_h(ring6)
    cqlf = lmicons.max_certified_h(ring6, degree=2)
    assert ladder_plan.LADDER_TARGET > cqlf.falsified_gap > 1e-4      # within the target
    assert r.kind == "polytope" and r.falsified_gap <= 1e-6 and r.certificate.check().valid
    assert r.counterexample.check().valid and r.certificate.h < r.counterexample.h
    assert switching_products_spectral_radius(ring6.laplacians, float(r.certificate.h), 6) < 1
    # the caller's rtol is the goal: asked for 1%, nothing climbs past the CQLF
    loose = lmicons.max_certified_h(ring6, rtol=1e-2)
    assert loose.kind == "cqlf" and not [st for st in loose.ladder if st.kind == "polytope"
                                         and st.solves]


def test_the_stop_rule_counts_predicted_work(ring6, monkeypatch):
    """Below the target a rung runs only while its predicted work (a formula of the sizes)
    fits the refinement allowance: with no allowance the polytope rung is skipped and says
    why, and the answer is the CQLF's."""
    monkeypatch.setattr(ladder_plan, "REFINE_WORK", 1e-9)
    r = lmicons.max_certified_h(ring6)
    poly = [st for st in r.ladder if st.kind == "polytope"]
    assert r.kind == "cqlf" and poly and "allowance" in poly[0].note and poly[0].solves == 0
    # the predictions grow with the size, so large sets stay fast: at 100 agents no rung of
    # the refinement zone fits (the polytope's gate aside)
    big = lmicons.GraphSet.example("relabelled-ring-100")
    allowance = ladder_plan.refine_allowance(big)
    for rung in ladder_plan.plan_ladder(big)[0]:
        assert ladder_plan.predicted_work(rung, big) > allowance, rung.label


@pytest.mark.parametrize("example, h", [("directed-switching-pair", "0.79"),
                                        ("complex-mode-4", "0.40302")])
def test_rates_where_certify_certifies(example, h):
    """certify proves consensus at h with a polytope (no CQLF exists there); the rate is
    CERTIFIED too, with exactly the rates the certificate proves: kappa = lambda^2, rho_c =
    (1 - lambda)/h, and alpha = min(rho_c, -ln(lambda))."""
    gs = lmicons.GraphSet.example(example)
    c = lmicons.certify(gs, h)
    assert c.verdict is lmicons.Verdict.CERTIFIED
    assert ladder_plan.kind_of(c.certificate) == "polytope"
    r = lmicons.max_decay_rate(gs, h)
    assert r.verdict is lmicons.Verdict.CERTIFIED and r.certificate.check().valid
    cert = r.certificate
    lam = cert.lam
    assert ladder_plan.kind_of(cert) == "polytope" and cert.h == Fraction(h)
    assert cert.kappa == lam ** 2 and cert.rho_c == (1 - lam) / Fraction(h)
    assert r.kappa >= float(lam) ** 2 and r.rho_c <= float((1 - lam) / Fraction(h))
    assert abs(r.alpha - min(float((1 - lam) / Fraction(h)), -np.log(float(lam)))) < 1e-9
    # the rate cannot beat the joint spectral radius: lambda >= growth of the best cycle
    best = lmicons.best_cycle(gs, h)
    assert float(lam) >= best.growth * (1 - 1e-12)
    d = json.loads(json.dumps(r.to_dict()))
    assert d["verdict"] == "CERTIFIED" and d["certificate"]["format"].endswith(
        "polytope-certificate/1")


def test_rates_are_disproved_where_certify_disproves():
    """Just above the pair's limit certify finds the 16-step cycle; so does the rate."""
    pair = lmicons.GraphSet.example("directed-switching-pair")
    c = lmicons.certify(pair, "0.8059")
    r = lmicons.max_decay_rate(pair, "0.8059")
    assert c.verdict is r.verdict is lmicons.Verdict.DISPROVED
    assert r.counterexample is not None and r.counterexample.check().valid
    assert r.counterexample.cycle == c.counterexample.cycle


def test_certify_shows_the_evidence_of_the_kind_that_certified():
    """CERTIFIED by a polytope: no LMI eigenvalue of the failed quadratic candidate, in the
    table or in --json; the margins are the polytope's (positive)."""
    pair = lmicons.GraphSet.example("directed-switching-pair")
    r = lmicons.certify(pair, "0.79")
    assert r.verdict is lmicons.Verdict.CERTIFIED
    assert r.margins and all(k.startswith("polytope") and v > 0 for k, v in r.margins.items())
    assert r.margins["polytope: 1 - lambda"] == pytest.approx(float(1 - r.certificate.lam))
    text = str(r)
    assert "LMI eigenvalue" not in text and "evidence" in text
    assert all(v > 0 for v in r.to_dict()["margins"].values())
    q = lmicons.certify(pair, "0.7")                   # a CQLF: its own LMI margins
    assert type(q.certificate).__name__ == "Certificate" and "LMI eigenvalue" in str(q)
    pc = lmicons.certify(pair, "0.78", method="path-complete", order=1)
    assert pc.verdict is lmicons.Verdict.CERTIFIED
    assert pc.margins and all(k.startswith("path-complete") and v > 0
                              for k, v in pc.margins.items())
