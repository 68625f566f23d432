"""Proof files: read any kind of certificate, and re-prove it.

Every kind of proof lmicons writes is its own module with its own file format, its
``from_dict`` / ``to_dict`` / ``save`` and an exact ``check()``:

* :mod:`lmicons.proofs.quadratic` - common quadratic Lyapunov functions (``lmicons-certificate/1``);
* :mod:`lmicons.proofs.polynomial` - polynomial (SOS) Lyapunov functions of degree 2d
  (``lmicons-polynomial-certificate/1``);
* :mod:`lmicons.proofs.pathcomplete` - path-complete (multiple quadratic) Lyapunov functions on a
  labelled graph, e.g. a De Bruijn graph of order k (``lmicons-pathcomplete-certificate/1``);
* :mod:`lmicons.proofs.counterexample` - switching cycles that do not converge
  (``lmicons-counterexample/1``);
* :mod:`lmicons.proofs.sector` - S-procedure certificates for every coupling in a sector
  (``lmicons-sector-certificate/1``) and linear-gain counterexamples
  (``lmicons-sector-counterexample/1``);
* :mod:`lmicons.proofs.linear_sector` - a certificate of the linear protocol (quadratic, polynomial,
  polytope, stochastic: ``LINEAR_KINDS``) read for the linear sector ``[gamma, gamma]``
  (``lmicons-linear-sector-certificate/1``);
* :mod:`lmicons.proofs.polytope` - invariant-polytope (extremal polytope norm) certificates
  (``lmicons-polytope-certificate/1``);
* :mod:`lmicons.proofs.complex_polytope` - balanced complex polytope norms, for cycles whose
  leading eigenvalue is a complex pair (``lmicons-complex-polytope-certificate/1``);
* :mod:`lmicons.proofs.stochastic` - the stochastic bound ``h < 1/d_max`` with a spanning tree in
  every graph (``lmicons-stochastic-certificate/1``);
* :mod:`lmicons.proofs.dwell` - switching with dwell times: multiple quadratic Lyapunov functions
  on a switch graph (``lmicons-dwell-certificate/1``) and dwell-respecting switching cycles
  that do not converge (``lmicons-dwell-counterexample/1``);
* :mod:`lmicons.proofs.delay` - Lyapunov-Krasovskii certificates for CT switching with a delay
  (``lmicons-delay-certificate/1``), and :mod:`lmicons.proofs.delay_root` single-mode
  counterexamples with a delay (``lmicons-delay-counterexample/1``).

This module only dispatches on the file's ``"format"`` (:data:`KINDS`): :func:`load_certificate`
reads a file of any kind, :func:`check` re-proves it. A new kind of proof is a new module and one
entry in :data:`KINDS`. :func:`read_proof_file` is the dispatch alone: a file it rejects is not a
proof file at all (``lmicons check`` exits 2), a file it accepts is a proof that re-proves or not
(exit 0 or 1).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..counterexamples.cycles import CycleCheck
from ..counterexamples.dwell import DWELL_COUNTEREXAMPLE_FORMAT, DwellCounterexample
from ..errors import CertificateError
from .complex_polytope import COMPLEX_POLYTOPE_FORMAT, ComplexPolytopeCertificate
from .counterexample import COUNTEREXAMPLE_FORMAT, Counterexample
from .delay import DELAY_FORMAT, DelayCertificate
from .delay_root import DELAY_COUNTEREXAMPLE_FORMAT, DelayCounterexample
from .dwell import DWELL_FORMAT, DwellCertificate
from .jsonio import read_json
from .linear_sector import LINEAR_SECTOR_FORMAT, LinearSectorCertificate
from .pathcomplete import PATHCOMPLETE_FORMAT, PathCompleteCertificate
from .polynomial import POLYNOMIAL_FORMAT, PolynomialCertificate
from .polytope import POLYTOPE_FORMAT, PolytopeCertificate
from .quadratic import FORMAT, Certificate
from .sector import (
    SECTOR_COUNTEREXAMPLE_FORMAT,
    SECTOR_FORMAT,
    SectorCertificate,
    SectorCounterexample,
)
from .stochastic import STOCHASTIC_FORMAT, StochasticCertificate
from .verify import CheckResult

__all__ = ["KINDS", "ProofFile", "load_certificate", "read_proof_file", "check"]

#: Every kind of proof file, by its ``"format"``. A file without ``"format"`` is read as a
#: quadratic certificate (the first format lmicons wrote).
KINDS: dict[str, Any] = {
    FORMAT: Certificate,
    COUNTEREXAMPLE_FORMAT: Counterexample,
    POLYNOMIAL_FORMAT: PolynomialCertificate,
    PATHCOMPLETE_FORMAT: PathCompleteCertificate,
    SECTOR_FORMAT: SectorCertificate,
    SECTOR_COUNTEREXAMPLE_FORMAT: SectorCounterexample,
    LINEAR_SECTOR_FORMAT: LinearSectorCertificate,
    POLYTOPE_FORMAT: PolytopeCertificate,
    COMPLEX_POLYTOPE_FORMAT: ComplexPolytopeCertificate,
    STOCHASTIC_FORMAT: StochasticCertificate,
    DWELL_FORMAT: DwellCertificate,
    DWELL_COUNTEREXAMPLE_FORMAT: DwellCounterexample,
    DELAY_FORMAT: DelayCertificate,
    DELAY_COUNTEREXAMPLE_FORMAT: DelayCounterexample,
}

ProofFile = (Certificate | PolynomialCertificate | Counterexample | SectorCertificate
             | SectorCounterexample | LinearSectorCertificate | PolytopeCertificate
             | ComplexPolytopeCertificate | StochasticCertificate | PathCompleteCertificate
             | DwellCertificate | DwellCounterexample | DelayCertificate | DelayCounterexample)


#: The keys that make a file without ``"format"`` a (first-format) quadratic certificate:
#: it has at least one of them. A graph-set file has neither.
_LEGACY_KEYS = ("P", "graph_set")


def read_proof_file(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """Read a file and tell which kind of proof file it is, without reading that kind's
    entries: the first half of :func:`load_certificate`.

    A file that fails here is not a proof file at all (``lmicons check`` exits 2); a file
    that passes is a proof file of the kind returned, and whatever is wrong with its entries
    (missing keys, malformed numbers, an invalid graph set, a step naming an unknown graph)
    makes it an invalid proof (``kind.from_dict`` raises, ``lmicons check`` exits 1).

    Parameters
    ----------
    path : str or Path
        A JSON file.

    Returns
    -------
    (kind, data)
        The class of :data:`KINDS` its ``"format"`` names (:class:`Certificate` for a
        file without ``"format"`` that has a ``"P"`` or ``"graph_set"`` entry: the first
        format lmicons wrote) and the parsed JSON object (numbers exact).

    Raises
    ------
    CertificateError
        The file is not UTF-8 or not JSON, not a JSON object, has a ``"format"`` that is
        not one of :data:`KINDS`, or no ``"format"`` and no certificate entries (a graph-set
        file, for instance). The message names the file.
    OSError
        The file cannot be read.

    Examples
    --------
    >>> import json, os, tempfile
    >>> from lmicons import GraphSet
    >>> f = os.path.join(tempfile.mkdtemp(), "g.json")
    >>> _ = open(f, "w").write(json.dumps(GraphSet.example("path-3").to_dict()))
    >>> read_proof_file(f)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.CertificateError: ...g.json: a graph-set file, not a proof file (...)
    >>> _ = open(f, "w").write('{"format": "lmicons-certificate/1", "h": "1/2"}')
    >>> read_proof_file(f)[0].__name__
    'Certificate'
    """
    path = Path(path)
    try:
        data = read_json(path)  # weights such as 0.1 stay exact
    except CertificateError:
        raise
    except (ValueError, RecursionError) as exc:  # e.g. an integer too long to convert
        raise CertificateError(f"{path}: not valid JSON: {' '.join(str(exc).split())}") \
            from None
    if not isinstance(data, dict):
        raise CertificateError(f"{path}: not a JSON object (a proof file is one), got a "
                               f"JSON {type(data).__name__}")
    if "format" not in data:
        if any(k in data for k in _LEGACY_KEYS):
            return KINDS[FORMAT], data
        what = ("a graph-set file" if "graphs" in data
                else "no \"format\" and no certificate entries (P, graph_set)")
        raise CertificateError(f"{path}: {what}, not a proof file (lmicons check re-proves "
                               "certificates and counterexamples)")
    fmt = data["format"]
    kind = KINDS.get(fmt) if isinstance(fmt, str) else None
    if kind is None:
        raise CertificateError(f"{path}: unknown format {fmt!r}, not a proof file (expected "
                               f"one of {', '.join(repr(k) for k in KINDS)})")
    return kind, data


def load_certificate(path: str | Path) -> ProofFile:
    """Read a proof file of any kind (:data:`KINDS`), written by its ``save``.

    Parameters
    ----------
    path : str or Path
        A JSON file; its ``"format"`` says which kind it is (``lmicons-certificate/1`` when
        absent). Numbers are read exactly.

    Returns
    -------
    Certificate, Counterexample, SectorCertificate or SectorCounterexample
        Not yet checked: call its ``check()`` or :func:`check` to re-prove it.

    Raises
    ------
    CertificateError
        Not a proof file (:func:`read_proof_file`: not JSON, not an object, an unknown
        format), or a proof file whose entries do not parse: missing keys, malformed
        numbers, an invalid graph set.
    OSError
        The file cannot be read.

    Examples
    --------
    >>> import lmicons, pathlib
    >>> lmicons.load_certificate(pathlib.Path("nonexistent.json"))
    Traceback (most recent call last):
    ...
    FileNotFoundError: [Errno 2] No such file or directory: 'nonexistent.json'
    """
    kind, data = read_proof_file(path)
    return kind.from_dict(data, source=str(path))


def check(certificate: ProofFile | str | Path) -> CheckResult | CycleCheck:
    """Re-prove a certificate (or a counterexample) exactly, with no solver.

    Parameters
    ----------
    certificate : Certificate, Counterexample or path
        A path is loaded first; a file that cannot be parsed gives an invalid result with
        the reason (not an exception).

    Returns
    -------
    CheckResult or CycleCheck
        ``.valid`` and ``.reason``.

    Examples
    --------
    >>> import lmicons
    >>> cert = lmicons.certify(lmicons.GraphSet.example("path-3"), "0.6").certificate
    >>> lmicons.check(cert).valid
    True
    """
    if not hasattr(certificate, "check"):  # a path
        try:
            certificate = load_certificate(certificate)
        except CertificateError as exc:
            return CheckResult(False, str(exc))
    return certificate.check()
