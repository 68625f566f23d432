"""Decide one claim: ``certify(graph_set, h, rho_c=0, kappa=1)``.

The answer is CERTIFIED (an exact certificate), DISPROVED (a mode that breaks the claim,
checked exactly), or INCONCLUSIVE (neither, with the reason). The order is

1. disproofs (a graph without spanning tree; a DT mode that does not converge at ``h``; a
   mode whose own decay is slower than the claimed rates),
2. cheap candidates (``P = I`` and, for one digraph, the eigenvector and commuting
   constructions), screened in floating point and then proved exactly,
3. one well-centred SDP (maximise the margin ``t`` with ``P >= t I``, each LMI ``>= t I``,
   ``trace P = n - 1``) whose ``P`` is rounded to rationals and proved exactly,
4. when no CQLF is found: a short search for a switching cycle that does not converge
   (:func:`lmicons.find_counterexample`, checked rigorously), which disproves the claim.
"""

from __future__ import annotations

import time
from fractions import Fraction

import numpy as np

from .disproof import dt_mode_disproof, rate_disproof, spanning_tree_disproof
from .errors import ArgumentError
from .exact import fraction_str, to_level
from .falsify import find_counterexample
from .graphs import GraphSet
from .jsonio import now
from .lmi import CQLFProblem, block_margins
from .quadratic import Certificate
from .results import CertifyResult, Verdict
from .search import Candidate, cheap_candidates
from .subspace import orthonormal_reduced
from .verify import verify_lmis

__all__ = ["certify"]


