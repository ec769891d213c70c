"""The ray executor (extra ``legocli[ray]``): a local ray instance or a running cluster.

A local instance gets one CPU per job, binds to 127.0.0.1 and writes straight into the sweep's
folder; a joined cluster (``--address``) sends each episode's files back. Every task asks for one
CPU and is never retried; a job past its timeout is force-cancelled, which kills its worker.
"""

from __future__ import annotations

import importlib.util
import os
from concurrent.futures import Future

from legocli.errors import LegoError
from legocli.sweep.executor_base import SweepExecutor, default_jobs
from legocli.sweep.job import EpisodeFn, SeedJob, execute_job

LOOPBACK_ONLY_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
"""Ray's switch between a multi-machine cluster ("1", Linux default) and a loopback-only instance ("0")."""


class RayExecutor(SweepExecutor):
    """Episodes as ray tasks.

    Args:
        jobs: CPUs of the local instance (default: the cores of this machine).
        address: cluster to join (``auto``, ``ray://host:10001``, ``host:6379``); None starts a
            local instance.
    """

    name = "ray"

    def __init__(self, jobs: int | None = None, address: str | None = None) -> None:
        super().__init__()
        if importlib.util.find_spec("ray") is None:
            raise LegoError("the ray executor needs the extra: pip install 'legocli[ray]'")
        self.jobs = jobs or default_jobs()
        self.address = address
        self.ships_files = address is not None
        self._refs: dict[int, object] = {}
        self._remote = None

    def start(self) -> None:
        if self.address is None:
            # On Linux ray swaps 127.0.0.1 for the machine's network address unless told that this
            # is a single-machine instance; read when ray is first imported, and by its daemons.
            os.environ.setdefault(LOOPBACK_ONLY_ENV, "0")
        import ray

        if self.address is None:
            ray.init(
                num_cpus=self.jobs,
                include_dashboard=False,
                log_to_driver=False,
                logging_level="ERROR",
                _node_ip_address="127.0.0.1",
            )
        else:
            ray.init(address=self.address, log_to_driver=False, logging_level="ERROR")
        self.slots = max(1, int(ray.cluster_resources().get("CPU", self.jobs)))
        self._remote = ray.remote(num_cpus=1, max_retries=0)(execute_job)

    def submit(self, fn: EpisodeFn, job: SeedJob) -> Future:
        ref = self._remote.remote(fn, job)
        future = ref.future()
        self._refs[id(future)] = ref
        # Dropping the reference once done lets the object store free the result.
        future.add_done_callback(lambda f: self._refs.pop(id(f), None))
        return future

    def kill(self, future: Future) -> None:
        import ray

        ref = self._refs.pop(id(future), None)
        if ref is not None:
            ray.cancel(ref, force=True)

    def close(self) -> None:
        import ray

        if ray.is_initialized():
            ray.shutdown()

    def describe(self) -> dict:
        return {"name": self.name, "slots": self.slots, "address": self.address or "local instance"}
