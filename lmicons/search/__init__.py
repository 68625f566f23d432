"""The search: the one level search (``engine.Engine``) over certificate families, the
families themselves (CQLF, SOS, S-procedure, path-complete, dwell), the candidates and
dual bounds, and the questions built on it: ``certify`` (one ``h``), ``maxh`` (the
largest certified ``h`` and the best rates) and the ladder of certificate kinds. Each
family calls a solver, rounds its candidate and hands it to its exact check.
"""
