"""The sweep loop: hand episodes to an executor, enforce timeouts, keep every result, resume.

An episode is a :class:`~legocli.sweep.spec.Task`: a cell of the grid and a seed (a sweep without a
grid has one cell).

The loop never holds more jobs in flight than the executor has slots, so a job's clock starts
when it is handed to a free worker (a fresh worker's start-up counts towards its first job).
A job past its timeout has its worker killed and is recorded as ``timeout``; a job whose worker
dies is recorded as ``failed``; either way the row keeps the error and the ``legocli run`` command
that reproduces the seed, and the other seeds go on. Ctrl-C kills the jobs in flight and returns
what finished. With ``resume``, an episode whose ``summary.json`` is in its folder and matches it
(assignment, seed, map, its cell's config) is read back instead of run again.
"""

from __future__ import annotations

import json
import math
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass, field
from pathlib import Path

from legocli.formats.atomic import write_text_atomic
from legocli.formats.sweep_csv import csv_columns
from legocli.sweep.aggregate import aggregate, column_stats, episode_success
from legocli.sweep.executor_base import SweepExecutor
from legocli.sweep.job import EpisodeFn, Outcome
from legocli.sweep.spec import SweepSpec, Task, seeds_range

__all__ = ["SweepSpec", "Task", "run_sweep", "seeds_range", "sweep_document"]

POLL_S = 0.25
"""Longest wait between two looks at the jobs in flight (progress and deadlines), seconds."""


@dataclass(frozen=True)
class SweepCounts:
    """Progress of a sweep: episodes to run this time, finished, failed among them, in flight, resumed."""

    total: int
    done: int
    failed: int
    running: int
    resumed: int


@dataclass
class SweepResult:
    """What a sweep produced.

    Attributes:
        rows: one row per episode that ran or was resumed, by cell, then seed.
        summaries: task -> summary of every episode that produced one.
        not_run: episodes left when the sweep was interrupted.
        interrupted: True when Ctrl-C stopped the sweep.
        wall_s: wall time of the sweep, seconds.
    """

    rows: list[dict] = field(default_factory=list)
    summaries: dict[Task, dict] = field(default_factory=dict)
    not_run: list[Task] = field(default_factory=list)
    interrupted: bool = False
    wall_s: float = 0.0


def _canonical(obj):
    return json.loads(json.dumps(obj))


def load_resumable(spec: SweepSpec, task: Task) -> dict | None:
    """The summary in an episode's folder when it belongs to this sweep and cell, else None."""
    path = spec.folder(task) / "summary.json"
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    matches = (
        isinstance(summary, dict)
        and summary.get("seed") == task.seed
        and summary.get("assignment") == spec.assignment
        and summary.get("map") == spec.map_label
        and summary.get("config") == _canonical(spec.cell(task.cell).config)
    )
    return summary if matches else None


def summary_row(spec: SweepSpec, task: Task, summary: dict) -> dict:
    """The sweep table's row of an episode that produced a summary."""
    kpi = summary.get("kpi", {})
    errors = [b["localization_error_m"] for b in summary["bricks"] if b.get("localization_error_m") is not None]
    return {
        "cell": task.cell,
        "seed": task.seed,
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
        "command": spec.command(task),
        "folder": spec.relative_folder(task),
    }


def failed_row(spec: SweepSpec, task: Task, status: str, error: str) -> dict:
    """The row of an episode that produced no summary (``failed`` or ``timeout``)."""
    return {
        "cell": task.cell,
        "seed": task.seed,
        "status": status,
        "success": False,
        "completed": False,
        "error": error,
        "command": spec.command(task),
        "folder": spec.relative_folder(task),
    }


def _write_files(folder: Path, files: dict[str, bytes]) -> None:
    for name, data in files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)


def _record_failure(spec: SweepSpec, task: Task, status: str, error: str, details: str | None) -> dict:
    folder = spec.folder(task)
    folder.mkdir(parents=True, exist_ok=True)
    text = f"{status}: {error}\nreproduce with: {spec.command(task)}\n"
    write_text_atomic(folder / "error.txt", text + (f"\n{details}" if details else ""))
    return failed_row(spec, task, status, error)


def _record(spec: SweepSpec, result: SweepResult, task: Task, future: Future) -> dict:
    try:
        outcome: Outcome = future.result()
    except Exception as exc:  # noqa: BLE001 - the worker died; the reason is the episode's error
        return _record_failure(spec, task, "failed", f"worker died: {type(exc).__name__}: {exc}", None)
    worker = {"host": outcome.host, "pid": outcome.pid, "wall_s": outcome.wall_s}
    if outcome.error is not None:
        row = _record_failure(spec, task, "failed", outcome.error, outcome.traceback)
    else:
        folder = spec.folder(task)
        if outcome.files is not None:
            _write_files(folder, outcome.files)
        (folder / "error.txt").unlink(missing_ok=True)
        result.summaries[task] = outcome.summary
        row = summary_row(spec, task, outcome.summary)
    return {**row, "peak_rss_mib": outcome.peak_rss_mib, "worker": worker}


