"""The studies: study files (validated YAML/JSON, stable row ids), the sweep on
dask.distributed (the worker side, the durable record and table, the runner), the
exact re-check of a finished sweep and the summary by ``(n, m)``.
"""
