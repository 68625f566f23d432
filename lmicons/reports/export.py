"""A proof file's matrices for other tools: NumPy ``.npz``, MATLAB ``.mat``, CSV.

:func:`certificate_matrices` reads every matrix a proof of any kind rests on, as floats, in
both bases of the disagreement subspace (docs/DESIGN.md section 2), and names it by a key that
says which: ``_rat`` is the basis ``y_i = x_i - x_n`` of the file (its exact rationals, here
rounded to the nearest double), ``_orth`` the orthonormal (Helmert) basis ``y = Q x`` the SDPs
are posed in (floats). :func:`export_certificate` writes them, so that MATLAB / YALMIP or NumPy
users can re-check a claim in their own tools:

* ``npz``: one ``numpy.savez`` archive (``np.load(f)["P_rat"]``), with ``manifest`` (one
  line per key), ``graph_names``, ``nodes``, ``format`` and ``claim`` as string arrays;
* ``mat``: one MATLAB file (``scipy.io.savemat``; ``load f.mat`` in MATLAB), with a struct
  ``info`` (``format``, ``claim``, cell arrays ``graph_names``, ``nodes``, ``manifest``);
* ``csv``: a directory, one ``KEY.csv`` per matrix (17 significant digits) and
  ``manifest.csv`` (key, rows, columns, description).

Keys (graphs ``s`` and pieces ``u`` counted from 1, in the file's order):

* every kind: ``h``; ``Laplacian_s`` (``n x n``); ``L_rat_s``, ``L_orth_s`` (reduced
  generators: ``Lrat_s = E L_s R`` and ``Lbar_s = Q L_s Q^T``; with agents the reduced
  family ``F_s``); ``A_rat_s``, ``A_orth_s`` (the DT maps ``I - h L``); ``M`` (``y_orth = M
  y_rat``) and ``Q`` (``y_orth = Q x``);
* quadratic and sector certificates: ``P_rat``, ``P_orth``, ``rho_c``, ``kappa`` (the LMIs:
  ``kappa P - A_s^T P A_s > 0``, ``L_s^T P + P L_s - 2 rho_c P > 0``, in either basis);
  sector: ``gamma1``, ``gamma2`` and the multipliers ``lambda_ct_s`` / ``lambda_dt_s``;
* polynomial: ``P_rat`` (Gram matrix in the monomials ``m_d(y_rat)``), ``P_orth`` (in the
  scaled orthonormal monomials ``S m_d(y_orth)``), ``monomials`` (exponents, one row per
  monomial), ``G_rat_DT_s`` / ``G_orth_DT_s`` (and ``CT``) the conditions' Gram matrices;
* path-complete and dwell: ``P_rat_u``, ``P_orth_u`` per node; path-complete ``edges``
  (``[u, v, s]``: ``kappa P_u - A_s^T P_v A_s > 0``) and ``kappa``; dwell ``K``, ``tau``;
* complex polytope: ``V_re_rat``, ``V_im_rat``, ... (real and imaginary parts of the vertices),
  ``C_s_re``, ``C_s_im`` (the sparse rows as dense matrices), ``lambda``;
* polytope: ``V_rat``, ``V_orth`` (the vertices as columns), ``C_s`` (``A_s V = V C_s``,
  column sums of ``|C_s|`` at most ``lambda``; basis-free) and ``lambda``;
* stochastic: ``W_s = I - h L_s`` (``n x n``, row-stochastic);
* counterexamples: ``T_rat``, ``T_orth`` (the cycle's transition matrix, first step
  rightmost), ``cycle`` (one row per step: ``[ct, s, tau]``, ``ct`` 1 for a CT flow) and
  ``rho`` (its floating-point spectral radius); sector counterexamples at their ``gain``.

The exact values stay in the JSON file: ``lmicons check FILE`` re-proves them.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from ..counterexamples.cycles import transition_matrix
from ..counterexamples.dwell import DwellCounterexample
from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..model.subspace import (
    ball_dt_maps,
    basis_matrix,
    orthonormal_basis,
    orthonormal_reduced,
    rational_reduced,
    rational_to_orth,
)
from ..proofs.complex_polytope import ComplexPolytopeCertificate
from ..proofs.counterexample import Counterexample
from ..proofs.dwell import DwellCertificate
from ..proofs.exact import fraction_str
from ..proofs.linear_sector import LinearSectorCertificate
from ..proofs.pathcomplete import PathCompleteCertificate
from ..proofs.polynomial import PolynomialCertificate, rational_basis_lift
from ..proofs.polytope import PolytopeCertificate
from ..proofs.quadratic import Certificate
from ..proofs.registry import load_certificate
from ..proofs.sector import SectorCertificate, SectorCounterexample
from ..proofs.stochastic import StochasticCertificate

__all__ = ["FORMATS", "CertificateMatrices", "certificate_matrices", "export_certificate"]

#: ``to=`` of :func:`export_certificate` (``npy`` is ``npz``: one archive of ``.npy`` arrays)
FORMATS = ("npz", "npy", "mat", "csv")


def _floats(X: Any) -> np.ndarray:
    """Exact rationals (nested sequences of Fraction, or a flint matrix) as doubles."""
    if hasattr(X, "nrows"):                                 # flint fmpq_mat
        X = [[Fraction(int(v.p), int(v.q)) for v in row] for row in X.tolist()]
    return np.array([[float(v) for v in row] for row in X], dtype=float).reshape(
        len(X), -1 if len(X) else 0)


@dataclass(frozen=True)
class CertificateMatrices:
    """The matrices of one proof file, as floats, each under a key that names its basis.

    Attributes
    ----------
    format : str
        The file's ``"format"`` (``lmicons-certificate/1``, ...).
    claim : str
        What the file proves, in words.
    arrays : dict of str to numpy.ndarray
        Every matrix (2-D; scalars as ``1 x 1``), in a stable order: see
        :mod:`lmicons.reports.export` for the keys.
    notes : dict of str to str
        One line per key: what it is, in which basis.
    graph_names, nodes : tuple of str

    Examples
    --------
    >>> import lmicons
    >>> cert = lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6").certificate
    >>> m = certificate_matrices(cert)
    >>> list(m.arrays)[:4], m.arrays["P_rat"].shape
    (['h', 'M', 'Q', 'Laplacian_1'], (2, 2))
    >>> m.notes["P_orth"]
    'V = y^T P y, orthonormal basis y = Q x (floats)'
    """

    format: str
    claim: str
    arrays: dict[str, np.ndarray] = field(repr=False)
    notes: dict[str, str] = field(repr=False)
    graph_names: tuple[str, ...] = ()
    nodes: tuple[str, ...] = ()

    def manifest(self) -> list[str]:
        """One line per key: ``KEY (rows x cols): note``."""
        return [f"{k} ({a.shape[0]} x {a.shape[1]}): {self.notes[k]}"
                for k, a in self.arrays.items()]

    def __str__(self) -> str:
        return "\n".join([f"{self.format}: {len(self.arrays)} matrices", *
                          (f"  {line}" for line in self.manifest())])


class _Collect:
    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}
        self.notes: dict[str, str] = {}

    def add(self, key: str, value: Any, note: str) -> None:
        a = np.atleast_2d(np.asarray(value, dtype=float))
        self.arrays[key] = a
        self.notes[key] = note

    def both(self, key: str, rat: Any, orth: np.ndarray, note: str) -> None:
        self.add(f"{key}_rat", rat, f"{note}, rational basis y_i = x_i - x_n (exact in the "
                                    "file, rounded to doubles)")
        self.add(f"{key}_orth", orth, f"{note}, orthonormal basis y = Q x (floats)")


def _rational_family(gs: GraphSet, h: Fraction) -> list[np.ndarray]:
    """The reduced family in the rational basis as floats: exact matrices rounded, or, for
    maps enclosed in balls (ZOH with a non-nilpotent A), ``(I - mid(Phi)) / h``."""
    if not gs.enclosed:
        return [_floats(R) for R in rational_reduced(gs)]
    k = gs.dim
    out = []
    for M in ball_dt_maps(gs, h):
        mid = np.array([[float(M[i, j].mid()) for j in range(k)] for i in range(k)])
        out.append((np.eye(k) - mid) / float(h))
    return out


def _network(c: _Collect, gs: GraphSet, h: Fraction) -> None:
    """What every kind shares: h, the bases, the Laplacians, the reduced family, the maps."""
    gs = gs.at(h)
    k = gs.dim
    c.add("h", float(h), f"sampling period h = {fraction_str(h)}")
    c.add("M", basis_matrix(gs), "basis change: y_orth = M y_rat")
    c.add("Q", orthonormal_basis(gs),
          "the orthonormal basis: y_orth = Q x (Helmert rows; Q 1 = 0; per block of the "
          "history for a DT delay)")
    rats, orths = _rational_family(gs, h), orthonormal_reduced(gs)
    for s, name in enumerate(gs.graph_names, 1):
        c.add(f"Laplacian_{s}", gs.laplacians[s - 1],
              f"Laplacian of graph {name!r} (n x n: a_ij = weight of agent i listening to j)")
    for s, name in enumerate(gs.graph_names, 1):
        what = "reduced generator" if gs.agent is None else "reduced family F"
        how = ("the DT map is I - h L at the file's h" if gs.pointwise else "dy/dt = -L y")
        c.add(f"L_rat_{s}", rats[s - 1], f"{what} of graph {name!r} ({how}), "
              "rational basis y_i = x_i - x_n (exact in the file, rounded to doubles"
              + ("; here the midpoints of ball enclosures" if gs.enclosed else "") + ")")
        c.add(f"L_orth_{s}", orths[s - 1], f"{what} of graph {name!r}, orthonormal basis "
              "y = Q x (floats)")
        c.add(f"A_rat_{s}", np.eye(k) - float(h) * rats[s - 1],
              f"DT map I - h L_rat of graph {name!r}, rational basis")
        c.add(f"A_orth_{s}", np.eye(k) - float(h) * orths[s - 1],
              f"DT map I - h L_orth of graph {name!r}, orthonormal basis")


def _quadratic(c: _Collect, cert: Any) -> None:
    P = _floats(cert.P)
    c.both("P", P, rational_to_orth(P, cert.graph_set), "V = y^T P y")
    c.add("rho_c", float(cert.rho_c), f"CT rate rho_c = {fraction_str(cert.rho_c)}")
    c.add("kappa", float(cert.kappa), f"DT factor kappa = {fraction_str(cert.kappa)}")


def _pieces(c: _Collect, gs: GraphSet, pieces: Iterable[Any], labels: list[str]) -> None:
    for u, (P, label) in enumerate(zip(pieces, labels, strict=True), 1):
        Pf = _floats(P)
        c.add(f"P_rat_{u}", Pf, f"piece P_u of node {label!r}, rational basis y_i = x_i - x_n "
                                "(exact in the file, rounded to doubles)")
        c.add(f"P_orth_{u}", rational_to_orth(Pf, gs), f"piece P_u of node {label!r}, "
                                                         "orthonormal basis y = Q x (floats)")


def _polynomial(c: _Collect, cert: PolynomialCertificate) -> None:
    gs = cert.graph_set
    T = rational_basis_lift(basis_matrix(gs), cert.d)   # S m_d(y_orth) = T m_d(y_rat)
    Tinv = np.linalg.inv(T)

    def orth(G: np.ndarray) -> np.ndarray:
        X = Tinv.T @ G @ Tinv
        return 0.5 * (X + X.T)

    P = _floats(cert.P)
    c.both("P", P, orth(P), f"Gram matrix of V = m_d(y)^T P m_d(y) (degree {cert.degree}; "
                            "orthonormal: scaled monomials S m_d)")
    c.add("monomials", np.array(cert.monomials, dtype=float),
          "exponents of the monomials m_d(y), one row per monomial (the order of P's rows)")
    index = {g: s for s, g in enumerate(gs.graph_names, 1)}
    for cond in cert.conditions:
        G = _floats(cond.gram)
        what = ("kappa^d V(y) - V(A y)" if cond.mode == "DT" else "-dV/dt - 2 d rho_c V")
        key = f"G_{{}}_{cond.mode}_{index[cond.graph]}"
        c.add(key.format("rat"), G, f"Gram matrix of {what}, graph {cond.graph!r}, rational "
                                    "basis (exact in the file)")
        c.add(key.format("orth"), orth(G), f"Gram matrix of {what}, graph {cond.graph!r}, "
                                           "orthonormal basis (floats)")
    c.add("rho_c", float(cert.rho_c), f"CT rate rho_c = {fraction_str(cert.rho_c)}")
    c.add("kappa", float(cert.kappa), f"DT factor kappa = {fraction_str(cert.kappa)}")


def _cycle(c: _Collect, gs: GraphSet, h: Fraction, cycle: tuple[tuple, ...]) -> None:
    gs = gs.at(h)
    k = gs.dim
    index = {g: s for s, g in enumerate(gs.graph_names)}
    rats = _rational_family(gs, h)
    from scipy.linalg import expm  # noqa: PLC0415

    T = np.eye(k)
    for st in cycle:
        L = rats[index[st[1]]]
        A = np.eye(k) - float(h) * L if st[0] == "DT" else expm(-float(st[2]) * L)
        T = A @ T
    c.both("T", T, transition_matrix(gs, h, cycle),
           "transition matrix of the cycle (first step rightmost; floats of the exact maps)")
    c.add("cycle", [[0.0 if st[0] == "DT" else 1.0, index[st[1]] + 1.0,
                     0.0 if st[0] == "DT" else float(st[2])] for st in cycle],
          "the cycle, one row per step: [ct (1: CT flow, 0: DT step), graph s, tau]")
    with np.errstate(all="ignore"):
        rho = float(max(abs(np.linalg.eigvals(T)))) if np.all(np.isfinite(T)) else np.nan
    c.add("rho", rho, "spectral radius of T (floating point; the proof is the JSON file's)")


def certificate_matrices(cert: Any) -> CertificateMatrices:
    """Every matrix of a proof file, as floats, in both bases (see the module docstring).

    Parameters
    ----------
    cert : proof object, str or Path
        A certificate or counterexample of any kind (:func:`lmicons.load_certificate` reads a
        path first).

    Returns
    -------
    CertificateMatrices

    Raises
    ------
    ArgumentError
        Not a proof of a kind lmicons writes.
    CertificateError
        A path that is not a proof file.

    Examples
    --------
    >>> import numpy as np, lmicons
    >>> cex = lmicons.find_counterexample(lmicons.GraphSet.example("path-3"), "0.7")
    >>> m = certificate_matrices(cex.counterexample)
    >>> m.arrays["cycle"].tolist(), round(float(m.arrays["rho"][0, 0]), 6)
    ([[0.0, 1.0, 0.0]], 1.1)
    """
    if isinstance(cert, (str, Path)):
        cert = load_certificate(cert)
    c = _Collect()
    fmt = cert.to_dict().get("format", "lmicons-certificate/1")
    gamma = None
    if isinstance(cert, LinearSectorCertificate):     # the linear certificate at gamma h
        gamma, cert = cert, cert.linear
    if isinstance(cert, SectorCounterexample):
        _network(c, cert.graph_set, cert.linear_h)
        c.add("gain", float(cert.gain), f"the linear gain f(z) = {fraction_str(cert.gain)} z "
                                        "at which the cycle diverges (h above is gain * h)")
        _cycle(c, cert.graph_set, cert.linear_h, cert.linear_cycle())
    elif isinstance(cert, (Counterexample, DwellCounterexample)):
        _network(c, cert.graph_set, cert.h)
        if isinstance(cert, DwellCounterexample):
            c.add("K", cert.dwell.K, "dwell: every DT run lasts >= K steps")
        _cycle(c, cert.graph_set, cert.h, cert.cycle)
    elif isinstance(cert, SectorCertificate):
        _network(c, cert.graph_set, cert.h)
        _quadratic(c, cert)
        c.add("gamma1", float(cert.sector.gamma1), "sector: gamma1 z <= f(z)")
        c.add("gamma2", float(cert.sector.gamma2), "sector: f(z) <= gamma2 z")
        index = {g: s for s, g in enumerate(cert.graph_set.graph_names, 1)}
        for mode, mults in (("ct", cert.ct_multipliers), ("dt", cert.dt_multipliers)):
            for g, row in zip(index, mults or (), strict=False):
                c.add(f"lambda_{mode}_{index[g]}", [[float(v) for v in row]],
                      f"S-procedure multipliers of the {mode.upper()} condition, graph {g!r}")
    elif isinstance(cert, Certificate):
        _network(c, cert.graph_set, cert.h)
        _quadratic(c, cert)
    elif isinstance(cert, PolynomialCertificate):
        _network(c, cert.graph_set, cert.h)
        _polynomial(c, cert)
    elif isinstance(cert, PathCompleteCertificate):
        gs = cert.graph_set
        _network(c, gs, cert.h)
        _pieces(c, gs, cert.pieces, [cert.graph.node_name(u)
                                     for u in range(len(cert.graph.nodes))])
        index = {g: s for s, g in enumerate(gs.graph_names, 1)}
        c.add("edges", [[u + 1.0, v + 1.0, float(index[s])] for u, v, s in cert.graph.edges],
              "edges [u, v, s]: kappa P_u - A_s^T P_v A_s > 0 (nodes and graphs from 1)")
        c.add("kappa", float(cert.kappa), f"DT factor kappa = {fraction_str(cert.kappa)}")
    elif isinstance(cert, DwellCertificate):
        gs = cert.graph_set
        _network(c, gs, cert.h)
        g = cert._graph
        _pieces(c, gs, cert.pieces, [g.node_name(u) for u in range(len(g.nodes))])
        c.add("K", cert.dwell.K, "dwell: every DT run lasts >= K steps")
        if cert.dwell.ct:
            c.add("tau", float(cert.dwell.tau), "dwell: every CT run lasts >= tau")
    elif isinstance(cert, PolytopeCertificate):
        gs = cert.graph_set
        _network(c, gs, cert.h)
        V = _floats(cert.vertices).T                   # columns are the vertices
        c.both("V", V, basis_matrix(gs) @ V, "vertices of the polytope (columns)")
        index = {g: s for s, g in enumerate(gs.graph_names, 1)}
        for g, C in cert.coefficients:
            c.add(f"C_{index[g]}", _floats(C).T, f"coefficients of graph {g!r}: A_s V = V C_s, "
                  "every column's absolute sum <= lambda (the same in both bases)")
        c.add("lambda", float(cert.lam), f"lambda = {fraction_str(cert.lam)} < 1")
    elif isinstance(cert, ComplexPolytopeCertificate):
        gs = cert.graph_set
        _network(c, gs, cert.h)
        M = cert.n_vertices
        for part, k in (("re", 0), ("im", 1)):
            V = np.array([[float(z[k]) for z in v] for v in cert.vertices]).T
            c.both(f"V_{part}", V, basis_matrix(gs) @ V,
                   f"{'real' if k == 0 else 'imaginary'} parts of the complex vertices (columns)")
        index = {g: s for s, g in enumerate(gs.graph_names, 1)}
        for g, rows in cert.coefficients:
            for part, k in (("re", 0), ("im", 1)):
                C = np.zeros((M, M))
                for j, row in enumerate(rows):
                    for i, z in row:
                        C[i, j] = float(z[k])
                c.add(f"C_{index[g]}_{part}", C, f"{'real' if k == 0 else 'imaginary'} parts "
                      f"of the coefficients of graph {g!r}: A_s V = V C_s over C, every "
                      "column's sum of moduli <= lambda")
        c.add("lambda", float(cert.lam), f"lambda = {fraction_str(cert.lam)} < 1")
    elif isinstance(cert, StochasticCertificate):
        gs = cert.graph_set
        _network(c, gs, cert.h)
        for s, name in enumerate(gs.graph_names, 1):
            c.add(f"W_{s}", np.eye(gs.n) - float(cert.h) * gs.laplacians[s - 1],
                  f"DT map I - h L of graph {name!r} on x (n x n, row-stochastic)")
    else:
        raise ArgumentError(f"not a proof lmicons writes: {type(cert).__name__}")
    if gamma is not None:
        c.add("gamma", float(gamma.gamma), f"linear sector [gamma, gamma]: the certificate is "
              f"the linear one at gamma h (h_sector = {fraction_str(gamma.h)})")
        c.add("h_sector", float(gamma.h), "the nonlinear protocol's sampling period")
    gs = cert.graph_set
    return CertificateMatrices(fmt, (gamma or cert).claim, c.arrays, c.notes,
                               tuple(gs.graph_names), tuple(gs.nodes))


def _target(to: str | None, path: Path) -> str:
    if to is None:
        to = {".npz": "npz", ".npy": "npz", ".mat": "mat"}.get(path.suffix.lower(), "")
        if not to:
            raise ArgumentError(f"{path}: say the format (to='npz', 'mat' or 'csv'); "
                                "a .npz or .mat suffix says it too")
    to = to.lower()
    if to not in FORMATS:
        raise ArgumentError(f"unknown export format {to!r} (one of {', '.join(FORMATS)})")
    return "npz" if to == "npy" else to


def export_certificate(cert: Any, path: str | Path, *, to: str | None = None) -> Path:
    """Write a proof file's matrices for NumPy, MATLAB or a spreadsheet.

    Parameters
    ----------
    cert : proof object, str or Path
        A certificate or counterexample of any kind, or its JSON file.
    path : str or Path
        The ``.npz`` / ``.mat`` file to write, or the directory of the CSV files.
    to : {"npz", "npy", "mat", "csv"}, optional
        The format (``npy`` writes the ``.npz`` archive); default from the suffix of
        ``path``.

    Returns
    -------
    Path
        The file or directory written.

    Raises
    ------
    ArgumentError
        An unknown format.

    Examples
    --------
    >>> import os, tempfile, numpy as np, scipy.io, lmicons
    >>> gs = lmicons.GraphSet.example("path-3")
    >>> cert = lmicons.certify(gs, "0.6", kappa="0.65").certificate
    >>> f = export_certificate(cert, os.path.join(tempfile.mkdtemp(), "p3.mat"))
    >>> m = scipy.io.loadmat(f)
    >>> P, A, kappa = m["P_orth"], m["A_orth_1"], m["kappa"][0, 0]
    >>> bool(np.linalg.eigvalsh(kappa * P - A.T @ P @ A).min() > 0)      # the DT LMI
    True
    """
    m = certificate_matrices(cert)
    path = Path(path)
    to = _target(to, path)
    if to == "npz":
        if path.suffix.lower() != ".npz":
            path = path.with_suffix(".npz") if path.suffix.lower() == ".npy" else \
                Path(f"{path}.npz")
        np.savez(path, **m.arrays, manifest=np.array(m.manifest()),
                 graph_names=np.array(m.graph_names), nodes=np.array(m.nodes),
                 format=np.array(m.format), claim=np.array(m.claim))
    elif to == "mat":
        import scipy.io  # noqa: PLC0415

        info = {"format": m.format, "claim": m.claim,
                "graph_names": np.array(m.graph_names, dtype=object),
                "nodes": np.array(m.nodes, dtype=object),
                "manifest": np.array(m.manifest(), dtype=object)}
        scipy.io.savemat(path, {**m.arrays, "info": info}, do_compression=True,
                         oned_as="row")
    else:
        import csv  # noqa: PLC0415

        path.mkdir(parents=True, exist_ok=True)
        for key, a in m.arrays.items():
            np.savetxt(path / f"{key}.csv", a, delimiter=",", fmt="%.17g")
        with open(path / "manifest.csv", "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["key", "rows", "columns", "description"])
            w.writerow(["format", 1, 1, m.format])
            w.writerow(["claim", 1, 1, m.claim])
            w.writerow(["graph_names", 1, len(m.graph_names), ";".join(m.graph_names)])
            w.writerow(["nodes", 1, len(m.nodes), ";".join(m.nodes)])
            for key, a in m.arrays.items():
                w.writerow([key, a.shape[0], a.shape[1], m.notes[key]])
    return path
