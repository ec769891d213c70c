"""The sweep loop: hand seeds to an executor, enforce timeouts, keep every result, resume.

The loop never holds more jobs in flight than the executor has slots, so a job's clock starts
when it is handed to a free worker (a fresh worker's start-up counts towards its first job).
A job past its timeout has its worker killed and is recorded as ``timeout``; a job whose worker
dies is recorded as ``failed``; either way the row keeps the error and the ``legocli run`` command
that reproduces the seed, and the other seeds go on. Ctrl-C kills the jobs in flight and returns
what finished. With ``resume``, a seed whose ``summary.json`` is in its folder and matches the
sweep (assignment, seed, map, config) is read back instead of run again.
"""

from __future__ import annotations

import json
import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass, field
from pathlib import Path

from legocli.formats.atomic import write_text_atomic
from legocli.formats.sweep_tables import csv_columns
from legocli.sweep.aggregate import aggregate, column_stats, episode_success
from legocli.sweep.executor_base import SweepExecutor
from legocli.sweep.job import EpisodeFn, Outcome, SeedJob, run_command

POLL_S = 0.25
"""Longest wait between two looks at the jobs in flight (progress and deadlines), seconds."""


@dataclass(frozen=True)
class SweepSpec:
    """What to sweep.

    Attributes:
        assignment: the assignment number.
        seeds: the seeds to run, in order.
        config: ``Config.to_dict()`` of every episode.
        out_dir: the sweep's folder; seed ``n`` goes to ``seed-<n>/``.
        map_label: the map as the summaries name it (``summary["map"]``).
        map_path: absolute path of ``--map``, None for the assignment's default map.
        strategy: the ``--strategy`` given, for the reproducing command (None: default).
        timeout_s: wall-time limit of one episode, seconds; None for no limit.
        resume: read back matching finished seeds instead of running them.
    """

    assignment: int
    seeds: tuple[int, ...]
    config: dict
    out_dir: Path
    map_label: str
    map_path: str | None = None
    strategy: str | None = None
    timeout_s: float | None = 600.0
    resume: bool = False

    def seed_dir(self, seed: int) -> Path:
        """The folder of one seed's outputs."""
        return self.out_dir / f"seed-{seed}"

    def command(self, seed: int) -> str:
        """The ``legocli run`` command that reproduces ``seed``."""
        faults = self.config.get("faults", {}).get("profile", "none")
        return run_command(
            self.assignment,
            seed,
            self.seed_dir(seed),
            self.map_path,
            self.strategy,
            None if faults == "none" else faults,
        )

    def job(self, seed: int, ship_files: bool) -> SeedJob:
        """The job of one seed; with ``ship_files`` the worker sends its files back."""
        return SeedJob(
            seed=seed,
            assignment=self.assignment,
            config=self.config,
            map_path=self.map_path,
            map_label=self.map_label,
            out_dir=None if ship_files else str(self.seed_dir(seed)),
            command=self.command(seed),
        )


@dataclass(frozen=True)
class SweepCounts:
    """Progress of a sweep: seeds to run this time, finished, failed among them, in flight."""

    total: int
    done: int
    failed: int
    running: int
    resumed: int


@dataclass
class SweepResult:
    """What a sweep produced.

    Attributes:
        rows: one row per seed that ran or was resumed, in seed order.
        summaries: seed -> summary of every seed that produced one.
        not_run: seeds left when the sweep was interrupted.
        interrupted: True when Ctrl-C stopped the sweep.
        wall_s: wall time of the sweep, seconds.
    """

    rows: list[dict] = field(default_factory=list)
    summaries: dict[int, dict] = field(default_factory=dict)
    not_run: list[int] = field(default_factory=list)
    interrupted: bool = False
    wall_s: float = 0.0


def _canonical(obj):
    return json.loads(json.dumps(obj))


def load_resumable(spec: SweepSpec, seed: int) -> dict | None:
    """The summary of ``seed`` in its folder when it belongs to this sweep, else None."""
    path = spec.seed_dir(seed) / "summary.json"
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    matches = (
        isinstance(summary, dict)
        and summary.get("seed") == seed
        and summary.get("assignment") == spec.assignment
        and summary.get("map") == spec.map_label
        and summary.get("config") == _canonical(spec.config)
    )
    return summary if matches else None


