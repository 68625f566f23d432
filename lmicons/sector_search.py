"""Certify, bracket and disprove the paper's nonlinear protocol for a sector of couplings.

The claim is the paper's (Corollary 1): consensus under arbitrary CT/DT switching *for every*
odd coupling ``f`` in the sector ``[gamma1, gamma2]`` (absolute stability). The functions here
are what :func:`lmicons.certify`, :func:`lmicons.max_certified_h`,
:func:`lmicons.max_decay_rate` and :func:`lmicons.find_counterexample` dispatch to when called
with ``sector=``:

* **Linear sector** (``gamma1 = gamma2 = gamma``): the class is the one coupling
  ``f(z) = gamma z``, i.e. the linear protocol at ``gamma h`` (CT time scaled by ``gamma``):
  today's linear code answers, and its certificate is wrapped as a
  :class:`~lmicons.sector_certificate.SectorCertificate` with the same ``P``.
* **Disproofs.** Every ``f(z) = gamma z`` with ``gamma`` in the sector is in the class, so a
  DT mode, a rate or a switching cycle that fails for the linear protocol at gain ``gamma``
  (its DT maps are ``I - gamma h L``, its CT flows ``expm(-gamma L tau)``) disproves the claim,
  with today's exact checks. The worst gain for a DT mode is ``gamma2``; cycles are searched at
  ``gamma2``.
* **Undirected sets** (every graph connected): ``min_s 2 / (gamma2 lambda_n(L_s))`` is the
  exact limit. ``V = |y|^2`` with explicit multipliers ``lambda_e`` proportional to the
  weights proves every ``h`` below it with no SDP (:func:`closed_form_certificate`), and
  ``f(z) = gamma2 z`` disproves it from there on.
* **Otherwise** the S-procedure LMI of :mod:`lmicons.sector_lmi` is solved (bisection on the
  level with jumps to each candidate's own level, as the feasible set is an interval); each
  candidate is rounded to rationals and proved by
  :func:`~lmicons.sector_certificate.verify_sector_lmis`. For directed sets the bracket is
  ``h_lo (S-procedure certificate) <= h_fals (a diverging cycle of f = gamma2 z) <=
  h_nec / gamma2``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from fractions import Fraction
from typing import Any

import numpy as np

from .bounds import analytic_bounds, nonlinear_protocol_bound
from .counterexample import Counterexample
from .cycles import check_cycle, cycle_str
from .disproof import dt_mode_disproof, h_nec_upper, rate_disproof, spanning_tree_disproof
from .engine import Engine, check_rtol
from .errors import ArgumentError
from .exact import (
    decimal_str,
    float_above,
    float_below,
    fraction_str,
    round_down,
    round_up,
    to_level,
)
from .graphs import GraphSet
from .jsonio import now
from .linear_sector import LinearSectorCertificate
from .quadratic import Certificate
from .results import (
    CertifyResult,
    Disproof,
    FalsifyResult,
    MaxHResult,
    SearchStep,
    Verdict,
)
from .sector import Sector, as_sector, closed_form_limit, edge_forms, linear_text
from .sector_certificate import SectorCertificate, SectorCounterexample, scale_cycle
from .sector_family import SDP_LABEL as _SDP_LABEL
from .sector_family import h_family, rational_certificate, sdp_candidate
from .sector_lmi import SectorProblem
from .subspace import identity_rational
from .verify import CheckResult

__all__ = ["certify_sector", "max_certified_h_sector", "find_counterexample_sector",
           "closed_form_certificate", "wrap_certificate", "wrap_counterexample"]

Progress = Callable[[SearchStep], None]

# certify() aims max_certified_h's search at the claim: its default tolerance and budget
_SEARCH_RTOL = 1e-6
_CLAIM_SOLVES = 40
# certify()'s switching-cycle search (as for the linear protocol, lmicons.decide)
CERTIFY_MAX_LENGTH = 32
_CLOSED_LABEL = "closed form: V = |y|^2, lambda_e proportional to a_ij (no SDP)"


# ---------------------------------------------------------------------------- wrapping
def wrap_certificate(cert: Any, sector: Sector, h: Fraction
                     ) -> SectorCertificate | LinearSectorCertificate | None:
    """A linear certificate at ``gamma h`` as the certificate at ``h`` of the linear sector
    ``[gamma, gamma]``: a quadratic one as a :class:`SectorCertificate` without multipliers
    (same ``P``; CT rate times ``gamma``), any other kind as a
    :class:`~lmicons.linear_sector.LinearSectorCertificate` around it (nothing recomputed)."""
    if cert is None:
        return None
    if not isinstance(cert, Certificate):
        return LinearSectorCertificate(sector, h, cert)
    g = sector.gamma1
    return SectorCertificate(cert.graph_set, sector, h, cert.rho_c * g, cert.kappa, cert.P,
                             None, None, method=cert.method, created=cert.created)


def wrap_counterexample(cex: Counterexample | None, sector: Sector, gain: Fraction
                        ) -> SectorCounterexample | None:
    """A linear counterexample at ``h'`` as the sector counterexample of the coupling
    ``gain z`` at ``h' / gain`` (CT durations divided by ``gain``)."""
    if cex is None:
        return None
    return SectorCounterexample(cex.graph_set, sector, gain, cex.h / gain,
                                scale_cycle(cex.cycle, 1 / gain), cex.evidence)


