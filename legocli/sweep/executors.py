"""Executors: where the episodes of a sweep run.

An executor runs :func:`legocli.sweep.job.execute_job` for one :class:`~legocli.sweep.job.SeedJob`
at a time per slot and hands back a :class:`concurrent.futures.Future` of its
:class:`~legocli.sweep.job.Outcome`; the sweep loop (:mod:`legocli.sweep.core`) decides what to
submit, when a job is overdue, and asks the executor to :meth:`~SweepExecutor.kill` it.

The local executor gives every slot its own single-process :class:`ProcessPoolExecutor`: killing a
hung worker then breaks only that slot's pool (a pool with several workers fails every job in
flight when one of its processes dies), and a crash is blamed on exactly the seed it ran. Workers
start with the ``forkserver`` method (``spawn`` where there is none), never ``fork``: a forked
copy of a parent that holds threads or a PyBullet client is not safe.

The interface is in :mod:`legocli.sweep.executor_base`, which the dask and ray executors
(:mod:`~legocli.sweep.executor_dask`, :mod:`~legocli.sweep.executor_ray`) build on;
:func:`make_executor` imports them only when asked for, so they never import this module back.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import Future, ProcessPoolExecutor

from legocli.errors import LegoError
from legocli.sweep.executor_base import SweepExecutor, default_jobs
from legocli.sweep.job import EpisodeFn, SeedJob, execute_job

__all__ = ["EXECUTORS", "LocalExecutor", "SweepExecutor", "default_jobs", "make_executor"]

EXECUTORS = ("local", "dask", "ray")


def _init_worker() -> None:
    # Ctrl-C reaches the whole process group; only the parent decides what to stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _Slot:
    """One worker process in its own pool, and the job it runs."""

    def __init__(self, ctx) -> None:
        self.pool = ProcessPoolExecutor(max_workers=1, mp_context=ctx, initializer=_init_worker)
        self.pid_future = self.pool.submit(os.getpid)
        self.job_future: Future | None = None

    def kill(self) -> None:
        try:
            os.kill(self.pid_future.result(timeout=30.0), signal.SIGKILL)
        except (ProcessLookupError, TimeoutError, OSError):
            pass  # already gone, or never started: shutting the pool down is enough
        self.pool.shutdown(wait=True, cancel_futures=True)


class LocalExecutor(SweepExecutor):
    """Worker processes on this machine, one episode (and one PyBullet client) per process.

    Args:
        jobs: number of worker processes (default: the cores this process may use).
        start_method: ``forkserver`` or ``spawn`` (default: forkserver where available).
    """

    name = "local"

    def __init__(self, jobs: int | None = None, start_method: str | None = None) -> None:
        super().__init__()
        self.slots = jobs or default_jobs()
        methods = multiprocessing.get_all_start_methods()
        self.start_method = start_method or ("forkserver" if "forkserver" in methods else "spawn")
        if self.start_method not in ("forkserver", "spawn"):
            raise LegoError(f"start method {self.start_method!r}: use forkserver or spawn, never fork")
        self._ctx = multiprocessing.get_context(self.start_method)
        self._slots: list[_Slot | None] = [None] * self.slots

    def submit(self, fn: EpisodeFn, job: SeedJob) -> Future:
        for i, slot in enumerate(self._slots):
            if slot is not None and slot.job_future is not None and not slot.job_future.done():
                continue
            if slot is not None and slot.job_future is not None and _died(slot.job_future):
                # The worker process died under its last job: its pool is broken for good.
                slot.pool.shutdown(wait=True, cancel_futures=True)
                slot = None
            if slot is None:
                slot = self._slots[i] = _Slot(self._ctx)
            slot.job_future = slot.pool.submit(execute_job, fn, job)
            return slot.job_future
        raise RuntimeError("every slot is busy: the sweep loop submitted more jobs than slots")

    def kill(self, future: Future) -> None:
        for i, slot in enumerate(self._slots):
            if slot is not None and slot.job_future is future:
                self._slots[i] = None
                slot.kill()
                return

    def close(self) -> None:
        for i, slot in enumerate(self._slots):
            if slot is not None:
                self._slots[i] = None
                if slot.job_future is not None and not slot.job_future.done():
                    slot.kill()
                else:
                    slot.pool.shutdown(wait=True, cancel_futures=True)

    def describe(self) -> dict:
        return {"name": self.name, "slots": self.slots, "start_method": self.start_method}


def _died(future: Future) -> bool:
    # execute_job returns every error of the episode as a value, so an exception here is the
    # death of the worker process.
    return future.cancelled() or future.exception() is not None


def make_executor(name: str, jobs: int | None = None, address: str | None = None) -> SweepExecutor:
    """An executor by name.

    Args:
        name: ``local``, ``dask`` or ``ray``.
        jobs: worker processes to start (local executor, and local dask/ray clusters).
        address: a running dask scheduler or ray cluster to join; None starts a local one.

    Raises:
        LegoError: unknown name, ``--address`` with the local executor, or the extra not installed.
    """
    if name == "local":
        if address is not None:
            raise LegoError("--address needs --executor dask or ray")
        return LocalExecutor(jobs)
    if name == "dask":
        from legocli.sweep.executor_dask import DaskExecutor

        return DaskExecutor(jobs, address)
    if name == "ray":
        from legocli.sweep.executor_ray import RayExecutor

        return RayExecutor(jobs, address)
    raise LegoError(f"unknown executor {name!r}; choose one of {', '.join(EXECUTORS)}")
