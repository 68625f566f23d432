"""The shared core of every simulation: the sampled trajectory and its bookkeeping.

:class:`SimulationResult` (the sampled trajectory and, with a certificate, ``V`` against the
certified bound) and :func:`run_schedule`, the loop every protocol shares: the linear one
(:func:`lmicons.simulate`), the sector-coupled one (:mod:`lmicons.simulation.sector`) and runs
with dwell times. The modules that pick the mode maps import this one; it imports none of them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import ArgumentError, DimensionError
from ..model.graphs import GraphSet
from ..proofs.exact import fraction_str
from ..proofs.polynomial import PolynomialCertificate
from ..proofs.polytope import PolytopeRates
from ..proofs.quadratic import Certificate
from .schedule import Schedule

__all__ = ["SimulationResult", "run_schedule", "certificate_fits", "decay_curves",
           "MAX_SAMPLES", "BOUND_RTOL", "GAUGE_RTOL"]

#: Largest number of time samples :func:`lmicons.simulate` will produce (lower
#: ``samples_per_unit``).
MAX_SAMPLES = 2_000_000

#: Relative slack allowed by :attr:`SimulationResult.bound_respected` (floating point).
BOUND_RTOL = 1e-9
#: the slack where V is a polytope norm from an LP/SOCP solve (its feasibility tolerance)
GAUGE_RTOL = 1e-6

# ---------------------------------------------------------------------------- results
def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Outcome of :func:`simulate`: the sampled trajectory and, with a certificate, ``V``.

    Attributes
    ----------
    times : numpy.ndarray
        Sample times ``t = t_c + t_d`` (non-decreasing; a DT step's end time appears twice,
        with the held and the new state).
    states : numpy.ndarray
        ``n x len(times)``: row ``i`` is agent ``nodes[i]``. For agents with ``p`` states,
        ``n p`` rows, agent-major (row ``i p + j`` is component ``j`` of agent ``i``; see
        :meth:`component`).
    modes : numpy.ndarray
        Per sample, the index (into ``schedule``) of the active segment (``0`` at ``t = 0``).
    segment_times : numpy.ndarray
        Start time of each segment, then the final time (``len(schedule) + 1`` values).
    segment_states : numpy.ndarray
        ``n x (len(schedule) + 1)``: the state at each segment boundary, computed segment by
        segment (one ``expm`` or one DT map each), independent of the dense grid.
    disagreement : numpy.ndarray
        ``||x - 1 (x) mean_i(x_i)||_2`` at each sample.
    ct_time, dt_steps : numpy.ndarray
        Elapsed CT time and DT steps at each sample.
    schedule : Schedule
    graph_set : str
        The graph set's name.
    h : Fraction
    nodes, graph_names : tuple of str
        Agent labels and graph names of the set (for plots).
    dt_duration : float
        Time units per DT step.
    V, V_bound : numpy.ndarray or None
        With a certificate: ``V = y^T P y`` (``y_i = x_i - x_n``) and the certified bound
        ``V(0) exp(-2 rho_c t_c) kappa^{t_d}`` at each sample.
    rho_c, kappa : Fraction or None
        The certificate's rates.
    coupling : str or None
        For a run of the nonlinear protocol (:mod:`lmicons.simulation.sector`): the coupling
        ``f`` (its formula); None for the linear protocol.
    sector : Sector or None
        The sector the coupling's values were checked against.
    bound_rtol : float
        The relative slack of :attr:`bound_respected`: :data:`BOUND_RTOL` (rounding) where
        ``V`` is a closed form, :data:`GAUGE_RTOL` where it is a polytope norm solved in
        floating point (LP/SOCP tolerances).

    Examples
    --------
    >>> import lmicons
    >>> from lmicons.simulation.simulate import Schedule, simulate
    >>> gs = lmicons.GraphSet.example("path-3")
    >>> cert = lmicons.certify(gs, "0.6", kappa="0.65").certificate
    >>> r = simulate(gs, "0.6", Schedule.random(gs, 1, segments=8), certificate=cert)
    >>> r.bound_respected, r.states.shape[1] == len(r.times)
    (True, True)
    """

    times: np.ndarray
    states: np.ndarray
    modes: np.ndarray
    segment_times: np.ndarray
    segment_states: np.ndarray
    disagreement: np.ndarray
    ct_time: np.ndarray
    dt_steps: np.ndarray
    schedule: Schedule
    graph_set: str
    h: Fraction
    nodes: tuple[str, ...] = ()
    graph_names: tuple[str, ...] = ()
    dt_duration: float = 1.0
    V: np.ndarray | None = None
    V_bound: np.ndarray | None = None
    rho_c: Fraction | None = None
    kappa: Fraction | None = None
    coupling: str | None = None
    sector: Any = None
    p: int = 1
    model: str = "single integrator"
    bound_rtol: float = BOUND_RTOL

    def component(self, j: int) -> np.ndarray:
        """Component ``j`` of every agent's state, ``n x len(times)`` (for agents with
        ``p`` states; ``j = 0`` is the whole state of single integrators).

        Examples
        --------
        >>> import lmicons
        >>> gs = lmicons.GraphSet.example("path-3")
        >>> r = lmicons.simulate(gs, "0.5", [("DT", "P3")], [[0, 0], [0, 0], [4, 0]],
        ...                      agent="double-integrator:kp=1,kv=1")
        >>> r.component(1)[:, -1].tolist()          # velocities after one Euler step
        [0.0, 2.0, -2.0]
        """
        if not 0 <= j < self.p:
            raise ArgumentError(f"component {j} out of range: the agents have {self.p} "
                                "state(s)")
        return self.states[j::self.p]

    @property
    def final_time(self) -> float:
        """End time ``t_c + t_d`` of the run."""
        return float(self.segment_times[-1])

    @property
    def bound_ratio(self) -> float | None:
        """``max_t V(t) / V_bound(t)`` (``0/0`` counts as 0); None without a certificate."""
        if self.V is None or self.V_bound is None:
            return None
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(self.V == 0, 0.0, self.V / self.V_bound)
        return float(np.max(r))

    @property
    def bound_respected(self) -> bool | None:
        """``V <= V_bound (1 + bound_rtol)`` at every sample; None without a certificate."""
        ratio = self.bound_ratio
        return None if ratio is None else ratio <= 1 + self.bound_rtol

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (arrays as lists, ``h`` and rates as exact strings).

        Examples
        --------
        >>> import lmicons
        >>> gs = lmicons.GraphSet.example("path-3")
        >>> d = lmicons.simulate(gs, "0.5", [("DT", "P3")], [0, 0, 4]).to_dict()
        >>> d["h"], d["segment_states"], d["V"]
        ('1/2', [[0.0, 0.0], [0.0, 2.0], [4.0, 2.0]], None)
        """
        def lst(a: np.ndarray | None) -> Any:
            return None if a is None else a.tolist()

        def q(x: Fraction | None) -> str | None:
            return None if x is None else fraction_str(x)

        return {
            "graph_set": self.graph_set, "nodes": list(self.nodes),
            "graph_names": list(self.graph_names), "h": fraction_str(self.h),
            "dt_duration": self.dt_duration, "schedule": self.schedule.to_dict()["schedule"],
            "times": lst(self.times), "states": lst(self.states), "modes": lst(self.modes),
            "segment_times": lst(self.segment_times),
            "segment_states": lst(self.segment_states),
            "disagreement": lst(self.disagreement), "ct_time": lst(self.ct_time),
            "dt_steps": lst(self.dt_steps), "V": lst(self.V), "V_bound": lst(self.V_bound),
            "rho_c": q(self.rho_c), "kappa": q(self.kappa),
            "bound_respected": self.bound_respected,
            "coupling": self.coupling,
            "sector": None if self.sector is None else self.sector.to_dict(),
            "p": self.p, "model": self.model,
        }

    def __str__(self) -> str:
        s = self.schedule
        n_ct = sum(1 for seg in s if seg.kind == "CT")
        lines = [f"Simulation of {self.graph_set!r} at h = {fraction_str(self.h)}: "
                 f"{len(s)} segment(s) ({n_ct} CT, t_c = {float(s.ct_time):.6g}; "
                 f"{s.dt_steps} DT step(s)), {len(self.times)} samples",
                 f"  final time {self.final_time:.6g}, disagreement "
                 f"{self.disagreement[0]:.4g} -> {self.disagreement[-1]:.4g}"]
        if self.coupling is not None:
            lines.insert(1, f"  nonlinear protocol: f(z) = {self.coupling} (sector {self.sector})")
        if self.V is not None:
            ok = "respected" if self.bound_respected else "VIOLATED"
            lines.append(f"  certified bound V(0) exp(-2 rho_c t_c) kappa^t_d (rho_c = "
                         f"{fraction_str(self.rho_c)}, kappa = {fraction_str(self.kappa)}): "
                         f"{ok} (max V / bound = {self.bound_ratio:.6g})")
        return "\n".join(lines)


# ---------------------------------------------------------------------------- simulation
def _initial_state(gs: GraphSet, x0: Any) -> np.ndarray:
    p = gs.p
    if x0 is None:
        if p == 1:
            return np.arange(1, gs.n + 1, dtype=float)
        x = np.zeros((gs.n, p))           # agents: first components 1..n, the others 0
        x[:, 0] = np.arange(1, gs.n + 1)
        return x.ravel()
    try:
        x = np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"x0 must be a vector of {gs.n * p} numbers, got {x0!r}") from None
    if p > 1:
        if x.shape == (gs.n, p):
            x = x.ravel()
        if x.ndim != 1 or x.shape[0] != gs.n * p:
            raise DimensionError(f"x0 has shape {x.shape}; graph set {gs.name!r} has {gs.n} "
                                 f"agents with {p} states each: give {gs.n * p} values "
                                 f"(agent-major) or an {gs.n} x {p} array")
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            i = int(bad[0])
            raise ArgumentError(f"x0[{i}] (agent {gs.nodes[i // p]!r}, state {i % p}) is "
                                f"{x[i]}: the initial state must be finite")
        return x.copy()
    if x.ndim != 1 or x.shape[0] != gs.n:
        raise DimensionError(f"x0 has shape {x.shape}; graph set {gs.name!r} has {gs.n} agents "
                             f"({', '.join(gs.nodes)}): give {gs.n} values")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        i = int(bad[0])
        raise ArgumentError(f"x0[{i}] (agent {gs.nodes[i]!r}) is {x[i]}: the initial state "
                            "must be finite")
    return x.copy()


def _certificate_data(cert: Any, gs: GraphSet, h: Fraction) -> tuple[Any, float, float]:
    if not isinstance(cert, (Certificate, PolynomialCertificate, PolytopeRates)):
        raise ArgumentError(f"certificate must be an lmicons Certificate, "
                            f"PolynomialCertificate or a (complex) PolytopeCertificate, got "
                            f"{type(cert).__name__}")
    certificate_fits(cert, gs, h)
    return cert, float(cert.rho_c), float(cert.kappa)


def certificate_fits(cert: Any, gs: GraphSet, h: Fraction) -> None:
    """Raise unless ``cert`` is for this graph set and covers the run's ``h``.

    A quadratic certificate covers a smaller ``h`` with ``rho_c = 0`` and ``kappa = 1`` (its
    ``V`` still decreases there). A polynomial one proves consensus at a smaller ``h`` too, but
    by an extremal norm, not by its own ``V`` (which need not be convex): its bound is drawn
    at its own ``h`` only.

    Raises
    ------
    ArgumentError
        Other agents, graph names or weights; or another ``h`` that the certificate does not
        cover.
    """
    c = cert.graph_set
    for what, a, b in (("agents", c.nodes, gs.nodes), ("graph names", c.graph_names,
                                                        gs.graph_names),
                       ("weights", c.adjacency, gs.adjacency),
                       ("agents' model", c.agent, gs.agent)):
        if a != b:
            raise ArgumentError(f"the certificate is for graph set {c.name!r}, which differs "
                                f"from {gs.name!r} in its {what}")
    plain = cert.rho_c == 0 and cert.kappa == 1
    if getattr(cert, "d", 1) > 1 and cert.h != h:
        raise ArgumentError(
            f"the polynomial certificate is for h = {fraction_str(cert.h)}, the simulation runs "
            f"at h = {fraction_str(h)}: its V decreases at its own h (at a smaller h consensus "
            "is proved by an extremal norm, not by V)")
    if not (cert.h == h or (plain and cert.h >= h)):
        raise ArgumentError(
            f"the certificate is for h = {fraction_str(cert.h)}, the simulation runs at "
            f"h = {fraction_str(h)}: a certificate covers a smaller h only with rho_c = 0 and "
            "kappa = 1")


def decay_curves(cert: Any, Zs: np.ndarray, t_c: np.ndarray, t_d: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """``V`` of a certificate along sampled states and the bound it proves.

    ``V(t) <= V(0) exp(-2 d rho_c t_c) kappa^(d t_d)`` for a certificate of degree ``2 d``
    (``d = 1``: quadratic).

    Parameters
    ----------
    cert : Certificate, PolynomialCertificate or a (complex) polytope certificate
        A polytope certificate's ``V`` is ``||y||_V^2`` (:func:`polytope_norm`).
    Zs : numpy.ndarray
        States, one row per sample (any common offset: ``V`` sees ``x_i - x_n``).
    t_c, t_d : numpy.ndarray
        CT time and DT steps at each sample.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``V`` and its certified bound, both frozen.

    Examples
    --------
    >>> import lmicons
    >>> c = lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6", kappa="0.65").certificate
    >>> V, B = decay_curves(c, np.array([[1.0, 2.0, 3.0]]), np.zeros(1), np.zeros(1))
    >>> bool(V[0] == B[0] > 0)
    True
    """
    d = getattr(cert, "d", 1)
    if isinstance(cert, PolynomialCertificate):
        V = cert.V(Zs)
    else:
        p = cert.graph_set.p
        if p == 1:
            Y = Zs[:, :-1] - Zs[:, -1:]
        else:                     # agents: y = (E (x) I_p) x, agent-major
            X = Zs.reshape(Zs.shape[0], -1, p)
            Y = (X[:, :-1, :] - X[:, -1:, :]).reshape(Zs.shape[0], -1)
        if isinstance(cert, PolytopeRates):
            V = polytope_norm(cert, Y) ** 2
        else:
            P = np.array([[float(v) for v in row] for row in cert.P], dtype=float)
            V = np.einsum("ki,ij,kj->k", Y, P, Y)
    rho, kap = float(cert.rho_c), float(cert.kappa)
    bound = V[0] * np.exp(d * (-2.0 * rho * t_c + t_d * math.log(kap)))
    return _frozen(V), _frozen(bound)


def _bound_rtol(cert: Any) -> float:
    return GAUGE_RTOL if isinstance(cert, PolytopeRates) else BOUND_RTOL


def polytope_norm(cert: PolytopeRates, Y: np.ndarray) -> np.ndarray:
    """The polytope norm ``||y||_V`` of a (complex) polytope certificate at each row of ``Y``.

    ``||y||_V = min { sum_k |c_k| : sum_k c_k v_k = y }`` (the gauge of the absolutely convex
    hull of the vertices), solved per row by the engines the polytope search uses: the warm
    simplex of :class:`lmicons.solvers.polytope_lp.AbscoNorm` (real vertices) or the SOCPs of
    :class:`lmicons.solvers.polytope_socp.ComplexAbscoNorm` (vertices in ``Q[i]^N``). Floating
    point, for plotting ``V = ||y||_V^2`` against the certified bound: the claim itself is the
    certificate's exact check.

    Examples
    --------
    >>> import lmicons
    >>> c = lmicons.certify(lmicons.GraphSet.example("directed-switching-pair"), "0.79").certificate
    >>> v = np.array([[float(x) for x in c.vertices[0]]])
    >>> float(np.round(polytope_norm(c, 3 * v)[0], 9))    # a vertex has norm <= 1 (here 1)
    3.0
    """
    from ..solvers.polytope_lp import AbscoNorm  # noqa: PLC0415 - only with a polytope
    from ..solvers.polytope_socp import ComplexAbscoNorm  # noqa: PLC0415

    N = Y.shape[1]
    first = cert.vertices[0][0] if cert.vertices and cert.vertices[0] else None
    cplx = isinstance(first, tuple)
    eng = ComplexAbscoNorm(N) if cplx else AbscoNorm(N)
    for v in cert.vertices:
        eng.add(np.array([float(a) + 1j * float(b) for a, b in v]) if cplx
                else np.array([float(a) for a in v]))
    return np.array([eng.norm(y.astype(complex) if cplx else y).value for y in Y])


def _ct_count(tau: float, samples_per_unit: float) -> int:
    x = samples_per_unit * tau
    return max(2, math.ceil(x)) if math.isfinite(x) else MAX_SAMPLES + 1


def _ct_grid(tau: float, samples_per_unit: float) -> np.ndarray:
    return np.linspace(0.0, tau, _ct_count(tau, samples_per_unit) + 1)[1:]


def run_schedule(gs: GraphSet, hq: Fraction, schedule: Schedule, x: np.ndarray, spu: int,
                 d_dt: Fraction, ct_segment: Callable[..., np.ndarray],
                 dt_step: Callable[[int, np.ndarray], np.ndarray], certificate: Any = None,
                 offset: tuple[Callable[..., np.ndarray], Callable[..., np.ndarray]] | None = None,
                 **extra: Any) -> SimulationResult:
    """Run a validated schedule with the given mode maps; sample it; draw ``V`` (internal).

    The bookkeeping every protocol shares (the linear one here, the sector-coupled one in
    :mod:`lmicons.simulation.sector`): ``x = z + c 1`` re-centred at every segment start, the
    CT grid and the DT steps (held, then new), the times ``t = t_c + t_d d_dt``, the segment
    ends, and ``V`` against the certified bound.

    ``ct_segment(k, s, z, tau, grid)`` returns the states at the grid points of a CT segment
    of graph ``s`` (its last row the segment's end); ``dt_step(s, z)`` the state after a DT
    step of graph ``s``. For agents with ``p`` states the offset is ``1 (x) c`` with
    ``c in R^p``, which moves by the agent's own dynamics: ``offset = (ct, dt)`` with
    ``ct(c, grid)`` the offsets at the grid times of a CT segment (last row its end) and
    ``dt(c)`` the offset after a DT step (the single integrator's offset is constant).
    """
    index = {g: s for s, g in enumerate(gs.graph_names)}
    p = gs.p
    if p > 1:
        return _run_agents(gs, hq, schedule, x, spu, d_dt, ct_segment, dt_step, certificate,
                           offset, index, **extra)
    c = float(x[-1])            # offset: x = z + c 1
    z = x - c
    z_samples: list[np.ndarray] = [z[None, :]]
    c_samples: list[np.ndarray] = [np.array([c])]
    times: list[np.ndarray] = [np.zeros(1)]
    modes: list[np.ndarray] = [np.zeros(1, dtype=int)]
    tcs: list[np.ndarray] = [np.zeros(1)]
    tds: list[np.ndarray] = [np.zeros(1, dtype=int)]
    seg_times = [0.0]
    seg_z = [z.copy()]
    seg_c = [c]
    t_c_exact = Fraction(0)
    t_d = 0
    for k, seg in enumerate(schedule):
        z_prev, c_prev = z, c
        shift = float(z[-1])     # re-centre: z_n = 0 at the start of every segment
        c += shift
        z = z - shift
        t0 = float(t_c_exact) + t_d * d_dt
        s = index[seg.graph]
        if seg.kind == "CT":
            grid = _ct_grid(float(seg.duration), spu)
            Z = ct_segment(k, s, z, float(seg.duration), grid)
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
            z_end = dt_step(s, z)
            t1 = float(t_c_exact) + (t_d + 1) * d_dt
            z_samples.append(np.stack([z_prev, z_end]))     # held (as sampled), then new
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

    Zs = np.concatenate(z_samples, axis=0)               # samples x n
    Cs = np.concatenate(c_samples)
    states = (Zs + Cs[:, None]).T
    dis = np.linalg.norm(Zs - Zs.mean(axis=1, keepdims=True), axis=1)
    t_c_arr = np.concatenate(tcs)
    t_d_arr = np.concatenate(tds)
    V = V_bound = None
    rho_c = kappa = None
    if certificate is not None:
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
        bound_rtol=_bound_rtol(certificate), **extra)


def _run_agents(gs: GraphSet, hq: Fraction, schedule: Schedule, x: np.ndarray, spu: int,
                d_dt: Fraction, ct_segment: Callable[..., np.ndarray],
                dt_step: Callable[[int, np.ndarray], np.ndarray], certificate: Any,
                offset: Any, index: dict[str, int], **extra: Any) -> SimulationResult:
    """:func:`run_schedule` for agents with ``p`` states: ``x = z + 1 (x) c``, ``c`` moving by
    the agent's own dynamics (``offset``), ``z`` by the network's maps; re-centred
    (``z_n = 0``) at every segment start, as for single integrators."""
    n, p = gs.n, gs.p
    off_ct, off_dt = offset
    c = x[-p:].copy()
    z = x - np.tile(c, n)
    z_samples: list[np.ndarray] = [z[None, :]]
    c_samples: list[np.ndarray] = [c[None, :]]
    times: list[np.ndarray] = [np.zeros(1)]
    modes: list[np.ndarray] = [np.zeros(1, dtype=int)]
    tcs: list[np.ndarray] = [np.zeros(1)]
    tds: list[np.ndarray] = [np.zeros(1, dtype=int)]
    seg_times = [0.0]
    seg_x = [x.copy()]
    t_c_exact = Fraction(0)
    t_d = 0
    for k, seg in enumerate(schedule):
        z_prev, c_prev = z, c
        shift = z[-p:].copy()
        c = c + shift
        z = z - np.tile(shift, n)
        t0 = float(t_c_exact) + t_d * d_dt
        s = index[seg.graph]
        if seg.kind == "CT":
            grid = _ct_grid(float(seg.duration), spu)
            Z = ct_segment(k, s, z, float(seg.duration), grid)
            Cg = off_ct(c, float(seg.duration), grid)
            z_samples.append(Z)
            c_samples.append(Cg)
            times.append(t0 + grid)
            tcs.append(float(t_c_exact) + grid)
            tds.append(np.full(len(grid), t_d))
            t_c_exact += seg.duration
            tcs[-1][-1] = float(t_c_exact)
            times[-1][-1] = float(t_c_exact) + t_d * d_dt
            modes.append(np.full(len(grid), k))
            z, c = Z[-1].copy(), Cg[-1].copy()
        else:
            z_end, c_end = dt_step(s, z), off_dt(c)
            t1 = float(t_c_exact) + (t_d + 1) * d_dt
            z_samples.append(np.stack([z_prev, z_end]))
            c_samples.append(np.stack([c_prev, c_end]))
            times.append(np.array([t1, t1]))
            tcs.append(np.full(2, float(t_c_exact)))
            tds.append(np.array([t_d, t_d + 1]))
            modes.append(np.full(2, k))
            t_d += 1
            z, c = z_end, c_end
        seg_times.append(float(t_c_exact) + t_d * d_dt)
        seg_x.append(z + np.tile(c, n))
    Zs = np.concatenate(z_samples, axis=0)               # samples x (n p)
    Cs = np.concatenate(c_samples, axis=0)               # samples x p
    states = (Zs + np.tile(Cs, (1, n))).T
    Z3 = Zs.reshape(Zs.shape[0], n, p)
    dis = np.linalg.norm((Z3 - Z3.mean(axis=1, keepdims=True)).reshape(Zs.shape[0], -1), axis=1)
    t_c_arr = np.concatenate(tcs)
    t_d_arr = np.concatenate(tds)
    V = V_bound = None
    rho_c = kappa = None
    if certificate is not None:
        V, V_bound = decay_curves(certificate, Zs, t_c_arr, t_d_arr)
        rho_c, kappa = certificate.rho_c, certificate.kappa
    return SimulationResult(
        times=_frozen(np.concatenate(times)), states=_frozen(states),
        modes=_frozen(np.concatenate(modes)), segment_times=_frozen(np.array(seg_times)),
        segment_states=_frozen(np.array(seg_x).T), disagreement=_frozen(dis),
        ct_time=_frozen(t_c_arr), dt_steps=_frozen(t_d_arr), schedule=schedule,
        graph_set=gs.name, h=hq, nodes=gs.nodes, graph_names=gs.graph_names,
        dt_duration=d_dt, V=V, V_bound=V_bound, rho_c=rho_c, kappa=kappa, p=p,
        model=gs.model, bound_rtol=_bound_rtol(certificate), **extra)
