"""Best certified decay rates for every coupling in a sector (``max_decay_rate(sector=)``).

Three level searches (:class:`lmicons.search.engine.Engine`) over the S-procedure families of
:mod:`lmicons.search.sector_family` (candidates, bisection with jumps, exact rounding): the CT rate
``rho_c`` with consensus, the DT factor ``kappa``, and the combined rate ``alpha`` of one
``(P, multipliers)``. Each candidate is proved by
:func:`~lmicons.proofs.sector.verify_sector_lmis`. ``gamma1 = gamma2`` is the linear
protocol at ``gamma h`` (:func:`lmicons.max_decay_rate` translates it,
:func:`lmicons.search.protocol.at_gain_rates`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from fractions import Fraction

from ..errors import ArgumentError
from ..model.bounds import analytic_bounds
from ..model.graphs import GraphSet
from ..model.sector import Sector, edge_forms
from ..proofs.exact import float_above, float_below, round_down
from ..proofs.sector import SectorCertificate
from ..results import DecayRateResult, SearchStep, Verdict
from ..solvers.sector_lmi import SectorProblem, own_h, own_rates
from .candidates import Candidate
from .engine import Engine, check_rtol, dt_exponent, kappa_up
from .protocol import sector_disproof
from .sector_family import SectorFamily

__all__ = ["rates_sprocedure"]

Progress = Callable[[SearchStep], None]


def rates_sprocedure(gs: GraphSet, hq: Fraction, sec: Sector, *, rtol: float = 1e-6,
                     max_solves: int = 40, progress: Progress | None = None,
                     method: str = "auto") -> DecayRateResult:
    """:func:`lmicons.max_decay_rate` for a sector with ``gamma1 < gamma2``.

    Three level searches on the S-procedure LMI (CT rate with consensus, DT factor, combined
    rate of one ``(P, multipliers)``), each candidate proved exactly. The mode-wise limits are
    the linear protocol's at the gains that bound them: ``rho_c <= gamma1 min Re(lambda)``
    (slowest CT gain) and ``kappa >= max_{gamma in {gamma1, gamma2}} max |1 - gamma h
    lambda|^2``.

    Returns
    -------
    DecayRateResult
        With ``sector`` set and :class:`~lmicons.proofs.sector.SectorCertificate`
        certificates.

    Examples
    --------
    >>> r = rates_sprocedure(GraphSet.example("path-3"), Fraction(3, 10), Sector("1/2", 1),
    ...                      rtol=1e-3)
    >>> r.verdict.name, r.certificate.check().valid, 0 < r.alpha <= r.alpha_limit
    ('CERTIFIED', True, True)
    """
    t0 = time.perf_counter()
    rtol = check_rtol(rtol)
    if isinstance(max_solves, bool) or not isinstance(max_solves, int) or max_solves < 1:
        raise ArgumentError(f"max_solves must be an integer >= 1, got {max_solves!r}")
    g1, g2 = sec.gamma1, sec.gamma2
    hf = float(hq)
    if method != "auto":
        raise ArgumentError(f"sector= with gamma1 < gamma2 bounds rates with the S-procedure "
                            f"only: method must be 'auto', got {method!r}")
    b1, b2 = analytic_bounds(gs, g1 * hq), analytic_bounds(gs, g2 * hq)
    rho_lim = float(g1) * b1.rho_c_limit
    kap_lim = max(b1.kappa_limit, b2.kappa_limit)
    th_lim = dt_exponent(kap_lim)
    a_lim = min(rho_lim, th_lim) if th_lim > -math.inf else None
    dis = sector_disproof(gs, sec, hq)
    if dis is not None:
        return DecayRateResult(Verdict.DISPROVED, hf, 0.0, 1.0, 0.0, rho_lim, kap_lim, a_lim,
                               None, None, None, 0, (), f"no consensus at h = {hq} for the "
                               f"sector {sec}: {dis}", time.perf_counter() - t0,
                               graph_set=gs.name, disproof=dis, sector=sec)
    forms = edge_forms(gs)
    problems: dict[bool, SectorProblem] = {}

    def problem(ct: bool) -> SectorProblem:
        if ct not in problems:
            problems[ct] = SectorProblem(forms, ct=ct, dt=True)
        return problems[ct]

    steps: list[SearchStep] = []
    orth = [ef.orthonormal() for ef in forms]

    def rates(c: Candidate) -> tuple[float, float]:
        lams, mus = c.data
        return own_rates(c.P, lams, mus, orth, sec, hf)

    def consensus(c: Candidate) -> bool:
        return own_h(c.P, c.data[1], orth, sec) > hf

    def own_rho(c: Candidate) -> float:
        return rates(c)[0] if consensus(c) else -math.inf

    def own_kap(c: Candidate) -> float:
        return dt_exponent(rates(c)[1])

    def own_alpha(c: Candidate) -> float:
        rho, kap = rates(c)
        return min(rho, dt_exponent(kap))

    def run(name: str, ct: bool, levels: Callable[[float], dict[str, float]],
            own: Callable[[Candidate], float], limit: float,
            exact: Callable[[Candidate, float, float], tuple[Fraction, Fraction]],
            level_of: Callable[[Fraction, Fraction], float]
            ) -> SectorCertificate | None:
        fam = SectorFamily(gs, sec, problem(ct), name, lambda th: {"h": hf, **levels(th)}, own,
                           lambda c, th, s: (hq, *exact(c, th, s)),
                           lambda h, rho, kap: level_of(rho, kap), limit)
        if not (limit > 0 and math.isfinite(limit)):
            return None
        eng = Engine(fam, rtol, max_solves, steps, progress)
        eng.run()
        return eng.certificate(gs)[0]

    kc = run("kappa", False, lambda th: {"kappa": math.exp(-2 * th)}, own_kap, th_lim,
             lambda c, th, s: (Fraction(0), kappa_up(math.exp(-2 * th), s)),
             lambda rho, kap: dt_exponent(float(kap)))
    rc = run("rho_c", True, lambda th: {"rho": th}, own_rho, rho_lim,
             lambda c, th, s: (max(Fraction(0), round_down(th * (1 - s))), Fraction(1)),
             lambda rho, kap: float(rho))

    def exact_alpha(c: Candidate, th: float, s: float) -> tuple[Fraction, Fraction]:
        rho, kap = rates(c)
        return max(Fraction(0), round_down(min(rho, th) * (1 - s))), kappa_up(
            max(kap, math.exp(-2 * th)), s)

    ac = run("alpha", True, lambda th: {"rho": th, "kappa": math.exp(-2 * th)}, own_alpha,
             a_lim if a_lim is not None else rho_lim, exact_alpha,
             lambda rho, kap: min(float(rho), dt_exponent(float(kap))))
    if ac is not None and (rc is None or ac.rho_c > rc.rho_c):
        rc = ac
    if ac is not None and (kc is None or ac.kappa < kc.kappa):
        kc = ac
    total = sum(p.solves for p in problems.values())
    seconds = time.perf_counter() - t0
    rho = float_below(rc.rho_c) if rc else 0.0
    kap = float_above(kc.kappa) if kc else 1.0
    alpha = ac.alpha if ac else 0.0
    if ac is None:
        return DecayRateResult(Verdict.INCONCLUSIVE, hf, rho, kap, 0.0, rho_lim, kap_lim, a_lim,
                               None, rc, kc, total, tuple(steps), "no S-procedure certificate "
                               "of a combined rate at this h", seconds, graph_set=gs.name,
                               sector=sec)
    reason = (f"every rate proved exactly for every f in the sector {sec}; the mode-wise "
              f"limits are those of the linear couplings gamma1 z (CT) and gamma1 z, gamma2 z "
              f"(DT), which are in the class")
    short = [name for name, got, lim in (("rho_c", rho, rho_lim), ("alpha", alpha, a_lim or 0.0))
             if lim > 0 and got < lim * (1 - rtol)]
    if kc is not None and dt_exponent(kap) < th_lim * (1 - rtol):
        short.append("kappa")
    if short:
        reason += (f"; {', '.join(short)} stayed more than rtol = {rtol:g} from the limit (the "
                   "S-procedure with a common quadratic V is only sufficient)")
    return DecayRateResult(Verdict.CERTIFIED, hf, rho, kap, alpha, rho_lim, kap_lim, a_lim, ac,
                           rc, kc, total, tuple(steps), reason, seconds, graph_set=gs.name,
                           sector=sec)
