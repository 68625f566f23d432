"""The rates of every kind that certifies consensus: ``max_decay_rate`` beyond the CQLF.

:func:`lmicons.max_decay_rate` searches common quadratic Lyapunov functions first
(:mod:`lmicons.search.maxh`). Where they certify nothing at ``h``, or less than another kind
proves, this module adds the other kinds, so that the rate answer and ``certify``'s come from
the same evidence (issue 25: the rate is never INCONCLUSIVE where ``certify`` is CERTIFIED):

* **polytope norms** (real or complex, :mod:`lmicons.proofs.polytope`): a valid certificate with
  ``||I - h F_s||_V <= lambda`` for every DT map gives the DT factor ``lambda`` per step
  (``kappa = lambda^2`` in the quadratic units) and the CT rate ``(1 - lambda) / h``
  (proofs/README.md, "Polytope certificates"), jointly. The polytope is grown from the best
  cycle at ``h`` with a small margin first (``lambda`` close to the joint spectral radius),
  then the ladder's margin;
* **path-complete** certificates: their DT factor ``kappa`` (no CT rate);
* whatever else ``certify`` proves consensus with (stochastic, SOS): its own rates (the
  stochastic kind claims none: ``rho_c = 0``, ``kappa = 1``); and where ``certify`` finds a
  diverging switching cycle, the rates are DISPROVED with it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from fractions import Fraction
from typing import Any

from ..counterexamples.bestcycle import best_cycle
from ..model.graphs import GraphSet
from ..proofs.exact import float_above, float_below
from ..results import DecayRateResult, SearchStep, Verdict
from ..solvers.work import Deadline
from .certify import certify
from .evidence import is_quadratic
from .invariant_polytope import build_polytope
from .ladder_plan import POLYTOPE_BUDGET, POLYTOPE_MAX_N

__all__ = ["polytope_rate_certificate", "other_kinds", "path_complete_kappa",
           "RATE_MARGINS"]

#: the polytope's margins for rates, tried in order: a small one first (``lambda`` near the
#: joint spectral radius, the best rates), then the ladder's (the polytope closes more often)
RATE_MARGINS = (0.2, 0.9)

Progress = Callable[[SearchStep], None]


def polytope_rate_certificate(gs: GraphSet, h: Fraction, cycle: Any = None) -> Any:
    """A polytope certificate at ``h`` for rates (None when none closes within the ladder's
    budget): grown from ``cycle`` (default: the best DT cycle at ``h``,
    :func:`lmicons.best_cycle`), with the margins :data:`RATE_MARGINS` in turn.

    Examples
    --------
    >>> import lmicons
    >>> pair = lmicons.GraphSet.example("directed-switching-pair")
    >>> cert = polytope_rate_certificate(pair, Fraction(79, 100))
    >>> cert.check().valid, float(cert.lam) < 0.9985, cert.rho_c == (1 - cert.lam) / cert.h
    (True, True, True)
    """
    if cycle is None:
        cycle = best_cycle(gs, h).best
    if not cycle or any(st[0] != "DT" for st in cycle):
        return None
    budget = {k: v for k, v in POLYTOPE_BUDGET.items() if k not in ("max_attempts", "widen")}
    for margin in RATE_MARGINS:
        a = build_polytope(gs, h, cycle, margin=margin, **budget)
        if a.certificate is not None:
            return a.certificate
        if a.reason.startswith(("the leading", "rho(Pi(h))")):
            return None           # the cycle does not qualify: another margin will not help
    return None


def _rates(cert: Any) -> tuple[Fraction, Fraction]:
    """``(rho_c, kappa)`` a certificate proves (a kind without a CT rate: 0)."""
    return Fraction(getattr(cert, "rho_c", 0)), Fraction(getattr(cert, "kappa", 1))


def _alpha(cert: Any) -> float:
    a = getattr(cert, "alpha", None)
    return float(a) if a is not None and getattr(cert, "rho_c", 0) else 0.0


def other_kinds(gs: GraphSet, h: Fraction, r: DecayRateResult, *, max_solves: int,
                method: str, order: int | None, deadline: Deadline,
                progress: Progress | None) -> DecayRateResult:
    """The quadratic rate result ``r`` at ``h``, with every other kind that certifies
    consensus taken into account (module docstring). Each of ``rho_c``, ``kappa``, ``alpha``
    keeps the best certificate; the verdict is CERTIFIED as soon as any kind certifies
    consensus, DISPROVED when ``certify`` finds a diverging cycle and nothing certifies.

    Examples
    --------
    >>> import lmicons
    >>> pair = lmicons.GraphSet.example("directed-switching-pair")   # no CQLF above 0.7507
    >>> r = lmicons.max_decay_rate(pair, "0.79")
    >>> r.verdict.name, type(r.certificate).__name__, r.kappa < 1, r.rho_c > 0
    ('CERTIFIED', 'PolytopeCertificate', True, True)
    """
    t0 = time.perf_counter()
    found: list[Any] = []
    notes: list[str] = []
    if gs.dim + 1 <= POLYTOPE_MAX_N and not deadline.expired():
        pc = polytope_rate_certificate(gs, h)
        if pc is not None:
            found.append(pc)
            notes.append(f"a polytope norm ({pc.n_vertices} vertices, lambda = "
                         f"{float(pc.lam):.10g}) gives the DT factor lambda and the CT rate "
                         "(1 - lambda)/h")
    disproof = None
    if r.certificate is None and not found:
        c = certify(gs, h, use_sdp=max_solves > 0, method=method, order=order,
                    time_limit=deadline.remaining())
        if c.verdict is Verdict.CERTIFIED:
            found.append(c.certificate)
            notes.append(f"consensus certified by {type(c.certificate).__name__} (as "
                         f"certify proves it)")
        elif c.verdict is Verdict.DISPROVED:
            disproof = c
    if disproof is not None:
        return replace(r, verdict=Verdict.DISPROVED, disproof=disproof.disproof,
                       counterexample=disproof.counterexample,
                       reason=f"no consensus at h = {h}: {disproof.reason}",
                       seconds=r.seconds + time.perf_counter() - t0)
    if not found:
        return r
    best_rho, best_kap, best_a = r.rho_c_certificate, r.kappa_certificate, r.certificate
    for cert in found:
        rho, kap = _rates(cert)
        if rho > 0 and (best_rho is None or rho > _rates(best_rho)[0]):
            best_rho = cert
        if kap < 1 and (best_kap is None or kap < _rates(best_kap)[1]):
            best_kap = cert
        if best_a is None or _alpha(cert) > _alpha(best_a):
            best_a = cert
    rho_f = 0.0 if best_rho is None else float_below(_rates(best_rho)[0])
    kap_f = 1.0 if best_kap is None else float_above(_rates(best_kap)[1])
    changed = (best_rho is not r.rho_c_certificate or best_kap is not r.kappa_certificate
               or best_a is not r.certificate)
    if not changed:
        return replace(r, seconds=r.seconds + time.perf_counter() - t0)
    head = r.reason if r.verdict is Verdict.CERTIFIED else "every rate proved exactly by its " \
        "certificate"
    reason = head + "; " + "; ".join(notes)
    if is_quadratic(best_a) or best_a is r.certificate:
        pass
    elif not getattr(best_a, "rho_c", 0):
        reason += " (this kind claims no CT rate: rho_c and alpha stay 0)"
    return replace(r, verdict=Verdict.CERTIFIED, rho_c=rho_f, kappa=kap_f,
                   alpha=_alpha(best_a), certificate=best_a, rho_c_certificate=best_rho,
                   kappa_certificate=best_kap, reason=reason,
                   seconds=r.seconds + time.perf_counter() - t0)


def path_complete_kappa(gs: GraphSet, hq: Fraction, r: DecayRateResult, order: int, *,
                        rtol: float, max_solves: int, progress: Progress | None,
                        deadline: Deadline) -> DecayRateResult:
    """Lower the DT factor with path-complete certificates of orders 1..order (each started
    from the one below; the CQLF's kappa certificate starts order 1). A path-complete
    certificate claims a DT factor per DT step and no CT rate, so only ``kappa`` moves."""
    from ..proofs.quadratic import Certificate  # noqa: PLC0415
    from .pathcomplete import min_kappa_path_complete  # noqa: PLC0415

    best = r.kappa_certificate
    # order 1 starts from the CQLF's kappa certificate (a polynomial one cannot be lifted)
    start = best if isinstance(best, Certificate) else None
    steps = list(r.trace)
    solves = 0
    t0 = time.perf_counter()
    for k in range(1, order + 1):
        if deadline.expired():
            break
        res = min_kappa_path_complete(gs, hq, k, rtol=rtol, max_solves=max_solves,
                                      start=start, progress=progress, steps=steps,
                                      deadline=deadline)
        solves += res.solves
        if res.certificate is None:
            break
        start = res.certificate
        if best is None or res.certificate.kappa < best.kappa:
            best = res.certificate
    if best is r.kappa_certificate:
        return replace(r, trace=tuple(steps), sdp_solves=r.sdp_solves + solves,
                       seconds=r.seconds + time.perf_counter() - t0)
    note = (f"; kappa lowered by a path-complete certificate of order {best.order} (a DT "
            f"factor per DT step; it claims no CT rate)")
    out = replace(r, kappa=float_above(best.kappa), kappa_certificate=best,
                  trace=tuple(steps), sdp_solves=r.sdp_solves + solves,
                  seconds=r.seconds + time.perf_counter() - t0, reason=r.reason + note)
    if out.verdict is not Verdict.CERTIFIED:      # a DT factor below 1 certifies consensus
        out = replace(out, verdict=Verdict.CERTIFIED, certificate=best,
                      rho_c_certificate=r.rho_c_certificate)
    return out
