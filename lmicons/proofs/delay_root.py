"""Delay counterexamples: one CT mode whose delayed system does not reach consensus (issue 26).

Under arbitrary switching the signal may stay in one mode ``g`` forever, so one mode that fails
at ``tau`` disproves consensus at ``tau``. Two kinds, file format
``lmicons-delay-counterexample/1`` (:class:`DelayCounterexample`):

* ``"root"`` (relative structure): a root ``s`` with ``Re s > 0`` of the characteristic
  quasi-polynomial ``det(s I + e^{-s tau} Lrat_g) = prod_i (s + mu_i e^{-s tau})`` (``mu_i``
  the eigenvalues of ``Lrat_g``; the product from a triangular form of ``Lrat_g``). Then
  ``y(t) = e^{s t} v`` (``Lrat_g v = mu v``) solves ``y' = -Lrat_g y(t - tau)`` and grows: its
  real or imaginary part is a real solution that does not decay. The file holds a square
  ``B`` (centre and half-width, exact decimals); the check encloses the eigenvalues of the
  exact ``Lrat_g`` (:func:`lmicons.model.subspace.eigenvalue_enclosures`: every ball holds an
  eigenvalue) and proves, in 256-bit ball arithmetic, for one eigenvalue ball ``m`` the
  Krawczyk inclusion ``K(B) = c - Y f(c) + (1 - Y f'(B)) (B - c)`` in ``B``
  (``f(s) = s + mu e^{-s tau}`` for every ``mu`` in ``m``, ``Y`` a point near ``1/f'(c)``):
  then ``N(s) = s - Y f(s)`` maps ``B`` into itself (the mean value theorem for an analytic
  ``f`` on the convex ``B``, its derivative's values in the rectangle ``f'(B)``), so it has a
  fixed point there (Brouwer), a root of ``f``; and ``Re B > 0``.
* ``"kernel"`` (both structures): ``Lrat_g`` is singular (exactly: ``det = 0``), i.e. ``G_g``
  has no directed spanning tree; then ``L_g c = 0`` for some ``c`` not in ``span{1}`` and the
  constant ``x = c`` solves both ``x' = -L_g x(t - tau)`` and ``x' = -D_g x + A_g x(t - tau)``
  without consensus, at every ``tau >= 0``.

The neighbours structure has no ``"root"`` kind: a root of ``det(s I + D - e^{-s tau} A)`` with
``Re s >= 0`` is ``0`` (take the largest ``|v_i|`` of a null vector: ``|s + d_i| <= d_i``), so a
single mode with a spanning tree converges at every ``tau`` (proofs/README.md).

:func:`mode_limit` encloses the exact limit of one relative mode: ``tau*_g = min_i (pi/2 -
|arg mu_i|) / |mu_i|`` (Olfati-Saber and Murray, IEEE TAC 49 (2004), Theorem 10 for undirected
graphs, where it is ``pi / (2 lambda_max)``; the same crossing for complex ``mu``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import flint

from ..errors import CertificateError, GraphSetError
from ..model.graphs import GraphSet
from ..model.subspace import eigenvalue_enclosures, rational_reduced
from .exact import arb_lower, arb_upper, fraction_str
from .jsonio import VERSION, JSONFile, exact_rational, now
from .verify import CheckResult, LMICheck

__all__ = ["DELAY_COUNTEREXAMPLE_FORMAT", "DelayCounterexample", "KINDS_OF_ROOT",
           "krawczyk_root", "mode_limit", "verify_delay_counterexample"]

DELAY_COUNTEREXAMPLE_FORMAT = "lmicons-delay-counterexample/1"
#: the kinds of delay counterexample
KINDS_OF_ROOT = ("root", "kernel")
#: working precision of the ball arithmetic (bits)
PREC = 256


def _arb(x: Fraction) -> flint.arb:
    return flint.arb(flint.fmpq(x.numerator, x.denominator))


def mode_limit(gs: GraphSet, s: int) -> tuple[Fraction, Fraction] | None:
    """Rigorous enclosure ``(lo, hi)`` of the exact delay limit ``tau*`` of relative mode ``s``
    alone: ``min_i (pi/2 - |arg mu_i|) / |mu_i|`` over the eigenvalues of ``Lrat_s``; None
    when some eigenvalue ball is not strictly in the right half-plane (no spanning tree: the
    mode never converges).

    Examples
    --------
    >>> import math
    >>> lo, hi = mode_limit(GraphSet.example("path-3"), 0)      # lambda_max = 3
    >>> round(float(lo), 12), round(math.pi / 6, 12), float(hi - lo) < 1e-30
    (0.523598775598, 0.523598775598, True)
    """
    best_lo = best_hi = None
    enclosures = eigenvalue_enclosures(gs, s)
    if enclosures is None:          # beyond the enclosures' size gate: not decided here
        return None
    with flint.ctx.workprec(PREC):
        half_pi = flint.arb.pi() / 2
        for mu in enclosures:
            if not mu.real > 0:
                return None
            v = (half_pi - abs(mu.arg())) / abs(mu)
            lo, hi = arb_lower(v), arb_upper(v)
            best_lo = lo if best_lo is None else min(best_lo, lo)
            best_hi = hi if best_hi is None else min(best_hi, hi)
    if best_lo is None or best_hi is None:
        return None
    return best_lo, best_hi


def krawczyk_root(mu: flint.acb, tau: Fraction, re: Fraction, im: Fraction,
                  radius: Fraction) -> bool:
    """Whether the square ``B = [re +- radius] + i [im +- radius]`` provably holds a root of
    ``s + mu e^{-s tau}`` for every ``mu`` in the ball ``mu``, with ``Re B > 0``.

    Examples
    --------
    >>> import math
    >>> mu = flint.acb(3)                          # at tau = pi/6 the root is 3i
    >>> t = Fraction(5236, 10000)                  # just above pi/6 = 0.523599
    >>> krawczyk_root(mu, t, Fraction(1, 10**5), Fraction(3), Fraction(1, 10**8))
    False
    >>> krawczyk_root(mu, t, Fraction("3.17805e-6"), Fraction("2.999995008"), Fraction(1, 10**8))
    True
    """
    if radius <= 0:
        return False
    with flint.ctx.workprec(PREC):
        t = _arb(tau)
        c = flint.acb(_arb(re), _arb(im))
        r = _arb(radius)
        B = flint.acb(flint.arb(_arb(re), r), flint.arb(_arb(im), r))
        if not B.real > 0:
            return False
        fc = c + mu * (-c * t).exp()
        dfc = 1 - t * mu * (-c * t).exp()
        if not dfc.is_finite() or dfc.contains(0):
            return False
        # Y: a point (exact) near 1/f'(c); any Y != 0 is sound
        approx = complex(float(dfc.real.mid()), float(dfc.imag.mid()))
        if approx == 0:
            return False
        y = 1 / approx
        if y == 0 or not (math.isfinite(y.real) and math.isfinite(y.imag)):
            return False
        Y = flint.acb(_arb(Fraction(y.real)), _arb(Fraction(y.imag)))
        dfB = 1 - t * mu * (-B * t).exp()
        K = c - Y * fc + (1 - Y * dfB) * (B - c)
        return bool(B.contains(K))


def verify_delay_counterexample(gs: GraphSet, structure: str, graph: str, tau: Fraction,
                                kind: str, root: tuple[Fraction, Fraction, Fraction] | None,
                                mu_hint: complex | None = None) -> CheckResult:
    """Re-prove a delay counterexample (see the module docstring); no solver.

    Parameters
    ----------
    gs : GraphSet
    structure : {"relative", "neighbours"}
    graph : str
        The mode held forever.
    tau : Fraction
        ``>= 0``.
    kind : {"root", "kernel"}
    root : (re, im, radius) or None
        The square of a ``"root"`` counterexample.
    mu_hint : complex, optional
        The eigenvalue the root belongs to (only orders the eigenvalue balls tried).

    Examples
    --------
    >>> gs = GraphSet.example("path-3")
    >>> B = (Fraction("3.17805e-6"), Fraction("2.999995008"), Fraction(1, 10**8))
    >>> verify_delay_counterexample(gs, "relative", "P3", Fraction(5236, 10000), "root", B).valid
    True
    >>> r = verify_delay_counterexample(gs, "relative", "P3", Fraction(1, 2), "root", B)
    >>> r.valid, r.reason[-22:]
    (False, '(Krawczyk test failed)')
    """
    t0 = time.perf_counter()
    checks: list[LMICheck] = []

    def done(ok: bool, reason: str) -> CheckResult:
        return CheckResult(ok, reason, tuple(checks), time.perf_counter() - t0)

    tau = Fraction(tau)
    if gs.agent is not None:
        return done(False, "delay counterexamples cover single integrators only")
    if structure not in ("relative", "neighbours"):
        return done(False, f"unknown delay structure {structure!r}")
    if tau < 0:
        return done(False, f"tau = {fraction_str(tau)} is negative")
    if graph not in gs.graph_names:
        return done(False, f"graph {graph!r} is not in the graph set")
    s = gs.graph_names.index(graph)
    if kind == "kernel":
        det = rational_reduced(gs)[s].det()
        checks.append(LMICheck(f"det Lrat_{graph} = 0", det == 0, "exact (fmpq)"))
        if det != 0:
            return done(False, f"Lrat_{graph} is not singular (det = {det}): the graph has a "
                               "directed spanning tree")
        return done(True, f"Lrat_{graph} is singular exactly: G_{graph} has no directed "
                          f"spanning tree, and a constant disagreement c (L c = 0, c not in "
                          f"span 1) never decays in that mode, at every tau")
    if kind != "root":
        return done(False, f"unknown counterexample kind {kind!r} (expected root or kernel)")
    if structure != "relative":
        return done(False, "the neighbours structure has no root with Re s > 0 but s = 0 "
                           "(proofs/README.md): only the kernel kind applies")
    if root is None:
        return done(False, "a root counterexample needs its square (re, im, radius)")
    re, im, radius = root
    enclosures = eigenvalue_enclosures(gs, s)
    if enclosures is None:
        return done(False, f"no rigorous eigenvalue enclosure of Lrat_{graph} at dimension "
                           f"{gs.dim} (beyond the size gate, or the time limit passed)")
    balls = list(enclosures)
    if mu_hint is not None:
        balls.sort(key=lambda b: abs(complex(float(b.real.mid()), float(b.imag.mid()))
                                     - mu_hint))
    for mu in balls:
        if krawczyk_root(mu, tau, re, im, radius):
            checks.append(LMICheck("Krawczyk K(B) in B, Re B > 0", True,
                                   f"arb ball arithmetic ({PREC} bits)"))
            mu_c = complex(float(mu.real.mid()), float(mu.imag.mid()))
            return done(True, f"s + mu e^(-s tau) has a root with Re s >= "
                              f"{float(re - radius):.6g} > 0 in the square (mu = "
                              f"{mu_c.real:.10g}{mu_c.imag:+.10g}i, an eigenvalue of "
                              f"Lrat_{graph}): mode {graph} alone diverges at tau = "
                              f"{fraction_str(tau)}")
    checks.append(LMICheck("Krawczyk K(B) in B, Re B > 0", False,
                           f"arb ball arithmetic ({PREC} bits)"))
    return done(False, f"no eigenvalue ball of Lrat_{graph} gives a proved root of s + mu "
                       "e^{-s tau} in the square (Krawczyk test failed)")


@dataclass(frozen=True)
class DelayCounterexample(JSONFile):
    """One CT mode that does not reach consensus with the delay ``tau``.

    Attributes
    ----------
    graph_set : GraphSet
    structure : str
    graph : str
        The mode held forever.
    tau : Fraction
    kind : str
        ``"root"`` or ``"kernel"``.
    root : (Fraction, Fraction, Fraction) or None
        ``(re, im, radius)`` of the square holding the root (kind ``"root"``).
    mu_hint : complex or None
        The eigenvalue of ``Lrat_graph`` the root belongs to (approximate; not part of the
        proof).
    created : str

    Examples
    --------
    >>> gs = GraphSet.example("path-3")
    >>> B = (Fraction("3.17805e-6"), Fraction("2.999995008"), Fraction(1, 10**8))
    >>> cex = DelayCounterexample(gs, "relative", "P3", Fraction(5236, 10000), "root", B)
    >>> cex.check().valid, DelayCounterexample.from_dict(cex.to_dict()) == cex
    (True, True)
    """

    graph_set: GraphSet
    structure: str
    graph: str
    tau: Fraction
    kind: str
    root: tuple[Fraction, Fraction, Fraction] | None = None
    mu_hint: complex | None = field(default=None, compare=False)
    created: str = field(default="", compare=False)

    def check(self) -> CheckResult:
        """Re-prove it (ball arithmetic or an exact determinant; no solver)."""
        return verify_delay_counterexample(self.graph_set, self.structure, self.graph,
                                           self.tau, self.kind, self.root, self.mu_hint)

    @property
    def growth(self) -> float | None:
        """A lower bound of ``Re s`` (the growth rate) of a ``"root"`` counterexample."""
        return None if self.root is None else float(self.root[0] - self.root[2])

    @property
    def claim(self) -> str:
        gs, t = self.graph_set, fraction_str(self.tau)
        mode = ("x'(t) = -L x(t - tau)" if self.structure == "relative"
                else "x'(t) = -D x(t) + A x(t - tau)")
        why = (f"the characteristic quasi-polynomial det(s I + e^(-s tau) Lrat) of mode "
               f"{self.graph} has a root with Re s > 0 (enclosed rigorously)"
               if self.kind == "root" else
               f"G_{self.graph} has no directed spanning tree (a constant disagreement stays)")
        return (f"Consensus under arbitrary switching of the CT modes {mode} (structure "
                f"{self.structure}) on graph set {gs.name!r} is false at tau = {t}: {why}, "
                f"so staying in mode {self.graph} forever keeps the agents apart.")

    def to_dict(self) -> dict[str, Any]:
        root = None
        if self.root is not None:
            re, im, rad = self.root
            root = {"re": fraction_str(re), "im": fraction_str(im), "radius": fraction_str(rad)}
        hint = None if self.mu_hint is None else [self.mu_hint.real, self.mu_hint.imag]
        return {
            "format": DELAY_COUNTEREXAMPLE_FORMAT,
            "claim": self.claim,
            "structure": self.structure,
            "graph": self.graph,
            "tau": fraction_str(self.tau),
            "kind": self.kind,
            "root": root,
            "approximately": {"tau": float(self.tau), "mu": hint,
                              "re_s": None if self.root is None else float(self.root[0]),
                              "im_s": None if self.root is None else float(self.root[1])},
            "graph_set": self.graph_set.to_dict(),
            "provenance": {"lmicons": VERSION, "created": self.created or now()},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "counterexample"
                  ) -> DelayCounterexample:
        """Read it from its JSON dictionary (exact strings)."""
        if not isinstance(data, dict):
            raise CertificateError(f"{source}: not a JSON object")
        missing = [k for k in ("structure", "graph", "tau", "kind", "graph_set")
                   if k not in data]
        if missing:
            raise CertificateError(f"{source}: missing key(s) {', '.join(missing)}")
        if data.get("format") != DELAY_COUNTEREXAMPLE_FORMAT:
            raise CertificateError(f"{source}: unknown format {data.get('format')!r} "
                                   f"(expected {DELAY_COUNTEREXAMPLE_FORMAT!r})")
        try:
            gs = GraphSet.from_dict(data["graph_set"], source=f"{source}: graph_set")
        except GraphSetError as exc:
            raise CertificateError(str(exc)) from None
        root = data.get("root")
        parsed = None
        if root is not None:
            if not isinstance(root, dict) or any(k not in root for k in ("re", "im", "radius")):
                raise CertificateError(f"{source}: root must be an object with re, im, radius")
            parsed = tuple(exact_rational(root[k], f"root.{k}", source)
                           for k in ("re", "im", "radius"))
        hint = (data.get("approximately") or {}).get("mu")
        mu = None
        if isinstance(hint, list) and len(hint) == 2:
            try:
                mu = complex(float(hint[0]), float(hint[1]))
            except (TypeError, ValueError):
                mu = None
        prov = data.get("provenance") or {}
        return cls(gs, str(data["structure"]), str(data["graph"]),
                   exact_rational(data["tau"], "tau", source), str(data["kind"]), parsed, mu,
                   created=str(prov.get("created", "")))

    def __str__(self) -> str:
        what = (f"a root s = {float(self.root[0]):.6g}{float(self.root[1]):+.6g}i"
                if self.root is not None else "no spanning tree")
        return (f"Delay counterexample for {self.graph_set.name!r} at tau = "
                f"{fraction_str(self.tau)} ({self.structure}): mode {self.graph} alone, "
                f"{what}")
