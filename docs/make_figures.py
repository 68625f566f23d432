"""Regenerate the figures of the README: the paper's Figs. 2 and 4, and a counterexample.

Usage::

    python docs/make_figures.py          # writes docs/fig2-example1.png, docs/fig4-example2.png,
                                         # docs/counterexample-directed-pair.png

Every figure is deterministic: seeded random schedules, the default initial state
``x0 = (1, 2, ..., n)`` and certificates computed by lmicons at the figure's ``h`` (the paper
gives neither its initial states nor its switching law, so ours are drawn at random).
"""

from __future__ import annotations

from pathlib import Path

import lmicons
from lmicons.cycles import cycle_str

HERE = Path(__file__).resolve().parent


def paper_figure(example: str, h: str, seed: int, segments: int, out: str, title: str) -> None:
    gs = lmicons.GraphSet.example(example)
    rate = lmicons.max_decay_rate(gs, h)
    assert rate.certificate is not None and rate.certificate.check().valid
    sched = lmicons.Schedule.random(gs, seed, segments=segments)
    res = lmicons.simulate(gs, h, sched, certificate=rate.certificate)
    assert res.bound_respected
    lmicons.plot_simulation(res, path=HERE / out, title=title)
    print(f"{out}: {res}")


def counterexample_figure(out: str, h: str = "0.81") -> None:
    gs = lmicons.GraphSet.example("directed-switching-pair")
    r = lmicons.find_counterexample(gs, h)
    cex = r.counterexample
    assert cex is not None and cex.check().valid
    res = lmicons.simulate(gs, h, lmicons.Schedule.periodic(cex.cycle, 40))
    title = (f"directed-switching-pair at h = {h} < h_nec: each DT mode alone converges,\n"
             f"the cycle {cycle_str(cex.cycle)} (rho = {cex.evidence.rho:.4f}) does not")
    lmicons.plot_simulation(res, path=HERE / out, title=title)
    print(f"{out}: {res}")


if __name__ == "__main__":
    paper_figure("paper-example-1", "0.4056", seed=3, segments=14, out="fig2-example1.png",
                 title="Example 1 (paper Fig. 2): directed graph, h = 0.4056")
    paper_figure("paper-example-2", "0.01", seed=2, segments=30, out="fig4-example2.png",
                 title="Example 2 (paper Fig. 4): three undirected graphs, h = 0.01")
    counterexample_figure("counterexample-directed-pair.png")
