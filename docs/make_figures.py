"""Regenerate the figures of the README: the paper's Figs. 2 and 4, a counterexample, and a
run of the nonlinear protocol.

Usage::

    python docs/make_figures.py          # writes docs/fig2-example1.png, docs/fig4-example2.png,
                                         # docs/counterexample-directed-pair.png,
                                         # docs/sector-example2-tanh.png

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


def sector_figure(out: str, h: str = "0.41") -> None:
    """Example 2 with the coupling f(z) = z/2 + tanh(z)/2 at h = 0.41, just below the exact
    limit 0.41549 for the sector [1/2, 1] (Corollary 1 guarantees only h < 0.2077); V against
    the bound of the best sector rate certificate at that h."""
    gs = lmicons.GraphSet.example("paper-example-2")
    sector = lmicons.Sector("1/2", 1)
    rate = lmicons.max_decay_rate(gs, h, sector=sector)
    cert = rate.certificate
    assert cert is not None and cert.check().valid
    sched = lmicons.Schedule.random(gs, 4, segments=30)
    x0 = [4.0, -3.0, 2.5, -1.0, 3.0, -4.5]
    res = lmicons.simulate(gs, h, sched, x0, coupling="tanh", sector=sector, certificate=cert)
    assert res.bound_respected
    limit = lmicons.max_certified_h(gs, sector=sector, falsify=False)
    title = (f"Example 2, nonlinear protocol f(z) = z/2 + tanh(z)/2 at h = {h}:\n"
             f"certified for every f in [1/2, 1] up to h = {limit.h_lo:.5f} "
             f"(Corollary 1: h < {limit.paper_bound:.4f})")
    lmicons.plot_simulation(res, path=HERE / out, title=title)
    print(f"{out}: {res}")


if __name__ == "__main__":
    paper_figure("paper-example-1", "0.4056", seed=3, segments=14, out="fig2-example1.png",
                 title="Example 1 (paper Fig. 2): directed graph, h = 0.4056")
    paper_figure("paper-example-2", "0.01", seed=2, segments=30, out="fig4-example2.png",
                 title="Example 2 (paper Fig. 4): three undirected graphs, h = 0.01")
    counterexample_figure("counterexample-directed-pair.png")
    sector_figure("sector-example2-tanh.png")
