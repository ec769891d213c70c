"""Which fields of summary.json depend on the machine: one list for the outputs, the trace and the comparisons."""

WALL_CLOCK_FIELDS = (
    "wall_time_s",
    "setup_wall_time_s",
    "real_time_factor",
    "total_wall_time_s",
    "total_real_time_factor",
)
"""Fields of summary.json that depend on the machine, not on the seed and config.

``wall_time_s`` and ``real_time_factor`` count the mission loop only (simulated mission time over
the loop's wall time); ``setup_wall_time_s`` is the scene's building before it;
``total_wall_time_s`` runs from the command's start (the process's, for ``legocli run``; the
episode's job, in a sweep) to the outputs written, and ``total_real_time_factor`` is the mission
time over it: the figure a user waiting for the command sees."""
