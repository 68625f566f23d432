"""Every certificate in proofs/ re-checks exactly, and proves what proofs/README.md says."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import lmicons

PROOFS = Path(__file__).resolve().parent.parent / "proofs"
FILES = sorted(PROOFS.glob("*.json"))


def test_proofs_directory_is_complete():
    """The certificates (and the counterexample) listed in proofs/README.md are present."""
    names = {p.name for p in FILES}
    readme = (PROOFS / "README.md").read_text()
    for name in names:
        assert f"`{name}`" in readme, f"{name} is not documented in proofs/README.md"
    assert len(names) >= 8


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_file_holds_the_built_in_example_it_names(path):
    """A check proves the claim for the graph set inside the file: it must be the built-in
    example of that name (same agents, graphs and exact weights), not a look-alike."""
    obj = lmicons.load_certificate(path)
    gs = obj.graph_set
    assert gs == lmicons.GraphSet.example(gs.name)
    assert gs.exact_laplacians == lmicons.GraphSet.example(gs.name).exact_laplacians


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_certificate_file_is_valid(path):
    """Each file passes the exact check (no solver involved)."""
    result = lmicons.check(path)
    assert result.valid, result.reason
    if isinstance(lmicons.load_certificate(path), lmicons.Certificate):
        assert all(c.positive_definite for c in result.checks)


def test_directed_pair_bracket():
    """The certificate and the counterexample of directed-switching-pair bracket the true
    limit: h_lo < h_fals < h_nec; numpy sees the cycle's spectral radius >= 1 at h_fals and
    < 1 for each DT mode alone; and certify() never says CERTIFIED at h_fals."""
    cert = _cert("directed-switching-pair-max-h.json")
    cex = lmicons.load_certificate(PROOFS / "directed-switching-pair-counterexample.json")
    assert isinstance(cex, lmicons.Counterexample)
    gs = cex.graph_set
    h = float(cex.h)
    n = gs.n
    maps = {g: np.eye(n) - h * L for g, L in zip(gs.graph_names, gs.laplacians, strict=True)}
    T = np.eye(n)
    for step in cex.cycle:
        assert step[0] == "DT"
        T = maps[step[1]] @ T
    # drop the consensus eigenvalue 1 (eigenvector 1) by projecting out the all-ones direction
    Q = np.linalg.svd(np.ones((1, n)))[2][1:]
    rho = max(abs(np.linalg.eigvals(Q @ T @ Q.T)))
    assert rho >= 1 - 1e-12
    for M in maps.values():
        assert max(abs(np.linalg.eigvals(Q @ M @ Q.T))) < 1
    assert {s[1] for s in cex.cycle} == set(gs.graph_names)
    assert float(cert.h) < h < lmicons.analytic_bounds(gs).h_nec
    assert lmicons.certify(gs, cex.h).verdict is not lmicons.Verdict.CERTIFIED


def _cert(name):
    return lmicons.load_certificate(PROOFS / name)


def _eigs(gs):
    return [np.linalg.eigvals(L) for L in gs.laplacians]


def test_example_1_claims():
    """Example 1: h = 0.4056 exactly, and the max-h certificate is within 1e-6 of the
    independent bound min 2 Re(l)/|l|^2 (computed here with numpy)."""
    assert _cert("paper-example-1-h0.4056.json").h == Fraction(4056, 10000)
    cert = _cert("paper-example-1-max-h.json")
    ev = [z for z in _eigs(cert.graph_set)[0] if abs(z) > 1e-9]
    h_nec = min(2 * z.real / abs(z) ** 2 for z in ev)
    assert round(h_nec, 4) == 0.8112
    assert h_nec * (1 - 1e-6) <= float(cert.h) < h_nec


def test_example_2_claims():
    """Example 2: h = 1/100, and the max-h certificate reaches the paper's 0.4155."""
    assert _cert("paper-example-2-h0.01.json").h == Fraction(1, 100)
    cert = _cert("paper-example-2-max-h.json")
    bound = min(2 / max(e.real for e in ev) for ev in _eigs(cert.graph_set))
    assert round(bound, 4) == 0.4155
    assert bound * (1 - 1e-6) <= float(cert.h) < bound