class _Loop:
    """The jobs in flight of one sweep, and what to do when one ends or overstays."""

    def __init__(self, spec: SweepSpec, executor: SweepExecutor, episode_fn: EpisodeFn, result: SweepResult):
        self.spec, self.executor, self.episode_fn, self.result = spec, executor, episode_fn, result
        self.running: dict[Future, tuple[Task, float]] = {}
        self.rows: dict[Task, dict] = {}
        self.failed = 0

    def submit(self, task: Task) -> None:
        future = self.executor.submit(self.episode_fn, self.spec.job(task, self.executor.ships_files))
        limit_s = self.spec.timeout_s if self.spec.timeout_s is not None else math.inf
        self.running[future] = (task, time.monotonic() + limit_s)

    def wait(self) -> None:
        """Wait for a job to end (or the next deadline, or the next progress tick); record it."""
        next_deadline = min(deadline for _, deadline in self.running.values())
        timeout_s = max(0.0, min(POLL_S, next_deadline - time.monotonic()))
        done, _ = wait(list(self.running), timeout=timeout_s, return_when=FIRST_COMPLETED)
        for future in done:
            task, _ = self.running[future]
            self._finish(task, _record(self.spec, self.result, task, future))
            del self.running[future]

    def kill_overdue(self) -> None:
        now = time.monotonic()
        for future, (task, deadline) in list(self.running.items()):
            if now >= deadline and not future.done():
                self.executor.kill(future)
                error = f"episode exceeded its timeout of {self.spec.timeout_s:g} s; worker killed"
                self._finish(task, _record_failure(self.spec, task, "timeout", error, None))
                del self.running[future]

    def kill_all(self) -> list[Task]:
        """Kill every job in flight; returns their tasks."""
        for future in self.running:
            self.executor.kill(future)
        return [task for task, _ in self.running.values()]

    def _finish(self, task: Task, row: dict) -> None:
        self.rows[task] = row
        self.failed += row["status"] in ("failed", "timeout")


def run_sweep(
    spec: SweepSpec,
    executor: SweepExecutor,
    episode_fn: EpisodeFn,
    on_progress: Callable[[SweepCounts], None] | None = None,
) -> SweepResult:
    """Run every episode (cell and seed) of ``spec`` on ``executor`` (started and closed here).

    Args:
        spec: the sweep.
        executor: where the episodes run.
        episode_fn: the per-seed function (:func:`legocli.sweep.episode.run_seed`, or a fake).
        on_progress: called whenever the counts may have changed (and a few times a second).

    Returns:
        The rows and summaries of every episode that finished, failed or was resumed; on Ctrl-C
        the seeds left are in ``not_run`` and ``interrupted`` is True (nothing is raised).
    """
    t0 = time.monotonic()
    spec.out_dir.mkdir(parents=True, exist_ok=True)
    result = SweepResult()
    resumed: dict[Task, dict] = {}
    for task in spec.tasks():
        summary = load_resumable(spec, task) if spec.resume else None
        if summary is not None:
            result.summaries[task] = summary
            resumed[task] = {**summary_row(spec, task, summary), "resumed": True}
    pending = deque(t for t in spec.tasks() if t not in resumed)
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
    result.rows = [rows[t] for t in sorted(rows)]
    result.wall_s = time.monotonic() - t0
    return result


def _aggregates(rows: list[dict], summaries: dict[Task, dict]) -> tuple[dict, dict]:
    """:func:`aggregate` and :func:`column_stats` of some rows."""
    found = [summaries[Task(r["cell"], r["seed"])] for r in rows if Task(r["cell"], r["seed"]) in summaries]
    agg = aggregate(rows, found)
    numeric = [c for c in csv_columns(agg["kpi"]) if c not in ("cell", "seed", "status", "error", "command")]
    return agg, column_stats(rows, numeric)


def sweep_document(spec: SweepSpec, result: SweepResult, executor: dict, command: str) -> dict:
    """The content of ``sweep.json``: what was swept, one row per episode, the aggregates, then per cell.

    ``cells`` has one entry per cell of the grid (one for a sweep without a grid): its ``overrides``,
    ``folder``, ``seeds``, and the ``aggregate`` and ``column_stats`` of its episodes alone.
    """
    ran = [r for r in result.rows if not r.get("resumed")]
    agg, stats = _aggregates(result.rows, result.summaries)
    cells = []
    for cell in spec.all_cells():
        cell_agg, cell_stats = _aggregates([r for r in result.rows if r["cell"] == cell.index], result.summaries)
        cells.append(
            {
                "index": cell.index,
                "overrides": cell.overrides,
                "folder": cell.folder,
                "seeds": list(spec.seeds),
                "aggregate": cell_agg,
                "column_stats": cell_stats,
            }
        )
    not_run = [t.seed for t in result.not_run] if not spec.cells else [spec.relative_folder(t) for t in result.not_run]
    return {
        "sweep": {
            "command": command,
            "assignment": spec.assignment,
            "seeds": list(spec.seeds),
            "map": spec.map_label,
            "strategy": spec.strategy,
            "timeout_s": spec.timeout_s,
            "config": spec.config,
            "overrides": spec.overrides,
            "grid": {key: list(values) for key, values in spec.grid},
            "executor": executor,
            "resumed": len(result.rows) - len(ran),
            "interrupted": result.interrupted,
            "not_run": not_run,
            "wall_s": result.wall_s,
            "episodes_per_min": 60.0 * len(ran) / result.wall_s if ran and result.wall_s > 0 else None,
        },
        "rows": result.rows,
        "aggregate": agg,
        "column_stats": stats,
        "cells": cells,
    }