def _gain_disproof(dis: Disproof, gain: Fraction) -> Disproof:
    g = fraction_str(gain)
    what = ("the linear protocol itself" if gain == 1 else
            f"the linear protocol with {g} L, i.e. the linear system at h' = {g} h with CT "
            f"rates divided by {g}")
    return replace(dis, detail=f"with the linear coupling f(z) = {linear_text(gain)} (in the "
                   f"sector; {what}): {dis.detail}")


def _sector_disproof(gs: GraphSet, sector: Sector, h: Fraction, rho_c: Fraction = Fraction(0),
                     kappa: Fraction = Fraction(1)) -> Disproof | None:
    """A disproof by a linear coupling in the sector (exact), or None."""
    dis = spanning_tree_disproof(gs)
    if dis is not None:
        return dis
    g1, g2 = sector.gamma1, sector.gamma2
    dis = dt_mode_disproof(gs, g2 * h)
    if dis is not None:
        return _gain_disproof(dis, g2)
    if rho_c > 0 or kappa < 1:
        # slowest CT decay with the smallest gain; the DT factor is worst at an end
        for g, r in ((g1, rho_c / g1), (g2, Fraction(0))):
            dis = rate_disproof(gs, g * h, r, kappa)
            if dis is not None:
                return _gain_disproof(dis, g)
    return None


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
def certify_sector(
    gs: GraphSet,
    h: object,
    sector: object,
    *,
    rho_c: object = 0,
    kappa: object = 1,
    use_sdp: bool = True,
    falsify: bool = True,
    falsify_max_length: int | None = None,
    degree: int | str = "auto",
    method: str = "auto",
    order: int | None = None,
    time_limit: float | None = None,
) -> CertifyResult:
    """:func:`lmicons.certify` for every coupling in a sector (see the module docstring).

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
    sector : Sector, pair or "G1,G2"
    rho_c, kappa : rational-like
        Rates claimed for ``V`` (CT ``dV/dt <= -2 rho_c V``, DT ``V+ <= kappa V``).
    use_sdp, falsify, falsify_max_length
        As in :func:`lmicons.certify` (cycles are searched for ``f(z) = gamma2 z``).
    degree, method, order, time_limit
        For a linear sector, passed to the linear :func:`lmicons.certify` (the whole ladder);
        otherwise the S-procedure certificate is quadratic (``degree`` 2 or "auto",
        ``method`` "auto" or "cqlf"; ``time_limit`` is not used).

    Returns
    -------
    CertifyResult
        With ``sector`` set; ``certificate`` a
        :class:`~lmicons.sector_certificate.SectorCertificate`, ``counterexample`` a
        :class:`~lmicons.sector_certificate.SectorCounterexample`.

    Examples
    --------
    >>> gs = GraphSet.example("paper-example-2")
    >>> certify_sector(gs, "0.4", "0.5,1").verdict.name, certify_sector(gs, "0.42", "0.5,1"
    ...     ).verdict.name
    ('CERTIFIED', 'DISPROVED')
    """
    t0 = time.perf_counter()
    sec = as_sector(sector)
    hq = to_level(h, "h")
    rq = to_level(rho_c, "rho_c", positive=False)
    kq = to_level(kappa, "kappa")
    if not kq <= 1:
        raise ArgumentError(f"kappa must be in (0, 1], got {kappa!r}")
    if sec.is_linear:
        from .decide import certify  # noqa: PLC0415 - decide dispatches here

        g = sec.gamma1
        # the linear protocol at gamma h, with its whole ladder; its proofs are wrapped
        r = certify(gs, g * hq, rho_c=rq / g, kappa=kq, use_sdp=use_sdp, falsify=falsify,
                    falsify_max_length=falsify_max_length, degree=degree, method=method,
                    order=order, time_limit=time_limit)
        note = ("" if g == 1 else f" [the linear protocol with gain {fraction_str(g)}: decided "
                f"as the linear system at gamma h = {fraction_str(g * hq)}]")
        return replace(r, h=float(hq), rho_c=float(rq), h_exact=hq, rho_c_exact=rq,
                       reason=r.reason + note, certificate=wrap_certificate(r.certificate, sec, hq),
                       counterexample=wrap_counterexample(r.counterexample, sec, g),
                       disproof=None if r.disproof is None
                       else r.disproof if g == 1 else _gain_disproof(r.disproof, g),
                       sector=sec, seconds=time.perf_counter() - t0)

    if method not in ("auto", "cqlf"):
        raise ArgumentError(f"sector= with gamma1 < gamma2 certifies with the S-procedure "
                            f"(a quadratic V) only: method must be 'auto' or 'cqlf', got "
                            f"{method!r}")

    def result(verdict: Verdict, reason: str, **kw: Any) -> CertifyResult:
        return CertifyResult(verdict, reason, float(hq), float(rq), float(kq), hq, rq, kq,
                             seconds=time.perf_counter() - t0, graph_set=gs.name, sector=sec,
                             **kw)

    dis = _sector_disproof(gs, sec, hq, rq, kq)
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
        f = find_counterexample_sector(gs, hq, sec, max_length=length)
        if f.counterexample is not None:
            return result(Verdict.DISPROVED, f"{notes[0]}; and consensus fails: {f.reason}",
                          counterexample=f.counterexample, method=_SDP_LABEL,
                          sdp_solves=solves)
        notes.append(f"the switching-cycle search for f(z) = {linear_text(sec.gamma2)} found "
                     f"no counterexample either ({f.products} cycles of up to "
                     f"{f.searched_length} steps examined)")
    return result(Verdict.INCONCLUSIVE, "; ".join(notes) + ". The S-procedure with a common "
                  "quadratic V is only sufficient", method=_SDP_LABEL, sdp_solves=solves)


