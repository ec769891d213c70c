"""Fault profiles in the config, and --faults on `run` and `sweep` reaching the episode's config."""

import dataclasses
import json
from types import SimpleNamespace

import pytest
from click.testing import CliRunner

import legocli.mission.runner as runner
from legocli.cli import cli
from legocli.config import FAULT_PROFILES, Config, FaultConfig, config_from_dict, fault_profile
from legocli.errors import ConfigError
from legocli.mission.runner import make_config


def test_default_config_injects_no_faults():
    assert Config().faults == FaultConfig() == FAULT_PROFILES["none"]
    assert not Config().faults.enabled and FAULT_PROFILES["default"].enabled
    assert make_config(3).faults == FaultConfig()


@pytest.mark.parametrize("name", sorted(FAULT_PROFILES))
def test_profiles_are_named_and_survive_json(name):
    faults = fault_profile(name)
    assert faults.profile == name
    cfg = make_config(3, faults=faults)
    assert config_from_dict(json.loads(cfg.to_json())) == cfg


def test_the_default_profile_has_every_kind_of_fault():
    f = FAULT_PROFILES["default"]
    assert f.wheel_friction_scale_min < 1 and f.wheel_friction_change_interval_s > 0
    assert f.pose_bias_xy_m > 0 and f.pose_noise_xy_m > 0
    assert f.camera_noise_sigma > 0 and f.blur_kernel_px > 1 and f.light_colour_range > 0 and f.light_gradient > 0
    assert (
        0 < f.grasp_slip_per_s < 1
        and f.nudge_per_s > 0
        and f.early_release_per_s > 0
        and f.camera_dropout_per_s > 0
        and f.nudge_distance_m > 0
    )


def test_unknown_profile_lists_the_known_ones():
    with pytest.raises(ConfigError, match="default"):
        fault_profile("sometimes")


@pytest.mark.parametrize(
    "bad",
    [
        {"grasp_slip_per_s": 1.0},
        {"nudge_per_s": -0.1},
        {"pose_bias_xy_m": float("nan")},
        {"camera_noise_sigma": float("inf")},
        {"wheel_friction_scale_min": 0.0},
        {"wheel_friction_scale_min": 0.9, "wheel_friction_scale_max": 0.5},
        {"blur_kernel_px": 4},
        {"blur_kernel_px": 3.0},
        {"light_gradient": 1.5},
        {"depth_noise_m": True},
        {"nudge_distance_m": "far"},
    ],
)
def test_out_of_range_fault_values_are_config_errors(bad):
    with pytest.raises(ConfigError, match="faults"):
        FaultConfig(**bad)


def test_a_trace_config_with_bad_faults_is_refused():
    data = Config().to_dict()
    data["faults"]["grasp_slip_per_s"] = 2.0
    with pytest.raises(ConfigError):
        config_from_dict(data)


@pytest.fixture
def captured(monkeypatch):
    """Stub out world generation and simulation; keep the config the CLI built."""
    seen = {}

    def load_inputs(cfg, seed, map_path=None, world_path=None):
        return SimpleNamespace(seed=seed, map_path="maps/assignment3.txt")

    def run_episode(cfg, inputs, out_dir, command, overrides=None, cell=None, started_s=None):
        seen["cfg"] = cfg
        seen["overrides"] = overrides
        return {"completed": True, "success": True}

    monkeypatch.setattr(runner, "load_inputs", load_inputs)
    monkeypatch.setattr(runner, "run_episode", run_episode)
    return seen


@pytest.mark.parametrize("name", ["none", "default", "harsh"])
def test_run_faults_flag_reaches_the_config(captured, tmp_path, name):
    result = CliRunner().invoke(cli, ["run", "-q", "--faults", name, "--out", str(tmp_path / "o")])
    assert result.exit_code == 0, result.output
    assert captured["cfg"].faults == FAULT_PROFILES[name]


def test_run_without_faults_flag_has_none(captured, tmp_path):
    assert CliRunner().invoke(cli, ["run", "-q", "--out", str(tmp_path / "o")]).exit_code == 0
    assert captured["cfg"].faults == FaultConfig()


def test_sweep_faults_flag_reaches_every_seed(tmp_path):
    out = tmp_path / "sw"
    args = ["sweep", "-q", "-k", "2", "-j", "1", "--faults", "default", "--out", str(out)]
    result = CliRunner().invoke(cli, [*args, "--episode", "legocli.sweep.fakes:fake_episode"])
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["sweep"]["config"]["faults"] == dataclasses.asdict(FAULT_PROFILES["default"])
    assert "--faults default" in doc["sweep"]["command"]
