"""
Twelve agents: path-complete rungs narrow the bracket
=====================================================

A sparse directed ring of 12 agents with one chord, switching with a relabelled copy of itself
(the ``chords`` family of ``benchmarks/bench_pathcomplete.py`` at n = 12, m = 2). Both graphs
have the same spectrum, so each DT mode alone allows the same ``h < h_nec``; under switching
the true limit is interior and no theorem of the paper applies. A common quadratic Lyapunov
function (CQLF) leaves a bracket of about 8%. At this size polynomial (SOS) certificates no
longer fit (their lifted size grows like ``n^d``) and the invariant polytope does not apply
(the best cycle's leading eigenvalue is complex), so the default ladder climbs path-complete
Lyapunov functions: one quadratic piece per node of a De Bruijn graph of order ``k`` over the
DT modes, each edge an LMI of the size of the CQLF's. Each order starts from the one below.
"""

import numpy as np

import lmicons
from lmicons.proofs.exact import decimal_str  # printed lower bounds round down, upper bounds up

n = 12
A = np.zeros((n, n))
for i in range(n):
    A[i, (i - 1) % n] = 1                     # the ring: agent i listens to agent i - 1
A[10, 0] = 1                                  # one chord: agent 11 listens to agent 1
perm = [1, 7, 6, 10, 11, 3, 4, 5, 8, 0, 9, 2]  # the relabelling of the copy
gs = lmicons.GraphSet.from_adjacency([A, A[np.ix_(perm, perm)]], name="ring-12-chord")
print(gs)

res = lmicons.max_certified_h(gs)             # the default ladder, as `lmicons max-h` runs it
print(res)

# %%
# The ladder, rung by rung
# ------------------------
# ``size`` is what a rung's cost grows with: the dimension ``n - 1 = 11`` for the CQLF, the
# lifted size for SOS (66 > 35: skipped), the number of quadratic pieces ``m^k`` for
# path-complete order ``k``. ``bracket`` is ``(h_fals - h_lo) / h_fals`` after the rung; the
# note says why a rung certified nothing or did not run.

for rung in res.ladder:
    h_lo = "-" if rung.h_lo is None else decimal_str(rung.h_lo, 8, up=False)
    print(f"{rung.name:<22} {rung.kind:<13} {rung.size:>4} {h_lo:>11} {rung.bracket:>9.2%}"
          f" {rung.solves:>5}  {rung.note[:60]}")

# %%
# The certificate, re-proved
# --------------------------
# The top rung's certificate holds a labelled graph (the De Bruijn graph of its order: a node
# per word of the last ``k`` modes, an edge per mode) and one exact rational ``P_u`` per node.
# The check proves every piece positive definite, every edge's
# ``P_u - A_s^T P_v A_s`` positive definite over the rationals, and the graph path-complete
# (every node has an outgoing edge for every mode), with no solver.

cert = res.certificate
print(res.kind, cert.order, len(cert.pieces), "pieces,", len(cert.graph.edges), "edges")
check = cert.check()
print(check.valid, check.reason)

# %%
# Where the true limit lies
# -------------------------
# Left: the certified ``h_lo`` after each rung against ``h_fals`` (a switching cycle that
# provably diverges there) and ``h_nec``. Right: the bracket on the true limit, rung by rung
# (:func:`lmicons.plot_ladder`; ``lmicons max-h GRAPHS --plot F`` draws the same).

fig = lmicons.plot_ladder(res, title="ring-12-chord (n = 12, m = 2): the ladder narrows "
                                     "the bracket")