def max_certified_h_sector(
    gs: GraphSet,
    sector: object,
    *,
    rtol: float = 1e-6,
    max_solves: int = 40,
    progress: Progress | None = None,
    falsify: bool = True,
    falsify_options: Mapping[str, Any] | None = None,
    degree: int | str = "auto",
    degree_options: Mapping[str, Any] | None = None,
    solver: str = "auto",
    method: str = "auto",
    order: int | None = None,
    time_limit: float | None = None,
) -> MaxHResult:
    """:func:`lmicons.max_certified_h` for every coupling in a sector.

    A linear sector ``[gamma, gamma]`` is the linear protocol at ``gamma h``: the linear
    search runs with ``degree``, ``degree_options``, ``solver``, ``method``, ``order`` and
    ``time_limit`` (the whole ladder) and
    every level is divided by ``gamma``; otherwise the S-procedure certificate is quadratic.

    Returns
    -------
    MaxHResult
        ``h_lo`` with its :class:`~lmicons.sector_certificate.SectorCertificate` (every
        ``h in (0, h_lo]``), ``h_hi`` (the S-procedure's limit as the solver sees it, or
        ``h_nec / gamma2``), ``h_fals`` with a
        :class:`~lmicons.sector_certificate.SectorCounterexample`, ``h_nec`` = the linear
        ``h_nec / gamma2`` (necessary: ``f = gamma2 z``) and, for undirected sets, Corollary
        1's bound as ``paper_bound``.

    Examples
    --------
    >>> r = max_certified_h_sector(GraphSet.example("paper-example-2"), "0.5,1")
    >>> round(r.h_lo, 5), round(r.paper_bound, 4), r.sdp_solves, r.certificate.check().valid
    (0.41549, 0.2077, 0, True)
    """
    t0 = time.perf_counter()
    sec = as_sector(sector)
    rtol = check_rtol(rtol)
    if isinstance(max_solves, bool) or not isinstance(max_solves, int) or max_solves < 1:
        raise ArgumentError(f"max_solves must be an integer >= 1, got {max_solves!r}")
    if falsify_options is not None and not isinstance(falsify_options, Mapping):
        raise ArgumentError(f"falsify_options must be a mapping, got "
                            f"{type(falsify_options).__name__}")
    for key in ("max_length", "max_searches", "max_level", "max_checks"):
        v = (falsify_options or {}).get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            raise ArgumentError(f"falsify_options[{key!r}] must be an integer >= 1, got {v!r}")
    opts = dict(falsify_options or {})
    g1, g2 = sec.gamma1, sec.gamma2
    if sec.is_linear:
        from .search import max_certified_h  # noqa: PLC0415 - search dispatches here

        r = max_certified_h(gs, rtol=rtol, max_solves=max_solves, progress=progress,
                            falsify=falsify, falsify_options=falsify_options, degree=degree,
                            degree_options=degree_options, solver=solver, method=method,
                            order=order, time_limit=time_limit)
        g = g1
        if g == 1:
            return replace(r, sector=sec, certificate=wrap_certificate(r.certificate, sec,
                                                                       r.certificate.h)
                           if r.certificate is not None else None,
                           counterexample=wrap_counterexample(r.counterexample, sec, g))
        cert = r.certificate

        def sc(x: float | None, up: bool) -> float | None:
            if x is None or not math.isfinite(x):
                return x
            q = Fraction(x) / g
            return float_above(q) if up else float_below(q)

        return replace(
            r, sector=sec, h_lo=float_below(cert.h / g) if cert is not None else 0.0,
            h_hi=sc(r.h_hi, True), h_hi_proved=sc(r.h_hi_proved, True), h_nec=r.h_nec / float(g),
            # from the exact counterexample (as the linear h_fals is): rounding the linear
            # float again would not be float_above of the file's h
            h_fals=float_above(r.counterexample.h / g) if r.counterexample is not None
            else sc(r.h_fals, True),
            paper_bound=None if r.paper_bound is None else r.paper_bound / float(g),
            paper_theorem=None if r.paper_bound is None else "Corollary 1",
            certificate=None if cert is None else wrap_certificate(cert, sec, cert.h / g),
            counterexample=wrap_counterexample(r.counterexample, sec, g),
            ladder=tuple(replace(st, h_lo=sc(st.h_lo, False), h_hi=sc(st.h_hi, True),
                                 h_hi_proved=sc(st.h_hi_proved, True)) for st in r.ladder),
            reason=r.reason + f" [the linear protocol with gain {fraction_str(g)}: every h "
            f"above is the linear system's divided by {fraction_str(g)}; the trace is the "
            f"linear search's]")

    if method not in ("auto", "cqlf"):
        raise ArgumentError(f"sector= with gamma1 < gamma2 certifies with the S-procedure "
                            f"(a quadratic V) only: method must be 'auto' or 'cqlf', got "
                            f"{method!r}")
    b = analytic_bounds(gs)
    cor1 = nonlinear_protocol_bound(gs, g1, g2) if b.undirected and b.paper_bound else None
    theorem = "Corollary 1" if cor1 is not None else None
    steps: list[SearchStep] = []
    nod = spanning_tree_disproof(gs)
    if nod is not None:
        return MaxHResult(Verdict.DISPROVED, 0.0, 0.0, "none", 0.0, cor1, theorem, 0, None, (),
                          f"no h > 0 works: {nod}", rtol, time.perf_counter() - t0,
                          graph_set=gs.name, disproof=nod, sector=sec)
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
                                    limit, float(hq) if res.valid else 0.0, hi, res.seconds,
                                    f"[h] {_CLOSED_LABEL}: exact check "
                                    f"{'valid' if res.valid else 'invalid'}"))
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
    if not falsify:
        return r
    return _with_falsification(gs, sec, r, t0, opts, Fraction(nec_lin))


