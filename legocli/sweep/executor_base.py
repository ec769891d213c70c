"""The interface every sweep executor implements, and the default number of worker processes.

Kept apart from :mod:`legocli.sweep.executors` (the local executor and :func:`make_executor`) so that
the optional dask and ray executors build on it without importing the module that imports them.
"""

from __future__ import annotations

import os
from concurrent.futures import Future

from legocli.sweep.job import EpisodeFn, SeedJob


class SweepExecutor:
    """Interface of an executor; use it as a context manager (start on enter, close on exit).

    Attributes:
        name: ``local``, ``dask`` or ``ray``.
        slots: how many episodes run at once (known after :meth:`start`).
        ships_files: True when workers may not share our file system, so they send the files of
            each episode back instead of writing into the sweep's folder.
    """

    name = "base"

    def __init__(self) -> None:
        self.slots = 1
        self.ships_files = False

    def start(self) -> None:
        """Acquire workers (processes, or a cluster connection)."""

    def submit(self, fn: EpisodeFn, job: SeedJob) -> Future:
        """Start ``execute_job(fn, job)`` on a free slot; at most :attr:`slots` jobs are in flight."""
        raise NotImplementedError

    def kill(self, future: Future) -> None:
        """Stop the job of ``future`` at once, killing its worker process; its slot becomes free."""
        raise NotImplementedError

    def close(self) -> None:
        """Stop every worker this executor started (running jobs are lost)."""

    def describe(self) -> dict:
        """JSON-ready description for the sweep's records."""
        return {"name": self.name, "slots": self.slots}

    def __enter__(self) -> SweepExecutor:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def default_jobs() -> int:
    """The number of cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)
