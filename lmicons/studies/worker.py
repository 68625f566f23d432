"""The worker side of a sweep: one row computed from its spec, in a Dask worker process.

:func:`run_task` rebuilds the row's graph set, calls the public API (the study's task with its
options) and returns plain JSON data: the row's columns and the certificate and counterexample
files. It never raises: a failing task is an error row. :func:`dask_setup` is the preload hook
of the local workers (``preload=["lmicons.studies.worker"]``). The runner is
:mod:`lmicons.studies.sweep`; this module imports neither it nor the table I/O.
"""

from __future__ import annotations

import gc
import json
import math
import os
import signal
import socket
import threading
import time
import traceback
import warnings
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

from ..model.graphs import GraphSet
from ..proofs.exact import float_above, float_below, fraction_str
from ..proofs.jsonio import json_float
from ..search.ladder import certificate_rung
from .keys import call_task
from .study import task_function

__all__ = ['TEST_HOOK', 'run_task', 'dask_setup']


#: Environment variable of the test hooks (JSON): ``{"crash_once": MARKER}`` makes the
#: first task that creates MARKER kill its worker process (``os._exit``), ``{"raise_for":
#: [NAMES]}`` makes the tasks of those graph sets raise, ``{"crash_for": [NAMES]}`` makes
#: them kill their worker every time, ``{"delay": SECONDS}`` slows every task,
#: ``{"trace": FILE}`` appends each task's id to FILE when it starts. Used by the fault
#: tests; never set it otherwise.
TEST_HOOK = "LMICONS_SWEEP_TEST_HOOK"


# ---------------------------------------------------------------------------- worker side
def _num(x: Any) -> float | None:
    return None if x is None else json_float(float(x))


#: The ``kind`` of a Lyapunov-Krasovskii certificate (task ``max-delay`` without ``h``; its
#: ``order`` is the Bessel-Legendre order of the functional)
LK_KIND = "lyapunov-krasovskii"


def _rung(cert: Any) -> dict[str, Any]:
    """The ``kind``, ``order`` and ``degree`` columns of a row's certificate (None without)."""
    from ..proofs.delay import DelayCertificate  # noqa: PLC0415

    if cert is None:
        return {"kind": None, "order": None, "degree": None}
    if isinstance(cert, DelayCertificate):
        return {"kind": LK_KIND, "order": cert.order, "degree": None}
    kind, order, degree = certificate_rung(cert)
    return {"kind": kind, "order": order, "degree": degree}


def _h_nec(gs: GraphSet) -> float | None:
    """The ``h_nec`` column at one ``h``: the paper's necessary limit; None for a pointwise
    family (sampled-data agents, a DT delay), whose maps are not ``I - h F`` (no such limit)."""
    from ..model.bounds import analytic_bounds  # noqa: PLC0415

    return None if gs.pointwise else _num(analytic_bounds(gs).h_nec)