def _with_falsification(gs: GraphSet, sec: Sector, r: MaxHResult, t0: float,
                        options: dict[str, Any], nec_lin: Fraction) -> MaxHResult:
    """``h_fals``: the smallest ``h`` at which ``f(z) = gamma2 z`` has a checked diverging
    cycle (the linear search at ``gamma2 h``; ``nec_lin`` is the proved linear ``h_nec``
    bound, where a single DT mode fails)."""
    from .falsify import smallest_falsified_h  # noqa: PLC0415 - keeps the import graph flat

    t1 = time.perf_counter()
    g2 = sec.gamma2
    if not nec_lin > 0:
        return r
    lo = g2 * r.certificate.h if r.certificate is not None else nec_lin * Fraction(1, 10**6)
    if lo >= nec_lin:
        lo = nec_lin * (1 - Fraction(1, 10**12))
    options.setdefault("max_length", 16)
    if "norm" not in options and r.certificate is not None:
        options["norm"] = r.certificate.P_orthonormal()
    if gs.undirected:  # the closed form is the limit: one single-mode check settles h_fals
        cex, runs = None, []
        for g in gs.graph_names:
            c = check_cycle(gs, nec_lin, [("DT", g)])
            if c.valid:
                cex = Counterexample(gs, nec_lin, (("DT", g),), c)
                break
    else:
        cex, runs = smallest_falsified_h(gs, lo, nec_lin, **options)
    secs = time.perf_counter() - t1
    products = sum(x.products for x in runs)
    if cex is None:
        return replace(r, reason=r.reason + f"; no counterexample found below h_nec / gamma2 "
                       f"({len(runs)} searches)", falsify_searches=len(runs),
                       falsify_products=products, falsify_seconds=secs,
                       seconds=time.perf_counter() - t0)
    scex = wrap_counterexample(cex, sec, g2)
    assert scex is not None
    h_fals = float_above(scex.h)
    gap = (h_fals - r.h_lo) / h_fals
    lo_text = decimal_str(r.certificate.h if r.certificate is not None else r.h_lo, up=False)
    note = (f"; h_fals = {decimal_str(scex.h, up=True)}: with f(z) = {linear_text(g2)} the "
            f"cycle {cycle_str(scex.cycle)} does not converge there "
            f"({cex.evidence.method}), so the true limit for the sector lies in "
            f"[{lo_text}, {decimal_str(scex.h, up=True)}] (relative width {gap:.1e})")
    return replace(r, reason=r.reason + note, h_fals=h_fals, counterexample=scex,
                   falsify_searches=len(runs), falsify_products=products,
                   falsify_seconds=secs, seconds=time.perf_counter() - t0)


