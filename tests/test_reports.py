"""Exports (.npz / .mat / CSV), LaTeX tables and figures (lmicons.reports) and their commands.

Every exported matrix is held against what it claims, in floating point and in both bases,
independently of lmicons' exact check: a CQLF's LMIs, a path-complete certificate's edges, a
polytope's ``A_s V = V C_s``, an SOS identity at random points, a cycle's spectral radius; the
bases against each other (``y_orth = M y_rat``); the files against each other (every format
holds the same numbers). Figures are checked by what they draw (the points of a level set
lie on it, the images inside it), not by pixels.
"""

from __future__ import annotations

import io
import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import lmicons
from lmicons.cli.commands import main
from lmicons.errors import ArgumentError
from lmicons.proofs.exact import decimal_str

ROOT = Path(__file__).resolve().parents[1]
PROOFS = ROOT / "proofs"
PAIR = "directed-switching-pair"


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    code = main([str(a) for a in argv], stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def pd(X: np.ndarray, tol: float = 0.0) -> bool:
    return bool(np.linalg.eigvalsh(0.5 * (X + X.T)).min() > tol)


FILES = {
    "quadratic": "paper-example-1-h0.4056.json",
    "rates": "path-3-rate-h0.6.json",
    "sos": "directed-switching-pair-max-h-sos.json",
    "path-complete": "directed-switching-pair-max-h-pathcomplete.json",
    "polytope": "directed-switching-pair-max-h-polytope.json",
    "stochastic": "chain-and-ring-6-max-h-stochastic.json",
    "sector": "paper-example-2-sector-max-h.json",
    "dwell": "directed-switching-pair-dwell3-max-h.json",
    "counterexample": "directed-switching-pair-cycle16-counterexample.json",
    "dwell-counterexample": "directed-switching-pair-dwell2-counterexample.json",
}


def _graphs(a: dict[str, np.ndarray], basis: str) -> list[int]:
    return sorted(int(k.rsplit("_", 1)[1]) for k in a if k.startswith(f"A_{basis}_"))


def _holds(kind: str, a: dict[str, np.ndarray], basis: str) -> None:
    """The claim of the file, re-read in floats in one basis."""
    h = float(a["h"][0, 0])
    graphs = _graphs(a, basis)
    assert graphs, "no DT maps"
    maps = {s: a[f"A_{basis}_{s}"] for s in graphs}
    for s in graphs:
        np.testing.assert_allclose(maps[s], np.eye(len(maps[s])) - h * a[f"L_{basis}_{s}"])
    if kind in ("quadratic", "rates", "sector"):
        P, kappa, rho = a[f"P_{basis}"], a["kappa"][0, 0], a["rho_c"][0, 0]
        assert pd(P)
        for s in graphs:
            L = a[f"L_{basis}_{s}"]
            if kind != "sector":            # the sector's LMI has the multipliers in it
                assert pd(kappa * P - maps[s].T @ P @ maps[s])
                assert pd(L.T @ P + P @ L - 2 * rho * P)
    elif kind == "sos":
        P = a[f"P_{basis}"]
        assert pd(P)
        for s in graphs:
            assert pd(a[f"G_{basis}_DT_{s}"])
    elif kind in ("path-complete", "dwell"):
        pieces = sorted(k for k in a if k.startswith(f"P_{basis}_"))
        assert pieces and all(pd(a[k]) for k in pieces)
        if kind == "path-complete":
            kappa = a["kappa"][0, 0]
            for u, v, s in a["edges"].astype(int):
                Pu, Pv, A = a[f"P_{basis}_{u}"], a[f"P_{basis}_{v}"], maps[s]
                assert pd(kappa * Pu - A.T @ Pv @ A)
    elif kind == "polytope":
        V, lam = a[f"V_{basis}"], a["lambda"][0, 0]
        assert np.linalg.matrix_rank(V) == V.shape[0] and lam < 1
        for s in graphs:
            C = a[f"C_{s}"]
            np.testing.assert_allclose(maps[s] @ V, V @ C, atol=1e-9)
            assert np.abs(C).sum(axis=0).max() <= lam + 1e-12
    elif kind == "stochastic":
        for s in graphs:
            W = a[f"W_{s}"]
            assert W.min() >= 0 and np.allclose(W.sum(axis=1), 1)
    else:                                    # counterexamples: rho(T) >= 1
        T = a[f"T_{basis}"]
        rho = max(abs(np.linalg.eigvals(T)))
        assert rho >= 1 - 1e-9 and math.isclose(rho, a["rho"][0, 0], rel_tol=1e-9)
        cyc = a["cycle"]
        prod = np.eye(len(T))
        for ct, s, tau in cyc:
            assert ct == 0 and tau == 0      # these cycles are DT-only
            prod = maps[int(s)] @ prod
        np.testing.assert_allclose(prod, T, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("kind", sorted(FILES))
def test_every_kind_exports_matrices_that_satisfy_its_claim_in_both_bases(kind):
    m = lmicons.certificate_matrices(PROOFS / FILES[kind])
    a = m.arrays
    assert set(m.notes) == set(a) and all(x.ndim == 2 for x in a.values())
    for basis in ("rat", "orth"):
        _holds(kind, a, basis)
    M = a["M"]
    Minv = np.linalg.inv(M)
    for key in a:                             # the bases are one congruence / similarity apart
        if key.endswith("_rat") or "_rat_" in key:
            other = key.replace("_rat", "_orth")
            if key.startswith(("L_", "A_", "T_")):
                np.testing.assert_allclose(M @ a[key] @ Minv, a[other], atol=1e-9)
            elif key.startswith("P_") and kind != "sos":
                np.testing.assert_allclose(M.T @ a[other] @ M, a[key], rtol=1e-9, atol=1e-9)
            elif key.startswith("V_"):
                np.testing.assert_allclose(M @ a[key], a[other], atol=1e-12)
    assert m.graph_names and len(m.manifest()) == len(a)


def test_exported_floats_are_the_files_exact_rationals_rounded():
    cert = lmicons.load_certificate(PROOFS / FILES["quadratic"])
    a = lmicons.certificate_matrices(cert).arrays
    assert a["P_rat"].tolist() == [[float(v) for v in row] for row in cert.P]
    assert a["h"][0, 0] == float(cert.h)
    gs = cert.graph_set
    assert a["Laplacian_1"].tolist() == gs.laplacians[0].tolist()


def test_sos_identity_holds_at_random_points_in_both_bases():
    cert = lmicons.load_certificate(PROOFS / FILES["sos"])
    a = lmicons.certificate_matrices(cert).arrays
    mons = a["monomials"].astype(int)
    d = cert.d
    from lmicons.proofs.lift import monomial_scales

    S = monomial_scales(mons.shape[1], d)

    def V(P, y, scaled=False):
        m = np.prod(y[None, :] ** mons, axis=1) * (S if scaled else 1)
        return m @ P @ m

    rng = np.random.default_rng(1)
    kappa = float(cert.kappa)
    for _ in range(5):
        y = rng.standard_normal(mons.shape[1])
        z = a["M"] @ y                               # the same point, orthonormal coordinates
        assert math.isclose(V(a["P_rat"], y), V(a["P_orth"], z, True), rel_tol=1e-8)
        for s in _graphs(a, "rat"):
            lhs = kappa ** d * V(a["P_rat"], y) - V(a["P_rat"], a[f"A_rat_{s}"] @ y)
            G = a[f"G_rat_DT_{s}"]
            assert math.isclose(lhs, V(G, y), rel_tol=1e-6, abs_tol=1e-9)
            Go = a[f"G_orth_DT_{s}"]
            assert math.isclose(V(G, y), V(Go, z, True), rel_tol=1e-6, abs_tol=1e-9)


@pytest.fixture(scope="module")
def made():
    """Proofs of the kinds no file in proofs/ holds."""
    pair = lmicons.GraphSet.example(PAIR)
    return {"linear-sector": lmicons.certify(pair, "0.395", sector=(2, 2)).certificate,
            "sector-counterexample": lmicons.find_counterexample(
                lmicons.GraphSet.example("path-3"), "0.4", sector=(1, 2)).counterexample}


def test_linear_sector_and_sector_counterexample_export(made):
    a = lmicons.certificate_matrices(made["linear-sector"]).arrays
    assert a["gamma"][0, 0] == 2 and a["h_sector"][0, 0] == 0.395
    assert math.isclose(a["h"][0, 0], 0.79)               # the linear certificate's h
    _holds("polytope", a, "orth")
    c = lmicons.certificate_matrices(made["sector-counterexample"]).arrays
    assert c["gain"][0, 0] == 2 and math.isclose(c["h"][0, 0], 0.8)
    _holds("counterexample", c, "rat")


def test_the_three_formats_hold_the_same_numbers(tmp_path):
    src = PROOFS / FILES["path-complete"]
    m = lmicons.certificate_matrices(src)
    npz = lmicons.export_certificate(src, tmp_path / "pc.npz")
    mat = lmicons.export_certificate(src, tmp_path / "pc.mat")
    csv = lmicons.export_certificate(src, tmp_path / "pc", to="csv")
    z = np.load(npz)
    loaded = scipy.io.loadmat(mat)
    for key, x in m.arrays.items():
        np.testing.assert_array_equal(z[key], x)
        np.testing.assert_array_equal(loaded[key], x)
        np.testing.assert_array_equal(np.loadtxt(csv / f"{key}.csv", delimiter=",", ndmin=2), x)
    assert list(z["graph_names"]) == ["G1", "G2"] and str(z["format"]).startswith("lmicons-")
    assert loaded["info"]["format"][0, 0][0] == m.format
    manifest = (csv / "manifest.csv").read_text().splitlines()
    assert manifest[0] == "key,rows,columns,description" and len(manifest) == len(m.arrays) + 5
    with pytest.raises(ArgumentError, match="format"):
        lmicons.export_certificate(src, tmp_path / "pc.txt")
    with pytest.raises(ArgumentError, match="unknown export format"):
        lmicons.export_certificate(src, tmp_path / "x", to="xls")


def test_mat_export_of_a_fresh_certificate_is_a_cqlf_in_scipy(tmp_path):
    """The issue's test: the .mat loads in scipy, P is positive definite and satisfies the DT
    LMI (and the CT one) in floating point, in both bases."""
    gs = lmicons.GraphSet.example(PAIR)
    cert = lmicons.certify(gs, "0.7", kappa="0.99", method="cqlf").certificate
    f = lmicons.export_certificate(cert, tmp_path / "pair.mat")
    m = scipy.io.loadmat(f)
    for basis in ("rat", "orth"):
        P = m[f"P_{basis}"]
        assert pd(P)
        for s in (1, 2):
            A = m[f"A_{basis}_{s}"]
            assert pd(m["kappa"][0, 0] * P - A.T @ P @ A)
            L = m[f"L_{basis}_{s}"]
            assert pd(L.T @ P + P @ L)


# ---------------------------------------------------------------------------- CLI export
def test_cli_export_writes_each_format_and_names_bad_input(tmp_path):
    src = PROOFS / FILES["polytope"]
    for to, name in (("mat", "x.mat"), ("npy", "x.npz"), ("csv", "x-csv")):
        code, out, err = run("export", src, "--to", to, "--out", tmp_path / to)
        assert code == 0, err
        assert out.strip() == str(tmp_path / to / name.replace("x", src.stem))
    assert (tmp_path / "csv" / f"{src.stem}-csv" / "V_rat.csv").is_file()
    graphs = tmp_path / "g.json"
    graphs.write_text(json.dumps(lmicons.GraphSet.example("path-3").to_dict()))
    code, _, err = run("export", graphs, "--to", "mat", "--out", tmp_path)
    assert code == 2 and "a graph-set file, not a proof file" in err
    assert run("export", src)[0] == 2                                  # no --to
    code, _, err = run("export", tmp_path / "missing.json", "--to", "mat")
    assert code == 2 and "missing.json" in err


# ---------------------------------------------------------------------------- LaTeX
@pytest.fixture(scope="module")
def pair_max_h():
    return lmicons.max_certified_h(lmicons.GraphSet.example(PAIR))


def test_latex_table_of_max_h_has_every_rung_and_a_bracket_that_contains_the_proved_one(
        pair_max_h, tmp_path):
    res = pair_max_h
    tex = lmicons.latex_table(res, label="tab:pair")
    lines = [x.strip() for x in tex.splitlines()]
    assert lines.count("\\toprule") == lines.count("\\bottomrule") == 1
    assert "\\label{tab:pair}" in tex and tex.count("\\begin{tabular}{lrrrrr}") == 1
    for rung in res.ladder:
        row = next(x for x in lines if x.startswith(rung.name + " &"))
        assert row.endswith("\\\\") and row.count("&") == 5
    lo = next(x for x in lines if "(certified, exact)" in x).split("&")[1].strip()
    fals = next(x for x in lines if "(disproved)" in x).split("&")[1].strip()
    assert Fraction(lo) <= res.certificate.h and Fraction(fals) >= res.counterexample.h
    assert Fraction(fals) - Fraction(lo) < Fraction(1, 10 ** 6)
    # the JSON of `lmicons max-h --json` gives the same table
    f = tmp_path / "pair.json"
    f.write_text(json.dumps(res.to_dict()))
    assert lmicons.latex_table(f) == lmicons.latex_table(json.loads(f.read_text())) == \
        lmicons.latex_table(res)


def test_latex_escapes_names_and_refuses_other_input(tmp_path):
    gs = lmicons.GraphSet.from_adjacency([[[0, 1], [1, 0]]], name="two_agents & 50%")
    tex = lmicons.latex_table(lmicons.max_certified_h(gs))
    body = "\n".join(x for x in tex.splitlines() if not x.startswith("%"))
    assert "two\\_agents \\& 50\\%" in body and "two_agents" not in body
    with pytest.raises(ArgumentError):
        lmicons.latex_table({"h_lo": 1})
    f = tmp_path / "cert.json"
    f.write_text((PROOFS / FILES["quadratic"]).read_text())
    with pytest.raises(ArgumentError, match="not a max-h result"):
        lmicons.latex_table(f)


def test_latex_table_of_a_study_has_one_row_per_group(tmp_path):
    from lmicons.studies.table import _write_table

    rows = [{"id": f"{n}{k}", "task": "max-h", "study": "toy", "n": n, "m": 2, "status": "ok",
             "verdict": "CERTIFIED", "h_lo_over_h_nec": 1 - 0.01 * k * n,
             "bracket_width": 1e-3 * k, "seconds": 0.5 + k} for n in (4, 6) for k in (1, 2, 3)]
    _write_table(tmp_path / "results.parquet", rows)
    tex = lmicons.latex_table(tmp_path)
    body = [x.strip() for x in tex.splitlines() if x.strip()[:1].isdigit()]
    assert [x.split("&")[0].strip() for x in body] == ["4", "6"]
    cells = [c.strip() for c in body[1].rstrip("\\").split("&")]
    assert cells[:4] == ["6", "2", "3", "0"]
    assert cells[4] == "0.8800" and cells[5] == "0.8200"        # median and worst of 1-.06k
    assert cells[6] == "$2.00 \\times 10^{-3}$" and cells[-1] == "3.50"
    code, out, _ = run("export", tmp_path, "--latex")
    assert code == 0 and Path(out.strip()) == tmp_path / "summary.tex"
    assert (tmp_path / "summary.tex").read_text() == tex


# ---------------------------------------------------------------------------- figures
def test_plot_ladder_draws_a_bar_per_rung_and_the_bracket(pair_max_h, tmp_path):
    res = pair_max_h
    fig = lmicons.plot_ladder(res, path=tmp_path / "l.png")
    assert (tmp_path / "l.png").stat().st_size > 10_000
    ax, bx = fig.axes
    certified = [r for r in res.ladder if r.h_lo is not None]
    widths = sorted(p.get_width() for p in ax.patches)
    assert widths == sorted(r.h_lo for r in certified)
    assert len(bx.lines[0].get_xdata()) == len(certified)
    lo, hi = ax.get_xlim()
    assert lo < min(widths) and hi > res.h_nec
    fig2 = lmicons.plot_ladder(res.to_dict(), res, bracket=False)
    assert len(fig2.axes) == 1
    assert len(fig2.axes[0].patches) == 2 * len(certified) - 1     # the 2nd CQLF left out
    with pytest.raises(ArgumentError):
        lmicons.plot_ladder("not a result")


def test_rate_curve_against_its_limits_and_the_closed_form():
    """Undirected path-3: the certified rates are the mode-wise limits (a closed form: P = I);
    the directed pair: never beyond them; above h_nec: disproved."""
    p3 = lmicons.rate_curve(lmicons.GraphSet.example("path-3"), ["0.1", "0.3", "0.5", "0.7"])
    assert [p.verdict for p in p3.points] == ["CERTIFIED"] * 3 + ["DISPROVED"]
    for p in p3.points[:3]:
        lam = np.array([1.0, 3.0])                               # the spectrum of L_P3
        assert math.isclose(p.kappa_limit, max((1 - float(p.h) * lam) ** 2), rel_tol=1e-9)
        assert math.isclose(p.kappa, p.kappa_limit, rel_tol=1e-6)
        assert math.isclose(p.rho_c, 1.0, rel_tol=1e-6) and p.rho_c_limit == pytest.approx(1)
    pair = lmicons.rate_curve(lmicons.GraphSet.example(PAIR), h_range=("0.1", "0.7"),
                              points=3)
    assert [p.h for p in pair.points] == ["0.1", "0.4", "0.7"]
    for p in pair.points:
        assert p.verdict == "CERTIFIED"
        assert p.kappa >= p.kappa_limit * (1 - 1e-7) and p.rho_c <= p.rho_c_limit * (1 + 1e-7)
    fig = lmicons.plot_rate_curve(pair)
    assert len(fig.axes) == 2 and all(len(ax.lines) == 2 for ax in fig.axes)
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), [p.kappa for p in pair.points])
    assert "0.7" in str(pair).splitlines()[-2]
    fig3 = lmicons.plot_rate_curve(p3)                           # h_nec drawn in the range
    assert len(fig3.axes[0].lines) == 3 and "h = 0.7" in fig3.get_suptitle()


