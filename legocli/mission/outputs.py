"""Writing a run's folder: OUTPUT.txt, world.json, summary.json (all atomic)."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from legocli import __version__
from legocli.config import Config
from legocli.formats.atomic import write_json_atomic, write_text_atomic
from legocli.formats.output import format_output
from legocli.formats.summary_fields import WALL_CLOCK_FIELDS as WALL_CLOCK_FIELDS  # re-exported
from legocli.formats.world import WorldSpec, save_world
from legocli.mission.missions import get_mission
from legocli.mission.results import EpisodeResult


def build_summary(
    result: EpisodeResult,
    world: WorldSpec,
    cfg: Config,
    map_path: str,
    command: str,
    overrides: Mapping[str, Any] | None = None,
    cell: Mapping[str, Any] | None = None,
) -> dict:
    """The content of ``summary.json``.

    Args:
        overrides: ``{key: value}`` the config files and ``--set`` gave (``config`` holds the result).
        cell: a sweep cell's ``{"index", "overrides"}``; recorded (as ``cell``) only when given.
    """
    mission = get_mission(result.assignment)
    scored = mission.score(result, world, cfg)
    own = mission.summary_fields(result, world, cfg)
    summary = {
        "legocli_version": __version__,
        "command": command,
        "assignment": result.assignment,
        "seed": result.seed,
        "map": map_path,
        "config": cfg.to_dict(),
        "overrides": dict(overrides or {}),
        "strategy": own["strategy"],
        "completed": result.completed,
        # A run that stopped short did not do its work, whatever the bricks it leaves score.
        "success": result.completed and scored["success"],
        "failures": [*result.failures, *scored.get("failures", ())],
        "mission_time_s": result.mission_time_s,
        "mission_steps": result.mission_steps,
        "wall_time_s": result.wall_time_s,
        "setup_wall_time_s": result.setup_wall_time_s,
        "real_time_factor": result.mission_time_s / result.wall_time_s if result.wall_time_s > 0 else 0.0,
        "route_length_m": result.route_length_m,
        "oracle_route_length_m": own["oracle_route_length_m"],
        "bricks_in_world": len(world.bricks),
        "bricks_reported": len(result.reports),
        "bricks": scored["bricks"],
        "stops": scored["stops"],
        "kpi": scored["kpi"],
        "faults": {"profile": cfg.faults.profile, "injected": list(result.faults)},
        "events": [{"time_s": e.time_s, "kind": e.kind, "message": e.message, "area": e.area} for e in result.events],
    }
    if cell is not None:
        summary["cell"] = dict(cell)
    return summary


def write_run(out_dir: Path, result: EpisodeResult, world: WorldSpec, summary: dict) -> None:
    """Write OUTPUT.txt, world.json and summary.json into ``out_dir`` (created if needed)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    records = [(r.area, r.estimated_class, r.estimated_xy_m[0], r.estimated_xy_m[1]) for r in result.reports]
    write_text_atomic(out_dir / "OUTPUT.txt", format_output(records, get_mission(result.assignment).output_format))
    save_world(out_dir / "world.json", world)
    write_json_atomic(out_dir / "summary.json", summary)


def add_total_wall_time(summary: dict, started_s: float) -> None:
    """Record ``total_wall_time_s`` (from ``started_s``, a :func:`time.perf_counter` value, to now) and its
    real-time factor in ``summary``; called when everything but the run's folder is written."""
    total = time.perf_counter() - started_s
    summary["total_wall_time_s"] = total
    summary["total_real_time_factor"] = summary["mission_time_s"] / total if total > 0 else 0.0


def process_started_s() -> float:
    """The :func:`time.perf_counter` value at this process's start.

    Read from ``/proc/self/stat`` (its start in clock ticks since boot, 10 ms resolution on Linux),
    so the interpreter's own start-up and the imports count; where there is no ``/proc``, the time
    of the first call.
    """
    now = time.perf_counter()
    try:
        fields = Path("/proc/self/stat").read_text(encoding="ascii").rsplit(")", 1)[1].split()
        started_since_boot_s = int(fields[19]) / os.sysconf("SC_CLK_TCK")  # field 22, starttime
        age_s = time.clock_gettime(time.CLOCK_BOOTTIME) - started_since_boot_s
    except (OSError, ValueError, IndexError, AttributeError):
        return now
    return now - max(age_s, 0.0)


def command_line() -> str:
    """The command line that started this process, for the records."""
    return " ".join(["legocli", *sys.argv[1:]])
