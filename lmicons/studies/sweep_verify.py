"""Trusting a sweep's output directory: file hashes on resume, exact re-proofs on demand.

A sweep's rows name proof files under ``DIR/certificates``; nothing stops a file (or a line of
``rows.jsonl``) from being edited after it was written. Two levels of checking:

* :func:`trust_problems` - cheap, run on every resume and by ``lmicons sweep --report``: every
  file a row names is where it should be (``certificates/NAME``), exists, and has the SHA-256
  the row recorded when the file was written; the row agrees with itself (``h_lo`` is
  ``h_lo_exact`` rounded down, ``h_fals`` is ``h_fals_exact`` rounded up, ``h_lo < h_fals``, a
  CERTIFIED row names its certificate). A row that fails is not trusted: the sweep computes
  it again, the report says so. A row written before the hashes existed (no SHA-256) is not
  trusted either (:data:`LEGACY`): the sweep computes it again.
* :func:`verify_row` - exact, run by ``lmicons sweep --verify DIR``: every file is re-proved
  by the exact checker (:func:`lmicons.check`), is about the row's graph set (its embedded
  set, the task, ``h`` and the options give the row's id again), and the row's numbers are
  the file's (``h_lo`` is the certificate's ``h`` rounded down, ``h_fals`` the
  counterexample's ``h`` rounded up, the degree, the rates); the verdict has its evidence
  (CERTIFIED a valid certificate, DISPROVED a valid counterexample or, without a file, the
  rigorous mode-wise disproof derived again from the row's graph set, rebuilt from the row's
  parameters and authenticated by its id). A SHA-256 proves only that a file did not change
  since the sweep wrote it; a re-proof does not depend on it.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path, PurePosixPath
from typing import Any

from ..errors import LmiconsError
from ..model.delay import Delay
from ..model.sector import as_sector
from ..proofs.counterexample import Counterexample
from ..proofs.delay import DelayCertificate
from ..proofs.delay_root import DelayCounterexample
from ..proofs.exact import float_above, float_below, fraction_str
from ..proofs.linear_sector import LinearSectorCertificate
from ..proofs.registry import load_certificate
from ..proofs.sector import SectorCertificate, SectorCounterexample
from ..search.ladder import certificate_rung
from .study import row_id
from .verify_delay import file_graph_dict, max_delay_mismatches

__all__ = ["FILE_COLUMNS", "SHA_COLUMNS", "LEGACY", "Mismatch", "SweepVerification",
           "sha256_bytes", "sha256_file", "sha_column", "trust_problems", "verify_row"]

#: The kinds of file that prove (or disprove) a claim about a sector's couplings, not the
#: linear protocol: a row with a sector needs one of them, a row without one never.
SECTOR_FILES = (SectorCertificate, SectorCounterexample, LinearSectorCertificate)

#: The columns of a row that name a file under ``DIR/certificates``.
FILE_COLUMNS = ("certificate", "counterexample", "rho_c_certificate", "kappa_certificate")
#: The problem of a row written by an lmicons that recorded no SHA-256 of its files.
LEGACY = "no SHA-256 recorded (written by an older lmicons)"


def sha_column(kind: str) -> str:
    """The column holding the SHA-256 of the file in column ``kind``.

    Examples
    --------
    >>> sha_column("certificate")
    'certificate_sha256'
    """
    return f"{kind}_sha256"


#: The SHA-256 columns, one per file column.
SHA_COLUMNS = tuple(sha_column(k) for k in FILE_COLUMNS)


def sha256_bytes(data: bytes) -> str:
    """The SHA-256 of ``data`` in hex (64 digits).

    Examples
    --------
    >>> sha256_bytes(b"")[:16]
    'e3b0c44298fc1c14'
    """
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: str | Path) -> str:
    """The SHA-256 of a file's bytes in hex, read in 1 MiB blocks.

    Raises
    ------
    OSError
        The file cannot be read.
    """
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _in_certificates(name: Any) -> bool:
    """``name`` is ``certificates/FILE`` (one component, no ``..``): nothing outside."""
    if not isinstance(name, str):
        return False
    p = PurePosixPath(name)
    return len(p.parts) == 2 and p.parts[0] == "certificates" and p.name not in ("", ".", "..")


def _exact(text: Any) -> Fraction | None:
    try:
        return None if text is None else Fraction(str(text))
    except (ValueError, ZeroDivisionError):
        return None


def trust_problems(row: Mapping[str, Any], out: str | Path) -> list[tuple[str, str]]:
    """Why a recorded row is not trusted as it stands (empty: trusted); cheap, no file parsed.

    Parameters
    ----------
    row : mapping
        A line of ``rows.jsonl`` or a row of ``results.parquet``.
    out : str or Path
        The sweep's output directory (the files are relative to it).

    Returns
    -------
    list of (file, problem)
        ``file`` is the file concerned (relative to ``out``), or ``""`` for the row itself;
        ``problem`` is :data:`LEGACY` for a file whose row records no SHA-256.

    Examples
    --------
    >>> import tempfile
    >>> trust_problems({"id": "x", "status": "ok", "verdict": "CERTIFIED", "task": "certify",
    ...                 "certificate": "certificates/x.json"}, tempfile.mkdtemp())
    [('certificates/x.json', 'certificate: the file is missing')]
    >>> trust_problems({"id": "x", "status": "ok", "verdict": "CERTIFIED", "task": "max-h",
    ...                 "h_lo": 0.5, "h_lo_exact": "1/2", "h_fals": 0.4,
    ...                 "h_fals_exact": "2/5"}, ".")[-1]
    ('', 'h_lo = 0.5 is not below h_fals = 0.4')
    """
    out = Path(out)
    found: list[tuple[str, str]] = []
    for kind in FILE_COLUMNS:
        name = row.get(kind)
        if name is None:
            continue
        if not _in_certificates(name):
            found.append((str(name), f"{kind}: {name!r} is not a file under certificates/"))
            continue
        digest = row.get(sha_column(kind))
        path = out / name
        if not path.is_file():
            found.append((name, f"{kind}: the file is missing"))
        elif digest is None:
            found.append((name, LEGACY))
        elif sha256_file(path) != digest:
            found.append((name, f"{kind}: the file changed since it was written (its SHA-256 "
                                "is not the one the row recorded)"))
    if row.get("status") != "ok":
        return found
    if row.get("verdict") == "CERTIFIED" and row.get("task") != "falsify" \
            and row.get("certificate") is None:
        found.append(("", "CERTIFIED, but the row names no certificate"))
    if row.get("verdict") == "DISPROVED" and row.get("task") == "falsify" \
            and row.get("counterexample") is None:
        found.append(("", "DISPROVED, but the row names no counterexample"))
    for col, up in (("h_lo", False), ("h_fals", True), ("tau_lo", False), ("tau_fals", True)):
        q, v = _exact(row.get(f"{col}_exact")), row.get(col)
        if row.get(f"{col}_exact") is not None and (q is None or v is None or v != (
                float_above(q) if up else float_below(q))):
            found.append(("", f"{col} = {v!r} is not {col}_exact = "
                              f"{row.get(f'{col}_exact')!r} rounded {'up' if up else 'down'}"))
    for low, high in (("h_lo", "h_fals"), ("tau_lo", "tau_fals"), ("d_lo", "d_fals")):
        lo, fals = row.get(low), row.get(high)
        if lo is not None and fals is not None and not lo < fals:
            found.append(("", f"{low} = {lo!r} is not below {high} = {fals!r}"))
    return found


# ---------------------------------------------------------------------------- --verify
@dataclass(frozen=True)
class Mismatch:
    """One thing wrong with a row of a sweep.

    Attributes
    ----------
    file : str
        The file concerned, relative to the output directory (``rows.jsonl`` or
        ``results.parquet`` for the row itself).
    row : str
        The row's id.
    what : str
        What differs.

    Examples
    --------
    >>> str(Mismatch("certificates/ab.json", "ab", "does not re-prove: P is not PD"))
    'certificates/ab.json: row ab: does not re-prove: P is not PD'
    """

    file: str
    row: str
    what: str

    def __str__(self) -> str:
        return f"{self.file}: row {self.row}: {self.what}"

    def to_dict(self) -> dict[str, str]:
        return {"file": self.file, "row": self.row, "what": self.what}


@dataclass(frozen=True)
class SweepVerification:
    """What ``lmicons sweep --verify DIR`` found.

    Attributes
    ----------
    out : str
        The output directory.
    rows : int
        Rows checked (the table's, and the record's lines that differ from the table).
    files : int
        Proof files re-proved.
    mismatches : tuple of Mismatch
    disproofs : int
        DISPROVED rows without a file whose mode-wise disproof was derived again.

    Examples
    --------
    >>> v = SweepVerification("runs/x", 3, 4, ())
    >>> v.ok, str(v)
    (True, 'VERIFIED: runs/x: 3 rows, 4 files re-proved exactly, no mismatch')
    """

    out: str
    rows: int
    files: int
    mismatches: tuple[Mismatch, ...]
    disproofs: int = 0

    @property
    def ok(self) -> bool:
        """No mismatch."""
        return not self.mismatches

    def to_dict(self) -> dict[str, Any]:
        return {"out": self.out, "ok": self.ok, "rows": self.rows, "files": self.files,
                "disproofs": self.disproofs,
                "mismatches": [m.to_dict() for m in self.mismatches]}

    def summary(self) -> str:
        """The closing line."""
        extra = (f", {self.disproofs} disproof{'s' if self.disproofs != 1 else ''} derived "
                 "again" if self.disproofs else "")
        head = (f"{self.rows} rows, {self.files} files re-proved exactly{extra}")
        if self.ok:
            return f"VERIFIED: {self.out}: {head}, no mismatch"
        bad = len({m.row for m in self.mismatches})
        return (f"MISMATCH: {self.out}: {head}; {len(self.mismatches)} mismatch"
                f"{'es' if len(self.mismatches) != 1 else ''} in {bad} row"
                f"{'s' if bad != 1 else ''}")

    def __str__(self) -> str:
        return "\n".join([str(m) for m in self.mismatches] + [self.summary()])


def _options(row: Mapping[str, Any]) -> dict[str, Any]:
    raw = row.get("options")
    if isinstance(raw, str):
        return json.loads(raw)
    return dict(raw or {})


def _degree(cert: Any) -> int | None:
    return certificate_rung(cert)[2]


def _rebuild_graph_set(row: Mapping[str, Any], out: Path) -> Any:
    """The row's graph set from its parameters (a generated family) or its file (a files
    row; relative to the study file's directory, from ``DIR/study.json``)."""
    from ..model.families import random_graph_set  # noqa: PLC0415
    from ..model.graphs import GraphSet  # noqa: PLC0415

    if row.get("family") == "files":
        src = Path(str(row.get("source")))
        if not src.is_absolute():
            study = json.loads((out / "study.json").read_text(encoding="utf-8"))
            src = Path(str(study.get("source", "."))).parent / src
        return GraphSet.load(src)
    weights = (row.get("weights") or "1").split(",")
    return random_graph_set(row["family"], int(row["n"]), int(row["m"]), p=row["p_exact"],
                            weights=weights, seed=int(row["seed"]))


