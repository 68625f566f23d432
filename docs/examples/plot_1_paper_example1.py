"""
Example 1 of the paper: one directed graph (Fig. 2)
===================================================

The paper's Example 1 is one directed graph on five agents with a directed spanning tree
(its Fig. 1; the figure is missing from the paper's source, so the graph is reconstructed,
see the set's ``description``). Theorem 2 claims consensus under arbitrary CT/DT switching
for ``h < min 2 Re(lambda) / |lambda|^2 = 0.8112`` and the paper simulates the system at
``h = 0.4056`` (its Fig. 2). lmicons proves the claim at 0.4056 exactly, shows that the
bound is tight, computes the best decay rates and draws Fig. 2 with ``V`` of the rate
certificate against the bound it proves.
"""

import lmicons

gs = lmicons.GraphSet.example("paper-example-1")
print(gs)
print(gs.description)

# %%
# The paper's bounds
# ------------------
# :func:`lmicons.analytic_bounds` evaluates the paper's formulas and the necessary limit
# ``h_nec``: for ``h >= h_nec`` the DT mode alone does not converge.

print(lmicons.analytic_bounds(gs, h="0.4056"))

# %%
# Consensus at the paper's h
# --------------------------
# ``"0.4056"`` is read exactly (507/1250). ``P = I`` already is a common quadratic Lyapunov
# function; the certificate is proved positive definite over the rationals.

r = lmicons.certify(gs, "0.4056")
print(r)

# %%
# The bound is tight
# ------------------
# The largest certified ``h`` reaches ``h_nec`` to a relative ``5e-8`` (the eigenvector
# construction ``P = (V V*)^-1``, no SDP); at ``h_nec`` the DT mode itself stops converging.

m = lmicons.max_certified_h(gs)
print(m)

# %%
# How fast, and the paper's Fig. 2
# --------------------------------
# The best certified CT rate ``rho_c`` and DT factor ``kappa`` at ``h = 0.4056`` reach the
# mode-wise limits. A seeded random switching law (the paper gives neither its switching law
# nor its initial state; ``x0 = (1, ..., n)``) is simulated exactly at every switching
# instant; the bottom panel shows ``V = y^T P y`` of the rate certificate under the bound
# ``V(0) exp(-2 rho_c t_c) kappa^t_d`` it proves.

rate = lmicons.max_decay_rate(gs, "0.4056")
print(rate)

schedule = lmicons.Schedule.random(gs, 3, segments=14)
sim = lmicons.simulate(gs, "0.4056", schedule, certificate=rate.certificate)
print(sim)
fig = lmicons.plot_simulation(sim, title="Example 1 (paper Fig. 2): directed graph, h = 0.4056")