def certify(
    gs: GraphSet,
    h: float | str | Fraction,
    *,
    rho_c: float | str | Fraction = 0,
    kappa: float | str | Fraction = 1,
    use_sdp: bool = True,
    falsify: bool = True,
    falsify_max_length: int = 8,
    sector: object = None,
) -> CertifyResult:
    """Certify, disprove, or fail to decide consensus under arbitrary switching at ``h``.

    Parameters
    ----------
    gs : GraphSet
    h : float, str or Fraction
        Sampling period, read exactly (``"0.4056"`` is 4056/10000; a float is read as the
        decimal it prints as).
    rho_c : float, str or Fraction
        CT rate to certify (``dV/dt <= -2 rho_c V``); 0 asks for convergence only.
    kappa : float, str or Fraction
        DT factor to certify (``V(k+1) <= kappa V(k)``), ``0 < kappa <= 1``.
    use_sdp : bool
        Allow an SDP solve when the closed-form candidates do not suffice.
    falsify : bool
        When no CQLF is found, search switching cycles of up to ``falsify_max_length``
        steps (DT maps and CT flows) for one that does not converge; a rigorously checked
        one makes the answer DISPROVED (consensus, and so any rate claim, fails at ``h``).
    falsify_max_length : int
    sector : Sector, pair or "G1,G2", optional
        Certify the paper's nonlinear protocol ``u_i = sum_j a_ij f(x_j - x_i)`` (DT:
        ``h`` times it) for *every* odd coupling ``f`` in the sector ``[gamma1, gamma2]``
        (:func:`lmicons.sector_search.certify_sector`): the certificate is then a
        :class:`~lmicons.sector_certificate.SectorCertificate`.

    Returns
    -------
    CertifyResult
        ``.verdict`` (:class:`Verdict`), ``.reason``, ``.margins``, and ``.certificate``
        (CERTIFIED) or ``.disproof`` / ``.counterexample`` (DISPROVED).

    Raises
    ------
    ArgumentError
        ``h <= 0``, ``rho_c < 0``, ``kappa`` outside ``(0, 1]``, or not numbers.

    Examples
    --------
    >>> gs = GraphSet.example("paper-example-1")
    >>> r = certify(gs, "0.4056")
    >>> r.verdict, r.certificate.h
    (<Verdict.CERTIFIED: 'certified'>, Fraction(507, 1250))
    >>> certify(gs, "0.82").verdict.name          # above h_nec = 0.811171
    'DISPROVED'
    >>> certify(GraphSet.example("path-3"), "0.6", kappa="0.16").verdict.name  # paper's k
    'DISPROVED'
    >>> r = certify(GraphSet.example("switching-chains-3"), "0.6")   # each mode: h_nec = 1
    >>> r.verdict.name, r.counterexample.cycle
    ('DISPROVED', (('DT', 'G1'), ('DT', 'G2')))
    """
    if sector is not None:
        from .sector_search import certify_sector  # noqa: PLC0415 - optional path, no cycle

        return certify_sector(gs, h, sector, rho_c=rho_c, kappa=kappa, use_sdp=use_sdp,
                              falsify=falsify, falsify_max_length=falsify_max_length)
    t0 = time.perf_counter()
    hq = to_level(h, "h")
    rq = to_level(rho_c, "rho_c", positive=False)
    kq = to_level(kappa, "kappa")
    if not kq <= 1:
        raise ArgumentError(f"kappa must be in (0, 1], got {kappa!r}")

    def result(verdict: Verdict, reason: str, **kw: object) -> CertifyResult:
        return CertifyResult(verdict, reason, float(hq), float(rq), float(kq), hq, rq, kq,
                             seconds=time.perf_counter() - t0, graph_set=gs.name, **kw)

    dis = spanning_tree_disproof(gs) or dt_mode_disproof(gs, hq)
    if dis is None and (rq > 0 or kq < 1):
        dis = rate_disproof(gs, hq, rq, kq)
    if dis is not None:
        return result(Verdict.DISPROVED, str(dis), disproof=dis)

    lbars = list(orthonormal_reduced(gs))
    hf, rf, kf = float(hq), float(rq), float(kq)
    tried: list[tuple[Candidate, dict[str, float]]] = []
    # floating point only screens: a candidate within rounding of the boundary is still
    # sent to the exact check (P = I is exact, and may prove a claim with a 1e-20 margin)
    scale = (1.0 + max(float(np.linalg.norm(L, 2)) for L in lbars)) ** 2
    for cand in cheap_candidates(gs, h=hf):
        margins = block_margins(lbars, gs.graph_names, cand.P, h=hf, rho=rf, kappa=kf)
        tried.append((cand, margins))
        if min(margins.values()) > -1e-9 * scale:
            res = verify_lmis(gs, hq, rq, kq, cand.rational())
            if res.valid:
                cert = Certificate(gs, hq, rq, kq, tuple(tuple(r) for r in cand.rational()),
                                   method=cand.label, created=now())
                return result(Verdict.CERTIFIED, f"{cand.label} proved exactly: {res.reason}",
                              margins=margins, certificate=cert, check=res, method=cand.label)
    best_cand, best_margins = max(tried, key=lambda cm: min(cm[1].values()))
    if not use_sdp:
        return result(Verdict.INCONCLUSIVE,
                      "no closed-form candidate works and SDP is disabled (use_sdp=False)",
                      margins=best_margins, method=best_cand.label)

    prob = CQLFProblem(lbars, ct=rq > 0, dt=True)
    out = prob.solve(h=hf, rho=rf, kappa=kf)

    notes: list[str] = []

    def falsified(norm_P: np.ndarray | None, **kw: object) -> CertifyResult | None:
        if not falsify:
            return None
        norm: object = "identity"
        if norm_P is not None and np.all(np.isfinite(norm_P)):
            w = np.linalg.eigvalsh(0.5 * (norm_P + norm_P.T))
            if w[0] > 1e-10 * w[-1]:
                norm = norm_P
        f = find_counterexample(gs, hq, max_length=falsify_max_length, norm=norm)
        if f.counterexample is None:
            notes.append(f"; the switching-cycle search found no counterexample either "
                         f"({f.products} cycles of up to {falsify_max_length} steps examined"
                         + (", a floating-point candidate failed its rigorous check"
                            if f.candidate is not None else "") + ")")
            return None
        return result(Verdict.DISPROVED,
                      f"no CQLF, and consensus fails: {f.reason}",
                      counterexample=f.counterexample, **kw)

    if not out.accurate:
        dis_r = falsified(None, margins=best_margins, method=best_cand.label,
                          sdp_solves=out.calls)
        if dis_r is not None:
            return dis_r
        return result(Verdict.INCONCLUSIVE,
                      f"the SDP solver returned {out.status!r}: no usable candidate"
                      + "".join(notes),
                      margins=best_margins, method=best_cand.label, sdp_solves=out.calls)
    assert out.P is not None and out.margin is not None
    margins = block_margins(lbars, gs.graph_names, out.P, h=hf, rho=rf, kappa=kf)
    label = "SDP (Clarabel, cvxpy)"
    if out.margin <= 0:
        dis_r = falsified(out.P, margins=margins, method=label, sdp_solves=out.calls)
        if dis_r is not None:
            return dis_r
        return result(
            Verdict.INCONCLUSIVE,
            f"no common quadratic Lyapunov function found: the best SDP margin is "
            f"t = {out.margin:.3e} <= 0 (Clarabel). Consensus may still hold (the CQLF test "
            f"is only sufficient for directed switching sets)" + "".join(notes),
            margins=margins, method=label, sdp_solves=out.calls)
    cand = Candidate(label, out.P)
    P_rat = cand.rational()
    res = verify_lmis(gs, hq, rq, kq, P_rat)
    if not res.valid:
        return result(Verdict.INCONCLUSIVE,
                      f"the solver's P (margin t = {out.margin:.3e}) failed the exact check: "
                      f"{res.reason}", margins=margins, check=res, method=label,
                      sdp_solves=out.calls)
    cert = Certificate(gs, hq, rq, kq, tuple(tuple(r) for r in P_rat), method=label,
                       created=now())
    return result(Verdict.CERTIFIED,
                  f"{label} at h = {fraction_str(hq)} proved exactly: {res.reason}",
                  margins=margins, certificate=cert, check=res, method=label, sdp_solves=out.calls)
