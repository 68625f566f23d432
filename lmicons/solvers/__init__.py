"""The solvers: the conditions of each certificate kind as numeric models and the one
solver seam (``lmi.solve_sdp``, Clarabel; the first-order solvers at large ``n``; the
polytope LPs), with pinned threads and explicit deadlines (``work``). What comes out
is a floating-point proposal, rounded and checked exactly by the search and proofs.
"""
