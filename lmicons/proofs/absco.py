"""The exact check of a balanced polytope norm, real or complex: one verifier for both kinds.

A polytope certificate (:mod:`lmicons.proofs.polytope`, real;
:mod:`lmicons.proofs.complex_polytope`, complex) holds vertices ``v_1 .. v_M`` of ``F^N``
(``F = Q`` or ``Q[i]``), a rational ``lambda`` and, per DT mode ``s`` and vertex ``j``, coefficients
``c_{j,k}`` in ``F`` with ``A_s v_j = sum_k c_{j,k} v_k`` (``A_s = I - h F_s``, ``F_s`` the
reduced generator of :func:`lmicons.model.subspace.rational_reduced`). :func:`verify_absco`
proves, all over the rationals and with no solver:

* ``h > 0`` and ``0 <= lambda < 1``; for a pointwise family (sampled-data agents, DT delays:
  :mod:`lmicons.proofs.scope`) ``h`` is the family's own, and its maps are exact;
* the vertices span ``F^N`` over ``F`` (exact rank ``N``; for ``Q[i]`` the rank of the real
  ``2N x 2M`` matrix ``[[Re V, -Im V], [Im V, Re V]]`` is ``2N``): then every real vector is
  a combination of them and the gauge of ``absco(V)`` is a norm on ``R^N``;
* every identity ``A_s v_j = sum_k c_{j,k} v_k``, exactly;
* every ``sum_k |c_{j,k}| <= lambda``: for a complex ``c = a + b i`` the modulus is
  replaced by a rational upper bound ``u >= |c|`` (:func:`modulus_upper`; ``u^2 >= a^2 +
  b^2`` holds exactly by construction), so the test is sound, and exact for real ``c``.

The coefficients are sparse: a row is a list of ``(k, c_k)`` pairs (the vertices it uses), so
the check costs ``O(m M N |row|)`` exact operations plus ``O(m N^2 M)`` for the images, not
the ``O(m N M^2)`` of dense coefficient matrices.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from fractions import Fraction

import flint

from ..model.graphs import GraphSet
from ..model.subspace import rational_reduced
from .exact import fraction_str, identity
from .scope import exact_problem, level_problem
from .verify import CheckResult, LMICheck

__all__ = ["Gauss", "gauss_str", "modulus_upper", "verify_absco"]

#: A number of ``Q[i]``: (real part, imaginary part)
Gauss = tuple[Fraction, Fraction]

# the relative precision (bits) of the rational upper bounds of the moduli
_BITS = 64


def gauss_str(z: Gauss) -> str:
    """A Gaussian rational as text: ``"a"``, ``"bi"`` or ``"a+bi"`` / ``"a-bi"``.

    Examples
    --------
    >>> F = Fraction
    >>> gauss_str((F(1, 2), F(-3, 4))), gauss_str((F(0), F(1))), gauss_str((F(2), F(0)))
    ('1/2-3/4i', '1i', '2')
    """
    re, im = Fraction(z[0]), Fraction(z[1])
    if im == 0:
        return fraction_str(re)
    tail = f"{fraction_str(abs(im))}i"
    if re == 0:
        return ("-" if im < 0 else "") + tail
    return f"{fraction_str(re)}{'-' if im < 0 else '+'}{tail}"


def modulus_upper(re: Fraction, im: Fraction) -> Fraction:
    """A rational ``u >= |re + i im|``: exact when one part is 0, else within about
    ``2^-64`` relative (``u = ceil(sqrt((re^2 + im^2) 4^K)) / 2^K``, so that ``u^2 >= re^2 +
    im^2`` holds exactly).

    Examples
    --------
    >>> F = Fraction
    >>> modulus_upper(F(3), F(4)), modulus_upper(F(-1, 2), F(0))
    (Fraction(5, 1), Fraction(1, 2))
    >>> u = modulus_upper(F(1), F(1))                  # sqrt(2)
    >>> u * u >= 2, float(u - F(14142135623730951, 10**16)) < 1e-16
    (True, True)
    """
    if im == 0:
        return abs(Fraction(re))
    if re == 0:
        return abs(Fraction(im))
    X = Fraction(re) ** 2 + Fraction(im) ** 2
    p, q = X.numerator, X.denominator
    K = _BITS - (p.bit_length() - q.bit_length()) // 2
    num, den = (p << (2 * K), q) if K >= 0 else (p, q << (-2 * K))
    n = -(-num // den)                                   # ceil(X 4^K)
    r = math.isqrt(n)
    r += 1 if r * r < n else 0                           # ceil(sqrt(n))
    return Fraction(r, 1 << K) if K >= 0 else Fraction(r << -K)


def _q(x: Fraction) -> flint.fmpq:
    return flint.fmpq(x.numerator, x.denominator)


def _frac(v: flint.fmpq) -> Fraction:
    return Fraction(int(v.p), int(v.q))


def verify_absco(
    gs: GraphSet,
    h: Fraction,
    lam: Fraction,
    vertices: Sequence[Sequence[Fraction]],
    rows: Mapping[str, Sequence[Sequence[tuple[int, Fraction, Fraction]]]],
    *,
    imag: Sequence[Sequence[Fraction]] | None = None,
) -> CheckResult:
    """Prove (or refute) exactly that every DT map ``I - h F_s`` maps the vertices into
    ``lambda absco(V)`` and that the vertices span: the common check of both polytope kinds.

    Parameters
    ----------
    gs : GraphSet
        Exact weights (and agent) are used.
    h, lam : Fraction
    vertices : M x N rationals
        The real parts of the vertices (the vertices, for a real polytope).
    rows : mapping graph name -> M rows
        Row ``j``: the pairs ``(k, re, im)`` (``k`` 0-based) of the coefficients of
        ``A_s v_j`` on the vertices it uses.
    imag : M x N rationals, optional
        The imaginary parts of the vertices: given, the polytope is complex (its check
        requires complex rank ``N``; the coefficients may be complex); None, it is real (the
        coefficients must be real).

    Returns
    -------
    CheckResult
        Valid iff every condition holds; ``checks`` holds one entry per graph.

    Examples
    --------
    ``path-3`` at ``h = 1/2`` (as :func:`lmicons.proofs.polytope.verify_polytope`): ``A e_1 =
    (e_1 + e_2) / 2`` is half the third vertex, ``A e_2 = -e_2 / 2``, ``A (e_1 + e_2) =
    e_1 / 2``.

    >>> F = Fraction
    >>> gs = GraphSet.example("path-3")
    >>> V = [[F(1), F(0)], [F(0), F(1)], [F(1), F(1)]]
    >>> rows = {"P3": [[(2, F(1, 2), F(0))], [(1, F(-1, 2), F(0))], [(0, F(1, 2), F(0))]]}
    >>> verify_absco(gs, F(1, 2), F(1, 2), V, rows).valid
    True
    >>> rows["P3"][2] = [(0, F(0), F(1, 2))]            # i/2 e_1: complex, in a real polytope
    >>> verify_absco(gs, F(1, 2), F(1, 2), V, rows).reason[:36]
    'DT P3: vertex 3 has a complex coeffi'
    """
    t0 = time.perf_counter()
    h, lam = Fraction(h), Fraction(lam)
    N = gs.dim
    names = list(gs.graph_names)
    field = "" if imag is None else ", moduli bounded above by rationals"

    def bad(reason: str, checks: Sequence[LMICheck] = ()) -> CheckResult:
        return CheckResult(False, reason, tuple(checks), time.perf_counter() - t0)

    if h <= 0:
        return bad(f"h = {fraction_str(h)} is not > 0")
    lev = level_problem(gs, h) or exact_problem(gs, "polytope")
    if lev:        # a pointwise family at another h, or maps known only in ball arithmetic
        return bad(lev)
    if not 0 <= lam < 1:
        return bad(f"lambda = {fraction_str(lam)} is not in [0, 1): the polytope norm would "
                   "not prove contraction")
    M = len(vertices)
    if M == 0 or any(len(v) != N for v in vertices) or (
            imag is not None and (len(imag) != M or any(len(v) != N for v in imag))):
        return bad(f"the vertices must be a non-empty list of vectors of length N = {N}")
    Vr = flint.fmpq_mat(N, M, [_q(Fraction(vertices[j][i])) for i in range(N)
                               for j in range(M)])
    Vi = None if imag is None else flint.fmpq_mat(
        N, M, [_q(Fraction(imag[j][i])) for i in range(N) for j in range(M)])
    if Vi is None:
        rank = Vr.rank()
    else:
        big = flint.fmpq_mat(2 * N, 2 * M)
        for i in range(N):
            for j in range(M):
                big[i, j] = big[N + i, M + j] = Vr[i, j]
                big[N + i, j] = Vi[i, j]
                big[i, M + j] = -Vi[i, j]
        rank = big.rank() // 2
    if rank != N:
        what = "a subspace" if Vi is None else "a complex subspace"
        return bad(f"the {M} vertices span {what} of dimension {rank} < N = {N}: "
                   "absco(V) has empty interior and its gauge is not a norm")
    unknown = sorted(set(rows) - set(names))
    if unknown:
        return bad(f"coefficients for unknown graph(s) {', '.join(unknown)} (graphs of "
                   f"{gs.name!r}: {', '.join(names)})")
    missing = [g for g in names if g not in rows]
    if missing:
        return bad(f"no coefficients for graph(s) {', '.join(missing)}: every DT mode needs "
                   "one row per vertex")
    cols_r = [[Vr[i, k] for i in range(N)] for k in range(M)]
    cols_i = None if Vi is None else [[Vi[i, k] for i in range(N)] for k in range(M)]
    hq = _q(h)
    zero = flint.fmpq(0)
    checks: list[LMICheck] = []
    worst = Fraction(0)
    for name, Lr in zip(names, rational_reduced(gs), strict=True):
        grows = rows[name]
        if len(grows) != M:
            return bad(f"DT {name}: {len(grows)} coefficient rows for {M} vertices", checks)
        A = identity(N) - Lr * hq
        Wr = A * Vr
        Wi = None if Vi is None else A * Vi
        sums = []
        for j, row in enumerate(grows):
            seen = set()
            er = [zero] * N
            ei = [zero] * N
            total = Fraction(0)
            for k, cre, cim in row:
                if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < M:
                    return bad(f"DT {name}: vertex {j + 1} uses vertex {k!r}, not one of "
                               f"1..{M}", checks)
                if k in seen:
                    return bad(f"DT {name}: vertex {j + 1} names vertex {k + 1} twice", checks)
                seen.add(k)
                cre, cim = Fraction(cre), Fraction(cim)
                if cim and cols_i is None:
                    return bad(f"DT {name}: vertex {j + 1} has a complex coefficient in a "
                               "real polytope", checks)
                total += modulus_upper(cre, cim)
                a, b = _q(cre), _q(cim)
                vr = cols_r[k]
                if cols_i is None:
                    for i in range(N):
                        er[i] += a * vr[i]
                else:
                    vi = cols_i[k]
                    for i in range(N):
                        er[i] += a * vr[i] - b * vi[i]
                        ei[i] += a * vi[i] + b * vr[i]
            for i in range(N):
                dr = Wr[i, j] - er[i]
                di = zero if Wi is None else Wi[i, j] - ei[i]
                if dr != 0 or di != 0:
                    checks.append(LMICheck(f"DT {name}: A V = V C", False, "exact (fmpq)"))
                    diff = (fraction_str(_frac(dr)) if Wi is None
                            else gauss_str((_frac(dr), _frac(di))))
                    return bad(f"DT {name}: (I - h Lrat) v_{j + 1} != sum_k c_k v_k (component "
                               f"{i + 1} differs by {diff})", checks)
            sums.append(total)
        jmax = max(range(M), key=lambda j: sums[j])
        worst = max(worst, sums[jmax])
        if sums[jmax] > lam:
            checks.append(LMICheck(f"DT {name}: sum |c| <= lambda", False, "exact (fmpq)"))
            return bad(f"DT {name}: the coefficients of vertex {jmax + 1} sum to "
                       f"{float(sums[jmax]):.12g} > lambda = {float(lam):.12g} in absolute "
                       "value" + ("" if Vi is None else " (rational upper bounds of the "
                                  "moduli)"), checks)
        checks.append(LMICheck(f"DT {name}: A V = V C, |C|_1 <= lambda", True,
                               f"exact (fmpq), max column sum ~ {float(sums[jmax]):.12g}"))
    span = (f"the vertices span R^{N}" if Vi is None else
            f"the vertices span C^{N} over C (so every real vector is a complex combination "
            "of them)")
    return CheckResult(True, f"every DT map maps the {M} vertices into lambda absco(V) "
                             f"exactly (largest coefficient sum {float(worst):.12g} <= lambda "
                             f"= {float(lam):.12g} < 1{field}) and {span}",
                       tuple(checks), time.perf_counter() - t0)
