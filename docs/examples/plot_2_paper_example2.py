"""
Example 2 of the paper: three undirected graphs (Fig. 4)
========================================================

Example 2 switches between three undirected connected graphs on six agents (the paper's
Fig. 3, reconstructed) and between CT and DT modes. Theorem 3 claims consensus for
``h < min_s 2 / lambda_n(L_s) = 0.4155``; the paper simulates ``h = 0.01`` (its Fig. 4).
For undirected sets ``P = I`` is optimal: no SDP is needed at any size. The paper's printed
DT rate for this case is wrong (a min where a max is needed); lmicons reports the correct
one and proves it.
"""

import lmicons

gs = lmicons.GraphSet.example("paper-example-2")
print(gs)

# %%
# The paper's bounds and rate formulas
# ------------------------------------
# ``h_nec`` is Theorem 3's bound; Remark 1's Gershgorin bound ``1 / max d_ii`` is
# sufficient but smaller. At ``h = 0.01`` the table also lists the paper's printed rates.

print(lmicons.analytic_bounds(gs, h="0.01"))

# %%
# Consensus, the largest h, the rates
# -----------------------------------

print(lmicons.certify(gs, "0.01"))
m = lmicons.max_certified_h(gs)
print(f"largest certified h = {m.h_lo:.8f}, h_nec = {m.h_nec:.8f}, SDP solves: {m.sdp_solves}")

rate = lmicons.max_decay_rate(gs, "0.01")
print(rate)

# %%
# The paper's printed DT factor ``kappa = (1 - h lambda_2)^2`` minimised over the graphs is
# too small: certifying it is DISPROVED by the mode whose eigenvalue breaks it.

paper = rate.paper_rates
print(lmicons.certify(gs, "0.01", kappa=paper.kappa))

# %%
# The paper's Fig. 4
# ------------------
# Top: the switching law (CT or DT) and the active graph; then the agents' states; bottom:
# ``V`` of the rate certificate against the decay bound it proves.

schedule = lmicons.Schedule.random(gs, 2, segments=30)
sim = lmicons.simulate(gs, "0.01", schedule, certificate=rate.certificate)
print(sim)
fig = lmicons.plot_simulation(
    sim, title="Example 2 (paper Fig. 4): three undirected graphs, h = 0.01")