def _disproof_again(row: Mapping[str, Any], out: Path, options: Mapping[str, Any],
                    h: Fraction | None, *, delay: Any = None,
                    what: str = "DISPROVED") -> str | None:
    """Derive a DISPROVED row's mode-wise disproof again; None when it holds, else why not.
    With ``delay`` (``max-delay`` at ``h``: the row's ``d_fals``, ``what``), the disproof at
    ``h`` of the row's graph set with that delay."""
    from ..counterexamples.disproof import ct_mode_disproof  # noqa: PLC0415
    from ..search.certify import certify  # noqa: PLC0415 - heavy, only for these rows

    try:
        base = _rebuild_graph_set(row, out)
        # the study's agents' models and delays (one row per pair): the one whose id is the
        # row's
        study_file = out / "study.json"
        study = json.loads(study_file.read_text(encoding="utf-8")) if study_file.exists() \
            else {}
        agents, delays = study.get("agent") or [None], study.get("delay") or [None]
        found = [g for g in (base.with_agent(a).with_delay(d) for a in agents for d in delays)
                 if row_id(g.to_dict(), row["task"], row.get("h_exact"), options) == row["id"]]
    except (LmiconsError, OSError, KeyError, TypeError, ValueError) as exc:
        return f"{what} without a file, and its graph set cannot be rebuilt: {exc}"
    if not found:
        return (f"{what} without a file, and the graph set rebuilt from the row's "
                "parameters is not the row's (its id differs)")
    gs = found[0] if delay is None else found[0].with_delay(delay)
    # (max-delay without h: a graph without a spanning tree fails at every tau)
    if (row["task"] == "max-h" or h is None) and delay is None:
        return None if ct_mode_disproof(gs) is not None else (
            "DISPROVED (no h > 0 works), but every CT mode alone converges (single "
            "integrators: every graph has a directed spanning tree)")
    claim = {k: options[k] for k in ("rho_c", "kappa") if k in options and
             row["task"] == "certify"}
    r = certify(gs, fraction_str(h), use_sdp=False, falsify=False, degree=2,
                sector=options.get("sector"), **claim)
    if r.verdict.name == "DISPROVED" and r.disproof is not None:
        return None
    return (f"{what} without a counterexample file, but no mode-wise disproof holds: "
            f"{r.verdict.name}: {r.reason}")


