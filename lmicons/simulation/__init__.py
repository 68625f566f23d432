"""The simulation: switching schedules, trajectories of the linear, sector-coupled and
dwell-time protocols, ``V`` against the certified bound, and the figures. It reads
certificates; nothing in the search depends on it.
"""