def _fields(task: str, r: Any, gs: GraphSet) -> tuple[dict[str, Any], dict[str, Any]]:
    """The row's numbers and its files (JSON dictionaries) from an API result."""
    f: dict[str, Any] = {"verdict": r.verdict.name, "reason": r.reason,
                         "seconds": _num(r.seconds)}
    files: dict[str, Any] = {}
    if task == "max-h":
        up = r.h_fals if r.h_fals is not None else r.h_nec
        f.update(h_lo=_num(r.h_lo), h_hi=_num(r.h_hi), h_hi_basis=r.h_hi_basis,
                 h_hi_proved=_num(r.h_hi_proved), h_hi_proved_basis=r.h_hi_proved_basis,
                 h_fals=_num(r.h_fals), h_nec=_num(r.h_nec),
                 h_lo_exact=None if r.certificate is None else fraction_str(r.certificate.h),
                 h_fals_exact=None if r.counterexample is None
                 else fraction_str(r.counterexample.h),
                 h_lo_over_h_nec=_num(r.h_lo / r.h_nec) if r.h_nec > 0 else None,
                 bracket_width=_num((up - r.h_lo) / up) if up and up > 0 else None,
                 **_rung(r.certificate),
                 sdp_solves=r.sdp_solves, falsify_searches=r.falsify_searches,
                 falsify_products=r.falsify_products)
        cert, cex = r.certificate, r.counterexample
    elif task == "certify":
        f.update(h_nec=_h_nec(gs), method=r.method,
                 **_rung(r.certificate), sdp_solves=r.sdp_solves)
        cert, cex = r.certificate, r.counterexample
    elif task == "rate":
        f.update(h_nec=_h_nec(gs), rho_c=_num(r.rho_c),
                 kappa=_num(r.kappa), alpha=_num(r.alpha), rho_c_limit=_num(r.rho_c_limit),
                 kappa_limit=_num(r.kappa_limit), alpha_limit=_num(r.alpha_limit),
                 sdp_solves=r.sdp_solves)
        cert, cex = r.certificate, None
        for kind in ("rho_c_certificate", "kappa_certificate"):
            c = getattr(r, kind)
            if c is not None:
                files[kind] = c.to_dict()
    elif task == "max-delay":
        f.update(_max_delay_fields(r))
        cex = r.counterexample
        cert = r.certificates[-1] if hasattr(r, "certificates") and r.certificates else \
            getattr(r, "certificate", None)      # with h: the certificate of d_lo
        f.update(_rung(cert))
    else:  # falsify
        from ..counterexamples.cycles import cycle_str  # noqa: PLC0415

        f.update(h_nec=_h_nec(gs), products=r.products,
                 exhaustive=bool(r.exhaustive),
                 cycle=None if r.cycle is None else cycle_str(r.cycle),
                 cycle_length=None if r.cycle is None else len(r.cycle))
        cert, cex = None, r.counterexample
    if cert is not None:
        files["certificate"] = cert.to_dict()
    if cex is not None:
        files["counterexample"] = cex.to_dict()
    return f, files


def _max_delay_fields(r: Any) -> dict[str, Any]:
    """The numbers of a :func:`lmicons.max_delay` result: ``d_lo, d_fals`` (with ``h``), or
    the bracket on ``tau`` (``tau_lo`` the certificate's ``tau`` rounded down, ``tau_fals``
    the counterexample's rounded up, as ``h_lo`` and ``h_fals`` of max-h)."""
    if hasattr(r, "d_lo"):
        return {"d_lo": r.d_lo, "d_fals": r.d_fals}
    cert, cex = r.certificate, r.counterexample
    lo = float_below(cert.tau) if cert is not None else r.tau_lo
    fals = float_above(cex.tau) if cex is not None else None
    nec = r.tau_nec if r.tau_nec is not None and math.isfinite(r.tau_nec) else None
    up = fals if fals is not None else nec
    return {"tau_lo": _num(lo),
            "tau_lo_exact": None if cert is None else fraction_str(cert.tau),
            "tau_fals": _num(fals),
            "tau_fals_exact": None if cex is None else fraction_str(cex.tau),
            "tau_nec": _num(nec), "tau_lo_over_tau_nec": _num(lo / nec) if nec else None,
            "bracket_width": _num((up - lo) / up) if up else None,
            "sdp_solves": r.sdp_solves}


def _rebuild(d: Mapping[str, Any]) -> GraphSet:
    """The graph set of :meth:`GraphSet.to_dict` (exact strings), rebuilt on a worker.

    The constructor's checks run as usual; equal strings share one Fraction, which makes
    this several times faster than :meth:`GraphSet.from_dict` for large sets (most entries
    are ``"0"``).
    """
    memo: dict[str, Fraction] = {}

    def q(text: str) -> Fraction:
        v = memo.get(text)
        if v is None:
            v = memo[text] = Fraction(text)
        return v

    graphs = d["graphs"]
    adjacency = tuple(tuple(tuple(q(x) for x in row) for row in g["adjacency"])
                      for g in graphs.values())
    gs = GraphSet(adjacency, tuple(graphs), tuple(d["nodes"]), name=d["name"],
                  directed=d["directed"], description=d.get("description", ""))
    return gs.with_model_data(d, source="graph_set")