def verify_row(row: Mapping[str, Any], out: str | Path, *, source: str = "rows.jsonl"
               ) -> tuple[list[Mismatch], int, int]:
    """Re-prove every file a row names and check the row's numbers against them.

    Parameters
    ----------
    row : mapping
        A line of ``rows.jsonl`` or a row of ``results.parquet``.
    out : str or Path
        The sweep's output directory.
    source : str
        Where the row came from (the file named by mismatches about the row itself).

    Returns
    -------
    (mismatches, files, disproofs)
        What differs (empty: the row is proved as it says), the number of files re-proved
        and of disproofs derived again (0 or 1).

    Notes
    -----
    Each file is loaded and re-proved exactly (:func:`lmicons.check`; a counterexample is
    re-proved while loading); its graph set, with the row's task, ``h`` and options, must
    give the row's id (:func:`lmicons.studies.study.row_id`). A row without a SHA-256 (written by an
    older lmicons) is re-proved like any other. The cost is that of the exact checks.
    """
    out = Path(out)
    rid = str(row.get("id"))
    bad: list[Mismatch] = []

    def miss(file: str, what: str) -> None:
        bad.append(Mismatch(file or source, rid, what))

    for file, what in trust_problems(row, out):
        if what != LEGACY:
            miss(file, what)
    task, verdict, ok = row.get("task"), row.get("verdict"), row.get("status") == "ok"
    if not ok:
        for kind in FILE_COLUMNS:
            if row.get(kind) is not None:
                miss(row[kind], f"an error row names a {kind}")
        return bad, 0, 0
    try:
        options = _options(row)
    except ValueError:
        miss("", f"options {row.get('options')!r} are not JSON")
        return bad, 0, 0
    sector = None
    if options.get("sector") is not None:
        try:
            sector = as_sector(options["sector"])
        except LmiconsError as exc:
            miss("", f"options.sector: {exc}")
    h = _exact(row.get("h_exact"))
    if row.get("h_exact") is not None and h is None:
        miss("", f"h_exact {row.get('h_exact')!r} is not a rational")
    files: dict[str, Any] = {}
    for kind in FILE_COLUMNS:
        name = row.get(kind)
        if name is None or not _in_certificates(name) or not (out / name).is_file():
            continue
        try:
            cert = load_certificate(out / name)
            res = (cert.evidence if isinstance(cert, (Counterexample, SectorCounterexample))
                   else cert.check())    # (a DelayCounterexample is re-proved by its check)
        except (LmiconsError, OSError) as exc:
            miss(name, f"{kind}: does not load: {exc}")
            continue
        except Exception as exc:  # noqa: BLE001 - a file is input: it never stops the rest
            miss(name, f"{kind}: its check raised {type(exc).__name__}: {exc}")
            continue
        if not res.valid:
            miss(name, f"{kind}: does not re-prove: {res.reason}")
            continue
        is_cex = isinstance(cert, (Counterexample, SectorCounterexample, DelayCounterexample))
        if is_cex != (kind == "counterexample"):
            miss(name, f"{kind}: the file is a {type(cert).__name__}")
            continue
        if isinstance(cert, (DelayCertificate, DelayCounterexample)) != (
                task == "max-delay" and h is None):
            miss(name, f"{kind}: the file is a {type(cert).__name__}: "
                       + ("a CT delay (max-delay without h) row's files are delay "
                          "certificates and counterexamples" if task == "max-delay" and
                          h is None else "only CT delay (max-delay without h) rows have one"))
            continue
        fgs = cert.graph_set
        if fgs.pointwise and getattr(cert, "h", None) is not None and fgs.bound_h != cert.h:
            miss(name, f"{kind}: the file's graph set is bound to another h than the file's "
                       f"h = {fraction_str(cert.h)}")
            continue
        if row_id(file_graph_dict(fgs, str(task), h), str(task), row.get("h_exact"),
                  options) != rid:
            miss(name, f"{kind}: the file is about another graph set, task, h or options "
                       "than the row (the row id does not match)")
            continue
        # a linear-sector wrapper proves the coupling gamma z at its h (the linear protocol
        # only at gamma h): it is a sector file like the others, never a linear row's proof
        if (sector is not None) != isinstance(cert, SECTOR_FILES) \
                or (sector is not None and cert.sector != sector):
            miss(name, f"{kind}: the file's coupling is not the row's "
                       f"({'sector ' + str(sector) if sector else 'linear'})")
            continue
        if h is not None and getattr(cert, "h", None) != h:
            fh = getattr(cert, "h", None)
            miss(name, f"{kind}: the file's h = {'none' if fh is None else fraction_str(fh)} "
                       f"is not the row's h = {fraction_str(h)}")
            continue
        files[kind] = cert
    checked = len(files)
    cert, cex = files.get("certificate"), files.get("counterexample")
    rf = row.get("certificate") or ""
    cf = row.get("counterexample") or ""

    def same(col: str, want: Any, file: str, what: str) -> None:
        if row.get(col) != want:
            miss(file, f"{col} = {row.get(col)!r} is not {what} = {want!r}")

    if task == "max-h" and cert is not None:
        same("h_lo", float_below(cert.h), rf, "the certificate's h rounded down")
        same("h_lo_exact", fraction_str(cert.h), rf, "the certificate's h")
        same("degree", _degree(cert), rf, "the certificate's degree")
        if "kind" in row:
            same("kind", certificate_rung(cert)[0], rf, "the certificate's kind")
        # (a polytope norm's rates follow from its lambda: it proves them too, issue 25)
        if certificate_rung(cert)[0] != "polytope" and (
                getattr(cert, "rho_c", 0) != 0 or getattr(cert, "kappa", 1) != 1):
            miss(rf, "the certificate claims rates, not the plain consensus of max-h")
    if task == "max-h" and cex is not None:
        same("h_fals", float_above(cex.h), cf, "the counterexample's h rounded up")
        same("h_fals_exact", fraction_str(cex.h), cf, "the counterexample's h")
        if cert is not None and not cert.h < cex.h:
            miss(cf, f"the counterexample's h = {fraction_str(cex.h)} is not above the "
                     f"certificate's h = {fraction_str(cert.h)}")
    if task == "certify" and cert is not None:
        same("degree", _degree(cert), rf, "the certificate's degree")
        rho = _exact(options.get("rho_c", 0))
        kap = _exact(options.get("kappa", 1))
        if rho is not None and cert.rho_c < rho:
            miss(rf, f"the certificate's rho_c = {fraction_str(cert.rho_c)} is below the "
                     f"claimed {fraction_str(rho)}")
        if kap is not None and cert.kappa > kap:
            miss(rf, f"the certificate's kappa = {fraction_str(cert.kappa)} is above the "
                     f"claimed {fraction_str(kap)}")
    if task == "rate" and verdict != "DISPROVED":
        rc, kc = files.get("rho_c_certificate"), files.get("kappa_certificate")
        same("rho_c", float_below(rc.rho_c) if rc is not None else 0.0,
             row.get("rho_c_certificate") or source, "the rho_c certificate's rho_c rounded "
             "down" if rc is not None else "0 (no rho_c certificate)")
        same("kappa", float_above(kc.kappa) if kc is not None else 1.0,
             row.get("kappa_certificate") or source, "the kappa certificate's kappa rounded "
             "up" if kc is not None else "1 (no kappa certificate)")
        if cert is not None and cert.graph_set.pointwise:
            # no CT mode (sampled data, a DT delay): alpha = -ln(kappa)/2 per DT step
            kap = float_above(cert.kappa)
            same("alpha", -0.5 * math.log(kap) if 0 < kap < 1 else 0.0, rf,
                 "-ln(kappa)/2 of the certificate's kappa rounded up (per DT step)")
        elif cert is not None:
            same("alpha", cert.alpha, rf, "the certificate's combined rate")
    if task == "falsify" and cex is not None:
        same("cycle_length", len(cex.cycle), cf, "the counterexample's cycle length")
    if task == "max-delay":
        max_delay_mismatches(row, files, options, h, same, miss)
    # the verdict and its evidence
    named = {k: row.get(k) for k in FILE_COLUMNS if row.get(k) is not None}
    disproofs = 0
    if verdict == "CERTIFIED":  # its certificate: named (trust_problems) and re-proved above
        if task == "falsify":
            miss("", "a falsify row is never CERTIFIED")
    elif verdict == "DISPROVED":
        if "certificate" in named:
            miss(rf, "DISPROVED, but the row names a certificate")
        if task == "max-h" and cex is not None:
            miss(cf, "DISPROVED for every h, but the row's evidence is a counterexample at "
                     "one h")
        if "counterexample" not in named:
            try:
                why = _disproof_again(row, out, options, h)
            except Exception as exc:  # noqa: BLE001 - the row is input, as above
                why = (f"DISPROVED without a file, and deriving its disproof again raised "
                       f"{type(exc).__name__}: {exc}")
            if why is not None:
                miss("", why)
            else:
                disproofs = 1
    elif verdict == "INCONCLUSIVE":
        if "certificate" in named:
            miss(rf, "INCONCLUSIVE, but the row names a certificate")
        if task in ("certify", "falsify") and "counterexample" in named:
            miss(cf, "INCONCLUSIVE, but the row names a counterexample at its h")
    else:
        miss("", f"verdict {verdict!r} is not CERTIFIED, DISPROVED or INCONCLUSIVE")
    if (task == "max-delay" and h is not None and verdict != "DISPROVED"
            and isinstance(row.get("d_fals"), int) and row["d_fals"] > 0
            and "counterexample" not in named):
        # d_fals disproved by one lifted DT mode (a proved eigenvalue outside the unit disk)
        dl = Delay(d=row["d_fals"], structure=options.get("structure", "relative"), ct=False)
        try:
            why = _disproof_again(row, out, options, h, delay=dl,
                                  what=f"d_fals = {row['d_fals']}")
        except Exception as exc:  # noqa: BLE001 - the row is input, as above
            why = (f"d_fals = {row['d_fals']} without a file, and deriving its disproof again "
                   f"raised {type(exc).__name__}: {exc}")
        if why is not None:
            miss("", why)
        else:
            disproofs += 1
    return bad, checked, disproofs