@pytest.fixture(scope="module")
def three():
    gs = lmicons.random_graph_set("relabelled-copies", n=3, m=2, p="0.5", seed=5,
                                  weights=[1, 2])
    return gs, {"cqlf": lmicons.certify(gs, "0.59", kappa="0.99").certificate,
                "sos": lmicons.certify(gs, "0.63", method="sos", degree=4).certificate,
                "polytope": lmicons.certify(gs, "0.63", method="polytope").certificate,
                "pc": lmicons.certify(gs, "0.63", method="path-complete",
                                      order=2).certificate}


def test_level_sets_lie_on_V_1_and_their_images_inside(three):
    from matplotlib.path import Path as MPath

    gs, certs = three
    assert type(certs["sos"]).__name__ == "PolynomialCertificate"
    assert type(certs["polytope"]).__name__ == "PolytopeCertificate"
    a = lmicons.certificate_matrices(certs["cqlf"]).arrays
    ax = lmicons.plot_level_set(certs["cqlf"]).axes[0]
    assert len(ax.lines) == 1 + gs.m + 1                          # V = 1, images, V = kappa
    P = a["P_orth"]
    pts = np.vstack([ax.lines[0].get_xdata(), ax.lines[0].get_ydata()])
    np.testing.assert_allclose(np.einsum("ik,ij,jk->k", pts, P, pts), 1, rtol=1e-9)
    kappa = a["kappa"][0, 0]
    for line in ax.lines[1:1 + gs.m]:
        img = np.vstack([line.get_xdata(), line.get_ydata()])
        assert np.einsum("ik,ij,jk->k", img, P, img).max() <= kappa + 1e-9
    # the rational basis: the same curve, mapped by M^-1
    axr = lmicons.plot_level_set(certs["cqlf"], basis="rational", images=False).axes[0]
    assert len(axr.lines) == 1
    y = np.vstack([axr.lines[0].get_xdata(), axr.lines[0].get_ydata()])
    np.testing.assert_allclose(np.einsum("ik,ij,jk->k", y, a["P_rat"], y), 1, rtol=1e-9)
    # the polytope: its images inside lambda times it
    axp = lmicons.plot_level_set(certs["polytope"]).axes[0]
    boundary = np.vstack([axp.lines[0].get_xdata(), axp.lines[0].get_ydata()]).T
    lam = float(certs["polytope"].lam)
    inside = MPath(boundary * (lam + 1e-9))
    for line in axp.lines[2:2 + gs.m]:
        img = np.vstack([line.get_xdata(), line.get_ydata()]).T
        assert inside.contains_points(img * (1 - 1e-9)).all()
    # SOS: images inside {V = kappa^d}, read off the drawn curve's radius
    axs = lmicons.plot_level_set(certs["sos"], images=True).axes[0]
    assert len(axs.lines) == 1 + gs.m
    curve = MPath(np.vstack([axs.lines[0].get_xdata(), axs.lines[0].get_ydata()]).T)
    for line in axs.lines[1:]:
        assert curve.contains_points(np.vstack([line.get_xdata(),
                                                line.get_ydata()]).T * 0.999).all()
    axc = lmicons.plot_level_set(certs["pc"]).axes[0]
    assert len(axc.lines) == len(certs["pc"].pieces)


