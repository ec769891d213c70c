"""End to end: real PyBullet episodes of assignment 1 (slow)."""

import json

import pytest
from click.testing import CliRunner

from legocli.cli import cli
from legocli.mission.outputs import WALL_CLOCK_FIELDS

pytestmark = pytest.mark.slow


def _run(tmp_path, name, *args):
    out = tmp_path / name
    result = CliRunner().invoke(cli, ["run", "--quiet", "--out", str(out), *args])
    return result, out


@pytest.mark.parametrize("seed", [3, 11])
def test_episode_localizes_and_classifies_every_brick(tmp_path, seed):
    result, out = _run(tmp_path, "r", "--assignment", "1", "--seed", str(seed))
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"]
    assert len(summary["bricks"]) == 4
    for b in summary["bricks"]:
        assert b["localization_error_m"] <= 0.010
        assert b["estimated_class"] == b["true_class"]
    assert summary["mission_time_s"] > 0 and summary["real_time_factor"] > 1
    # The whole command (from its start to the outputs) takes longer than its setup and mission loop.
    assert summary["total_wall_time_s"] > summary["setup_wall_time_s"] + summary["wall_time_s"]
    assert summary["total_real_time_factor"] == summary["mission_time_s"] / summary["total_wall_time_s"]
    # The stop poses were corrected on arrival, so the upper camera looked at the area.
    for stop in summary["stops"]:
        assert stop["position_error_m"] < 0.1 and stop["heading_error_rad"] < 0.05
    lines = (out / "OUTPUT.txt").read_text().splitlines()
    assert len(lines) == 4 and all(line.startswith("LEGO class: ") for line in lines)
    world = json.loads((out / "world.json").read_text())
    assert [b["area"] for b in world["bricks"]] == [1, 2, 3, 4]


def _strip_wall_clock(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK_FIELDS}


def test_same_seed_twice_gives_identical_outputs(tmp_path):
    r1, a = _run(tmp_path, "a", "--assignment", "1", "--seed", "5")
    r2, b = _run(tmp_path, "b", "--assignment", "1", "--seed", "5")
    assert r1.exit_code == r2.exit_code == 0
    assert (a / "OUTPUT.txt").read_bytes() == (b / "OUTPUT.txt").read_bytes()
    assert (a / "world.json").read_bytes() == (b / "world.json").read_bytes()
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    sa.pop("command"), sb.pop("command")
    assert _strip_wall_clock(sa) == _strip_wall_clock(sb)


def test_world_file_reproduces_the_seeded_run(tmp_path):
    world_file = tmp_path / "w.json"
    result = CliRunner().invoke(cli, ["world", "--assignment", "1", "--seed", "7", "-o", str(world_file)])
    assert result.exit_code == 0, result.output
    r1, a = _run(tmp_path, "a", "--assignment", "1", "--seed", "7")
    r2, b = _run(tmp_path, "b", "--assignment", "1", "--seed", "7", "--world", str(world_file))
    assert r1.exit_code == r2.exit_code == 0
    assert (a / "OUTPUT.txt").read_bytes() == (b / "OUTPUT.txt").read_bytes()
    assert (a / "world.json").read_bytes() == world_file.read_bytes()
