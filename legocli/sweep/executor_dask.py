"""The dask executor (extra ``legocli[dask]``): a local ``LocalCluster`` or a running scheduler.

A local cluster gets one single-threaded worker process per job, listening on 127.0.0.1 only, and
writes straight into the sweep's folder. A joined cluster (``--address``) may run on other
machines, so its workers send each episode's files back. Give such workers one thread each
(``dask worker --nthreads 1``): an episode holds one PyBullet client for its whole run.
A job past its timeout is cancelled and its worker process restarted by its nanny. In a local
cluster a seed whose worker dies is tried once more before it counts as failed, because dask
cannot tell the culprit from a task that was merely queued on the same worker.
"""

from __future__ import annotations

import logging
import secrets
from concurrent.futures import Future

from legocli.errors import LegoError
from legocli.sweep.executor_base import SweepExecutor, default_jobs
from legocli.sweep.job import EpisodeFn, SeedJob, execute_job


class DaskExecutor(SweepExecutor):
    """Episodes as dask tasks.

    Args:
        jobs: workers of the local cluster (default: the cores of this machine).
        address: scheduler address to join (``tcp://host:8786``); None starts a local cluster.
    """

    name = "dask"

    def __init__(self, jobs: int | None = None, address: str | None = None) -> None:
        super().__init__()
        try:
            import distributed  # noqa: F401 - only checking that the extra is installed
        except ImportError as err:
            raise LegoError("the dask executor needs the extra: pip install 'legocli[dask]'") from err
        self.jobs = jobs or default_jobs()
        self.address = address
        self.ships_files = address is not None
        self._client = None
        self._cluster = None
        self._tasks: dict[int, object] = {}
        self._run = secrets.token_hex(4)
        self._submitted = 0

    def start(self) -> None:
        import dask
        from distributed import Client, LocalCluster

        if self.address is None:
            # When a worker dies, every task on it is suspect, also one merely queued behind the
            # culprit: one retry saves those, and a seed that crashes its worker twice is failed.
            with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
                self._cluster = LocalCluster(
                    n_workers=self.jobs,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    silence_logs=logging.CRITICAL,
                )
            self._client = Client(self._cluster)
        else:
            self._client = Client(self.address)
        threads = self._client.nthreads()
        self.slots = max(1, sum(threads.values())) if threads else self.jobs

    def submit(self, fn: EpisodeFn, job: SeedJob) -> Future:
        # Unique per submission: the same seed runs once per grid cell, and dask keeps one result per key.
        self._submitted += 1
        key = f"legocli-{self._run}-{self._submitted}-seed-{job.seed}"
        task = self._client.submit(execute_job, fn, job, key=key, pure=False, retries=0)
        future: Future = Future()
        future.set_running_or_notify_cancel()
        self._tasks[id(future)] = task

        def relay(done) -> None:
            # Dropping our reference lets the cluster forget the result once it is copied here.
            self._tasks.pop(id(future), None)
            try:
                future.set_result(done.result())
            except BaseException as exc:  # noqa: BLE001 - cancelled, worker lost: the job's failure
                if not future.done():
                    future.set_exception(exc)

        task.add_done_callback(relay)
        return future

    def kill(self, future: Future) -> None:
        task = self._tasks.pop(id(future), None)
        if task is None:
            return
        workers = [addr for addr, keys in self._client.processing().items() if task.key in keys]
        task.cancel()
        if workers:
            # Cancelling only forgets the task; the worker thread runs on until its process goes.
            self._client.restart_workers(workers, raise_for_error=False)

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None

    def describe(self) -> dict:
        return {"name": self.name, "slots": self.slots, "address": self.address or "local cluster"}
