"""
A small study: how much does switching between relabelled copies cost?
=======================================================================

Each graph of a ``relabelled-copies`` set is the same random digraph with its agents
renumbered, so every graph alone allows the same ``h < h_nec``. Switching between them can
cost stability. This study runs :func:`lmicons.max_certified_h` (quadratic certificates,
``degree=2``) on 24 such sets - 4 and 6 agents, 2 and 3 copies, 6 seeds each - as one Dask
task per set on a local cluster of 2 worker processes (:func:`lmicons.run_sweep`, the API
behind ``lmicons sweep``), and draws ``h_lo / h_nec`` against ``n``: 1 when switching costs
the quadratic certificate nothing.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import lmicons

study = lmicons.Study.from_dict({
    "name": "relabelled-copies-small",
    "task": "max-h",
    "options": {"rtol": 1e-3, "degree": 2, "falsify_options": {"max_length": 8}},
    "graphs": {"family": "relabelled-copies", "n": [4, 6], "m": [2, 3], "p": "0.4",
               "weights": [1, 2], "seeds": 6},
})
out = Path(tempfile.mkdtemp()) / "study"
res = lmicons.run_sweep(study, out, workers=2)
print(res)

# %%
# The table
# ---------
# One row per graph set in ``results.parquet``, with a stable id, the family parameters and
# seed (so any row can be rebuilt with :func:`lmicons.random_graph_set`), the verdict, the
# bracket and the files of its certificate and counterexample.

rows = lmicons.read_table(out)
for row in rows[:6]:
    print(f'{row["id"]}  n={row["n"]} m={row["m"]} seed={row["seed"]}  {row["verdict"]:9}  '
          f'h_lo/h_nec={row["h_lo_over_h_nec"]:.4f}  bracket={row["bracket_width"]:.1e}')

worst = min(rows, key=lambda r: r["h_lo_over_h_nec"])
gs = lmicons.random_graph_set(worst["family"], worst["n"], worst["m"], p=worst["p_exact"],
                              weights=worst["weights"].split(","), seed=worst["seed"])
print("worst row rebuilt:", gs.name, "certificate re-proved:",
      lmicons.check(out / worst["certificate"]).valid)

# %%
# The summary figure
# ------------------
# ``summary.png`` is drawn from the table alone (``lmicons sweep --report DIR``): the median
# of ``h_lo / h_nec`` with its quartile band, one line per ``m``, and the worst set (triangles).

fig, ax = plt.subplots(figsize=(7, 4.5))
ax.imshow(plt.imread(out / "summary.png"))
ax.set_axis_off()
fig.tight_layout()
