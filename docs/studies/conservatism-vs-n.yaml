# How conservative is the quadratic certificate as n grows? Relabelled copies of one random
# digraph switch among themselves: every graph has the same spectrum (so the same h_nec), and
# h_lo / h_nec says how much of it a common quadratic Lyapunov function certifies.
name: conservatism-vs-n
task: max-h                  # max-h | certify | rate | falsify
options:                     # keyword arguments of lmicons.max_certified_h
  rtol: 1.0e-4
  degree: 2                  # the quadratic certificate alone (default "auto": the SOS ladder)
  falsify_options: {max_length: 10}   # h_fals from switching cycles of up to 10 steps
graphs:
  family: relabelled-copies  # random-directed | random-undirected | relabelled-copies
  n: [4, 6, 8, 10]
  m: [2, 3]
  p: 0.3                     # edge probability (exact); sets without spanning tree redrawn
  weights: [1, 2]            # weights drawn from these values (exact)
  seeds: 10                  # seeds 0..9 for every (n, m)