def summary_row(seed: int, summary: dict, command: str) -> dict:
    """The sweep table's row of a seed that produced a summary."""
    kpi = summary.get("kpi", {})
    errors = [b["localization_error_m"] for b in summary["bricks"] if b.get("localization_error_m") is not None]
    return {
        "seed": seed,
        "status": "ok" if summary["completed"] else "incomplete",
        "success": episode_success(summary),
        "completed": summary["completed"],
        "bricks_in_world": summary["bricks_in_world"],
        "bricks_reported": summary["bricks_reported"],
        "bricks_correct": sum(bool(b["correct_class"]) for b in summary["bricks"]),
        "mission_time_s": summary["mission_time_s"],
        "localization_error_max_m": max(errors) if errors else None,
        "kpi": dict(kpi),
        "wall_time_s": summary["wall_time_s"],
        "real_time_factor": summary["real_time_factor"],
        "error": None,
        "command": command,
        "folder": f"seed-{seed}",
    }


def failed_row(seed: int, status: str, error: str, command: str) -> dict:
    """The row of a seed that produced no summary (``failed`` or ``timeout``)."""
    return {
        "seed": seed,
        "status": status,
        "success": False,
        "completed": False,
        "error": error,
        "command": command,
        "folder": f"seed-{seed}",
    }


def _write_files(folder: Path, files: dict[str, bytes]) -> None:
    for name, data in files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)


def _record_failure(spec: SweepSpec, seed: int, status: str, error: str, details: str | None) -> dict:
    command = spec.command(seed)
    folder = spec.seed_dir(seed)
    folder.mkdir(parents=True, exist_ok=True)
    text = f"{status}: {error}\nreproduce with: {command}\n"
    write_text_atomic(folder / "error.txt", text + (f"\n{details}" if details else ""))
    return failed_row(seed, status, error, command)


def _record(spec: SweepSpec, result: SweepResult, seed: int, future: Future) -> dict:
    try:
        outcome: Outcome = future.result()
    except Exception as exc:  # noqa: BLE001 - the worker died; the reason is the seed's error
        return _record_failure(spec, seed, "failed", f"worker died: {type(exc).__name__}: {exc}", None)
    worker = {"host": outcome.host, "pid": outcome.pid, "wall_s": outcome.wall_s}
    if outcome.error is not None:
        row = _record_failure(spec, seed, "failed", outcome.error, outcome.traceback)
    else:
        folder = spec.seed_dir(seed)
        if outcome.files is not None:
            _write_files(folder, outcome.files)
        (folder / "error.txt").unlink(missing_ok=True)
        result.summaries[seed] = outcome.summary
        row = summary_row(seed, outcome.summary, spec.command(seed))
    return {**row, "peak_rss_mib": outcome.peak_rss_mib, "worker": worker}


class _Loop:
    """The jobs in flight of one sweep, and what to do when one ends or overstays."""

    def __init__(self, spec: SweepSpec, executor: SweepExecutor, episode_fn: EpisodeFn, result: SweepResult):
        self.spec, self.executor, self.episode_fn, self.result = spec, executor, episode_fn, result
        self.running: dict[Future, tuple[int, float]] = {}
        self.rows: dict[int, dict] = {}
        self.failed = 0

    def submit(self, seed: int) -> None:
        future = self.executor.submit(self.episode_fn, self.spec.job(seed, self.executor.ships_files))
        limit_s = self.spec.timeout_s if self.spec.timeout_s is not None else math.inf
        self.running[future] = (seed, time.monotonic() + limit_s)

    def wait(self) -> None:
        """Wait for a job to end (or the next deadline, or the next progress tick); record it."""
        next_deadline = min(deadline for _, deadline in self.running.values())
        timeout_s = max(0.0, min(POLL_S, next_deadline - time.monotonic()))
        done, _ = wait(list(self.running), timeout=timeout_s, return_when=FIRST_COMPLETED)
        for future in done:
            seed, _ = self.running[future]
            self._finish(seed, _record(self.spec, self.result, seed, future))
            del self.running[future]

    def kill_overdue(self) -> None:
        now = time.monotonic()
        for future, (seed, deadline) in list(self.running.items()):
            if now >= deadline and not future.done():
                self.executor.kill(future)
                error = f"episode exceeded its timeout of {self.spec.timeout_s:g} s; worker killed"
                self._finish(seed, _record_failure(self.spec, seed, "timeout", error, None))
                del self.running[future]

    def kill_all(self) -> list[int]:
        """Kill every job in flight; returns their seeds."""
        for future in self.running:
            self.executor.kill(future)
        return [seed for seed, _ in self.running.values()]

    def _finish(self, seed: int, row: dict) -> None:
        self.rows[seed] = row
        self.failed += row["status"] in ("failed", "timeout")


