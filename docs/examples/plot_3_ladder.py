"""
The directed switching pair: the ladder of certificate kinds
=============================================================

``directed-switching-pair`` switches between two directed graphs on five agents with the same
spectrum (the paper's Example 1 graph and a relabelled copy). Each graph alone allows
``h < h_nec = 0.8112``; under switching no theorem of the paper applies. lmicons brackets the
true limit from both sides: below by an exact certificate, above by a switching cycle that
provably does not converge (``h_fals``). The default ``max_certified_h`` climbs a ladder of
certificate kinds, each started from the best level below it: the stochastic bound, a common
quadratic Lyapunov function (CQLF), then an invariant polytope grown from the cycle behind
``h_fals``. Here the polytope meets the cycle: the bracket closes to 5e-7. This is
``lmicons max-h directed-switching-pair``.
"""

import lmicons
from lmicons.proofs.exact import decimal_str  # printed lower bounds round down, upper bounds up

gs = lmicons.GraphSet.example("directed-switching-pair")
res = lmicons.max_certified_h(gs)  # the default ladder
print(res)

# %%
# The ladder, rung by rung
# ------------------------
# Each rung is a kind of certificate (``LadderStep.kind``) at an order; ``size`` is what its
# cost grows with (the dimension ``n - 1`` for the CQLF, the number of vertices for the
# polytope). ``bracket`` is ``(h_fals - h_lo) / h_fals`` after the rung. The ladder stops once
# the bracket is narrower than its target (0.5%): the rungs above the polytope (SOS degrees,
# path-complete orders) are not needed here.

print(f"{'rung':<12}  {'kind':<11}  {'size':>4}  {'h_lo (certified)':>16}  {'bracket':>9}")
for rung in res.ladder:
    h_lo = "-" if rung.h_lo is None else decimal_str(rung.h_lo, 10, up=False)
    print(f"{rung.name:<12}  {rung.kind:<11}  {rung.size:>4}  {h_lo:>16}  "
          f"{rung.bracket:>9.2e}")
print(res.kind, res.falsified_gap)

# %%
# Every kind, one at a time
# -------------------------
# ``method=`` asks for one kind alone, whatever the default ladder would do: polynomial
# Lyapunov functions of degree 4 and 6 (SOS certificates) and path-complete Lyapunov
# functions (quadratic pieces on De Bruijn graphs of order 1-3). Each certifies more than the
# CQLF, none reaches the polytope: their conditions are only sufficient, while the polytope is
# built from the spectrum-maximizing cycle itself.

sos = lmicons.max_certified_h(gs, method="sos", degree=6)
pc = lmicons.max_certified_h(gs, method="path-complete", order=3)
rows = [(f"{s.name}", s.h_lo) for r in (res, sos, pc) for s in r.ladder
        if s.h_lo is not None and (r is res or s.kind != "cqlf")]
for name, h in rows:
    print(f"{name:<22} {decimal_str(h, 10, up=False)}")

# %%
# Both ends are re-proved exactly
# -------------------------------
# The polytope certificate at ``h_lo`` (rational vertices and, for every vertex and DT map,
# rational coefficients whose absolute sums stay below ``lambda < 1``) and the diverging
# cycle at ``h_fals`` are checked again with no solver, as ``lmicons check`` would.

print(res.certificate.check())
cex = res.counterexample
print(len(cex.cycle), "steps:", cex.check().valid, cex.check().method)

# %%
# Where the true limit lies
# -------------------------
# The certified ``h_lo`` of every rung against the proved upper ends: the cycle diverges from
# ``h_fals`` on and each DT mode alone fails from ``h_nec``. Above the line the default
# ladder, below it the kinds asked for one at a time (:func:`lmicons.plot_ladder`: the figure
# ``lmicons max-h GRAPHS --plot F`` writes). The polytope's ``h_lo`` and ``h_fals`` coincide
# at this scale: the true limit of consensus under arbitrary switching is known to 5e-7.

fig = lmicons.plot_ladder(res, sos, pc, bracket=False)   # the figure of `max-h --plot`
