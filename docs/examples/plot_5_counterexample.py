"""
A counterexample: a switching cycle that never converges
========================================================

On ``directed-switching-pair`` each DT mode alone converges for every ``h < h_nec = 0.8112``.
Switching between them is less forgiving: at ``h = 0.81`` :func:`lmicons.find_counterexample`
finds a short cycle of DT steps whose transition matrix has spectral radius above 1, proves it
exactly (Schur-Cohn on its rational characteristic polynomial) and returns a counterexample
file anyone can re-check. Repeating the cycle keeps the agents apart forever.
"""

import lmicons
from lmicons.counterexamples.cycles import cycle_str
from lmicons.proofs.exact import decimal_str

gs = lmicons.GraphSet.example("directed-switching-pair")
h = "0.81"
r = lmicons.find_counterexample(gs, h)
print(r)

# %%
# The evidence
# ------------
# ``T = A_k ... A_1`` with ``A = I - h L_g`` per DT step, formed over the rationals in the
# basis ``y_i = x_i - x_n``; ``rho(T) >= 1`` is decided exactly.

cex = r.counterexample
check = cex.check()
print(cycle_str(cex.cycle))
print(check.valid, check.method, f"rho(T) >= {decimal_str(check.rho_lower, 6, up=False)}")

# %%
# The cycle, repeated
# -------------------
# Forty repetitions of the cycle: the disagreement does not decay. There is no certificate to
# draw, so the figure has no ``V`` panel.

schedule = lmicons.Schedule.periodic(cex.cycle, 40)
sim = lmicons.simulate(gs, h, schedule)
rho = decimal_str(check.rho_lower, 4, up=False)
print(sim)
fig = lmicons.plot_simulation(
    sim, title=f"directed-switching-pair at h = {h} < h_nec: each DT mode alone converges,\n"
               f"the cycle {cycle_str(cex.cycle)} (rho >= {rho}) does not")
