"""End to end: assignment 3 on the shipped map, bricks in every pose (slow)."""

import dataclasses
import json
import math

import pytest
from click.testing import CliRunner

from legocli.cli import cli
from legocli.mission.episode import Episode
from legocli.mission.outputs import WALL_CLOCK_FIELDS, build_summary
from legocli.mission.runner import load_inputs, make_config
from legocli.mission.scoring import delivered_basket

pytestmark = pytest.mark.slow


def _episode(seed: int, strategy: str):
    cfg = make_config(3, strategy)
    cfg = cfg.replace(trace=dataclasses.replace(cfg.trace, enabled=False))
    inputs = load_inputs(cfg, seed)
    result = Episode(cfg, inputs.map_spec, inputs.world, seed).run()
    return cfg, inputs, result, build_summary(result, inputs.world, cfg, inputs.map_path, "test")


@pytest.mark.parametrize(("seed", "strategy"), [(0, "greedy"), (6, "plan")])
def test_every_brick_in_its_basket_and_no_other_brick_moved(seed, strategy):
    cfg, inputs, result, summary = _episode(seed, strategy)
    poses = {b.pose for b in inputs.world.bricks}
    assert {"standing", "lying", "upside_down"} <= poses  # the seeds were chosen to hold every pose
    assert result.completed, result.failures
    assert summary["success"]
    for b in summary["bricks"]:
        assert b["in_right_basket"], b
        assert b["localization_error_m"] <= 0.010
        assert b["correct_class"]
    # Ground truth: a brick that is not in a basket at the end has not moved (here: none).
    for placed, final in zip(inputs.world.bricks, result.final_bricks, strict=True):
        in_basket = delivered_basket(final, placed.brick_class, inputs.map_spec.baskets_xy, cfg.baskets)
        assert in_basket is not None or math.dist(placed.position_m, final["position"]) < 0.005
    assert summary["route_length_m"] >= summary["oracle_route_length_m"] - 1e-9
    assert summary["strategy"] == strategy
    assert "KPI-3-1_mission_time_s" in summary["kpi"]


def test_output_lines_carry_the_area_in_exploration_order(tmp_path):
    out = tmp_path / "r"
    result = CliRunner().invoke(cli, ["run", "--quiet", "--seed", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    lines = (out / "OUTPUT.txt").read_text().splitlines()
    summary = json.loads((out / "summary.json").read_text())
    assert len(lines) == summary["bricks_reported"] > 0
    assert all(line.startswith("AREA: ") and " - LEGO class: " in line for line in lines)
    first_seen = [e["area"] for e in summary["events"] if e["kind"] == "looked"]
    areas = [int(line.split()[1]) for line in lines]
    assert areas == sorted(areas, key=first_seen.index)


def test_same_seed_twice_gives_identical_outputs(tmp_path):
    outs = []
    for name in ("a", "b"):
        out = tmp_path / name
        result = CliRunner().invoke(cli, ["run", "--quiet", "--seed", "3", "--out", str(out)])
        assert result.exit_code == 0, result.output
        outs.append(out)
    a, b = outs
    # (trace.mcap records the command line, whose --out differs)
    for name in ("OUTPUT.txt", "world.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    sa, sb = (json.loads((o / "summary.json").read_text()) for o in outs)
    drop = (*WALL_CLOCK_FIELDS, "command")
    assert {k: v for k, v in sa.items() if k not in drop} == {k: v for k, v in sb.items() if k not in drop}
