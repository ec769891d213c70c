"""Writing a run's folder: OUTPUT.txt, world.json, summary.json (all atomic)."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from legocli import __version__
from legocli.config import Config
from legocli.formats.atomic import write_json_atomic, write_text_atomic
from legocli.formats.output import format_output
from legocli.formats.world import WorldSpec, save_world
from legocli.mission.missions import get_mission
from legocli.mission.results import EpisodeResult

WALL_CLOCK_FIELDS = ("wall_time_s", "setup_wall_time_s", "real_time_factor")
"""Fields of summary.json that depend on the machine, not on the seed and config."""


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


def command_line() -> str:
    """The command line that started this process, for the records."""
    return " ".join(["legocli", *sys.argv[1:]])