def test_path_3_rate_refutes_the_papers_formula():
    """The rate certificate proves kappa <= 0.64 (just above), and kappa = 0.16 is disproved."""
    cert = _cert("path-3-rate-h0.6.json")
    assert Fraction(64, 100) < cert.kappa <= Fraction(64, 100) * (1 + Fraction(1, 10**6))
    r = lmicons.certify(cert.graph_set, cert.h, kappa="0.16")
    assert r.verdict is lmicons.Verdict.DISPROVED


def test_directed_switching_pair_is_beyond_each_mode():
    """The pair's certified h is below each graph's own limit (0.811171) and above 0.75."""
    cert = _cert("directed-switching-pair-max-h.json")
    assert 0.750 < float(cert.h) < 0.8111


def test_directed_switching_pair_polynomial_certificate_closes_the_bracket():
    """The SOS certificate of directed-switching-pair: degree >= 4, exact, independently
    valid (Fraction polynomials), above the proved no-CQLF bound of the quadratic file's
    search (0.75069) and below the counterexample, within 0.5% of it."""
    from conftest import independent_check_polynomial

    cert = _cert("directed-switching-pair-max-h-sos.json")
    cex = _cert("directed-switching-pair-counterexample.json")
    assert isinstance(cert, lmicons.PolynomialCertificate) and cert.degree >= 4
    assert cert.check().valid and independent_check_polynomial(cert)
    assert 0.7507 < float(cert.h) < float(cex.h)
    assert (cex.h - cert.h) / cex.h <= Fraction(5, 1000)
    assert lmicons.certify(cert.graph_set, cert.h, degree=2).verdict is not \
        lmicons.Verdict.CERTIFIED


def test_example_2_sector_claims():
    """Corollary 1's protocol on Example 2 with (1/2, 1): the sector certificate is within
    1e-6 of min_s 2/(gamma2 lambda_n(L_s)) (numpy) and twice Corollary 1's bound."""
    cert = _cert("paper-example-2-sector-max-h.json")
    assert isinstance(cert, lmicons.SectorCertificate)
    assert cert.sector == lmicons.Sector("1/2", 1)
    g1, g2 = float(cert.sector.gamma1), float(cert.sector.gamma2)
    limit = min(2 / (g2 * max(e.real for e in ev)) for ev in _eigs(cert.graph_set))
    assert limit * (1 - 1e-6) <= float(cert.h) < limit
    cor1 = g1 / g2 ** 2 * min(2 / max(e.real for e in ev) for ev in _eigs(cert.graph_set))
    assert round(cor1, 4) == 0.2077 and float(cert.h) > 2 * cor1 * (1 - 1e-6)


def test_example_2_delay_bracket():
    """Example 2 with the relative delay: the certificate proves [0, tau_lo], the counterexample
    fails just above the smallest single-mode limit pi / (2 lambda_max) (numpy), and certify_delay
    never says CERTIFIED at the counterexample's tau."""
    cert = _cert("paper-example-2-max-delay.json")
    cex = _cert("paper-example-2-max-delay-counterexample.json")
    assert isinstance(cert, lmicons.DelayCertificate)
    assert isinstance(cex, lmicons.DelayCounterexample)
    gs = cert.graph_set
    limit = min(np.pi / (2 * max(np.linalg.eigvalsh(L))) for L in gs.laplacians)
    assert cert.tau_from == 0 and cert.structure == cex.structure == "relative"
    assert 0.95 * limit < float(cert.tau) < limit < float(cex.tau) < limit * (1 + 1e-8)
    assert lmicons.certify_delay(gs, cex.tau).verdict is not lmicons.Verdict.CERTIFIED
