"""The example worlds in worlds/: the original's recorded scenes and one generated world per assignment."""

import json
import re

import numpy as np
import pytest
from click.testing import CliRunner

from legocli import resources
from legocli.cli import cli
from legocli.formats.world import load_world, world_to_json
from legocli.mission import shipped_worlds
from legocli.mission.sampling import placement_footprint


def test_the_shipped_worlds_are_what_the_module_makes():
    made = shipped_worlds.shipped_worlds()
    on_disk = resources.shipped_worlds()
    assert sorted(made) == sorted(on_disk)
    for name, world in made.items():
        regenerate = "regenerate with `python -m legocli.mission.shipped_worlds`"
        assert world_to_json(world) == on_disk[name].read_text(encoding="utf-8"), f"{name}: {regenerate}"


@pytest.mark.parametrize("assignment", [1, 2, 3])
def test_original_worlds_hold_the_recorded_bricks_where_they_were(assignment):
    world = load_world(resources.WORLDS_DIR / f"original-assignment{assignment}.json")
    recorded = shipped_worlds.ORIGINAL_SPAWNS[assignment]
    assert world.assignment == assignment and world.seed is None and world.settled
    assert world.map_path == f"assignment{assignment}"
    assert "not recorded" in world.note and "settled by physics" in world.note
    assert [(b.area, b.brick_class) for b in world.bricks] == [(area, cls) for area, _, _, cls in recorded]
    for brick, (_, x, y, _) in zip(world.bricks, recorded, strict=True):
        poly = placement_footprint(brick)
        centre = (poly.min(axis=0) + poly.max(axis=0)) / 2.0
        assert np.hypot(centre[0] - x, centre[1] - y) < 0.005, (brick, x, y)
    if assignment in (1, 2):
        assert {b.pose for b in world.bricks} == {"standing"}


@pytest.mark.parametrize("assignment", [1, 2, 3])
def test_generated_worlds_say_how_to_make_them(assignment):
    world = load_world(resources.WORLDS_DIR / f"seed7-assignment{assignment}.json")
    assert (world.assignment, world.seed, world.map_path) == (assignment, 7, f"assignment{assignment}")
    assert f"legocli world --assignment {assignment} --seed 7" in world.note


@pytest.mark.slow
def test_run_on_the_originals_assignment1_world_finds_its_bricks(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(cli, ["run", "--world", "original-assignment1", "--quiet"])
    assert result.exit_code == 0, result.output
    out = tmp_path / "outputs" / "original-assignment1-0"
    lines = (out / "OUTPUT.txt").read_text().splitlines()
    pattern = r"LEGO class: (\d+), name: \w+, x:\s*(-?[\d.]+), y:\s*(-?[\d.]+)"
    reported = [tuple(float(v) for v in re.fullmatch(pattern, line).groups()) for line in lines]
    recorded = shipped_worlds.ORIGINAL_SPAWNS[1]
    assert [int(c) for c, _, _ in reported] == [cls for _, _, _, cls in recorded]
    for (_, x, y), (_, rx, ry, _) in zip(reported, recorded, strict=True):
        assert np.hypot(x - rx, y - ry) < 0.01
    world = json.loads((out / "world.json").read_text())
    assert world["map"] == "assignment1" and "not recorded" in world["note"]