def test_level_set_refuses_what_has_none():
    with pytest.raises(ArgumentError, match="dimension 4"):
        lmicons.plot_level_set(PROOFS / FILES["quadratic"])
    with pytest.raises(ArgumentError, match="no level set"):
        lmicons.plot_level_set(lmicons.find_counterexample(
            lmicons.GraphSet.example("path-3"), "0.7").counterexample)
    with pytest.raises(ArgumentError, match="basis"):
        lmicons.plot_level_set(PROOFS / FILES["rates"], basis="polar")


def test_cli_figures_and_tables(tmp_path, three):
    gs, certs = three
    code, out, err = run("max-h", "path-3", "--quiet", "--plot", tmp_path / "l.png",
                         "--latex", tmp_path / "l.tex")
    assert code == 0 and "figure written" in err and "LaTeX table written" in err
    assert (tmp_path / "l.png").stat().st_size > 5000
    assert "\\bottomrule" in (tmp_path / "l.tex").read_text()
    code, out, err = run("plot-rates", "path-3", "--h-range", "0.2,0.6,3", "--out",
                         tmp_path / "r.png")
    assert code == 0 and (tmp_path / "r.png").is_file() and len(out.splitlines()) == 7
    code, out, _ = run("plot-rates", "path-3", "--h-range", "0.5,0.8,2", "--json")
    assert code == 3 and [p["verdict"] for p in json.loads(out)["points"]] == \
        ["CERTIFIED", "DISPROVED"]
    f = certs["cqlf"].save(tmp_path / "c.json")
    code, out, _ = run("plot-certificate", f, "--out", tmp_path / "c.png")
    assert code == 0 and (tmp_path / "c.png").stat().st_size > 5000
    code, _, err = run("plot-certificate", f, "--out", tmp_path / "c.nosuchformat")
    assert code == 2 and "c.nosuchformat" in err
    code, _, err = run("plot-certificate", PROOFS / FILES["quadratic"], "--out",
                       tmp_path / "x.png")
    assert code == 2 and "dimension 4" in err
    code, _, err = run("max-h", PAIR, "--dwell", "2", "--plot", tmp_path / "d.png")
    assert code == 2 and "--dwell" in err
    assert decimal_str(1, up=True) == "1"
