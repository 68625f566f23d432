"""Trajectories of the switched system, computed exactly at every switching instant.

The system of docs/DESIGN.md section 1 switches between

* CT mode ``s``: ``dx/dt = -L_s x`` for any duration ``tau > 0`` (``x(t + tau) =
  expm(-L_s tau) x(t)``, :func:`scipy.linalg.expm`), and
* DT mode ``s``: one step ``x+ = (I - h L_s) x``.

A :class:`Schedule` is a finite switching signal: a sequence of :class:`Segment` objects, each a
CT mode with its duration (an exact :class:`fractions.Fraction`) or one DT step. Build one from
a list (:meth:`Schedule.from_list`), a repeated pattern (:meth:`Schedule.periodic`), a seeded
random draw (:meth:`Schedule.random`) or a JSON file (:meth:`Schedule.load`).

:func:`simulate` runs a schedule from an initial state and returns a :class:`SimulationResult`:

* **Time.** ``t = t_c + t_d``: elapsed CT time plus the DT steps, each DT step taking
  ``dt_duration`` time units (default 1, the paper's convention ``x(t + 1) = (I - h L) x(t)``).
* **Samples.** The state at every segment boundary is computed segment by segment (one matrix
  exponential or one DT map per segment: no error from the dense grid accumulates). Inside a CT
  segment of duration ``tau`` there are ``k = max(2, ceil(samples_per_unit * tau))`` further
  samples at ``t_j = j tau / k``, by repeated application of ``expm(-L tau / k)``; the last
  one is the segment's end, ``expm(-L tau) x_start``. A DT step is drawn as a
  jump at the end of its interval: two samples share the time ``t + dt_duration``, the old
  state (held over the step) and then the new one. So ``times`` is non-decreasing, with each
  DT step's time repeated.
* **Accuracy.** Both maps fix ``1`` (``L 1 = 0``), so the code propagates ``z = x - c 1``,
  re-centred with ``z_n = 0`` at every segment start, and adds ``c`` back only for
  ``states``. The disagreement and ``V`` are computed from ``z``, so they keep their relative
  accuracy as they decay (no cancellation against the consensus value).
* **Certified bound.** With a :class:`~lmicons.Certificate` ``(P, rho_c, kappa)`` the result
  holds ``V = y^T P y`` (``y_i = x_i - x_n``, the certificate's rational basis) at every
  sample and the bound ``V(0) exp(-2 rho_c t_c) kappa^{t_d}`` that the certificate proves
  along every switching signal. A certificate at a larger ``h`` is accepted only when it is
  a plain consensus certificate (``rho_c = 0``, ``kappa = 1``), which also proves every
  smaller ``h``.

Examples
--------
>>> import lmicons
>>> from lmicons.simulation.simulate import Schedule, simulate
>>> gs = lmicons.GraphSet.example("path-3")
>>> sched = Schedule.from_list([("CT", "P3", "1/2"), ("DT", "P3"), ("DT", "P3")])
>>> r = simulate(gs, "0.6", sched, [1, 2, 3])
>>> r.segment_times.tolist()
[0.0, 0.5, 1.5, 2.5]
>>> [round(float(v), 12) for v in r.states.mean(axis=0)[[0, -1]]]  # undirected: mean kept
[2.0, 2.0]
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..errors import ArgumentError
from ..model.dwell import as_dwell, schedule_dwell_violation
from ..model.graphs import GraphSet
from ..model.network import with_model
from ..proofs.exact import to_level
from ..proofs.quadratic import Certificate
from .delayed import simulate_delayed
from .schedule import KINDS, Schedule, Segment, _positive
from .sector import simulate_coupled
from .trajectory import (
    MAX_SAMPLES,
    SimulationResult,
    _certificate_data,
    _ct_count,
    _initial_state,
    run_schedule,
)

__all__ = ["Segment", "Schedule", "SimulationResult", "simulate", "simulate_dwell", "KINDS",
           "MAX_SAMPLES"]


def simulate(
    gs: GraphSet,
    h: float | str | Fraction,
    schedule: Schedule | Sequence[Any],
    x0: Sequence[float] | np.ndarray | None = None,
    *,
    samples_per_unit: float = 50,
    dt_duration: float = 1.0,
    certificate: Certificate | None = None,
    check_certificate: bool = True,
    coupling: Any = None,
    sector: object = None,
    dwell: object = None,
    agent: object = None,
    delay: object = None,
) -> SimulationResult:
    """Run the switched system along a schedule.

    Parameters
    ----------
    gs : GraphSet
    h : float, str or Fraction
        Sampling period of the DT modes, read exactly (``"0.6"`` is 3/5), ``> 0``.
    schedule : Schedule or sequence
        The switching signal (plain data goes through :meth:`Schedule.from_list`).
    x0 : array-like, optional
        Initial state, ``n`` finite numbers in ``gs.nodes`` order. Default: the agents'
        indices ``1, 2, ..., n``.
    samples_per_unit : float
        Density of the grid inside CT segments: ``max(2, ceil(samples_per_unit * tau))``
        samples in a segment of duration ``tau``.
    dt_duration : float
        Time units per DT step (default 1: ``t = t_c + t_d``).
    certificate : Certificate, optional
        For ``gs`` at ``h`` (or, with ``rho_c = 0`` and ``kappa = 1``, at some ``h' >= h``):
        then ``V`` and the certified bound ``V_bound`` are computed at every sample.
    check_certificate : bool
        Re-prove the certificate exactly first (default): an invalid one is refused, so
        ``V_bound`` is always a proved bound. With False it is used as given (to test a
        claim against a run).
    coupling : str, Coupling or callable, optional
        Run the paper's nonlinear protocol ``u_i = sum_j a_ij f(x_j - x_i)`` with this
        coupling instead (a built-in name such as ``"tanh"``, see
        :data:`lmicons.model.sector.COUPLINGS`): :func:`lmicons.simulation.sector.simulate_coupled`,
        CT segments by ``scipy.integrate.solve_ivp`` (rtol 1e-10), DT steps as the protocol
        says; ``certificate`` is then a :class:`~lmicons.proofs.sector.SectorCertificate`.
    sector : Sector, pair or "G1,G2", optional
        The coupling's sector (its values are checked against it); alone it means
        ``coupling="tanh"``.
    dwell : Dwell, int or mapping, optional
        Check that the schedule respects these dwell times (an int ``schedule`` is then the
        seed of a random one that does): :func:`lmicons.counterexamples.dwell.simulate_dwell`.
    agent : Agent, str or mapping, optional
        Agents with dynamics (:class:`lmicons.Agent`): the state has ``n p`` entries,
        agent-major (``x0`` may also be an ``n x p`` array; default: first components
        ``1..n``, the others 0); CT segments ``x' = M_s x``, DT steps the Euler or ZOH map
        (a ZOH model has no CT mode: DT segments only). The agreement may move (the offset
        ``1 (x) c`` follows ``c' = A c``); ``disagreement`` and ``V`` see only ``x_i - x_j``.
    delay : Delay, str or mapping, optional
        A DT delay of ``d`` steps (``"d=2"``): DT segments only, each step the lifted map of
        the history; the initial history is constant, ``x(-j) = x0`` for ``j = 1..d`` (the
        result's ``history`` says so). ``V`` of a certificate of the lifted family is drawn on
        the history's disagreement.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ArgumentError
        Bad ``h``, ``samples_per_unit`` or ``dt_duration``; a schedule that is empty or does
        not fit ``gs`` (naming the index and the segment); a non-finite ``x0`` entry; a
        certificate for another graph set or another ``h``; more than :data:`MAX_SAMPLES`
        samples.
    DimensionError
        ``x0`` is not a vector of length ``n``.

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("path-3")
    >>> r = simulate(gs, "0.5", [("DT", "P3"), ("CT", "P3", 2)], [0, 0, 2])
    >>> r.segment_states[:, 1].tolist()          # (I - L/2) x0, exactly representable
    [0.0, 1.0, 1.0]
    >>> r.times[:3].tolist(), r.dt_steps[:3].tolist()   # the DT step: held, then the jump
    ([0.0, 1.0, 1.0], [0, 0, 1])
    >>> simulate(gs, "0.5", [("DT", "P3")], [1, 2])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.DimensionError: x0 has shape (2,); graph set 'path-3' has 3 agents ...

    Notes
    -----
    CT segments use :func:`scipy.linalg.expm`: the state at a segment's end is
    ``expm(-L tau) x_start``; the grid samples inside are ``expm(-L tau / k)^j x_start``
    (two exponentials per segment: small-matrix ``expm`` is the cost of a run).
    DT steps apply ``I - h L`` in floating point. The dynamics fix ``1``, so the propagated
    vector is re-centred at every segment start (see the module docstring); the disagreement
    and ``V`` then keep their relative accuracy over long runs.
    """
    if isinstance(gs, GraphSet):
        gs = with_model(gs, agent, h=to_level(h, "h"), sector=sector or coupling, dwell=dwell,
                        delay=delay)
    if dwell is not None:
        return simulate_dwell(gs, h, schedule, x0, dwell=dwell, samples_per_unit=samples_per_unit,
                              dt_duration=dt_duration, certificate=certificate,
                              check_certificate=check_certificate)
    if coupling is not None or sector is not None:
        return simulate_coupled(gs, h, schedule, x0, coupling=coupling, sector=sector,
                                samples_per_unit=samples_per_unit, dt_duration=dt_duration,
                                certificate=certificate, check_certificate=check_certificate)
    if not isinstance(gs, GraphSet):
        raise ArgumentError(f"gs must be a GraphSet, got {type(gs).__name__}")
    hq = to_level(h, "h")
    if not isinstance(schedule, Schedule):
        schedule = Schedule.from_list(schedule)
    schedule.validate(gs)
    spu = _positive(samples_per_unit, "samples_per_unit")
    d_dt = _positive(dt_duration, "dt_duration")
    x = _initial_state(gs, x0)
    cert = None if certificate is None else _certificate_data(certificate, gs, hq)
    if certificate is not None and check_certificate:
        chk = certificate.check()
        if not chk.valid:
            raise ArgumentError(f"the certificate does not pass the exact check: {chk.reason}")

    total = 1 + sum(_ct_count(float(s.duration), spu) if s.kind == "CT" else 2
                    for s in schedule)
    if total > MAX_SAMPLES:
        raise ArgumentError(f"the run would take {total} samples (> {MAX_SAMPLES}): lower "
                            "samples_per_unit")

    if gs.lag:
        return simulate_delayed(gs, hq, schedule, x, d_dt,
                                certificate if cert is not None else None)
    if gs.agent is not None:
        return _simulate_agents(gs, hq, schedule, x, spu, d_dt,
                                certificate if cert is not None else None)
    n = gs.n
    Ls = gs.laplacians
    A_dt = [np.eye(n) - float(hq) * L for L in Ls]

    def ct_segment(k: int, s: int, z: np.ndarray, tau: float, grid: np.ndarray) -> np.ndarray:
        step = sla.expm(-(tau / len(grid)) * Ls[s])
        Z = np.empty((len(grid), n))
        w = z
        for j in range(len(grid) - 1):
            w = step @ w
            Z[j] = w
        Z[-1] = sla.expm(-tau * Ls[s]) @ z      # the segment's end: one exponential
        return Z

    return run_schedule(gs, hq, schedule, x, spu, d_dt, ct_segment,
                        lambda s, z: A_dt[s] @ z, certificate if cert is not None else None)


def _simulate_agents(gs: GraphSet, hq: Fraction, schedule: Schedule, x: np.ndarray, spu: float,
                     d_dt: float, certificate: Any) -> SimulationResult:
    """The maps of agents with dynamics for :func:`run_schedule`: CT ``expm(tau M_s)``, DT
    the Euler or ZOH map; the agreement's offset follows the agent alone."""
    ag = gs.agent
    if gs.pointwise and any(s.kind == "CT" for s in schedule):
        raise ArgumentError("a sampled-data (zoh) model has no CT mode: give DT segments only")
    hf = float(hq)
    Ms = [ag.full_generator(L) for L in gs.laplacians]
    A_dt = [ag.full_dt_map(L, hf) for L in gs.laplacians]
    Af = np.array([[float(v) for v in r] for r in ag.A])
    A_off = (sla.expm(hf * Af) if gs.pointwise else np.eye(ag.p) + hf * Af)

    def ct_segment(k: int, s: int, z: np.ndarray, tau: float, grid: np.ndarray) -> np.ndarray:
        step = sla.expm((tau / len(grid)) * Ms[s])
        Z = np.empty((len(grid), z.shape[0]))
        w = z
        for j in range(len(grid) - 1):
            w = step @ w
            Z[j] = w
        Z[-1] = sla.expm(tau * Ms[s]) @ z
        return Z

    def off_ct(c: np.ndarray, tau: float, grid: np.ndarray) -> np.ndarray:
        step = sla.expm((tau / len(grid)) * Af)
        C = np.empty((len(grid), c.shape[0]))
        w = c
        for j in range(len(grid) - 1):
            w = step @ w
            C[j] = w
        C[-1] = sla.expm(tau * Af) @ c
        return C

    return run_schedule(gs, hq, schedule, x, spu, d_dt, ct_segment,
                        lambda s, z: A_dt[s] @ z, certificate,
                        offset=(off_ct, lambda c: A_off @ c))


def simulate_dwell(gs: GraphSet, h: object, schedule: Any, x0: Any = None, *,
                   dwell: Any, **options: Any) -> Any:
    """:func:`lmicons.simulate` along a schedule that respects the dwell times.

    ``schedule`` is checked (every run but the last must respect the model); an integer is a
    seed: a random dwell-respecting schedule (:meth:`lmicons.Schedule.random` with DT draws
    of ``K .. 2K`` steps and CT durations ``>= tau``, consecutive draws of one mode merged).

    Raises
    ------
    ArgumentError
        A schedule that breaks the dwell times (naming the run).

    Examples
    --------
    >>> gs = GraphSet.example("directed-switching-pair")
    >>> r = simulate_dwell(gs, "0.79", 3, dwell=2)
    >>> bool(r.disagreement[-1] < r.disagreement[0])
    True
    """
    d = as_dwell(dwell)
    if isinstance(schedule, int) and not isinstance(schedule, bool):
        base = Schedule.random(gs, schedule, segments=options.pop("segments", 30),
                               p_dt=options.pop("p_dt", 0.5 if d.ct else 1.0),
                               max_dt_steps=2 * d.K,
                               dwell=(float(max(d.tau, Fraction(1, 20))),
                                      float(max(d.tau, Fraction(1, 20))) + 1.0))
        steps = list(base)     # stretch every DT run to K steps, every CT run to tau
        out: list[Any] = []
        i = 0
        while i < len(steps):
            j = i
            while j < len(steps) and (steps[j].kind, steps[j].graph) == (steps[i].kind,
                                                                       steps[i].graph):
                j += 1
            run = steps[i:j]
            if run[0].kind == "DT":
                out.extend([run[0]] * max(len(run), d.K))
            else:
                tot = sum((s.duration for s in run), Fraction(0))
                out.append(Segment("CT", run[0].graph, max(tot, d.tau)))
            i = j
        schedule = Schedule(tuple(out), description=base.description +
                            f"; stretched to the dwell times ({d})")
    sched = schedule if isinstance(schedule, Schedule) else Schedule.from_list(schedule)
    sched.validate(gs)
    steps_t = [("DT", s.graph) if s.kind == "DT" else ("CT", s.graph, s.duration)
               for s in sched]
    why = schedule_dwell_violation(steps_t, d)
    if why:
        raise ArgumentError(f"the schedule breaks the dwell times ({d}): {why}")
    return simulate(gs, h, sched, x0, **options)
