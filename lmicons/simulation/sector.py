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
class a certificate speaks about. The result is a
:class:`lmicons.simulation.simulate.SimulationResult` (the same layout as the linear runs:
:func:`lmicons.plot_simulation` draws it), with ``V`` of a
:class:`~lmicons.proofs.sector.SectorCertificate` against the bound it proves.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ArgumentError
from ..model.graphs import GraphSet
from ..model.sector import Coupling, Sector, as_sector
from ..proofs.exact import fraction_str, to_level
from ..proofs.sector import SectorCertificate
from .schedule import Schedule, _positive
from .trajectory import (
    MAX_SAMPLES,
    SimulationResult,
    _ct_count,
    _initial_state,
    certificate_fits,
    run_schedule,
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
        ``"upper"``; see :data:`lmicons.model.sector.COUPLINGS`), a
        :class:`~lmicons.model.sector.Coupling`, or a vectorized callable ``f(z)``; None means
        ``"tanh"``.
    sector : Sector, pair, "G1,G2" or None
        Needed unless ``coupling`` is a :class:`~lmicons.model.sector.Coupling` (whose sector is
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
    hf = float(hq)

    def field(s: int) -> Callable[[np.ndarray], np.ndarray]:
        i, j, a = arcs[s]

        def u(z: np.ndarray) -> np.ndarray:
            out = np.zeros(n)
            np.add.at(out, i, a * fc(z[j] - z[i]))
            return out
        return u

    fields = [field(s) for s in range(gs.m)]
    def ct_segment(k: int, s: int, z: np.ndarray, tau: float, grid: np.ndarray) -> np.ndarray:
        scale = max(float(np.max(np.abs(z))), 1e-300)
        sol = solve_ivp(lambda _t, y, u=fields[s]: u(y), (0.0, tau), z, method="DOP853",
                        t_eval=grid, rtol=RTOL, atol=ATOL * scale)
        if sol.status != 0 or sol.y.shape[1] != len(grid):
            raise ArgumentError(f"schedule[{k}]: the ODE solver failed on this CT segment "
                                f"({sol.message})")
        return sol.y.T

    return run_schedule(gs, hq, schedule, x, spu, d_dt, ct_segment,
                        lambda s, z: z + hf * fields[s](z),
                        certificate if cert is not None else None,
                        coupling=f.formula or f.name, sector=sec)
