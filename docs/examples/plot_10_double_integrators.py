"""
Double integrators: positions and velocities under the same switching
=====================================================================

Vehicles are double integrators: position ``r_i`` and velocity ``v_i``, ``r_i' = v_i``,
``v_i' = u_i`` with ``u_i = sum_j a_ij (kp (r_j - r_i) + kv (v_j - v_i))``. The network
switches, as in the paper, between the two digraphs of ``directed-switching-pair`` and between
continuous time and Euler steps of period ``h``. The agents' model is data
(:class:`lmicons.Agent`): it is reduced once to the disagreement family
``F_s = Lrat_s (x) B K - I (x) A`` (state dimension ``2 (n - 1) = 8``), and every question and
certificate kind of lmicons works as for single integrators. This is
``lmicons max-h directed-switching-pair --agent double-integrator:kp=1,kv=2``.
"""

import lmicons

di = lmicons.Agent.double_integrator(kp=1, kv=2)
gs = lmicons.GraphSet.example("directed-switching-pair").with_agent(di)
res = lmicons.max_certified_h(gs)
print(res)

# %%
# The bracket closes
# ------------------
# The quadratic certificate stops about 5% below the limit; the cycle search finds the
# fastest-growing switching cycle, and an invariant polytope grown from its leading
# eigenvector proves consensus just below its crossing: the true limit lies in a bracket of
# 5e-7. Both files are re-checked exactly; the certificate records the agents' model
# (``A``, ``B``, ``K``, the discretization), so ``lmicons check`` re-proves it for these agents.

print(res.kind, res.certificate.check().valid, res.counterexample.check().valid)
print(res.certificate.to_dict()["graph_set"]["agent"])

# %%
# A run, and the certified bound
# ------------------------------
# A random switching schedule at ``h = 0.3`` from positions ``1, ..., 5`` at rest: the
# positions agree while the common velocity need not be zero (the agreement moves, as it
# should for double integrators); ``V(y) = y^T P y`` of a certificate at ``h`` never exceeds
# its certified bound. One panel per state component.

cert = lmicons.certify(gs, "0.3").certificate
run = lmicons.simulate(gs, "0.3", lmicons.Schedule.random(gs, 3, segments=24),
                       certificate=cert)
print(run)
fig = lmicons.plot_simulation(run)
