"""The counterexamples: switching cycles and their rigorous divergence check, the search
for the fastest-growing cycle (spectrum-maximizing products, ``h_fals``), mode-wise
disproofs, and the same for dwell times. The DISPROVED side of every bracket.
"""
