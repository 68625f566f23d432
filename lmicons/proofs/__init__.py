"""The proofs: one module per kind of proof file (its format, from_dict/to_dict/save and
an exact check() that needs no solver), the exact arithmetic they rest on (rationals,
rounding, exact positive definiteness, root enclosures), the JSON layout they share and
the registry behind ``lmicons check`` (``registry.KINDS``). The last step of every
answer: a claim counts only once a check here passes.
"""
