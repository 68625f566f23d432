"""
Communication delays: the largest tau against the graph set
===========================================================

Agent ``i`` hears its neighbours ``tau`` time units late: ``x'(t) = -L_s x(t - tau)`` in each
CT mode (the *relative* structure of Olfati-Saber and Murray), the network switching among its
graphs arbitrarily fast. One graph alone reaches consensus exactly for
``tau < pi / (2 lambda_max)`` (undirected); a switched network for no ``tau`` above its
smallest single-mode limit ``tau_nec``.

:func:`lmicons.max_delay` brackets the largest ``tau``: ``tau_lo`` proved by one exact
Lyapunov-Krasovskii certificate (the Wirtinger-based functional) on all of ``[0, tau_lo]``,
``tau_fals`` disproved by one mode whose characteristic quasi-polynomial has a root with
``Re s > 0`` (enclosed in ball arithmetic). This is ``lmicons max-delay GRAPHS``.
"""

import matplotlib.pyplot as plt
import numpy as np

import lmicons

sets = {
    "path-3 (1 graph)": lmicons.GraphSet.example("path-3"),
    "paper-example-2": lmicons.GraphSet.example("paper-example-2"),
    "random, n=5, m=2": lmicons.random_graph_set("random-undirected", 5, 2, p="0.5", seed=1),
    "random, n=5, m=3": lmicons.random_graph_set("random-undirected", 5, 3, p="0.5",
                                                 weights=[1, 2], seed=3),
}
results = {name: lmicons.max_delay(gs, rtol=1e-2) for name, gs in sets.items()}
for name, r in results.items():
    print(f"{name:<20} tau_lo = {r.tau_lo:.5f}   tau_nec = {r.tau_nec:.5f}   "
          f"tau_fals = {r.tau_fals:.5f}   ({r.fraction:.3f} of tau_nec)")

# %%
# The figure
# ----------
# Per set: every mode's exact limit alone (grey ticks), the certified ``[0, tau_lo]`` (green)
# and the smallest ``tau`` proved to fail (red). The true limit of the switched network lies
# between the green bar and the red mark, which sits ``1e-9`` above the lowest grey tick.

fig, ax = plt.subplots(figsize=(8, 4.6))
for i, r in enumerate(results.values()):
    ax.barh(i, r.tau_lo, color="tab:green", alpha=0.7,
            label="certified: every tau in [0, tau_lo]" if i == 0 else None)
    for m in r.mode_limits:
        ax.plot([m.tau_star] * 2, [i - 0.35, i + 0.35], color="0.4", lw=1.5,
                label="one mode alone: pi / (2 lambda_max)" if i == 0 and m is r.mode_limits[0]
                else None)
    ax.plot(r.tau_fals, i, "v", color="tab:red", ms=9,
            label="disproved (a root with Re s > 0)" if i == 0 else None)
ax.set_yticks(np.arange(len(results)), list(results))
ax.invert_yaxis()
ax.set_xlabel("communication delay tau")
ax.set_title("largest CT delay: certified tau_lo, disproved tau_fals, single-mode limits")
ax.legend(loc="upper center", bbox_to_anchor=(0.4, -0.16), ncol=2, fontsize=8)
fig.tight_layout()

# %%
# The proofs
# ----------
# Both sides re-check with no solver: the certificate's matrix inequalities over the
# rationals, the counterexample's root by a Krawczyk test.

r = results["paper-example-2"]
print(r.certificate)
print(r.certificate.check().reason)
print(r.counterexample.check().reason)
