"""A fake episode for testing and benchmarking the sweep machinery without a simulator.

:func:`fake_episode` returns a summary shaped like ``summary.json`` whose numbers follow from the
seed (and ``base.lyapunov_kp``, so grid cells differ), and can be told to raise, hang or kill its
process for chosen seeds. Bind those choices with :func:`functools.partial`; the result pickles, so
it runs under every executor.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from legocli.catalog import NUM_CLASSES, brick
from legocli.formats.atomic import write_json_atomic, write_text_atomic
from legocli.sweep.job import SeedJob

AREAS = (1, 2, 3, 4)


def fake_summary(job: SeedJob) -> dict:
    """A deterministic summary for ``job.seed``: one brick per area, some misclassified or missed.

    The mission time also grows with the config's ``base.lyapunov_kp``, so the cells of a grid over
    it differ.
    """
    rng = np.random.default_rng(job.seed)
    bricks = []
    for area in AREAS:
        true_class = int(rng.integers(NUM_CLASSES))
        draw = float(rng.random())
        row = {"area": area, "true_class": true_class, "true_name": brick(true_class).name}
        if draw < 0.08:  # missed: the robot reported nothing for this brick
            row.update(estimated_class=None, localization_error_m=None, correct_class=False)
        else:
            estimated = true_class if draw < 0.8 else int((true_class + 1) % NUM_CLASSES)
            row.update(
                estimated_class=estimated,
                estimated_name=brick(estimated).name,
                localization_error_m=float(rng.uniform(0.002, 0.012)),
                correct_class=estimated == true_class,
            )
        bricks.append(row)
    errors = [b["localization_error_m"] for b in bricks if b["localization_error_m"] is not None]
    kp = job.config.get("base", {}).get("lyapunov_kp", 10.0)
    mission_time_s = float(30.0 + 5.0 * rng.random() + 0.5 * (kp - 10.0))
    wall_time_s = 0.01
    reported = sum(b["estimated_class"] is not None for b in bricks)
    return {
        "command": job.command,
        "assignment": job.assignment,
        "seed": job.seed,
        "map": job.map_label,
        "config": job.config,
        "overrides": dict(job.overrides),
        "completed": reported == len(bricks),
        "failures": [] if reported == len(bricks) else ["a brick was not found"],
        "mission_time_s": mission_time_s,
        "wall_time_s": wall_time_s,
        "setup_wall_time_s": 0.0,
        "real_time_factor": mission_time_s / wall_time_s,
        "bricks_in_world": len(bricks),
        "bricks_reported": reported,
        "bricks": bricks,
        "kpi": {
            "KPI-1-1_mission_time_s": mission_time_s,
            "KPI-1-2_localization_error_mean_m": float(np.mean(errors)) if errors else None,
            "KPI-1-2_localization_error_max_m": float(np.max(errors)) if errors else None,
            "KPI-1-3_classification_error_rate": sum(not b["correct_class"] for b in bricks) / len(bricks),
        },
        **({"cell": dict(job.cell)} if job.cell is not None else {}),
    }


def fake_episode(
    job: SeedJob,
    out_dir: Path,
    *,
    raise_seeds: tuple[int, ...] = (),
    hang_seeds: tuple[int, ...] = (),
    die_seeds: tuple[int, ...] = (),
    delay_s: float = 0.0,
) -> dict:
    """Pretend to run the episode of ``job``: write OUTPUT.txt and summary.json, return the summary.

    Args:
        job: the seed's job.
        out_dir: folder to write into.
        raise_seeds: seeds for which the episode raises ``RuntimeError``.
        hang_seeds: seeds for which it sleeps for an hour (a hang the sweep must time out).
        die_seeds: seeds for which the process exits at once without cleaning up (a crash).
        delay_s: wall time every other seed takes, seconds.
    """
    if job.seed in die_seeds:
        os._exit(3)
    if job.seed in hang_seeds:
        time.sleep(3600.0)
    if job.seed in raise_seeds:
        raise RuntimeError(f"fake episode failure for seed {job.seed}")
    time.sleep(delay_s)
    summary = fake_summary(job)
    write_text_atomic(out_dir / "OUTPUT.txt", f"fake episode, seed {job.seed}\n")
    write_json_atomic(out_dir / "summary.json", summary)
    return summary


def failing_episode(job: SeedJob, out_dir: Path) -> dict:
    """An episode that always raises: proves that ``--resume`` runs nothing that already finished."""
    raise RuntimeError(f"failing_episode was asked to run seed {job.seed}")


def slow_episode(job: SeedJob, out_dir: Path) -> dict:
    """Seed 0 finishes at once, every other seed takes a minute: for interrupting a sweep midway."""
    return fake_episode(job, out_dir, delay_s=0.0 if job.seed == 0 else 60.0)
