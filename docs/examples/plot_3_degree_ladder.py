"""
The directed switching pair: the bracket by degree
==================================================

``directed-switching-pair`` switches between two directed graphs on five agents with the same
spectrum (the paper's Example 1 graph and a relabelled copy). Each graph alone allows
``h < h_nec = 0.8112``; under switching no theorem of the paper applies. lmicons brackets the
true limit from both sides: below by an exact Lyapunov certificate, above by a switching cycle
that provably does not converge (``h_fals``). A common quadratic Lyapunov function (degree 2)
leaves a gap; polynomial Lyapunov functions of degree 4 and 6 (SOS certificates, checked
exactly) close most of it. This is ``lmicons max-h directed-switching-pair``.
"""

import matplotlib.pyplot as plt

import lmicons
from lmicons.exact import decimal_str  # printed lower bounds round down, upper bounds up

gs = lmicons.GraphSet.example("directed-switching-pair")
res = lmicons.max_certified_h(gs)  # degree="auto": the CQLF, the cycle search, the ladder
print(res)

# %%
# The ladder, rung by rung
# ------------------------
# Each rung is a Lyapunov function of degree ``2d`` in the ``n - 1`` disagreement
# coordinates; its *lifted size* ``M`` (the size of ``P`` and of every Gram matrix) grows
# like ``C(n + d - 2, d)``. Each rung starts from the level the one below certified, so the
# ladder never goes down. ``bracket`` is ``(h_fals - h_lo) / h_fals``.

print(f"{'degree':>6}  {'lifted size':>11}  {'h_lo (certified)':>16}  {'bracket':>8}"
      f"  {'solves':>6}")
for rung in res.ladder:
    h_lo = decimal_str(rung.h_lo, 10, up=False)
    print(f"{rung.degree:>6}  {rung.lifted_size:>11}  {h_lo:>16}  "
          f"{rung.bracket:>8.2%}  {rung.solves:>6}")

# %%
# Both ends are re-proved exactly
# -------------------------------
# The certificate at ``h_lo`` (a degree-6 polynomial ``V``: ``P`` and one Gram matrix per
# condition, exact rationals) and the diverging cycle at ``h_fals`` are checked again with
# no solver, as ``lmicons check`` would.

print(res.certificate.method, "->", res.certificate.check().valid)
cex = res.counterexample
print(len(cex.cycle), "steps:", cex.check().valid, cex.check().method)

# %%
# Where the true limit lies
# -------------------------
# Certified ``h_lo`` per degree against the proved upper ends: no CQLF exists above the
# degree-2 rung's proved end, the cycle diverges from ``h_fals`` on, and each DT mode alone
# fails from ``h_nec``. The true limit of consensus under arbitrary switching lies in the
# shaded band.

degrees = [rung.degree for rung in res.ladder]
h_los = [rung.h_lo for rung in res.ladder]
no_cqlf = res.ladder[0].h_hi_proved

fig, ax = plt.subplots(figsize=(7, 4.2))
ax.axhspan(res.h_lo, res.h_fals, color="tab:orange", alpha=0.25,
           label=f"true limit in [{decimal_str(res.h_lo, 5, up=False)}, "
                 f"{decimal_str(res.h_fals, 5, up=True)}]")
ax.plot(degrees, h_los, "o-", color="tab:blue", label="h_lo (certified, exact)")
for d, h in zip(degrees, h_los, strict=True):
    ax.annotate(decimal_str(h, 5, up=False), (d, h), textcoords="offset points", xytext=(8, -12))
ax.axhline(res.h_fals, color="tab:red", ls="--", label="h_fals (diverging cycle, exact)")
ax.axhline(res.h_nec, color="black", ls=":", label="h_nec (each DT mode alone)")
ax.axhline(no_cqlf, color="tab:gray", ls="-.", lw=1, label="no CQLF above (proved)")
ax.set_xticks(degrees)
ax.set_xlim(min(degrees) - 0.5, max(degrees) + 1.0)
ax.set_xlabel("degree of the Lyapunov function V")
ax.set_ylabel("sampling period h")
ax.set_title("directed-switching-pair: the bracket by degree")
ax.legend(loc="lower right", fontsize=8)
fig.tight_layout()

# %%
# One claim at a time
# -------------------
# :func:`lmicons.certify` climbs the same ladder for one ``h``: at ``h = 0.79`` no quadratic
# ``V`` exists, a quartic one does.

print(lmicons.certify(gs, "0.79", degree=2).verdict)
r = lmicons.certify(gs, "0.79")
print(r.verdict, r.certificate.degree, r.certificate.method)
