"""Shipped files: found by name or path, recorded by name, listed, and outputs under the working directory."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

import legocli.mission.runner as runner
import legocli.mission.worldgen as worldgen
from legocli import resources
from legocli.cli import cli
from legocli.errors import MapFormatError, WorldFormatError
from legocli.formats.world import WorldSpec

CHECKOUT = Path(__file__).resolve().parent.parent


def test_in_a_checkout_the_checkouts_own_folders_are_used():
    assert resources.URDF_DIR == CHECKOUT / "urdf"
    assert resources.MAPS_DIR == CHECKOUT / "maps"
    assert resources.WORLDS_DIR == CHECKOUT / "worlds"
    assert resources.ROBOT_URDF.is_file() and resources.CNN_WEIGHTS.is_file()


def test_shipped_maps_and_worlds_by_name():
    maps = resources.shipped_maps()
    assert {"assignment1", "assignment2", "assignment3"} <= set(maps)
    assert all(p.suffix == ".txt" and p.parent == resources.MAPS_DIR for p in maps.values())
    worlds = resources.shipped_worlds()
    for a in (1, 2, 3):
        assert f"original-assignment{a}" in worlds
    assert "__init__" not in maps and "__init__" not in worlds


@pytest.mark.parametrize("value", ["assignment3", "assignment3.txt"])
def test_a_map_name_finds_the_shipped_map(value, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resources.find_map(value) == resources.MAPS_DIR / "assignment3.txt"


def test_an_existing_file_wins_over_a_shipped_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "assignment3.txt").write_text("mine\n")
    assert resources.find_map("assignment3.txt") == Path("assignment3.txt")
    assert resources.find_world(resources.WORLDS_DIR / "original-assignment3.json").is_file()


def test_neither_file_nor_name_lists_the_shipped_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(MapFormatError, match="assignment1, assignment2, assignment3") as info:
        resources.find_map("assignment9")
    assert info.value.path == "assignment9" and "legocli list maps" in info.value.message
    with pytest.raises(WorldFormatError, match="original-assignment1"):
        resources.find_world("nope")


def test_shipped_maps_are_recorded_by_name_other_files_by_path(tmp_path):
    shipped = resources.MAPS_DIR / "assignment3.txt"
    assert resources.map_label(shipped) == "assignment3"
    copy = tmp_path / "assignment3.txt"
    copy.write_bytes(shipped.read_bytes())
    assert resources.map_label(copy) == str(copy)
    assert resources.map_label("assignment3") == "assignment3"  # a name given to the workers of a sweep


def test_run_inputs_record_the_shipped_name(monkeypatch):
    monkeypatch.setattr(worldgen, "generate_world", lambda a, seed, spec, text, cfg: _world(a, spec.path))
    inputs = runner.load_inputs(runner.make_config(1), 0)
    assert inputs.map_path == "assignment1" and inputs.world.map_path == "assignment1"
    inputs = runner.load_inputs(runner.make_config(3), 0, Path("custom_ring"))
    assert inputs.map_path == "custom_ring"


def _world(assignment: int, map_path: str) -> WorldSpec:
    text = runner.default_map(assignment).read_text(encoding="utf-8")
    return WorldSpec(assignment, 0, map_path, text, 0.15, True, ())


@pytest.fixture
def no_simulation(tmp_path, monkeypatch):
    """An empty working directory; world generation and the episode are stubs that write a summary."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(worldgen, "generate_world", lambda a, seed, spec, text, cfg: _world(a, spec.path))

    def run_episode(cfg, inputs, out_dir, command, overrides=None, started_s=None):
        summary = {"completed": True, "success": True, "assignment": cfg.mission.assignment, "seed": inputs.seed}
        summary.update(map=inputs.map_path, config=cfg.to_dict())
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        (Path(out_dir) / "summary.json").write_text(json.dumps(summary))
        return summary

    monkeypatch.setattr(runner, "run_episode", run_episode)
    return tmp_path


def test_run_writes_its_outputs_under_the_working_directory(no_simulation):
    result = CliRunner().invoke(cli, ["run", "--assignment", "1", "--seed", "5", "--map", "assignment1", "--quiet"])
    assert result.exit_code == 0, result.output
    summary = json.loads((no_simulation / "outputs" / "1-5" / "summary.json").read_text())
    assert summary["map"] == "assignment1"


def test_run_on_a_shipped_world_takes_its_assignment_and_names_the_folder_after_it(no_simulation):
    result = CliRunner().invoke(cli, ["run", "--world", "original-assignment2", "--quiet"])
    assert result.exit_code == 0, result.output
    summary = json.loads((no_simulation / "outputs" / "original-assignment2-0" / "summary.json").read_text())
    assert summary["assignment"] == 2 and summary["map"] == "assignment2"
    result = CliRunner().invoke(cli, ["run", "--world", "original-assignment2", "--assignment", "3"])
    assert result.exit_code == 2 and "world is for assignment 2, but the run is 3" in result.output


def test_sweep_default_folder_is_under_the_working_directory(tmp_path, monkeypatch):
    from legocli.sweep.command import default_out_dir

    monkeypatch.chdir(tmp_path)
    assert default_out_dir(3, 0, 10) == Path("outputs") / "sweep-a3-s0-k10"


def test_list_shows_what_is_shipped():
    maps = CliRunner().invoke(cli, ["list", "maps"])
    assert maps.exit_code == 0
    assert [line.split()[0] for line in maps.output.splitlines()] == list(resources.shipped_maps())
    worlds = CliRunner().invoke(cli, ["list", "worlds"])
    assert worlds.exit_code == 0
    assert "original-assignment3     assignment 3, 10 bricks: The bricks the original project spawned" in worlds.output
    assert CliRunner().invoke(cli, ["list", "bricks"]).exit_code == 2


def test_the_simulator_prints_nothing_of_its_own():
    # As a user's shell runs it: no PYTHONUNBUFFERED, so C's stdout is buffered and what pybullet
    # printed while silenced would come out at exit unless it was flushed in time.
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")} | {"PYTHONPATH": str(CHECKOUT)}
    code = (
        "from legocli.config import Config\n"
        "from legocli.sim.scene import Scene\n"
        "import pybullet\n"
        "Scene(Config(), []).add_robot(0.0, 0.0, 0.0)\n"
        "print('done')\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert result.stdout == "done\n" and result.stderr == ""
