"""`legocli sweep --grid`: cells x the same seeds, their folders, tables, plot and resume (fake episode)."""

import csv
import json

import pytest
from click.testing import CliRunner
from sweep_helpers import grid_spec

from legocli.cli import cli
from legocli.errors import ConfigError
from legocli.sweep.core import run_sweep, sweep_document
from legocli.sweep.executors import LocalExecutor
from legocli.sweep.fakes import fake_episode
from legocli.sweep.spec import Task, make_cells

FAKE = ["--episode", "legocli.sweep.fakes:fake_episode"]
KP = ["--grid", "base.lyapunov_kp=5,10"]


def _sweep(out, *args):
    base = ["sweep", "-q", "-a", "1", "-k", "2", "-s", "1000", "-j", "2", "--out", str(out)]
    return CliRunner().invoke(cli, [*base, *args], catch_exceptions=False)


def test_a_grid_runs_every_cell_on_the_same_seeds(tmp_path):
    result = _sweep(tmp_path, *KP, *FAKE)
    assert result.exit_code == 0, result.output
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert len(doc["rows"]) == 4 and doc["aggregate"]["episodes"]["ran"] == 4
    assert [c["overrides"] for c in doc["cells"]] == [{"base.lyapunov_kp": 5.0}, {"base.lyapunov_kp": 10.0}]
    assert [c["seeds"] for c in doc["cells"]] == [[1000, 1001], [1000, 1001]]
    assert doc["sweep"]["grid"] == {"base.lyapunov_kp": [5.0, 10.0]}
    assert "--grid base.lyapunov_kp=5.0,10.0" in doc["sweep"]["command"]
    for cell in doc["cells"]:
        assert cell["aggregate"]["episodes"]["ran"] == 2 and "wilson95" in cell["aggregate"]["success"]
        assert cell["aggregate"]["kpi"]["KPI-1-1_mission_time_s"]["ci95"] is not None
    # The fake's mission time grows with kp: the cells really ran with their own config.
    times = [c["aggregate"]["kpi"]["KPI-1-1_mission_time_s"]["mean"] for c in doc["cells"]]
    assert times[1] == pytest.approx(times[0] + 2.5)
    for k, kp in enumerate((5.0, 10.0)):
        for seed in (1000, 1001):
            summary = json.loads((tmp_path / f"cell-{k}" / f"seed-{seed}" / "summary.json").read_text())
            assert summary["cell"] == {"index": k, "overrides": {"base.lyapunov_kp": kp}}
            assert summary["config"]["base"]["lyapunov_kp"] == kp
    row = doc["rows"][0]
    assert row["folder"] == "cell-0/seed-1000" and "--set base.lyapunov_kp=5.0" in row["command"]


def test_grid_tables_are_tidy_and_compare_the_cells(tmp_path):
    assert _sweep(tmp_path, *KP, "--grid", "mission.strategy=greedy,plan", *FAKE).exit_code == 0
    with (tmp_path / "sweep.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 8 and {r["seed"] for r in rows} == {"1000", "1001"}  # episodes only
    assert [(r["cell"], r["base.lyapunov_kp"], r["mission.strategy"]) for r in rows[::2]] == [
        ("0", "5.0", "greedy"),
        ("1", "5.0", "plan"),
        ("2", "10.0", "greedy"),
        ("3", "10.0", "plan"),
    ]
    with (tmp_path / "sweep_stats.csv").open() as handle:
        stats = list(csv.DictReader(handle))
    assert {r["cell"] for r in stats} == {"0", "1", "2", "3", ""}  # per cell, and all episodes
    mean = next(r for r in stats if r["cell"] == "" and r["statistic"] == "mean")
    assert float(mean["bricks_in_world"]) == 4.0
    md = (tmp_path / "sweep.md").read_text()
    assert "## Cells" in md and "| cell | base.lyapunov_kp | mission.strategy | episodes | success rate |" in md
    assert (tmp_path / "sweep.png").read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_a_strategy_grid_gives_each_cell_its_strategy(tmp_path):
    assert _sweep(tmp_path, "--grid", "mission.strategy=greedy,plan", *FAKE).exit_code == 0
    doc = json.loads((tmp_path / "sweep.json").read_text())
    strategies = {r["folder"]: json.loads((tmp_path / r["folder"] / "summary.json").read_text()) for r in doc["rows"]}
    assert {f: s["config"]["mission"]["strategy"] for f, s in strategies.items()} == {
        "cell-0/seed-1000": "greedy",
        "cell-0/seed-1001": "greedy",
        "cell-1/seed-1000": "plan",
        "cell-1/seed-1001": "plan",
    }


def test_resume_skips_finished_cell_seed_pairs(tmp_path):
    assert _sweep(tmp_path, *KP, *FAKE).exit_code == 0
    (tmp_path / "cell-1" / "seed-1001" / "summary.json").unlink()
    again = _sweep(tmp_path, *KP, "--resume", *FAKE)
    assert again.exit_code == 0
    doc = json.loads((tmp_path / "sweep.json").read_text())
    resumed = {r["folder"]: bool(r.get("resumed")) for r in doc["rows"]}
    assert resumed == {
        "cell-0/seed-1000": True,
        "cell-0/seed-1001": True,
        "cell-1/seed-1000": True,
        "cell-1/seed-1001": False,
    }
    # Nothing that finished runs again: an episode function that always fails is never called.
    final = _sweep(tmp_path, *KP, "--resume", "--episode", "legocli.sweep.fakes:failing_episode")
    assert final.exit_code == 0


def test_another_grid_in_the_same_folder_is_refused(tmp_path):
    assert _sweep(tmp_path, *KP, *FAKE).exit_code == 0
    args = ["sweep", "-q", "-a", "1", "-k", "2", "-s", "1000", "--out", str(tmp_path), "--grid", "base.lyapunov_kp=1,2"]
    other = CliRunner().invoke(cli, [*args, *FAKE])
    assert other.exit_code == 2 and "grid" in other.output


@pytest.mark.parametrize(
    "grid, message",
    [
        ("base.lyapunov_kp=5,abc", "'abc' is not a number >= 0"),
        ("sim.physics_dt_s=0.01,0.007", "whole multiple"),
        ("nonsense.key=1,2", "nonsense"),
        ("base.lyapunov_kp", "expected KEY=V1,V2"),
    ],
)
def test_a_bad_grid_is_one_line_and_writes_nothing(tmp_path, grid, message):
    out = tmp_path / "sw"
    result = _sweep(out, "--grid", grid, *FAKE)
    assert result.exit_code == 2 and message in result.output and len(result.output.strip().splitlines()) == 1
    assert not out.exists()


def test_the_same_key_twice_is_refused():
    with pytest.raises(ConfigError, match="given twice"):
        make_cells({}, [("base.lyapunov_kp", (1.0,)), ("base.lyapunov_kp", (2.0,))])


def test_grid_cells_run_seed_by_seed_and_report_by_cell(tmp_path):
    spec = grid_spec(tmp_path, seeds=(0, 1))
    assert spec.tasks() == [Task(0, 0), Task(1, 0), Task(0, 1), Task(1, 1)]
    result = run_sweep(spec, LocalExecutor(2), fake_episode)
    assert [(r["cell"], r["seed"]) for r in result.rows] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    doc = sweep_document(spec, result, {}, "test")
    assert [c["aggregate"]["episodes"]["ran"] for c in doc["cells"]] == [2, 2]
