"""What a sweep worker receives and sends back, and the wrapper that runs one seed in a worker.

A worker gets a :class:`SeedJob` (plain data: seed, config dict, paths, the reproducing command),
never a live simulator or file handle, so the same job runs in a local process, a dask worker or a
ray worker. It returns an :class:`Outcome`; an exception of the episode becomes a value there, so
one bad seed never takes the others down.
"""

from __future__ import annotations

import os
import resource
import shlex
import socket
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

EpisodeFn = Callable[["SeedJob", Path], dict]
"""A per-seed function: runs the episode of ``job`` writing its files into the folder, returns the
summary (the content of ``summary.json``). Must be picklable (a module-level function or a
``functools.partial`` of one)."""


@dataclass(frozen=True)
class SeedJob:
    """Everything a worker needs to run one seed.

    Attributes:
        seed: the run's seed.
        assignment: the assignment number.
        config: ``Config.to_dict()`` of the sweep.
        map_path: the map given with ``--map`` (a shipped map's name or the file's absolute path), or None
            for the assignment's default.
        map_label: what ``summary["map"]`` will say (used by ``--resume`` to match results).
        out_dir: the seed's folder when the worker shares our file system; None to write into a
            temporary folder and ship the files back in :attr:`Outcome.files`.
        command: the ``legocli run ...`` command that reproduces this seed on its own.
        overrides: ``{key: value}`` of the sweep's --config / --set and its grid cell (``config``
            has them applied), recorded in the summary.
        cell: the grid cell, ``{"index", "overrides"}``, recorded in the summary; None without a grid.
    """

    seed: int
    assignment: int
    config: dict
    map_path: str | None
    map_label: str
    out_dir: str | None
    command: str
    overrides: dict = field(default_factory=dict)
    cell: dict | None = None


@dataclass(frozen=True)
class Outcome:
    """What a worker sends back for one seed.

    Attributes:
        seed: the seed.
        summary: the episode's summary, or None when it raised.
        error: ``"ExceptionType: message"`` when the episode raised, else None.
        traceback: the formatted traceback of that exception, else None.
        wall_s: wall time of the whole job in the worker (world generation included), seconds.
        peak_rss_mib: peak resident memory of the worker process so far, MiB.
        host: host name of the worker.
        pid: process id of the worker.
        files: name -> content of the files written, when the job had no ``out_dir``.
    """

    seed: int
    summary: dict | None
    error: str | None
    traceback: str | None
    wall_s: float
    peak_rss_mib: float
    host: str
    pid: int
    files: dict[str, bytes] | None = None


def run_command(
    assignment: int,
    seed: int,
    out_dir: Path,
    map_path: str | None = None,
    strategy: str | None = None,
    faults: str | None = None,
    sets: Sequence[str] = (),
) -> str:
    """The ``legocli run`` command line that reproduces one seed of a sweep (shell-quoted).

    Args:
        sets: ``KEY=VALUE`` of every config value the sweep's files, ``--set`` and grid cell gave.
    """
    parts = ["legocli", "run", "--assignment", str(assignment), "--seed", str(seed)]
    if map_path is not None:
        parts += ["--map", map_path]
    if strategy is not None:
        parts += ["--strategy", strategy]
    if faults is not None:
        parts += ["--faults", faults]
    for text in sets:
        parts += ["--set", text]
    parts += ["--out", str(out_dir)]
    return shlex.join(parts)


def peak_rss_mib() -> float:
    """Peak resident set size of this process, MiB (``getrusage``; Linux counts KiB, macOS bytes)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0) if sys.platform == "darwin" else peak / 1024.0


def _read_folder(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def execute_job(fn: EpisodeFn, job: SeedJob) -> Outcome:
    """Run ``fn`` for ``job`` in this (worker) process and package the result.

    Exceptions of ``fn`` are caught and returned in the outcome; only the death of the process
    (a crash, or the sweep killing it at its timeout) leaves the caller without an outcome.
    """
    t0 = time.perf_counter()
    summary = error = tb = files = None
    try:
        if job.out_dir is None:
            with tempfile.TemporaryDirectory(prefix=f"legocli-seed-{job.seed}-") as tmp:
                summary = fn(job, Path(tmp))
                files = _read_folder(Path(tmp))
        else:
            out = Path(job.out_dir)
            out.mkdir(parents=True, exist_ok=True)
            summary = fn(job, out)
    except Exception as exc:  # noqa: BLE001 - any failure of one episode is that seed's result
        summary, files = None, None
        error = f"{type(exc).__name__}: {exc}"
        tb = traceback.format_exc()
    return Outcome(
        seed=job.seed,
        summary=summary,
        error=error,
        traceback=tb,
        wall_s=time.perf_counter() - t0,
        peak_rss_mib=peak_rss_mib(),
        host=socket.gethostname(),
        pid=os.getpid(),
        files=files,
    )
