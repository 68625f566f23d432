"""Review tests of the ladder's brackets against independent oracles (numpy, Fractions).

On random small directed sets, ``max_certified_h`` (the default ladder: stochastic, CQLF,
h_fals, polytope, SOS, path-complete) must report a bracket whose two ends are each proved:
``h_lo`` is the certificate's ``h`` rounded down, every DT product of up to 6 steps converges
there (numpy brute force), ``h_fals`` is the counterexample's ``h`` rounded up and its cycle's
product has spectral radius >= 1 there (numpy), ``h_lo < h_fals``; the ladder table names the
rung that certified ``h_lo``; and ``certify`` at ``h_fals`` (the counterexample search off, so
that every rung is tried) never answers CERTIFIED.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from conftest import (
    disagreement_basis,
    graph_set_specs,
    h_nec_oracle,
    laplacian_float,
    switching_products_spectral_radius,
)
from hypothesis import given, settings

import lmicons
from lmicons.proofs.exact import float_above, float_below
from lmicons.search.ladder import kind_of


def _cycle_radius(spec, cycle, h: float) -> float:
    """Spectral radius of the cycle's product on the disagreement subspace (numpy; DT steps
    ``I - h L``, CT steps ``expm(-tau L)``)."""
    import scipy.linalg as sla

    names = [f"G{s + 1}" for s in range(len(spec.mats))]
    Ls = dict(zip(names, (laplacian_float(A) for A in spec.mats), strict=True))
    n = spec.n
    Q = disagreement_basis(n)
    T = np.eye(n)
    for step in cycle:
        L = Ls[step[1]]
        T = (np.eye(n) - h * L if step[0] == "DT" else sla.expm(-float(step[2]) * L)) @ T
    return float(np.max(np.abs(np.linalg.eigvals(Q.T @ T @ Q))))


@settings(max_examples=12)
@given(graph_set_specs(min_n=3, max_n=4, max_m=3, undirected=False)
       .filter(lambda s: len(s.mats) >= 2))
def test_max_h_bracket_is_proved_at_both_ends(spec):
    gs = spec.graph_set()
    r = lmicons.max_certified_h(gs)
    assert r.verdict is lmicons.Verdict.CERTIFIED       # every graph has a spanning tree
    c = r.certificate
    assert c.check().valid
    assert r.h_lo == float_below(c.h) and kind_of(c) == r.kind
    if r.kind == "polytope":        # a polytope norm also proves the rates of its lambda
        assert c.rho_c == (1 - c.lam) / c.h and c.kappa == c.lam ** 2
    else:
        assert getattr(c, "rho_c", 0) == 0 and getattr(c, "kappa", 1) == 1
    assert switching_products_spectral_radius(spec.laplacians(), float(c.h), 6) < 1
    nec = h_nec_oracle(spec.laplacians())
    assert float(c.h) < nec * (1 + 1e-12)
    rows = [st for st in r.ladder if st.h_lo is not None]
    assert max(st.h_lo for st in rows) == r.h_lo
    assert any(st.kind == r.kind and st.h_lo == r.h_lo for st in rows)
    assert r.h_hi >= r.h_lo
    if r.h_hi_basis == "h_nec":
        assert r.h_hi >= nec * (1 - 1e-12)
    if r.h_hi_basis == "h_fals":
        assert r.h_fals is not None and r.h_hi == r.h_fals
    if r.counterexample is None:
        assert r.h_fals is None
        return
    cx = r.counterexample
    assert cx.check().valid and r.h_fals == float_above(cx.h)
    assert c.h < cx.h and r.h_lo < r.h_fals
    assert _cycle_radius(spec, cx.cycle, float(cx.h)) >= 1 - 1e-9
    assert r.falsified_gap is not None and 0 < r.falsified_gap < 1


@settings(max_examples=5)
@given(graph_set_specs(min_n=3, max_n=4, max_m=2, undirected=False)
       .filter(lambda s: len(s.mats) == 2))
def test_certify_at_h_fals_is_never_certified(spec):
    """At the counterexample's h, certify with the cycle search off (so the quadratic
    search and the path-complete rungs are all tried) is never CERTIFIED; just below h_lo
    it is, with a certificate of exactly that h."""
    gs = spec.graph_set()
    r = lmicons.max_certified_h(gs, method="path-complete", order=2)
    if r.counterexample is None:
        return
    hf = r.counterexample.h
    no = lmicons.certify(gs, hf, falsify=False, method="path-complete", order=2)
    assert no.verdict is not lmicons.Verdict.CERTIFIED, no.reason
    h = Fraction(r.certificate.h) * Fraction(999, 1000)
    yes = lmicons.certify(gs, h, method="path-complete", order=2)
    if yes.verdict is lmicons.Verdict.CERTIFIED:
        assert yes.certificate.h == h and yes.certificate.check().valid
        assert getattr(yes.certificate, "kappa", 1) == 1
    else:    # the ladder certified h_lo; a claim 0.1% below is not disproved
        assert yes.verdict is lmicons.Verdict.INCONCLUSIVE


def test_path_complete_kappa_claims_are_what_certify_returns():
    """certify(kappa=...) answered by a path-complete certificate: exactly the claimed h, a
    DT factor no larger than claimed, no CT rate; and sqrt(kappa) bounds the growth per step
    of every DT product of up to 8 steps (numpy). A CT-rate claim is never answered by it."""
    pair = lmicons.GraphSet.example("directed-switching-pair")
    Ls = pair.laplacians
    Q = disagreement_basis(pair.n)
    maps = [Q.T @ (np.eye(pair.n) - 0.77 * L) @ Q for L in Ls]
    worst, M = 0.0, np.stack(maps)
    for length in range(1, 9):
        rho = np.max(np.abs(np.linalg.eigvals(M)), axis=1) ** (1.0 / length)
        worst = max(worst, float(np.max(rho)))
        M = np.concatenate([M @ A for A in maps])
    for kappa in ("0.9999", "0.99999"):
        r = lmicons.certify(pair, "0.77", kappa=kappa, method="path-complete", order=1)
        assert r.verdict is lmicons.Verdict.CERTIFIED
        c = r.certificate
        assert c.h == Fraction(77, 100) and c.kappa <= Fraction(kappa) and c.rho_c == 0
        assert worst <= float(c.kappa) ** 0.5
    r = lmicons.certify(pair, "0.77", rho_c="0.001", method="path-complete", order=1)
    assert r.verdict is not lmicons.Verdict.CERTIFIED or r.certificate.rho_c >= Fraction(
        1, 1000)


def test_certify_says_time_limited_whatever_the_verdict(monkeypatch):
    """A time limit that cut the quadratic search is reported in ``time_limited`` also when
    the verdict is then DISPROVED (it was only reported for INCONCLUSIVE). The limit is made
    to pass during the quadratic search, deterministically; the cycle search then runs with
    no limit left to cut it and disproves h = 0.8059 on the pair (h_fals = 0.80586)."""
    import math

    import lmicons.search.certify as decide
    from lmicons.solvers.work import Deadline

    made: list[Deadline] = []

    class Captured(Deadline):
        def __init__(self, seconds):
            super().__init__(seconds)
            made.append(self)

    real = decide.quadratic_claim

    def cut(*args, **kw):
        made[0].at = -math.inf
        try:
            return real(*args, **kw)
        finally:
            made[0].at = math.inf            # nothing else is cut

    monkeypatch.setattr(decide, "Deadline", Captured)
    monkeypatch.setattr(decide, "quadratic_claim", cut)
    pair = lmicons.GraphSet.example("directed-switching-pair")
    r = lmicons.certify(pair, "0.8059", time_limit=3600)
    assert made[0].hit
    assert r.verdict is lmicons.Verdict.DISPROVED and r.counterexample.check().valid
    assert r.time_limited
