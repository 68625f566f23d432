"""Polynomial (SOS) Lyapunov certificates: the lifts, the exact check, tampering, the degree
ladder, and the consequences a certificate claims (checked against independent oracles)."""

from __future__ import annotations

import itertools
import json
import math
from fractions import Fraction

import flint
import numpy as np
import pytest
from conftest import (
    SDP_EXAMPLES,
    disagreement_basis,
    graph_set_specs,
    h_nec_oracle,
    independent_check_polynomial,
    switching_products_spectral_radius,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import lmicons
from lmicons import CertificateError, GraphSet, Verdict
from lmicons.cli.commands import main
from lmicons.proofs.lift import (
    coefficient_matrix,
    lift,
    lift_derivation,
    lift_in_h,
    lifted_size,
    monomial_scales,
    monomials,
    power_gram,
    project_gram,
)
from lmicons.proofs.polynomial import PolynomialCertificate


def mono_vector(y: np.ndarray, d: int) -> np.ndarray:
    """m_d(y) evaluated directly (numpy powers), in lmicons' documented order."""
    return np.array([np.prod(y ** np.array(a)) for a in monomials(len(y), d)])


# ---------------------------------------------------------------------------- lifts
def test_monomials_are_every_monomial_once():
    """monomials(N, d): C(N + d - 1, d) distinct exponent tuples of total degree d, y1^d
    first (the documented order)."""
    for N, d in itertools.product(range(1, 5), range(1, 5)):
        mons = monomials(N, d)
        assert len(mons) == len(set(mons)) == math.comb(N + d - 1, d) == lifted_size(N, d)
        assert all(sum(a) == d and len(a) == N for a in mons)
        assert mons[0] == (d,) + (0,) * (N - 1)


@given(st.integers(2, 4), st.integers(1, 4), st.integers(0, 2**31 - 1))
def test_lift_maps_monomials(N, d, seed):
    """m_d(A y) = A^[d] m_d(y) at random A, y; the scaled lift of an orthogonal map is
    orthogonal and |S m_d(y)| = |y|^d."""
    rng = np.random.default_rng(seed)
    A, y = rng.standard_normal((N, N)), rng.standard_normal(N)
    assert np.allclose(lift(A, d) @ mono_vector(y, d), mono_vector(A @ y, d), rtol=1e-10,
                       atol=1e-10)
    Q = np.linalg.qr(A)[0]
    S = monomial_scales(N, d)
    Ql = S[:, None] * lift(Q, d) / S[None, :]
    assert np.allclose(Ql.T @ Ql, np.eye(len(S)), atol=1e-10)
    assert np.linalg.norm(S * mono_vector(y, d)) == pytest.approx(np.linalg.norm(y) ** d)


def test_exact_lift_equals_float_lift_and_fractions():
    """The exact lift agrees with the float lift, and with Fraction arithmetic at a point."""
    A = [[Fraction(1, 3), Fraction(-2)], [Fraction(5, 7), Fraction(1, 2)]]
    Ae = flint.fmpq_mat([[flint.fmpq(v.numerator, v.denominator) for v in r] for r in A])
    Af = np.array([[float(v) for v in r] for r in A])
    E = lift(Ae, 3)
    assert np.allclose(np.array([[float(v) for v in r] for r in E.tolist()]), lift(Af, 3))
    y = [Fraction(2, 3), Fraction(-1, 5)]
    Ay = [sum(A[i][j] * y[j] for j in range(2)) for i in range(2)]
    mons = monomials(2, 3)
    m = [math.prod(v ** e for v, e in zip(y, a, strict=True)) for a in mons]
    mA = [math.prod(v ** e for v, e in zip(Ay, a, strict=True)) for a in mons]
    for i in range(len(mons)):
        row = sum(Fraction(int(E[i, j].p), int(E[i, j].q)) * m[j] for j in range(len(mons)))
        assert row == mA[i]


@given(st.integers(2, 4), st.integers(1, 3), st.integers(0, 2**31 - 1))
def test_lift_derivation_is_the_derivative_of_the_flow(N, d, seed):
    """d/dt m_d(expm(-L t) y) at t = 0 is -D_d(L) m_d(y) (central differences), and
    (I - h L)^[d] = sum_k h^k B_k."""
    import scipy.linalg as sla

    rng = np.random.default_rng(seed)
    L, y = rng.standard_normal((N, N)), rng.standard_normal(N)
    e = 1e-5
    fd = (mono_vector(sla.expm(-e * L) @ y, d) - mono_vector(sla.expm(e * L) @ y, d)) / (2 * e)
    assert np.allclose(fd, -lift_derivation(L, d) @ mono_vector(y, d), rtol=1e-5, atol=1e-6)
    h = float(rng.uniform(0.1, 1.0))
    B = lift_in_h(L, d)
    assert np.allclose(sum(h ** k * Bk for k, Bk in enumerate(B)), lift(np.eye(N) - h * L, d))


@given(st.integers(2, 3), st.integers(1, 3), st.integers(0, 2**31 - 1))
def test_gram_coefficients_and_exact_projection(N, d, seed):
    """coefficient_matrix(G) gives the form's coefficients (checked at random points);
    project_gram makes the identity hold exactly and moves G only where the residuals are."""
    rng = np.random.default_rng(seed)
    M = lifted_size(N, d)
    X = rng.integers(-5, 6, (M, M))
    G = (X + X.T).astype(float)
    c = coefficient_matrix(N, d) @ G.ravel()
    mons2 = monomials(N, 2 * d)
    for _ in range(3):
        y = rng.standard_normal(N)
        m = mono_vector(y, d)
        assert m @ G @ m == pytest.approx(sum(ci * np.prod(y ** np.array(a))
                                              for ci, a in zip(c, mons2, strict=True)))
    Gq = flint.fmpq_mat([[int(v) for v in r] for r in G])
    target = [flint.fmpq(int(v)) + flint.fmpq(1, 3) for v in c]
    P = project_gram(Gq, target, N, d)
    from lmicons.proofs.lift import gram_coefficients

    assert gram_coefficients(P, N, d) == target
    assert P.transpose() == P


def test_power_gram_is_a_gram_matrix_of_the_power():
    """power_gram(P, N, d, k) represents V^k: equal values at random points."""
    rng = np.random.default_rng(3)
    X = rng.standard_normal((3, 3))
    P = X @ X.T + np.eye(3)
    G = power_gram(P, 3, 1, 2)
    for _ in range(5):
        y = rng.standard_normal(3)
        assert mono_vector(y, 2) @ G @ mono_vector(y, 2) == pytest.approx((y @ P @ y) ** 2)
    assert np.linalg.eigvalsh(G)[0] > 0


# ---------------------------------------------------------------------------- certificates
@pytest.fixture(scope="module")
def quartic_cert():
    """A quartic certificate of directed-switching-pair at h = 0.79 (no CQLF above 0.7507)."""
    r = lmicons.certify(GraphSet.example("directed-switching-pair"), "0.79", degree=4)
    assert r.verdict is Verdict.CERTIFIED, r.reason
    return r.certificate


def test_quartic_certificate_is_exact_and_independently_valid(quartic_cert):
    """The certificate re-checks (lmicons), and passes an independent check written with
    dict polynomials over Fractions; the claim is at exactly h = 79/100."""
    c = quartic_cert
    assert isinstance(c, PolynomialCertificate) and c.degree == 4
    assert c.h == Fraction(79, 100) and c.check().valid
    assert independent_check_polynomial(c)
    assert {(x.mode, x.graph) for x in c.conditions} == {("DT", "G1"), ("DT", "G2"),
                                                          ("CT", "G1"), ("CT", "G2")}


def test_quartic_certificate_decreases_along_simulated_switching(quartic_cert):
    """V of the certificate decreases along every DT step at h and every CT flow (random
    states, scipy expm): the claim the certificate proves, checked numerically."""
    import scipy.linalg as sla

    c = quartic_cert
    gs = c.graph_set
    rng = np.random.default_rng(0)
    for _ in range(200):
        x = rng.standard_normal(gs.n)
        for L in gs.laplacians:
            v0 = c.V(x)
            assert v0 > 0
            assert c.V((np.eye(gs.n) - 0.79 * L) @ x) < v0
            assert c.V(sla.expm(-0.05 * L) @ x) < v0
    assert c.V(np.ones(gs.n)) == 0.0


def test_polynomial_certificate_file_roundtrip(quartic_cert, tmp_path):
    """save / load_certificate / check: the file re-proves; lmicons check exits 0."""
    path = quartic_cert.save(tmp_path / "q.json")
    data = json.loads(path.read_text())
    assert data["format"] == "lmicons-polynomial-certificate/1" and data["degree"] == 4
    loaded = lmicons.load_certificate(path)
    assert isinstance(loaded, PolynomialCertificate)
    assert loaded.P == quartic_cert.P and loaded.conditions == quartic_cert.conditions
    assert lmicons.check(path).valid
    assert main(["check", str(path)], stdout=__import__("io").StringIO(),
                stderr=__import__("io").StringIO()) == 0


def _tampered(data: dict, what: str) -> dict:
    d = json.loads(json.dumps(data))
    if what == "monomial":
        d["monomials"][1], d["monomials"][2] = d["monomials"][2], d["monomials"][1]
    elif what == "gram":
        d["conditions"][0]["gram"][0][1] = str(Fraction(d["conditions"][0]["gram"][0][1])
                                               + Fraction(1, 10**6))
        d["conditions"][0]["gram"][1][0] = d["conditions"][0]["gram"][0][1]
    elif what == "gram-diagonal":
        d["conditions"][1]["gram"][0][0] = str(Fraction(d["conditions"][1]["gram"][0][0]) * 2)
    elif what == "P":
        d["P"][0][0] = str(Fraction(d["P"][0][0]) * Fraction(101, 100))
    elif what == "h":
        d["h"] = str(Fraction(d["h"]) + Fraction(1, 1000))
    elif what == "kappa":
        d["kappa"] = "9/10"
    elif what == "weight":
        d["graph_set"]["graphs"]["G1"]["adjacency"][0][1] = 2
    elif what == "drop-condition":
        d["conditions"] = [c for c in d["conditions"] if c["mode"] != "DT" or c["graph"] != "G2"]
    elif what == "swap-graph":
        for c in d["conditions"]:
            c["graph"] = {"G1": "G2", "G2": "G1"}[c["graph"]]
    elif what == "degree":
        d["degree"] = 6
    elif what == "asymmetric":
        d["conditions"][0]["gram"][0][1] = str(Fraction(d["conditions"][0]["gram"][0][1]) + 1)
    elif what == "rho_c":
        d["rho_c"] = "1/100"
    elif what == "negate-all":   # every identity still holds; nothing is positive definite
        for M in [d["P"]] + [c["gram"] for c in d["conditions"]]:
            for row in M:
                row[:] = [str(-Fraction(x)) for x in row]
    elif what == "gram-indefinite":
        # a null-space move: y1^2 * y2^2 = (y1 y2)^2, so adding c at (y1^2, y2^2) and -2c at
        # (y1 y2, y1 y2) leaves m^T G m (every identity) unchanged; a large c breaks G > 0
        mons = [tuple(m) for m in d["monomials"]]
        N = len(mons[0])
        unit = [tuple(1 if k == i else 0 for k in range(N)) for i in range(N)]
        a = mons.index(tuple(2 * x for x in unit[0]))
        b = mons.index(tuple(2 * x for x in unit[1]))
        e = mons.index(tuple(x + y for x, y in zip(unit[0], unit[1], strict=True)))
        G = d["conditions"][0]["gram"]
        c = 10 * max(abs(Fraction(x)) for row in G for x in row)
        G[a][b] = G[b][a] = str(Fraction(G[a][b]) + c)
        G[e][e] = str(Fraction(G[e][e]) - 2 * c)
    return d


@pytest.mark.parametrize("what", ["monomial", "gram", "gram-diagonal", "P", "h", "kappa",
                                  "weight", "drop-condition", "swap-graph", "degree",
                                  "asymmetric", "rho_c", "negate-all", "gram-indefinite"])
def test_tampering_with_any_part_fails(quartic_cert, tmp_path, what):
    """Altering a monomial, a Gram entry, P, h, kappa, a weight, the degree, or dropping or
    relabelling a condition makes the check fail (or the file unreadable), with a reason."""
    d = _tampered(quartic_cert.to_dict(), what)
    path = tmp_path / f"{what}.json"
    path.write_text(json.dumps(d))
    res = lmicons.check(path)
    assert not res.valid, what
    assert res.reason
    try:
        cert = lmicons.load_certificate(path)
    except CertificateError:
        return
    assert not independent_check_polynomial(cert), what


def test_the_positive_definiteness_checks_decide_where_the_identities_hold(quartic_cert):
    """Tampered files whose every coefficient identity still holds (all matrices negated; a
    Gram matrix moved along its null space until indefinite) are rejected by the exact PD
    tests themselves, with the failing matrix named."""
    from lmicons.proofs.polynomial import PolynomialCertificate

    first = quartic_cert.conditions[0]
    expect = {"negate-all": {"V: P > 0"} | {f"{c.mode} {c.graph}: G > 0"
                                            for c in quartic_cert.conditions},
              "gram-indefinite": {f"{first.mode} {first.graph}: G > 0"}}
    for what, failing in expect.items():
        cert = PolynomialCertificate.from_dict(_tampered(quartic_cert.to_dict(), what))
        res = cert.check()
        assert not res.valid, what
        assert {c.name for c in res.checks if not c.positive_definite} == failing, what
        assert all("identity" not in c.name for c in res.checks), what   # identities hold
        assert not independent_check_polynomial(cert), what


def test_a_rate_claim_needs_the_ct_conditions():
    """With kappa < 1 (and rho_c = 0) the claimed decay needs V non-increasing along the CT
    flows: a file without its CT conditions is rejected (by lmicons and independently);
    with kappa = 1 (consensus only) the DT conditions suffice (step 4 of proofs/README.md)."""
    from lmicons.proofs.polynomial import PolynomialCertificate

    r = lmicons.certify(GraphSet.example("directed-switching-pair"), "0.7", kappa="0.9",
                        degree=4)
    assert r.verdict is Verdict.CERTIFIED, r.reason
    d = r.certificate.to_dict()
    d["conditions"] = [c for c in d["conditions"] if c["mode"] != "CT"]
    cut = PolynomialCertificate.from_dict(d)
    res = cut.check()
    assert not res.valid and "missing condition(s): CT" in res.reason
    assert not independent_check_polynomial(cut)


def test_verifier_rejects_wrong_monomial_order(quartic_cert):
    """verify_polynomial with a permuted monomial list is invalid (order is part of P)."""
    from lmicons.proofs.polynomial import verify_polynomial

    c = quartic_cert
    mons = list(c.monomials)
    mons[0], mons[-1] = mons[-1], mons[0]
    res = verify_polynomial(c.graph_set, c.h, c.rho_c, c.kappa, 4, mons, c.P, c.conditions)
    assert not res.valid and "monomials" in res.reason


def test_rate_certificate_needs_ct_conditions():
    """With rho_c > 0 the CT conditions are required; the certificate proves the rate."""
    gs = GraphSet.example("path-3")
    r = lmicons.certify(gs, "0.6", rho_c="0.9", kappa="0.7", degree=4)
    assert r.verdict is Verdict.CERTIFIED and r.certificate.degree == 4
    assert independent_check_polynomial(r.certificate)
    d = r.certificate.to_dict()
    d["conditions"] = [c for c in d["conditions"] if c["mode"] == "DT"]
    from lmicons.proofs.polynomial import PolynomialCertificate as PC

    res = PC.from_dict(d).check()
    assert not res.valid and "missing" in res.reason


# ---------------------------------------------------------------------------- the ladder
@pytest.fixture(scope="module")
def pair_ladder():
    """The SOS ladder alone (the default ladder also has a polytope rung, which closes this
    set's bracket by itself: tests/test_ladder.py)."""
    return lmicons.max_certified_h(GraphSet.example("directed-switching-pair"), method="sos")


def test_ladder_closes_the_bracket_on_the_switching_pair(pair_ladder):
    """directed-switching-pair, SOS ladder: the ladder raises h_lo degree by degree; the best
    certificate is polynomial, exact and independently valid, below the checked
    counterexample, and the bracket [h_lo, h_fals] is at most 0.5% wide (the issue's
    target; the CQLF leaves 6.9%)."""
    r = pair_ladder
    assert r.verdict is Verdict.CERTIFIED
    degrees = [x.degree for x in r.ladder]
    assert degrees[:3] == [2, 4, 6]
    los = [x.h_lo for x in r.ladder if x.h_lo is not None]
    assert los == sorted(los) and los[-1] == r.h_lo
    assert r.degree >= 6 and r.certificate.degree == r.degree
    assert r.certificate.check().valid and independent_check_polynomial(r.certificate)
    assert r.counterexample.check().valid
    assert r.certificate.h < r.counterexample.h
    assert r.falsified_gap <= 5e-3
    assert r.ladder[0].bracket > 0.05                       # the quadratic's 6.9%
    assert h_nec_oracle(GraphSet.example("directed-switching-pair").laplacians) > r.h_fals
    d = json.loads(json.dumps(r.to_dict()))
    assert [x["degree"] for x in d["ladder"]] == degrees and d["degree"] == r.degree
    text = str(r)
    assert "ladder (each rung" in text and "SOS degree 6" in text


def test_degree_two_is_todays_cqlf(pair_ladder, switching_pair_max_h):
    """degree=2 gives the quadratic result, which is the ladder's first rung."""
    q = switching_pair_max_h
    assert q.degree == 2 and len(q.ladder) <= 1
    assert pair_ladder.ladder[0].h_lo == q.h_lo


def test_interval_claim_on_the_ladders_certificate(pair_ladder):
    """A polynomial certificate at h claims consensus at every h' <= h. Consequences checked
    independently: all DT switching products of up to 8 steps at h' = t h, t in {1/3, 2/3,
    19/20, 1}, have spectral radius < 1 (numpy brute force); and at t = 19/20, where h' is
    above the quadratic limit (0.7507), certify() proves h' with a polynomial V of its own."""
    gs = GraphSet.example("directed-switching-pair")
    h = pair_ladder.certificate.h
    assert pair_ladder.certificate.degree >= 4
    for t in (Fraction(1, 3), Fraction(2, 3), Fraction(19, 20), Fraction(1)):
        assert switching_products_spectral_radius(gs.laplacians, float(h * t), 8) < 1
    h_prime = h * Fraction(19, 20)
    assert h_prime > pair_ladder.ladder[0].h_hi_proved     # no CQLF there (proved)
    assert pair_ladder.ladder[0].degree == 2
    r = lmicons.certify(gs, h_prime, method="sos")
    assert r.verdict is Verdict.CERTIFIED and r.certificate.degree >= 4, r.reason


DIRECTED_SMALL = graph_set_specs(min_n=3, max_n=4, max_m=2, trees=True, undirected=False)


@given(DIRECTED_SMALL)
@settings(max_examples=max(4, SDP_EXAMPLES // 3))
def test_ladder_never_certifies_above_a_counterexample(spec):
    """Random directed switching sets (3-4 agents): with the quartic rung, the certified h
    stays below every checked counterexample, every certificate passes the independent
    check, and below h_lo all DT switching products of up to 6 steps converge (numpy)."""
    gs = spec.graph_set()
    r = lmicons.max_certified_h(gs, degree=4, rtol=1e-5)
    if r.verdict is not Verdict.CERTIFIED:
        return
    cert = r.certificate
    if cert.__class__.__name__ == "PolynomialCertificate":
        assert independent_check_polynomial(cert)
    if r.counterexample is not None:
        assert cert.h < r.counterexample.h
        assert r.counterexample.check().valid
    assert switching_products_spectral_radius(spec.laplacians(), float(cert.h) * 0.999, 6) < 1


@given(DIRECTED_SMALL, st.sampled_from([Fraction(1, 2), Fraction(9, 10)]))
@settings(max_examples=max(4, SDP_EXAMPLES // 3))
def test_polynomial_interval_claim_on_random_sets(spec, t):
    """The interval claim on random sets: a quartic certificate at h (from the ladder)
    means certify() at t h is CERTIFIED and DT products there converge (numpy)."""
    gs = spec.graph_set()
    r = lmicons.max_certified_h(gs, degree=4, falsify=False)
    if r.verdict is not Verdict.CERTIFIED or r.degree != 4:
        return
    h = r.certificate.h * t
    assert switching_products_spectral_radius(spec.laplacians(), float(h), 6) < 1
    c = lmicons.certify(gs, h)
    assert c.verdict is Verdict.CERTIFIED, c.reason


def test_bad_degree_arguments():
    """degree must be 'auto' or an even integer >= 2: one-line ArgumentError."""
    gs = GraphSet.example("path-3")
    for bad in (3, 0, -2, "five", 2.5, True):
        with pytest.raises(lmicons.ArgumentError, match="degree"):
            lmicons.max_certified_h(gs, degree=bad)
        with pytest.raises(lmicons.ArgumentError, match="degree"):
            lmicons.certify(gs, "0.5", degree=bad)
    with pytest.raises(lmicons.ArgumentError, match="degree_options"):
        lmicons.max_certified_h(gs, degree_options={"targett": 0.1})


def test_cli_degree_flags(tmp_path):
    """certify --degree 4 saves a polynomial certificate that lmicons check re-proves;
    max-h --degree 4 prints the ladder; a bad --degree exits 2."""
    import io

    out, err = io.StringIO(), io.StringIO()
    f = tmp_path / "c.json"
    code = main(["certify", "directed-switching-pair", "--h", "0.78", "--degree", "4", "--save",
                 str(f)], stdout=out, stderr=err)
    assert code == 0, out.getvalue() + err.getvalue()
    assert "degree 4" in out.getvalue()
    assert main(["check", str(f)], stdout=io.StringIO(), stderr=io.StringIO()) == 0
    out = io.StringIO()
    code = main(["max-h", "directed-switching-pair", "--degree", "4", "--quiet"], stdout=out,
                stderr=io.StringIO())
    assert code == 0 and "SOS degree 4" in out.getvalue()
    err = io.StringIO()
    assert main(["max-h", "path-3", "--degree", "5"], stdout=io.StringIO(), stderr=err) == 2
    assert "--degree" in err.getvalue().strip().splitlines()[-1]


def test_polynomial_rates_improve_on_quadratic_and_hold_in_simulation():
    """max_decay_rate(degree=4) on directed-switching-pair at h = 0.7: the combined rate is
    at least the quadratic one, every certificate is exact, and along random DT steps and
    CT flows V shrinks at least by the certified factors (scipy expm oracle)."""
    import scipy.linalg as sla

    gs = GraphSet.example("directed-switching-pair")
    q = lmicons.max_decay_rate(gs, "0.7")
    r = lmicons.max_decay_rate(gs, "0.7", degree=4)
    assert r.alpha >= q.alpha and r.rho_c >= q.rho_c and r.kappa <= q.kappa
    assert r.rho_c <= r.rho_c_limit and r.kappa >= r.kappa_limit
    rng = np.random.default_rng(1)
    for cert in (r.certificate, r.rho_c_certificate, r.kappa_certificate):
        assert cert.check().valid
        if not isinstance(cert, PolynomialCertificate):
            continue
        assert independent_check_polynomial(cert)
        d = cert.d
        kd, rho = float(cert.kappa) ** d, float(cert.rho_c)
        for _ in range(50):
            x = rng.standard_normal(gs.n)
            for L in gs.laplacians:
                v0 = cert.V(x)
                assert cert.V((np.eye(gs.n) - 0.7 * L) @ x) <= kd * v0 * (1 + 1e-9)
                tau = 0.1
                assert cert.V(sla.expm(-tau * L) @ x) <= math.exp(-2 * d * rho * tau) * v0 \
                    * (1 + 1e-9)


# ---------------------------------------------------------------------------- certify == max-h
# Sets from an independent campaign (issue 8, item 6), a_ij rows, directed.
CHAINS_34 = [[[0, 0, 0], ["3/4", 0, 0], [0, "3/4", 0]], [[0, "3/4", 0], [0, 0, 0], ["3/4", 0, 0]]]
THREE_CHAINS = [[[0, 0, 0], [2, 0, 0], [0, 2, 0]], [[0, 0, 2], [0, 0, 0], [0, 2, 0]],
                [[0, 2, 0], [0, 0, 2], [0, 0, 0]]]


def test_certify_proves_what_max_h_proved():
    """certify(gs, h_lo) is CERTIFIED where max_certified_h proved h_lo exactly (quadratic;
    the single SDP at h_lo had margin -2.7e-9 before), and so at h_lo (1 - 1e-4)."""
    gs = GraphSet.from_adjacency(CHAINS_34)
    r = lmicons.max_certified_h(gs, degree=2)
    h = r.certificate.h
    for hh in (h, h * (1 - Fraction(1, 10**4))):
        c = lmicons.certify(gs, hh, degree=2)
        assert c.verdict is Verdict.CERTIFIED, c.reason
        assert c.certificate.check().valid


def test_certify_disproves_where_max_h_found_a_cycle():
    """Where max_certified_h found a 2-step counterexample, certify at that h is DISPROVED
    (it searches cycles whenever nothing is proved); the cycle's product has spectral
    radius >= 1 (numpy)."""
    gs = GraphSet.from_adjacency(THREE_CHAINS)
    r = lmicons.max_certified_h(gs, degree=2)
    assert r.counterexample is not None
    c = lmicons.certify(gs, r.counterexample.h)
    assert c.verdict is Verdict.DISPROVED and c.counterexample.check().valid
    Q = disagreement_basis(gs.n)
    T = np.eye(gs.n - 1)
    names = gs.graph_names
    for step in c.counterexample.cycle:
        L = gs.laplacians[names.index(step[1])]
        T = Q.T @ (np.eye(gs.n) - float(c.counterexample.h) * L) @ Q @ T
    assert max(abs(np.linalg.eigvals(T))) >= 1 - 1e-9


def test_find_counterexample_deepens_to_long_cycles():
    """directed-switching-pair at h = 0.807 (between h_fals = 0.80612 and the shortest
    cycles' crossings): the default search deepens past 8 steps and finds a diverging cycle
    (checked exactly; its numpy spectral radius is >= 1); with max_length=8 it finds none."""
    gs = GraphSet.example("directed-switching-pair")
    r = lmicons.find_counterexample(gs, "0.807")
    assert r.verdict is Verdict.DISPROVED and len(r.cycle) > 8
    assert r.searched_length == len(r.cycle) - 1     # it stopped at the first diverging level
    assert lmicons.find_counterexample(gs, "0.807", max_length=8).verdict is not \
        Verdict.DISPROVED


def test_the_square_of_a_cqlf_is_an_exact_quartic_certificate(switching_pair_max_h):
    """The ladder's warm start: V^2 of the CQLF certificate (power_gram) is a degree-4
    certificate where V is one (here 1% below its limit, so that the 52-bit rounding keeps a
    margin), with the plain-lift Gram matrices (null parts zero), proved by the exact rounding
    path and by the independent check."""
    from lmicons.model.subspace import rational_to_orth
    from lmicons.search.polynomial import DegreeSetup
    from lmicons.solvers.polylmi import PolySolveOutcome

    cert = switching_pair_max_h.certificate
    gs = cert.graph_set
    P = rational_to_orth(np.array([[float(v) for v in r] for r in cert.P]))
    S = monomial_scales(gs.n - 1, 2)
    P4 = power_gram(P, gs.n - 1, 1, 2) / np.outer(S, S)        # scaled monomials
    P4 *= len(S) / np.trace(P4)
    setup = DegreeSetup(gs, 2)
    keys = [f"{m} {g}" for g in gs.graph_names for m in ("DT", "CT")]
    h = cert.h * Fraction(99, 100)
    out = PolySolveOutcome("optimal", 0.0, P4, {k: np.zeros_like(P4) for k in keys},
                           float(h), 0.0, 1.0, 0.0)
    c, res = setup.exact(out, h)
    assert res.valid, res.reason
    assert c.degree == 4 and independent_check_polynomial(c)


def test_simulate_draws_a_polynomial_certificates_bound():
    """simulate() with a quartic rate certificate: V (degree 4) stays under its certified
    bound V(0) exp(-4 rho_c t_c) kappa^(2 t_d) along a random schedule, and V is recomputed
    independently from the states (Fraction-free numpy, the certificate's own P)."""
    gs = GraphSet.example("directed-switching-pair")
    r = lmicons.certify(gs, "0.7", rho_c="0.5", kappa="0.9", degree=4)
    assert r.verdict is Verdict.CERTIFIED and r.certificate.degree == 4
    cert = r.certificate
    sim = lmicons.simulate(gs, "0.7", lmicons.Schedule.random(gs, seed=3, segments=30),
                           certificate=cert)
    assert sim.bound_respected
    x = np.asarray(sim.states).T
    y = x[:, :-1] - x[:, -1:]
    m = np.stack([mono_vector(row, 2) for row in y])
    P = np.array([[float(v) for v in row] for row in cert.P])
    vals = np.asarray(sim.V)
    vo = np.einsum("ki,ij,kj->k", m, P, m)       # from the absolute states (cancellation:
    big = vals > 1e-12 * vals[0]                 # compare where it is above rounding)
    assert big.sum() > 10 and np.allclose(vo[big], vals[big], rtol=1e-6)
    t_c, t_d = np.asarray(sim.ct_time), np.asarray(sim.dt_steps)
    bound = vals[0] * np.exp(-4 * 0.5 * t_c) * 0.9 ** (2 * t_d)
    assert np.all(vals <= bound * (1 + 1e-9))
