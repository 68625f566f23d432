"""
The nonlinear protocol: every coupling in a sector
==================================================

The paper's Corollary 1 is about the protocol ``u_i = sum_j a_ij f(x_j - x_i)`` (CT; ``h``
times it in DT) for *every* odd ``f`` with ``gamma1 z <= f(z) <= gamma2 z`` for ``z > 0``.
For undirected sets it claims consensus when
``h < (gamma1 / gamma2^2) min_s 2 / lambda_n(L_s)``. lmicons certifies the whole class at once
(S-procedure certificates, checked exactly), finds the exact limit for undirected sets - twice
Corollary 1's bound on Example 2 with the sector ``[1/2, 1]`` - and simulates one coupling,
``f(z) = z/2 + tanh(z)/2``, near that limit.
"""

import matplotlib.pyplot as plt
import numpy as np

import lmicons
from lmicons.proofs.exact import decimal_str

# sphinx_gallery_thumbnail_number = 2
gs = lmicons.GraphSet.example("paper-example-2")
sector = lmicons.Sector("1/2", 1)  # every odd f with z/2 <= f(z) <= z for z > 0

# %%
# The class of couplings
# ----------------------
# The built-in couplings of a sector, for simulation; the certificates hold for all of them
# (and every other odd ``f`` between the two lines).

z = np.linspace(-4, 4, 401)
fig, ax = plt.subplots(figsize=(6, 3.6))
g1, g2 = float(sector.gamma1), float(sector.gamma2)
ax.fill_between(z, g1 * z, g2 * z, color="0.9", label="the sector")
for name in ("tanh", "sat", "rational", "wavy"):
    f = sector.coupling(name)
    ax.plot(z, f(z), label=f"{name}: {f.formula}")
ax.set_xlabel("z = x_j - x_i")
ax.set_ylabel("f(z)")
ax.legend(fontsize=7, loc="upper left")
fig.tight_layout()

# %%
# The exact limit, against Corollary 1
# ------------------------------------
# For undirected sets the limit is ``min_s 2 / (gamma2 lambda_n(L_s))``: below it
# ``V = |x - mean(x) 1|^2`` with explicit multipliers is a certificate (no SDP), from it on the
# linear ``f(z) = gamma2 z`` - a member of the class - makes a DT mode diverge.

limit = lmicons.max_certified_h(gs, sector=sector)
print(limit)
print(f"h_lo / Corollary 1 = {limit.h_lo / limit.paper_bound:.4f}")
print(lmicons.certify(gs, "0.4", sector=sector).verdict,
      lmicons.certify(gs, "0.42", sector=sector).verdict)

# %%
# A run near the limit
# --------------------
# At ``h = 0.41`` the best sector rate certificate bounds ``V`` for every coupling in the
# class; the run uses ``f(z) = z/2 + tanh(z)/2`` (CT segments by ``solve_ivp``, DT steps as
# the protocol says; every value of ``f`` is checked against the sector).

h = "0.41"
h_lo = decimal_str(limit.h_lo, 5, up=False)
cor1 = decimal_str(limit.paper_bound, 4, up=False)
rate = lmicons.max_decay_rate(gs, h, sector=sector)
print(rate)
cert = rate.certificate
print(cert.check().valid)

schedule = lmicons.Schedule.random(gs, 4, segments=30)
x0 = [4.0, -3.0, 2.5, -1.0, 3.0, -4.5]
sim = lmicons.simulate(gs, h, schedule, x0, coupling="tanh", sector=sector, certificate=cert)
print(sim)
fig = lmicons.plot_simulation(
    sim, title=f"Example 2, nonlinear protocol f(z) = z/2 + tanh(z)/2 at h = {h}:\n"
               f"certified for every f in [1/2, 1] up to h = {h_lo} (Corollary 1: h < {cor1})")