def _hook(spec: Mapping[str, Any]) -> None:
    """The test hooks of :data:`TEST_HOOK` (no-op unless it is set)."""
    raw = os.environ.get(TEST_HOOK)
    if not raw:
        return
    hook = json.loads(raw)
    if hook.get("trace"):
        fd = os.open(hook["trace"], os.O_CREAT | os.O_APPEND | os.O_WRONLY)
        os.write(fd, (spec["id"] + "\n").encode())
        os.close(fd)
    if hook.get("delay"):
        time.sleep(float(hook["delay"]))
    marker = hook.get("crash_once")
    if marker:
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            pass
        else:
            os.write(fd, spec["id"].encode())
            os.close(fd)
            os._exit(70)  # the worker process dies mid-task
    if spec["graph_set"].get("name") in hook.get("crash_for", ()):
        os._exit(70)
    if spec["graph_set"].get("name") in hook.get("raise_for", ()):
        raise RuntimeError(f"test hook: task for {spec['graph_set']['name']} raises")


_FROZEN = False


def _freeze_imports() -> None:
    """Once per worker process: move everything alive now (lmicons, cvxpy, scipy, Dask's own
    objects) out of the garbage collector's reach (``gc.freeze``). The API calls allocate
    many short-lived objects; each full collection would otherwise walk the worker's whole
    heap again. Measured: the same calls took about 10% less CPU time in a worker with it."""
    global _FROZEN
    if _FROZEN:
        return
    try:  # only in a Dask worker process (run_task called anywhere else changes nothing)
        from distributed import get_worker  # noqa: PLC0415

        get_worker()
    except (ImportError, ValueError):
        return
    gc.collect()
    gc.freeze()
    _FROZEN = True


def run_task(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Compute one row (runs on a Dask worker); never raises.

    Parameters
    ----------
    spec : mapping
        :meth:`Study.spec` of the row: ``id``, ``task``, ``h`` (exact string or None),
        ``options`` and ``graph_set`` (its dictionary).

    Returns
    -------
    dict
        ``{"id", "fields", "files"}``: the row's columns (``status`` ``"ok"`` or
        ``"error"`` with ``error`` and ``traceback``) and the certificate / counterexample
        dictionaries to write (``certificate``, ``counterexample``, ``rho_c_certificate``,
        ``kappa_certificate``).

    Examples
    --------
    >>> spec = {"id": "x", "task": "certify", "h": "3/5", "options": {},
    ...         "graph_set": GraphSet.example("path-3").to_dict()}
    >>> out = run_task(spec)
    >>> out["fields"]["status"], out["fields"]["verdict"], sorted(out["files"])
    ('ok', 'CERTIFIED', ['certificate'])
    >>> run_task({**spec, "h": "-1"})["fields"]["error"]
    "ArgumentError: h must be > 0, got '-1'"
    """
    _freeze_imports()
    t0 = time.perf_counter()
    files: dict[str, Any] = {}
    try:
        _hook(spec)
        gs = _rebuild(spec["graph_set"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = call_task(task_function(spec["task"]), spec["task"], gs, spec["h"],
                          spec["options"])
        fields, files = _fields(spec["task"], r, gs)
        fields["status"] = "ok"
    except Exception as exc:  # a failing task is a row, never a crashed study
        fields = {"status": "error", "error": f"{type(exc).__name__}: {exc}"[:4000],
                  "traceback": traceback.format_exc()[-8000:]}
        files = {}
    fields["wall_seconds"] = time.perf_counter() - t0
    fields["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return {"id": spec["id"], "fields": fields, "files": files}


def dask_setup(worker: Any) -> None:
    """Dask's preload hook, run in each local worker process at start (internal).

    Ctrl-C in a terminal reaches the whole process group; the workers ignore it and the
    sweep process handles it (it cancels the tasks and closes the workers).
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
