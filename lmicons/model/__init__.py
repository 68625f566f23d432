"""The model: what is verified. Graph sets (agents, graphs, exact weights, files and the
built-in examples), the disagreement subspace and its two bases, the paper's analytic
bounds, the sector of nonlinear couplings, dwell-time models and reproducible random
families. Everything downstream (search, proofs, counterexamples, simulation) reads a
GraphSet from here; this subpackage imports none of them.
"""