def run_sweep(
    spec: SweepSpec,
    executor: SweepExecutor,
    episode_fn: EpisodeFn,
    on_progress: Callable[[SweepCounts], None] | None = None,
) -> SweepResult:
    """Run every seed of ``spec`` on ``executor`` (started and closed here).

    Args:
        spec: the sweep.
        executor: where the episodes run.
        episode_fn: the per-seed function (:func:`legocli.sweep.episode.run_seed`, or a fake).
        on_progress: called whenever the counts may have changed (and a few times a second).

    Returns:
        The rows and summaries of every seed that finished, failed or was resumed; on Ctrl-C the
        seeds left are in ``not_run`` and ``interrupted`` is True (nothing is raised).
    """
    t0 = time.monotonic()
    spec.out_dir.mkdir(parents=True, exist_ok=True)
    result = SweepResult()
    resumed: dict[int, dict] = {}
    for seed in spec.seeds:
        summary = load_resumable(spec, seed) if spec.resume else None
        if summary is not None:
            result.summaries[seed] = summary
            resumed[seed] = {**summary_row(seed, summary, spec.command(seed)), "resumed": True}
    pending = deque(s for s in spec.seeds if s not in resumed)
    total = len(pending)
    loop = _Loop(spec, executor, episode_fn, result)

    def report() -> None:
        if on_progress is not None:
            counts = SweepCounts(total, len(loop.rows), loop.failed, len(loop.running), len(resumed))
            on_progress(counts)

    report()
    if pending:
        with executor:
            try:
                while pending or loop.running:
                    while pending and len(loop.running) < executor.slots:
                        loop.submit(pending.popleft())
                    report()
                    loop.wait()
                    loop.kill_overdue()
            except KeyboardInterrupt:
                result.interrupted = True
                result.not_run = sorted(loop.kill_all() + list(pending))
    report()
    rows = {**resumed, **loop.rows}
    result.rows = [rows[s] for s in spec.seeds if s in rows]
    result.wall_s = time.monotonic() - t0
    return result


def sweep_document(spec: SweepSpec, result: SweepResult, executor: dict, command: str) -> dict:
    """The content of ``sweep.json``: what was swept, one row per seed, then the aggregates."""
    ran = [r for r in result.rows if not r.get("resumed")]
    summaries = [result.summaries[r["seed"]] for r in result.rows if r["seed"] in result.summaries]
    agg = aggregate(result.rows, summaries)
    numeric = [c for c in csv_columns(agg["kpi"]) if c not in ("seed", "status", "error", "command")]
    return {
        "sweep": {
            "command": command,
            "assignment": spec.assignment,
            "seeds": list(spec.seeds),
            "map": spec.map_label,
            "strategy": spec.strategy,
            "timeout_s": spec.timeout_s,
            "config": spec.config,
            "executor": executor,
            "resumed": len(result.rows) - len(ran),
            "interrupted": result.interrupted,
            "not_run": result.not_run,
            "wall_s": result.wall_s,
            "episodes_per_min": 60.0 * len(ran) / result.wall_s if ran and result.wall_s > 0 else None,
        },
        "rows": result.rows,
        "aggregate": agg,
        "column_stats": column_stats(result.rows, numeric),
    }


def seeds_range(start_seed: int, count: int) -> Sequence[int]:
    """Seeds ``start_seed`` ... ``start_seed + count - 1``."""
    return tuple(range(start_seed, start_seed + count))
