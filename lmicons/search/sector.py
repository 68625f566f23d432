"""Certify and bracket the paper's nonlinear protocol for a proper sector of couplings.

The claim is the paper's (Corollary 1): consensus under arbitrary CT/DT switching *for every*
odd coupling ``f`` in the sector ``[gamma1, gamma2]``, ``gamma1 < gamma2`` (absolute
stability). :func:`lmicons.certify` and :func:`lmicons.max_certified_h` called with such a
``sector=`` build the S-procedure family here instead of the linear one (a linear sector
``[gamma, gamma]`` is the linear protocol at ``gamma h``, :mod:`lmicons.search.protocol`):

* **Disproofs.** Every ``f(z) = gamma z`` with ``gamma`` in the sector is in the class, so a
  DT mode, a rate or a switching cycle that fails for the linear protocol at gain ``gamma``
  disproves the claim, with today's exact checks (:func:`lmicons.search.protocol.sector_disproof`;
  cycles are searched at ``gamma2`` by :func:`lmicons.find_counterexample`).
* **Undirected sets** (every graph connected): ``min_s 2 / (gamma2 lambda_n(L_s))`` is the
  exact limit. ``V = |y|^2`` with explicit multipliers ``lambda_e`` proportional to the
  weights proves every ``h`` below it with no SDP (:func:`closed_form_certificate`), and
  ``f(z) = gamma2 z`` disproves it from there on.
* **Otherwise** the level search of :class:`lmicons.search.engine.Engine` over the S-procedure
  family of :mod:`lmicons.search.sector_family` (a probe near the limit, midpoints with jumps to
  each candidate's own level, as the feasible set is an interval); each candidate is rounded to
  rationals and proved by :func:`~lmicons.proofs.sector.verify_sector_lmis`. For
  directed sets the bracket is ``h_lo (S-procedure certificate) <= h_fals (a diverging cycle
  of f = gamma2 z) <= h_nec / gamma2``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np

from ..counterexamples.disproof import ct_mode_disproof, h_nec_upper
from ..counterexamples.falsify import find_counterexample
from ..errors import ArgumentError
from ..model.bounds import analytic_bounds, nonlinear_protocol_bound
from ..model.graphs import GraphSet
from ..model.sector import Sector, closed_form_limit, edge_forms, linear_text
from ..model.subspace import identity_rational
from ..proofs.exact import (
    float_above,
    float_below,
    fraction_str,
    round_down,
    round_up,
)
from ..proofs.jsonio import now
from ..proofs.sector import SectorCertificate
from ..proofs.verify import CheckResult
from ..results import (
    CertifyResult,
    MaxHResult,
    SearchStep,
    Verdict,
)
from ..solvers.sector_lmi import SectorProblem
from .engine import Engine, check_rtol
from .protocol import sector_disproof
from .sector_family import SDP_LABEL as _SDP_LABEL
from .sector_family import h_family, rational_certificate, sdp_candidate

__all__ = ["certify_sprocedure", "max_h_sprocedure", "closed_form_certificate"]

Progress = Callable[[SearchStep], None]

# certify() aims max_certified_h's search at the claim: its default tolerance and budget
_SEARCH_RTOL = 1e-6
_CLAIM_SOLVES = 40
# certify()'s switching-cycle search (as for the linear protocol, lmicons.search.certify)
CERTIFY_MAX_LENGTH = 32
_CLOSED_LABEL = "closed form: V = |y|^2, lambda_e proportional to a_ij (no SDP)"


# ---------------------------------------------------------------------------- closed form
def closed_form_certificate(gs: GraphSet, sector: Sector, h: Fraction) -> SectorCertificate:
    """The undirected closed form: ``V = |x - mean(x) 1|^2`` with explicit multipliers.

    For an undirected graph with weights ``a_e`` and ``mu = h lambda_n(L)``, the multipliers
    ``lambda_e = (2 / (gamma1 + gamma2)) a_e`` (CT) and ``lambda_e = h kappa* a_e`` (DT) with
    ``kappa* = 2 (gamma1 + gamma2 - gamma1 gamma2 mu) / (gamma2 - gamma1)^2`` make every
    S-procedure matrix negative definite iff ``h < 2 / (gamma2 lambda_n)`` (docs/DESIGN.md
    section 10): with ``|H w|^2 <= lambda_n w^T W w`` each edge contributes a 2 x 2 form in
    ``(z_e, w_e)`` that is negative definite exactly then. ``lambda_n`` enters only through
    the floating-point choice of ``kappa*``; the certificate is checked exactly.

    Parameters
    ----------
    gs : GraphSet
        Undirected, every graph connected.
    sector : Sector
        ``gamma1 < gamma2``.
    h : Fraction

    Returns
    -------
    SectorCertificate
        Not yet checked (call ``check()``).

    Raises
    ------
    ArgumentError
        A directed set or a linear sector.

    Examples
    --------
    >>> gs = GraphSet.example("path-3")                # lambda_n = 3: limit 2/3 for g2 = 1
    >>> closed_form_certificate(gs, Sector("1/2", 1), Fraction(66, 100)).check().valid
    True
    >>> closed_form_certificate(gs, Sector("1/2", 1), Fraction(67, 100)).check().valid
    False
    """
    if not gs.undirected:
        raise ArgumentError("the closed form needs an undirected graph set")
    if sector.is_linear:
        raise ArgumentError("the closed form needs gamma1 < gamma2 (a linear sector is the "
                            "linear protocol)")
    g1, g2 = sector.gamma1, sector.gamma2
    c_ct = 2 / (g1 + g2)
    ct, dt = [], []
    for ef, L in zip(edge_forms(gs), gs.laplacians, strict=True):
        mu = float(h) * float(np.linalg.eigvalsh(L)[-1])
        kap = 2.0 * (float(g1 + g2) - float(g1 * g2) * mu) / float(g2 - g1) ** 2
        kq = round_up(kap, 15) if kap > 0 else Fraction(0)
        ct.append(tuple(c_ct * aij for aij, _ in ef.weights))
        dt.append(tuple(h * kq * aij for aij, _ in ef.weights))
    P = tuple(tuple(r) for r in identity_rational(gs.n))
    return SectorCertificate(gs, sector, h, Fraction(0), Fraction(1), P, tuple(ct), tuple(dt),
                             method=_CLOSED_LABEL, created=now())


# ---------------------------------------------------------------------------- certify
def certify_sprocedure(gs: GraphSet, hq: Fraction, sec: Sector, rq: Fraction, kq: Fraction,
                       *, use_sdp: bool = True, falsify: bool = True,
                       falsify_max_length: int | None = None, method: str = "auto"
                       ) -> CertifyResult:
    """:func:`lmicons.certify` for a sector with ``gamma1 < gamma2`` (see the module
    docstring): disproofs by the linear couplings in the sector, the undirected closed form,
    one S-procedure solve at the claim, the S-procedure level search aimed at it, and the
    cycle search for ``f(z) = gamma2 z``.

    Returns
    -------
    CertifyResult
        With ``sector`` set; ``certificate`` a
        :class:`~lmicons.proofs.sector.SectorCertificate`, ``counterexample`` a
        :class:`~lmicons.proofs.sector.SectorCounterexample`.

    Examples
    --------
    >>> gs, sec = GraphSet.example("paper-example-2"), Sector("1/2", 1)
    >>> [certify_sprocedure(gs, Fraction(h), sec, Fraction(0), Fraction(1)).verdict.name
    ...  for h in ("0.4", "0.42")]
    ['CERTIFIED', 'DISPROVED']
    """
    t0 = time.perf_counter()
    if method not in ("auto", "cqlf"):
        raise ArgumentError(f"sector= with gamma1 < gamma2 certifies with the S-procedure "
                            f"(a quadratic V) only: method must be 'auto' or 'cqlf', got "
                            f"{method!r}")

    def result(verdict: Verdict, reason: str, **kw: Any) -> CertifyResult:
        return CertifyResult(verdict, reason, float(hq), float(rq), float(kq), hq, rq, kq,
                             seconds=time.perf_counter() - t0, graph_set=gs.name, sector=sec,
                             **kw)

    dis = sector_disproof(gs, sec, hq, rq, kq)
    if dis is not None:
        return result(Verdict.DISPROVED, str(dis), disproof=dis)
    if gs.undirected and rq == 0 and kq == 1:
        cert = closed_form_certificate(gs, sec, hq)
        res = cert.check()
        if res.valid:
            return result(Verdict.CERTIFIED, f"{_CLOSED_LABEL} proved exactly: {res.reason}",
                          certificate=cert, check=res, method=_CLOSED_LABEL)
    if not use_sdp:
        return result(Verdict.INCONCLUSIVE, "no closed form applies and SDP is disabled "
                      "(use_sdp=False)")
    prob = SectorProblem(edge_forms(gs), ct=rq > 0, dt=True)
    out = prob.solve(sec, h=float(hq), rho=float(rq), kappa=float(kq))
    notes: list[str] = []
    if out.accurate and out.margin is not None and out.margin > 0:
        cert = rational_certificate(gs, sec, sdp_candidate(out), hq, rq, kq)
        res = cert.check()
        if res.valid:
            return result(Verdict.CERTIFIED, f"{_SDP_LABEL} at h = {fraction_str(hq)} proved "
                          f"exactly: {res.reason}", certificate=cert, check=res,
                          method=_SDP_LABEL, sdp_solves=out.calls)
        notes.append(f"the solver's candidate (margin t = {out.margin:.3e}) failed the exact "
                     f"check: {res.reason}")
    elif out.accurate:
        notes.append(f"no S-procedure certificate found: the best SDP margin is "
                     f"t = {out.margin:.3e} <= 0 (Clarabel)")
    else:
        notes.append(f"the SDP solver returned {out.status!r}: no usable candidate")
    solves = out.calls
    if rq == 0 and kq == 1:
        # the search of max_certified_h (same trajectory), stopped once a candidate's own
        # level reaches h: a level max-h certifies is certified here too
        dprob = SectorProblem(edge_forms(gs), ct=False, dt=True)
        eng = Engine(h_family(gs, sec, dprob), _SEARCH_RTOL, _CLAIM_SOLVES, [], None)
        eng.stop_at = float(hq)
        eng.run()
        solves += dprob.solves
        for pooled in sorted(eng.pool, key=lambda p: -p.theta)[:4]:
            if not pooled.theta >= float(hq) * (1 - 1e-9):
                break
            cert, res = eng.fam.prove(gs, pooled.cand, hq, rq, kq, _SDP_LABEL)
            if cert is not None:
                return result(Verdict.CERTIFIED, f"{_SDP_LABEL} (the max-h search aimed at h = "
                              f"{fraction_str(hq)}) proved exactly: {res.reason}",
                              certificate=cert, check=res, method=_SDP_LABEL,
                              sdp_solves=solves)
        best = max((p.theta for p in eng.pool), default=0.0)
        notes.append(f"the S-procedure search aimed at h reached h = {best:.10g} "
                     f"({dprob.solves} solves)")
    if falsify:
        length = falsify_max_length or CERTIFY_MAX_LENGTH
        f = find_counterexample(gs, hq, sector=sec, max_length=length)
        if f.counterexample is not None:
            return result(Verdict.DISPROVED, f"{notes[0]}; and consensus fails: {f.reason}",
                          counterexample=f.counterexample, method=_SDP_LABEL,
                          sdp_solves=solves)
        notes.append(f"the switching-cycle search for f(z) = {linear_text(sec.gamma2)} found "
                     f"no counterexample either ({f.products} cycles of up to "
                     f"{f.searched_length} steps examined)")
    return result(Verdict.INCONCLUSIVE, "; ".join(notes) + ". The S-procedure with a common "
                  "quadratic V is only sufficient", method=_SDP_LABEL, sdp_solves=solves)


def max_h_sprocedure(gs: GraphSet, sec: Sector, *, rtol: float = 1e-6, max_solves: int = 40,
                     progress: Progress | None = None, method: str = "auto"
                     ) -> tuple[MaxHResult, Fraction]:
    """:func:`lmicons.max_certified_h` for a sector with ``gamma1 < gamma2``, before the
    counterexample search: the undirected closed form, or the S-procedure level search.

    Returns
    -------
    (MaxHResult, Fraction)
        ``h_lo`` with its :class:`~lmicons.proofs.sector.SectorCertificate` (every
        ``h in (0, h_lo]``), ``h_hi`` (the S-procedure's limit as the solver sees it, or
        ``h_nec / gamma2``), ``h_nec`` = the linear ``h_nec / gamma2`` (necessary:
        ``f = gamma2 z``) and, for undirected sets, Corollary 1's bound as ``paper_bound``;
        and the proved linear bound of ``h_nec`` (where a single DT mode of the linear
        protocol fails), the top of the counterexample search at gain ``gamma2``.

    Examples
    --------
    >>> r, _ = max_h_sprocedure(GraphSet.example("paper-example-2"), Sector("1/2", 1))
    >>> round(r.h_lo, 5), round(r.paper_bound, 4), r.sdp_solves, r.certificate.check().valid
    (0.41549, 0.2077, 0, True)
    """
    t0 = time.perf_counter()
    rtol = check_rtol(rtol)
    if isinstance(max_solves, bool) or not isinstance(max_solves, int) or max_solves < 1:
        raise ArgumentError(f"max_solves must be an integer >= 1, got {max_solves!r}")
    g1, g2 = sec.gamma1, sec.gamma2
    if method not in ("auto", "cqlf"):
        raise ArgumentError(f"sector= with gamma1 < gamma2 certifies with the S-procedure "
                            f"(a quadratic V) only: method must be 'auto' or 'cqlf', got "
                            f"{method!r}")
    b = analytic_bounds(gs)
    cor1 = nonlinear_protocol_bound(gs, g1, g2) if b.undirected and b.paper_bound else None
    theorem = "Corollary 1" if cor1 is not None else None
    steps: list[SearchStep] = []
    nod = ct_mode_disproof(gs)
    if nod is not None:
        return MaxHResult(Verdict.DISPROVED, 0.0, 0.0, "none", 0.0, cor1, theorem, 0, None, (),
                          f"no h > 0 works: {nod}", rtol, time.perf_counter() - t0,
                          graph_set=gs.name, disproof=nod, sector=sec), Fraction(0)
    nec_lin = h_nec_upper(gs, b.h_nec_graph)          # proved: DT mode fails at gain g2
    nec_up = float_above(Fraction(nec_lin) / g2)
    h_nec = b.h_nec / float(g2)
    solves = 0
    limit = closed_form_limit(gs, sec)
    cert: SectorCertificate | None = None
    res: CheckResult | None = None
    hi, basis = nec_up, "h_nec/gamma2"
    if limit is not None:
        for slack in (rtol / 20, rtol / 5, rtol / 2):
            hq = round_down(limit * (1 - slack))
            c = closed_form_certificate(gs, sec, hq)
            res = c.check()
            steps.append(SearchStep(len(steps) + 1, "candidate", float(hq), "no-sdp", None,
                                    limit, float_below(hq) if res.valid else 0.0, hi,
                                    res.seconds, f"[h] {_CLOSED_LABEL}: exact check "
                                    f"{'valid' if res.valid else 'invalid'}",
                                    certified="lo" if res.valid else "", candidate=limit))
            if progress is not None:
                progress(steps[-1])
            if res.valid:
                cert = c
                break
    if cert is None:
        prob = SectorProblem(edge_forms(gs), ct=False, dt=True)
        eng = Engine(h_family(gs, sec, prob), rtol, max_solves, steps, progress)
        eng.run()
        solves = prob.solves
        cert, res = eng.certificate(gs)
        if eng.hi_basis == "solver" and eng.hi < nec_up:
            hi, basis = eng.hi, "s-procedure"
    seconds = time.perf_counter() - t0
    common: dict[str, Any] = dict(graph_set=gs.name, h_hi_proved=nec_up,
                                  h_hi_proved_basis="h_nec/gamma2", sector=sec)
    if cert is None:
        why = res.reason if res is not None else "no candidate certifies any h > 0"
        r = MaxHResult(Verdict.INCONCLUSIVE, 0.0, hi, basis, h_nec, cor1, theorem, solves, None,
                       tuple(steps), f"no certificate: {why}", rtol, seconds, **common)
    else:
        h_lo = float_below(cert.h)
        if h_lo >= hi:
            hi, basis = nec_up, "h_nec/gamma2"
        gap = (hi - h_lo) / hi if hi > 0 else 0.0
        parts = [f"h_lo proved exactly for every f in the sector {sec} (every h in (0, h_lo])"]
        if limit is not None:
            parts.append(f"undirected: min_s 2 / (gamma2 lambda_n(L_s)) = {limit:.10g} is the "
                         f"exact limit (V = |y|^2 with explicit multipliers proves every h "
                         f"below it, no SDP; f(z) = {linear_text(g2)} is in the class and "
                         f"disproves it above)")
        if basis == "s-procedure":
            parts.append("h_hi: Clarabel finds no S-procedure certificate with a common "
                         "quadratic V there (a solver claim about the method, not a proof)")
            parts.append(f"consensus itself may hold up to h_nec / gamma2 = {h_nec:.10g}")
        else:
            parts.append(f"h_hi = h_nec / gamma2: with f(z) = {linear_text(g2)} the DT mode "
                         f"of graph {b.h_nec_graph} alone fails from there on")
        if cor1 is not None:
            parts.append(f"Corollary 1 guarantees only h < {cor1:.10g} "
                         f"(h_lo is {h_lo / cor1:.4g} times that)")
        parts.append(f"relative gap {gap:.1e}")
        reason = "; ".join(parts)
        if gap > rtol:
            reason += (f". The bracket is wider than rtol = {rtol:g}: the search stopped after "
                       f"{solves} solves")
        r = MaxHResult(Verdict.CERTIFIED, h_lo, hi, basis, h_nec, cor1, theorem, solves, cert,
                       tuple(steps), reason, rtol, seconds, **common)
    return r, Fraction(nec_lin)
