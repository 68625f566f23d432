"""Every verdict carries its evidence, on every path of every public function.

A CERTIFIED result carries a certificate that re-proves (also from its file), a DISPROVED one a
checked disproof or a counterexample that re-proves (also from its file), an INCONCLUSIVE one
its reason. The walk covers the linear protocol at each degree, linear sectors (gain 1 and 2,
which are the linear protocol) and a proper sector, on sets that reach each verdict by each
route: a graph without spanning tree, a DT mode that diverges, a switching cycle, a quadratic
and a polynomial certificate, and a claim nothing settles.
"""

from __future__ import annotations

from fractions import Fraction

import pytest

import lmicons
from lmicons import Sector, Verdict

NO_TREE = lmicons.GraphSet.from_dict({
    "name": "no-tree", "directed": True, "nodes": ["a", "b", "c"],
    "graphs": {"G1": {"edges": [["a", "b"], ["b", "c"]]},
               "G2": {"edges": [["a", "b"]]}}})


def _refile(proof, tmp_path) -> bool:
    """The proof re-checks, in memory and from its saved file."""
    if not proof.check().valid:
        return False
    path = proof.save(tmp_path / f"proof-{id(proof)}.json")
    return lmicons.check(path).valid


def _assert_evidence(r, tmp_path) -> None:
    assert r.reason, "every verdict has its reason"
    if r.verdict is Verdict.CERTIFIED:
        assert r.certificate is not None, r.reason
        assert _refile(r.certificate, tmp_path), r.reason
    elif r.verdict is Verdict.DISPROVED:
        cex = getattr(r, "counterexample", None)
        assert r.disproof is not None or cex is not None, r.reason
        if cex is not None:
            assert _refile(cex, tmp_path), r.reason
        if r.disproof is not None:
            assert r.disproof.method and r.disproof.detail
    else:
        assert r.certificate is None or not getattr(r, "counterexample", None)


SECTORS = [None, Sector(1, 1), Sector(2, 2), Sector(Fraction(1, 2), 1)]
# (graph set, h, the verdict the linear protocol must reach)
CLAIMS = [
    (NO_TREE, "0.1", Verdict.DISPROVED),                                      # no tree
    ("path-3", "0.7", Verdict.DISPROVED),                                     # DT mode
    ("switching-chains-3", "0.6", Verdict.DISPROVED),                         # a cycle
    ("path-3", "0.6", Verdict.CERTIFIED),                                     # P = I
    ("directed-switching-pair", "0.79", Verdict.CERTIFIED),                   # degree 4
]


def _gs(name):
    return name if isinstance(name, lmicons.GraphSet) else lmicons.GraphSet.example(name)


@pytest.mark.parametrize("sector", SECTORS, ids=str)
@pytest.mark.parametrize(("name", "h", "want"), CLAIMS,
                         ids=[f"{getattr(c[0], 'name', c[0])}@{c[1]}" for c in CLAIMS])
def test_certify_verdicts_carry_evidence(name, h, want, sector, tmp_path):
    gs = _gs(name)
    hq = Fraction(h)
    degrees = ["auto", 2, 4] if sector is None or sector.is_linear else ["auto", 2]
    for degree in degrees:
        linear = sector is not None and sector.is_linear
        claim = hq / sector.gamma1 if linear else hq      # linear: the protocol at gamma h
        r = lmicons.certify(gs, claim, degree=degree, sector=sector)
        _assert_evidence(r, tmp_path)
        if sector is None or sector.is_linear:
            if want is Verdict.DISPROVED:
                assert r.verdict is Verdict.DISPROVED, (degree, r.reason)
            elif degree != 2 or name == "path-3":
                assert r.verdict is Verdict.CERTIFIED, (degree, r.reason)
        if r.verdict is Verdict.CERTIFIED:
            assert r.certificate.h == claim


def test_certify_rate_disproof_carries_evidence(tmp_path):
    r = lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6", kappa="0.16")
    assert r.verdict is Verdict.DISPROVED and r.disproof.kind == "dt-factor-too-low"
    _assert_evidence(r, tmp_path)


@pytest.mark.parametrize("sector", SECTORS, ids=str)
@pytest.mark.parametrize("name", [NO_TREE, "path-3", "switching-chains-3",
                                  "directed-switching-pair"],
                         ids=lambda n: getattr(n, "name", n))
def test_max_h_verdicts_carry_evidence(name, sector, tmp_path):
    gs = _gs(name)
    for degree in (["auto", 2] if name == "directed-switching-pair" else [2]):
        r = lmicons.max_certified_h(gs, sector=sector, degree=degree)
        _assert_evidence(r, tmp_path)
        if name is NO_TREE:
            assert r.verdict is Verdict.DISPROVED and r.disproof.kind == "no-spanning-tree"
            continue
        assert r.verdict is Verdict.CERTIFIED
        if r.counterexample is not None:                     # h_fals: a checked cycle
            assert _refile(r.counterexample, tmp_path)
            assert r.h_lo < r.h_fals


@pytest.mark.parametrize("sector", SECTORS, ids=str)
def test_rates_and_counterexamples_carry_evidence(sector, tmp_path):
    path3 = lmicons.GraphSet.example("path-3")
    g = sector.gamma1 if sector is not None and sector.is_linear else Fraction(1)
    for h in ("0.3", "0.7"):
        r = lmicons.max_decay_rate(path3, Fraction(h) / g, sector=sector)
        _assert_evidence(r, tmp_path)
        assert r.verdict is (Verdict.CERTIFIED if h == "0.3" else Verdict.DISPROVED)
        for c in (r.rho_c_certificate, r.kappa_certificate):
            assert c is None or _refile(c, tmp_path)
    chains = lmicons.GraphSet.example("switching-chains-3")
    f = lmicons.find_counterexample(chains, Fraction(6, 10) / g, sector=sector)
    assert f.verdict is Verdict.DISPROVED or (sector is not None and not sector.is_linear)
    if f.verdict is Verdict.DISPROVED:
        assert f.counterexample is not None and _refile(f.counterexample, tmp_path)


def test_linear_sector_rate_disproof_speaks_of_the_gain():
    """A rate query with the linear sector (2, 2) decided at 2 h: its disproof is the linear
    protocol's, wrapped with the gain (as certify's is), not the linear system's at 2 h
    presented as if it were at h. Independent check: the DT mode's eigenvalue at gain 2
    and h = 0.45 is that of I - 0.9 L, outside the unit disc (numpy)."""
    import numpy as np

    pair = lmicons.GraphSet.example("directed-switching-pair")
    h = Fraction(45, 100)
    r = lmicons.max_decay_rate(pair, h, sector=(2, 2))
    c = lmicons.certify(pair, h, sector=(2, 2))
    assert r.verdict is Verdict.DISPROVED and c.verdict is Verdict.DISPROVED
    assert "f(z) = 2 z" in r.disproof.detail
    assert r.disproof.detail == c.disproof.detail
    L = np.asarray(pair.laplacians[[g for g in pair.graph_names].index(r.disproof.graph)],
                   dtype=float)
    assert max(abs(np.linalg.eigvals(np.eye(pair.n) - 0.9 * L))) > 1 + 1e-9