# ---------------------------------------------------------------------------- falsify
def find_counterexample_sector(
    gs: GraphSet,
    h: object,
    sector: object,
    *,
    taus: Sequence[object] | None = None,
    **options: Any,
) -> FalsifyResult:
    """:func:`lmicons.find_counterexample` for a sector: the search for the coupling
    ``f(z) = gamma2 z`` (the linear search at ``gamma2 h``, CT durations ``gamma2 tau``).

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
    sector : Sector, pair or "G1,G2"
    taus : sequence, optional
        CT durations of the nonlinear protocol (default ``h/2`` and ``2h``).
    **options
        ``max_length``, ``modes``, ``norm``, ``max_level``, ``max_checks`` as in
        :func:`lmicons.find_counterexample`.

    Returns
    -------
    FalsifyResult
        In the nonlinear protocol's terms (``h``, cycles and durations), with ``sector`` set
        and a :class:`~lmicons.sector_certificate.SectorCounterexample`.

    Examples
    --------
    >>> r = find_counterexample_sector(GraphSet.example("path-3"), "0.7", "0.5,1")
    >>> r.verdict.name, r.counterexample.gain
    ('DISPROVED', Fraction(1, 1))
    """
    from .falsify import find_counterexample  # noqa: PLC0415 - falsify dispatches here

    sec = as_sector(sector)
    hq = to_level(h, "h")
    g = sec.gamma2
    lin_taus = None if taus is None else [g * to_level(t, f"taus[{i}]")
                                          for i, t in enumerate(taus)]
    r = find_counterexample(gs, g * hq, taus=lin_taus, **options)

    def sc(c: tuple | None) -> tuple | None:
        return None if c is None else scale_cycle(c, 1 / g)

    prefix = f"with f(z) = {linear_text(g)} (in the sector {sec}): "
    return replace(r, h=float(hq), h_exact=hq, taus=tuple(t / g for t in r.taus),
                   cycle=sc(r.cycle), best_cycle=sc(r.best_cycle) or (), candidate=sc(r.candidate),
                   counterexample=wrap_counterexample(r.counterexample, sec, g),
                   reason=prefix + r.reason, sector=sec)
