"""Every run ends, and no input gives a traceback (issue 19): the inputs a user tried, and the time budget."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from legocli.cli import cli
from legocli.config import MAPS_DIR, ConfigError, MissionConfig
from legocli.mission.runner import load_inputs, make_config, run_episode

MAP = MAPS_DIR / "assignment3.txt"
OUTPUTS = ("OUTPUT.txt", "world.json", "summary.json", "trace.mcap")


def _legocli(*args: str, cwd: Path, timeout_s: float = 60.0) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "legocli", *args], cwd=cwd, capture_output=True, text=True, timeout=timeout_s
    )
    return done, time.perf_counter() - t0


def _one_line_exit_2(done: subprocess.CompletedProcess, path: Path) -> str:
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"legocli: error: {path}:"), done.stderr
    return lines[0]


def _world_file(tmp_path: Path, bricks: list[dict]) -> Path:
    data = {
        "format": "legocli-world",
        "version": 1,
        "assignment": 3,
        "seed": None,
        "map": "maps/assignment3.txt",
        "map_text": MAP.read_text(),
        "area_radius_m": 0.15,
        "settled": True,
        "bricks": bricks,
    }
    path = tmp_path / "w.json"
    path.write_text(json.dumps(data, indent=1))
    return path


def _brick(dx_m: float) -> dict:
    x, y = (float(v) for v in MAP.read_text().splitlines()[1].split())
    return {
        "class": 9,
        "name": "X2_Y2_Z2",
        "area": 1,
        "position": [x + dx_m, y, 0.0],
        "orientation_xyzw": [0.0, 0.0, 0.0, 1.0],
        "pose": "standing",
        "colour_rgba": [0.9, 0.1, 0.1, 1.0],
    }


def test_map_starting_at_1e308(tmp_path):
    lines = MAP.read_text().splitlines()
    lines[0] = "1e308 1e308"
    bad = tmp_path / "far.txt"
    bad.write_text("\n".join(lines) + "\n")
    done, _ = _legocli("run", "--map", str(bad), "--out", str(tmp_path / "o"), cwd=tmp_path)
    line = _one_line_exit_2(done, bad)
    assert line.endswith(
        ":1: expected coordinates within 1000 m of the origin (|x|, |y| <= 1000) for the start, got '1e308'"
    )
    assert not (tmp_path / "o").exists()


def test_four_hundred_copies_of_one_brick(tmp_path):
    world = _world_file(tmp_path, [_brick(0.0)] * 400)
    done, elapsed_s = _legocli("run", "--world", str(world), "--out", str(tmp_path / "o"), cwd=tmp_path)
    line = _one_line_exit_2(done, world)
    assert "expected at most 370 bricks in area 1" in line and line.endswith("got 400")
    assert elapsed_s < 30.0
    assert not (tmp_path / "o").exists()


def test_two_bricks_overlapping_by_most_of_their_footprint(tmp_path):
    world = _world_file(tmp_path, [_brick(0.0), _brick(0.012)])
    done, _ = _legocli("run", "--world", str(world), "--out", str(tmp_path / "o"), cwd=tmp_path)
    line = _one_line_exit_2(done, world)
    assert "bricks[0] and bricks[1]: expected bricks that do not interpenetrate" in line
    assert line.endswith("overlapping by 51.0 mm")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf"), True, "600"])
def test_budget_must_be_a_finite_positive_number(value):
    with pytest.raises(ConfigError, match="mission.max_wall_time_s = .*: expected a number > 0"):
        MissionConfig(max_wall_time_s=value)
    with pytest.raises(ConfigError, match="mission.max_mission_time_s = .*: expected a number > 0"):
        MissionConfig(max_mission_time_s=value)


def test_budget_from_the_command_line_is_checked(tmp_path):
    result = CliRunner().invoke(cli, ["run", "--set", "mission.max_wall_time_s=0", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "mission.max_wall_time_s" in lines[0], result.output
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_run_out_of_wall_clock_time_exits_1_with_every_output(tmp_path):
    out = tmp_path / "out"
    args = ["run", "--assignment", "3", "--seed", "0", "--set", "mission.max_wall_time_s=0.5", "--out", str(out)]
    t0 = time.perf_counter()
    result = CliRunner().invoke(cli, [*args, "--quiet"])
    assert result.exit_code == 1, result.output
    assert time.perf_counter() - t0 < 60.0
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUTS)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is False and summary["success"] is False
    assert len(summary["failures"]) == 1
    assert summary["failures"][0].startswith("wall-clock limit of 0.5 s reached after ")
    assert summary["config"]["mission"]["max_wall_time_s"] == 0.5
    assert summary["mission_time_s"] < 100.0  # far from the 495 s this world takes
    assert [e["kind"] for e in summary["events"]][-2:] == ["failed", "end"]
    from legocli.trace.reader import read_trace

    assert read_trace(out / "trace.mcap") is not None


@pytest.mark.slow
def test_run_out_of_simulated_time_stops_at_the_limit(tmp_path):
    cfg = make_config(1)
    cfg = cfg.replace(mission=dataclasses.replace(cfg.mission, max_mission_time_s=6.0))
    summary = run_episode(cfg, load_inputs(cfg, 0), tmp_path, "test")
    assert summary["failures"] == ["mission time limit of 6 s (simulated) reached"]
    assert summary["mission_time_s"] == pytest.approx(6.0, abs=cfg.sim.control_dt_s)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(OUTPUTS)
    assert summary["events"][-2]["message"] == "mission time limit of 6 s (simulated) reached"
