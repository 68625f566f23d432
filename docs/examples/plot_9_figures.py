"""
Three agents in the plane: certified level sets, and the rates against h
========================================================================

With three agents the disagreement subspace is a plane, so a certificate can be seen. Two
relabelled copies of a random 3-agent digraph (one spectrum: each DT mode alone converges up
to ``h_nec = 0.8``) switch; a common quadratic Lyapunov function (CQLF) exists only up to
``h = 0.6``, while the true limit is ``0.6655`` (an invariant polytope meets a diverging
cycle there). At ``h = 0.63`` no ellipse works, but a quartic ``V`` (SOS), a polytope and a
pair of ellipses on a path-complete graph do.
"""

from matplotlib.figure import Figure

import lmicons

gs = lmicons.random_graph_set("relabelled-copies", n=3, m=2, p="0.5", seed=5, weights=[1, 2])
res = lmicons.max_certified_h(gs)
cqlf = next(r.h_lo for r in res.ladder if r.kind == "cqlf")
print(f"CQLF up to {cqlf:.6f}; {res.kind}: h_lo = {res.h_lo:.6f}, h_fals = {res.h_fals:.6f}")

certs = {"CQLF at h = 0.59": lmicons.certify(gs, "0.59", kappa="0.99").certificate}
for method, opts in (("sos", {"degree": 4}), ("polytope", {}),
                     ("path-complete", {"order": 2})):
    r = lmicons.certify(gs, "0.63", method=method, **opts)
    certs[f"{type(r.certificate).__name__} at h = 0.63"] = r.certificate
for name, cert in certs.items():
    print(f"{name:<40} re-checked: {cert.check().valid}")

# %%
# The certified sets
# ------------------
# :func:`lmicons.plot_level_set` draws ``{V = 1}`` (solid) and its image under each DT map
# ``I - h L_s`` (dashed): every image lies inside the set, which is what the certificate
# proves; dotted, the level it is proved to lie in (``kappa`` for the CQLF, ``lambda`` times
# the polytope). The path-complete certificate has one ellipse per node of its graph: the map
# of an edge ``u -> v`` takes ``{V_u <= 1}`` into ``{V_v <= 1}``. Coordinates: the orthonormal
# basis ``y = Q x`` of the plane ``x_1 + x_2 + x_3 = 0``. This is
# ``lmicons plot-certificate CERT.json --out F.png``.

fig = Figure(figsize=(10, 10.5), layout="constrained")
for ax, cert in zip(fig.subplots(2, 2).ravel(), certs.values(), strict=True):
    lmicons.plot_level_set(cert, ax=ax)
fig.suptitle(f"{gs.name}: what each certificate proves, in the disagreement plane")

# %%
# The rates against h
# -------------------
# :func:`lmicons.rate_curve` runs :func:`lmicons.max_decay_rate` on a grid of ``h``; the
# mode-wise limits (:func:`lmicons.analytic_bounds`) are the other side: no CQLF certifies a
# DT factor below ``kappa_limit`` or a CT rate above ``rho_c_limit``. Past ``h = 0.6`` no CQLF
# exists, so no rate is certified there. This is ``lmicons plot-rates GRAPHS --h-range
# 0.05,0.75,8 --out F.png``.

curve = lmicons.rate_curve(gs, h_range=("0.05", "0.75"), points=8)
print(curve)
rates = lmicons.plot_rate_curve(curve)
