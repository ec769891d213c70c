"""`legocli config show`, and --config / --set on run, world, sweep (without a simulator: stubs and fakes)."""

import json
import tomllib
from types import SimpleNamespace

import pytest
from click.testing import CliRunner

import legocli.mission.runner as runner
from legocli.cli import cli
from legocli.config import FAULT_PROFILES, Config


def _invoke(*args):
    return CliRunner().invoke(cli, list(args))


def test_config_show_set_prints_toml_with_the_value():
    result = _invoke("config", "show", "--set", "base.lyapunov_kp=5")
    assert result.exit_code == 0, result.output
    assert "\nlyapunov_kp = 5.0\n" in result.output
    assert tomllib.loads(result.output)["base"]["lyapunov_kp"] == 5.0


def test_config_show_reads_back_what_it_printed(tmp_path):
    first = _invoke("config", "show", "-a", "1", "--faults", "default", "--set", "mission.strategy=plan")
    path = tmp_path / "shown.toml"
    path.write_text(first.output)
    again = _invoke("config", "show", "-a", "1", "--config", str(path))
    assert first.exit_code == again.exit_code == 0
    assert again.output == first.output
    explained = _invoke("config", "show", "-a", "1", "--explain", "--config", str(path))
    path.write_text(explained.output)
    assert _invoke("config", "show", "-a", "1", "--config", str(path)).output == first.output


def test_config_show_defaults_and_explain():
    defaults = _invoke("config", "show", "--defaults")
    assert defaults.exit_code == 0 and tomllib.loads(defaults.output)["mission"]["assignment"] == 3
    explained = _invoke("config", "show", "--defaults", "--explain").output
    assert "physics_dt_s = 0.008333333333333333  # [s] physics time step." in explained
    refused = _invoke("config", "show", "--defaults", "--set", "base.lyapunov_kp=5")
    assert refused.exit_code == 2 and "--defaults" in refused.output


@pytest.fixture
def captured(monkeypatch):
    """`legocli run` and `world` without a simulator: keep the config and overrides they built."""
    seen = {}

    def load_inputs(cfg, seed, map_path=None, world_path=None):
        seen["cfg"] = cfg
        return SimpleNamespace(seed=seed, map_path="maps/assignment1.txt", world=SimpleNamespace(bricks=()))

    def run_episode(cfg, inputs, out_dir, command, overrides=None, cell=None, started_s=None):
        seen.update(cfg=cfg, overrides=overrides)
        return {"completed": True, "success": True}

    monkeypatch.setattr(runner, "load_inputs", load_inputs)
    monkeypatch.setattr(runner, "run_episode", run_episode)
    monkeypatch.setattr(runner, "prepare_out_dir", lambda *args: None)
    return seen


def test_run_applies_files_then_sets_and_passes_the_overrides_on(captured, tmp_path):
    conf = tmp_path / "c.toml"
    conf.write_text("[base]\nlyapunov_ktheta = 4.0\nlyapunov_kp = 1\n")
    args = ["run", "-q", "-a", "1", "--config", str(conf), "--set", "base.lyapunov_kp=5", "--out", str(tmp_path / "o")]
    result = _invoke(*args)
    assert result.exit_code == 0, result.output
    assert (captured["cfg"].base.lyapunov_kp, captured["cfg"].base.lyapunov_ktheta) == (5.0, 4.0)
    assert captured["overrides"] == {"base.lyapunov_ktheta": 4.0, "base.lyapunov_kp": 5.0}


def test_flags_are_the_base_that_files_and_sets_change(captured, tmp_path):
    out = ["--out", str(tmp_path / "o")]
    assert _invoke("run", "-q", "--strategy", "plan", "--set", "mission.strategy=greedy", *out).exit_code == 0
    assert captured["cfg"].mission.strategy == "greedy"
    assert _invoke("run", "-q", "--faults", "default", "--set", "faults.nudge_per_s=0", *out).exit_code == 0
    faults = captured["cfg"].faults
    assert faults.nudge_per_s == 0.0 and faults.grasp_slip_per_s == FAULT_PROFILES["default"].grasp_slip_per_s
    assert _invoke("run", "-q", "--classifier", "cnn", *out).exit_code == 0
    assert captured["cfg"].vision.classifier == "cnn" and captured["overrides"] == {}


def test_world_takes_config_and_set(captured, tmp_path):
    result = _invoke("world", "-a", "1", "--set", "world.area_radius_m=0.12", "-o", str(tmp_path / "w.json"))
    assert captured["cfg"].world.area_radius_m == 0.12, result.output


@pytest.mark.parametrize(
    "bad, named",
    [
        (["--set", "nonsense.key=1"], "nonsense"),
        (["--set", "base.lyapunov_kp=abc"], "base.lyapunov_kp=abc"),
        (["--set", "base.lyapunov_kp"], "KEY=VALUE"),
        (["--set", "sim.physics_dt_s=-1"], "sim.physics_dt_s=-1"),
        (["--config", "missing.toml"], "missing.toml"),
    ],
)
@pytest.mark.parametrize("command", ["run", "world", "sweep"])
def test_bad_config_input_is_one_line_exit_2_and_writes_nothing(tmp_path, monkeypatch, command, bad, named):
    monkeypatch.chdir(tmp_path)
    out = ["-o", "w.json"] if command == "world" else ["--out", "out"]
    extra = ["--episode", "legocli.sweep.fakes:fake_episode", "-k", "1"] if command == "sweep" else []
    result = _invoke(command, "-a", "1", *bad, *out, *extra)
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("legocli: error:") and named in lines[0], result.output
    assert list(tmp_path.iterdir()) == []


def test_learning_commands_take_config_and_set():
    for command in ("train-classifier", "evaluate-classifier"):
        text = _invoke(command, "--help").output
        assert "--config" in text and "--set" in text
    result = _invoke("evaluate-classifier", "--set", "vision.gray_threshold=400")
    assert result.exit_code == 2 and "vision.gray_threshold=400" in result.output


def test_the_default_config_is_what_a_run_records():
    cfg = Config()
    assert json.loads(cfg.to_json()) == json.loads(json.dumps(cfg.to_dict()))
