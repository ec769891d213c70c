"""Real assignment 1 episodes with a config file and --set: recorded, replayable, and swept over a grid."""

import json

import pytest
from click.testing import CliRunner

from legocli.cli import cli

pytestmark = pytest.mark.slow


def test_a_run_with_overrides_records_them_and_replay_verify_matches(tmp_path):
    conf = tmp_path / "c.toml"
    conf.write_text("[base]\nlyapunov_ktheta = 4.0\n")
    out = tmp_path / "run"
    args = ["run", "-q", "--assignment", "1", "--seed", "1000", "--config", str(conf), "--set", "base.lyapunov_kp=5"]
    result = CliRunner().invoke(cli, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["config"]["base"]["lyapunov_kp"] == 5.0 and summary["config"]["base"]["lyapunov_ktheta"] == 4.0
    assert summary["overrides"] == {"base.lyapunov_kp": 5.0, "base.lyapunov_ktheta": 4.0}
    verify = CliRunner().invoke(cli, ["replay", "--verify", str(out / "trace.mcap")])
    assert verify.exit_code == 0 and "verify: match" in verify.output, verify.output


def test_a_grid_sweep_of_real_episodes(tmp_path):
    args = ["sweep", "-q", "--assignment", "1", "--seeds", "2", "--start-seed", "1000", "-j", "2"]
    result = CliRunner().invoke(cli, [*args, "--grid", "base.lyapunov_kp=5,10", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert len(doc["rows"]) == 4 and all(r["status"] == "ok" for r in doc["rows"])
    assert [c["overrides"] for c in doc["cells"]] == [{"base.lyapunov_kp": 5.0}, {"base.lyapunov_kp": 10.0}]
    for cell, kp in ((0, 5.0), (1, 10.0)):
        summary = json.loads((tmp_path / f"cell-{cell}" / "seed-1001" / "summary.json").read_text())
        assert summary["config"]["base"]["lyapunov_kp"] == kp and summary["cell"]["index"] == cell
