"""Trajectories of the paper's nonlinear protocol along a schedule.

The protocol (paper, Corollary 1) with a coupling ``f``:

* CT mode ``s``: ``x_i' = sum_j a_ij f(x_j - x_i)``, integrated by
  :func:`scipy.integrate.solve_ivp` (DOP853, ``rtol = 1e-10``, ``atol = 1e-12`` times the
  disagreement at the segment's start, so the relative accuracy is kept as the agents
  converge);
* DT mode ``s``: one step ``x_i+ = x_i + h sum_j a_ij f(x_j - x_i)``, exactly as the protocol
  says (in floating point).

The sum runs over the arcs ``j -> i`` of the graph; no property of ``f`` is assumed, but every
value of ``f`` used is checked against the sector (``gamma1 z <= f(z) <= gamma2 z`` for
``z > 0``, mirrored for ``z < 0``) and against oddness, so a run never silently leaves the
class a certificate speaks about. The result is a :class:`lmicons.simulate.SimulationResult`
(the same layout as the linear runs: :func:`lmicons.plot_simulation` draws it), with ``V`` of a
:class:`~lmicons.sector_certificate.SectorCertificate` against the bound it proves.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from .errors import ArgumentError
from .exact import fraction_str, to_level
from .graphs import GraphSet
from .schedule import Schedule, _positive
from .sector import Coupling, Sector, as_sector
from .sector_certificate import SectorCertificate
from .simulate import (
    MAX_SAMPLES,
    SimulationResult,
    _ct_count,
    _ct_grid,
    _frozen,
    _initial_state,
    certificate_fits,
    decay_curves,
)

__all__ = ["simulate_coupled", "resolve_coupling", "RTOL", "ATOL"]

#: solve_ivp tolerances: relative, and absolute per unit of the segment's initial disagreement.
RTOL, ATOL = 1e-10, 1e-12

# slack of the sector / oddness checks of the coupling's values (floating point)
_SECTOR_SLACK = 1e-9


def resolve_coupling(coupling: Any, sector: object | None) -> tuple[Coupling, Sector]:
    """The coupling and the sector of a run.

    Parameters
    ----------
    coupling : str, Coupling, callable or None
        A built-in name (``"tanh"``, ``"sat"``, ``"rational"``, ``"wavy"``, ``"lower"``,
        ``"upper"``; see :data:`lmicons.sector.COUPLINGS`), a :class:`~lmicons.sector.Coupling`,
        or a vectorized callable ``f(z)``; None means ``"tanh"``.
    sector : Sector, pair, "G1,G2" or None
        Needed unless ``coupling`` is a :class:`~lmicons.sector.Coupling` (whose sector is
        then used).

    Raises
    ------
    ArgumentError
        No sector, an unknown name, or something that is not callable.

    Examples
    --------
    >>> f, s = resolve_coupling("sat", "0.5,1")
    >>> f.name, str(s)
    ('sat', '[1/2, 1]')
    """
    if isinstance(coupling, Coupling) and sector is None:
        return coupling, coupling.sector
    if sector is None:
        raise ArgumentError("a coupling needs sector=(gamma1, gamma2): the class its values are "
                            "checked against")
    sec = as_sector(sector)
    if coupling is None:
        coupling = "tanh"
    if isinstance(coupling, str):
        return sec.coupling(coupling), sec
    if isinstance(coupling, Coupling):
        return coupling, sec
    if not callable(coupling):
        raise ArgumentError(f"coupling must be a built-in name, a Coupling or a callable, got "
                            f"{type(coupling).__name__}")
    name = getattr(coupling, "__name__", "f")
    return Coupling(name, sec, coupling, f"{name}(z)"), sec


def _checked(f: Coupling, sec: Sector) -> Callable[[np.ndarray], np.ndarray]:
    """``f`` with every value checked: finite, odd, in the sector (with a relative slack)."""
    g1, g2 = float(sec.gamma1), float(sec.gamma2)

    def call(z: np.ndarray) -> np.ndarray:
        v = np.asarray(f(z), dtype=float)
        if v.shape != z.shape:
            raise ArgumentError(f"coupling {f.name!r}: returned shape {v.shape} for input "
                                f"shape {z.shape} (it must act elementwise)")
        m = np.asarray(f(-z), dtype=float)
        a = np.abs(z)
        tol = _SECTOR_SLACK * (g2 * a + np.abs(v)) + 1e-300
        s = np.sign(z)
        lo, hi = g1 * a, g2 * a
        bad = ~np.isfinite(v) | (s * v < lo - tol) | (s * v > hi + tol) | (np.abs(v + m) > tol)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ArgumentError(
                f"coupling {f.name!r} leaves the class at z = {z.flat[i]:.17g}: f(z) = "
                f"{v.flat[i]:.17g}, f(-z) = {m.flat[i]:.17g}; it must be odd with "
                f"{fraction_str(sec.gamma1)} z <= f(z) <= {fraction_str(sec.gamma2)} z for z > 0")
        return v
    return call


def _sector_certificate_data(cert: Any, gs: GraphSet, h: Fraction, sec: Sector
                             ) -> tuple[np.ndarray, float, float]:
    if not isinstance(cert, SectorCertificate):
        raise ArgumentError(f"a run with a coupling needs a SectorCertificate (from certify / "
                            f"max_decay_rate with sector=), got {type(cert).__name__}")
    if not cert.sector.contains(sec):
        raise ArgumentError(f"the certificate is for the sector {cert.sector}, which does not "
                            f"contain the run's sector {sec}")
    certificate_fits(cert, gs, h)
    return cert, float(cert.rho_c), float(cert.kappa)


def simulate_coupled(
    gs: GraphSet,
    h: object,
    schedule: Schedule | Sequence[Any],
    x0: Sequence[float] | np.ndarray | None = None,
    *,
    coupling: Any = None,
    sector: object | None = None,
    samples_per_unit: float = 50,
    dt_duration: float = 1.0,
    certificate: SectorCertificate | None = None,
    check_certificate: bool = True,
) -> SimulationResult:
    """Run the nonlinear protocol along a schedule (see the module docstring).

    Parameters
    ----------
    gs : GraphSet
    h : rational-like
        Sampling period of the DT modes (``> 0``).
    schedule : Schedule or sequence
    x0 : array-like, optional
        Default ``1, 2, ..., n``.
    coupling, sector
        See :func:`resolve_coupling`.
    samples_per_unit, dt_duration
        As in :func:`lmicons.simulate`.
    certificate : SectorCertificate, optional
        For ``gs``, a sector containing the run's, and ``h`` (or a plain consensus
        certificate at some ``h' >= h``): ``V`` and ``V_bound`` are computed.
    check_certificate : bool
        Re-prove it exactly first (default).

    Returns
    -------
    SimulationResult
        With ``coupling`` (the formula) and ``sector`` set.

    Raises
    ------
    ArgumentError
        As :func:`lmicons.simulate`, and a coupling value outside the sector or not odd.

    Examples
    --------
    >>> import lmicons
    >>> gs = lmicons.GraphSet.example("path-3")
    >>> r = simulate_coupled(gs, "0.6", [("DT", "P3"), ("CT", "P3", 1)], [0, 1, 3],
    ...                      coupling="tanh", sector="0.5,1")
    >>> r.coupling, [round(v, 12) for v in r.segment_states[:, 1].tolist()]   # one DT step
    ('1/2 z + 1/2 tanh(z)', [0.528478246787, 1.360730027236, 2.110791725977])
    """
    if not isinstance(gs, GraphSet):
        raise ArgumentError(f"gs must be a GraphSet, got {type(gs).__name__}")
    hq = to_level(h, "h")
    f, sec = resolve_coupling(coupling, sector)
    if not isinstance(schedule, Schedule):
        schedule = Schedule.from_list(schedule)
    schedule.validate(gs)
    spu = _positive(samples_per_unit, "samples_per_unit")
    d_dt = _positive(dt_duration, "dt_duration")
    x = _initial_state(gs, x0)
    cert = None if certificate is None else _sector_certificate_data(certificate, gs, hq, sec)
    if certificate is not None and check_certificate:
        chk = certificate.check()
        if not chk.valid:
            raise ArgumentError(f"the certificate does not pass the exact check: {chk.reason}")
    total = 1 + sum(_ct_count(float(s.duration), spu) if s.kind == "CT" else 2 for s in schedule)
    if total > MAX_SAMPLES:
        raise ArgumentError(f"the run would take {total} samples (> {MAX_SAMPLES}): lower "
                            "samples_per_unit")
    n = gs.n
    fc = _checked(f, sec)
    arcs = []
    for A in gs.adjacency_arrays:
        i, j = np.nonzero(A)
        arcs.append((i, j, A[i, j]))
    index = {g: s for s, g in enumerate(gs.graph_names)}
    hf = float(hq)

    def field(s: int) -> Callable[[np.ndarray], np.ndarray]:
        i, j, a = arcs[s]

        def u(z: np.ndarray) -> np.ndarray:
            out = np.zeros(n)
            np.add.at(out, i, a * fc(z[j] - z[i]))
            return out
        return u

    fields = [field(s) for s in range(gs.m)]
    c = float(x[-1])
    z = x - c
    z_samples: list[np.ndarray] = [z[None, :]]
    c_samples: list[np.ndarray] = [np.array([c])]
    times: list[np.ndarray] = [np.zeros(1)]
    modes: list[np.ndarray] = [np.zeros(1, dtype=int)]
    tcs: list[np.ndarray] = [np.zeros(1)]
    tds: list[np.ndarray] = [np.zeros(1, dtype=int)]
    seg_times, seg_z, seg_c = [0.0], [z.copy()], [c]
    t_c_exact = Fraction(0)
    t_d = 0
    for k, seg in enumerate(schedule):
        z_prev, c_prev = z, c
        shift = float(z[-1])
        c += shift
        z = z - shift
        t0 = float(t_c_exact) + t_d * d_dt
        u = fields[index[seg.graph]]
        if seg.kind == "CT":
            tau = float(seg.duration)
            grid = _ct_grid(tau, spu)
            scale = max(float(np.max(np.abs(z))), 1e-300)
            sol = solve_ivp(lambda _t, y, u=u: u(y), (0.0, tau), z, method="DOP853",
                            t_eval=grid, rtol=RTOL, atol=ATOL * scale)
            if sol.status != 0 or sol.y.shape[1] != len(grid):
                raise ArgumentError(f"schedule[{k}]: the ODE solver failed on this CT segment "
                                    f"({sol.message})")
            Z = sol.y.T
            z_samples.append(Z)
            c_samples.append(np.full(len(grid), c))
            times.append(t0 + grid)
            tcs.append(float(t_c_exact) + grid)
            tds.append(np.full(len(grid), t_d))
            t_c_exact += seg.duration
            tcs[-1][-1] = float(t_c_exact)
            times[-1][-1] = float(t_c_exact) + t_d * d_dt
            modes.append(np.full(len(grid), k))
            z = Z[-1].copy()
        else:
            z_end = z + hf * u(z)
            t1 = float(t_c_exact) + (t_d + 1) * d_dt
            z_samples.append(np.stack([z_prev, z_end]))     # held, then new
            c_samples.append(np.array([c_prev, c]))
            times.append(np.array([t1, t1]))
            tcs.append(np.full(2, float(t_c_exact)))
            tds.append(np.array([t_d, t_d + 1]))
            modes.append(np.full(2, k))
            t_d += 1
            z = z_end
        seg_times.append(float(t_c_exact) + t_d * d_dt)
        seg_z.append(z.copy())
        seg_c.append(c)
    Zs = np.concatenate(z_samples, axis=0)
    Cs = np.concatenate(c_samples)
    states = (Zs + Cs[:, None]).T
    dis = np.linalg.norm(Zs - Zs.mean(axis=1, keepdims=True), axis=1)
    t_c_arr, t_d_arr = np.concatenate(tcs), np.concatenate(tds)
    V = V_bound = None
    rho_c = kappa = None
    if cert is not None:
        V, V_bound = decay_curves(certificate, Zs, t_c_arr, t_d_arr)
        rho_c, kappa = certificate.rho_c, certificate.kappa
    seg_states = (np.array(seg_z) + np.array(seg_c)[:, None]).T
    return SimulationResult(
        times=_frozen(np.concatenate(times)), states=_frozen(states),
        modes=_frozen(np.concatenate(modes)), segment_times=_frozen(np.array(seg_times)),
        segment_states=_frozen(seg_states), disagreement=_frozen(dis),
        ct_time=_frozen(t_c_arr), dt_steps=_frozen(t_d_arr), schedule=schedule,
        graph_set=gs.name, h=hq, nodes=gs.nodes, graph_names=gs.graph_names,
        dt_duration=d_dt, V=V, V_bound=V_bound, rho_c=rho_c, kappa=kappa,
        coupling=f.formula or f.name, sector=sec)
