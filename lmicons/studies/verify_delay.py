"""``lmicons sweep --verify`` for the rows of task ``max-delay`` (:func:`lmicons.max_delay`).

Without ``h`` (the largest CT delay ``tau``) a row's files are a Lyapunov-Krasovskii
certificate (:class:`~lmicons.proofs.delay.DelayCertificate`) and a single-mode counterexample
(:class:`~lmicons.proofs.delay_root.DelayCounterexample`); with ``h`` (the largest DT delay
``d`` at ``h``) the certificate of ``d_lo`` and the counterexample at ``d_fals``, ordinary
certificate and counterexample files of the lifted family, whose graph sets carry the delay.
Both are re-proved by :func:`lmicons.studies.sweep_verify.verify_row` (the exact checks of
``lmicons check``); :func:`max_delay_mismatches` checks that the row's numbers are theirs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from fractions import Fraction
from typing import Any

from ..model.delay import Delay
from ..proofs.delay import DelayCertificate
from ..proofs.delay_root import DelayCounterexample
from ..proofs.exact import float_above, float_below, fraction_str
from ..search.delay import DEFAULT_ORDER
from ..search.ladder import certificate_rung
from .worker import LK_KIND

__all__ = ["file_graph_dict", "max_delay_mismatches"]


def file_graph_dict(gs: Any, task: str, h: Fraction | None) -> dict[str, Any]:
    """The dictionary of a file's graph set that gives the row's id (:func:`row_id`): the
    row's graph set is not bound to an ``h`` (a pointwise family is bound by each question at
    its own ``h``, which the file's check ties to the file's ``h``), and for ``max-delay`` at
    ``h`` it has no delay (the file's delay is the row's ``d_lo`` or ``d_fals``, checked by
    :func:`max_delay_mismatches`).

    Examples
    --------
    >>> from lmicons import GraphSet
    >>> gs = GraphSet.example("path-3")
    >>> lifted = gs.with_delay("d=2").at("1/5")
    >>> file_graph_dict(lifted, "certify", Fraction(1, 5)) == gs.with_delay("d=2").to_dict()
    True
    >>> file_graph_dict(lifted, "max-delay", Fraction(1, 5)) == gs.to_dict()
    True
    """
    d = gs.to_dict()
    if gs.pointwise:
        d.pop("h", None)
    if task == "max-delay" and h is not None:
        d.pop("delay", None)
    return d


def _lag(gs: Any, structure: str) -> int | None:
    """The DT delay of a file's graph set in steps (0: none), None when it is not a DT-only
    delay of the given structure."""
    dl = gs.delay
    if dl is None:
        return 0
    if dl != Delay(d=dl.d, structure=structure, ct=False):
        return None
    return dl.d


def max_delay_mismatches(row: Mapping[str, Any], files: Mapping[str, Any],
                         options: Mapping[str, Any], h: Fraction | None,
                         same: Callable[[str, Any, str, str], None],
                         miss: Callable[[str, str], None]) -> None:
    """Check a ``max-delay`` row's numbers against its re-proved files (``files``: kind ->
    loaded file), calling ``miss(file, what)`` for each difference (``same(col, want, file,
    what)`` compares one column)."""
    structure = options.get("structure", "relative")
    cert, cex = files.get("certificate"), files.get("counterexample")
    rf, cf = row.get("certificate") or "", row.get("counterexample") or ""
    verdict = row.get("verdict")
    if h is None:       # the largest CT delay tau
        if cert is not None:
            if not isinstance(cert, DelayCertificate):
                miss(rf, f"the certificate is a {type(cert).__name__}, not a delay "
                         "(Lyapunov-Krasovskii) certificate")
                return
            if cert.structure != structure:
                miss(rf, f"the certificate's structure {cert.structure!r} is not the row's "
                         f"{structure!r}")
            same("tau_lo", float_below(cert.tau), rf, "the certificate's tau rounded down")
            same("tau_lo_exact", fraction_str(cert.tau), rf, "the certificate's tau")
            same("kind", LK_KIND, rf, "the certificate's kind")
            same("order", cert.order, rf, "the certificate's Bessel-Legendre order")
            if cert.order != options.get("order", DEFAULT_ORDER):
                miss(rf, f"the certificate's order {cert.order} is not the row's option "
                         f"{options.get('order', DEFAULT_ORDER)}")
            if structure == "relative" and cert.tau_from != 0:
                miss(rf, f"the certificate proves tau in [{fraction_str(cert.tau_from)}, "
                         f"{fraction_str(cert.tau)}] only, not every tau in [0, tau_lo]")
        if cex is not None:
            if not isinstance(cex, DelayCounterexample):
                miss(cf, f"the counterexample is a {type(cex).__name__}, not a delay "
                         "counterexample")
                return
            if cex.structure != structure:
                miss(cf, f"the counterexample's structure {cex.structure!r} is not the row's "
                         f"{structure!r}")
            if verdict == "DISPROVED":
                if cex.kind != "kernel":
                    miss(cf, "DISPROVED for every tau, but the counterexample is a root at "
                             f"tau = {fraction_str(cex.tau)} alone")
            else:
                same("tau_fals", float_above(cex.tau), cf, "the counterexample's tau rounded up")
                same("tau_fals_exact", fraction_str(cex.tau), cf, "the counterexample's tau")
                if isinstance(cert, DelayCertificate) and not cert.tau < cex.tau:
                    miss(cf, f"the counterexample's tau = {fraction_str(cex.tau)} is not above "
                             f"the certificate's tau = {fraction_str(cert.tau)}")
        return
    # the largest DT delay d at h: each file's graph set carries its delay
    d_lo, d_fals = row.get("d_lo"), row.get("d_fals")
    if verdict == "CERTIFIED" and (d_lo is None or d_lo < 0):
        miss("", f"CERTIFIED, but d_lo = {d_lo!r} (d = 0 at least is certified)")
    if cert is not None:
        lag = _lag(cert.graph_set, structure)
        if lag is None or lag != d_lo:
            miss(rf, f"the certificate is about {cert.graph_set.model}, not the row's d_lo = "
                     f"{d_lo!r} ({structure}, DT only)")
        kind, order, degree = certificate_rung(cert)
        same("kind", kind, rf, "the certificate's kind")
        same("degree", degree, rf, "the certificate's degree")
        if getattr(cert, "rho_c", 0) != 0 or getattr(cert, "kappa", 1) != 1:
            miss(rf, "the certificate claims rates, not the plain consensus of max-delay")
    if cex is not None:
        lag = _lag(cex.graph_set, structure)
        if lag is None or lag != d_fals:
            miss(cf, f"the counterexample is about {cex.graph_set.model}, not the row's "
                     f"d_fals = {d_fals!r} ({structure}, DT only)")
    if d_fals is not None and d_fals != (d_lo if d_lo is not None else -1) + 1:
        miss("", f"d_fals = {d_fals} is not d_lo + 1 = {(d_lo or 0) + 1} (the search stops at "
                 "the first d it does not certify)")
    if verdict == "DISPROVED" and d_fals != 0:
        miss("", f"DISPROVED (no d works), but d_fals = {d_fals!r}, not 0")
