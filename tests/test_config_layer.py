"""The config layer: keys with units and docs, TOML out and back, --set / file / grid values and their errors."""

import dataclasses
import math
import tomllib
import typing

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocli.config import BaseConfig, Config, MissionConfig, SimConfig, TraceConfig, VisionConfig, config_from_dict
from legocli.config.check import Bounds, FieldError
from legocli.config.keys import config_keys, field_docs, flat, value_of
from legocli.config.overrides import apply, as_dict, load_config, parse_grid, parse_set, read_file, set_text
from legocli.config.toml import dump_toml
from legocli.errors import ConfigError
from legocli.trace.writer import IMAGE_FORMATS


def test_every_key_has_a_unit_and_a_one_line_meaning():
    keys = config_keys()
    assert len(keys) > 80 and "cameras.upper.width_px" in keys and "faults.grasp_slip_per_s" in keys
    for key in keys.values():
        assert key.unit and key.doc and "\n" not in key.doc, key.name
        assert not key.doc.startswith("["), key.name  # the [unit] tag was taken off


@pytest.mark.parametrize(
    "key, unit",
    [
        ("sim.physics_dt_s", "s"),
        ("base.wheel_radius_m", "m"),
        ("base.max_accel_mps2", "m/s²"),
        ("base.turn_rate_first_radps", "rad/s"),
        ("base.wheel_max_torque_nm", "N·m"),
        ("faults.grasp_slip_per_s", "1/s"),
        ("trace.tf_rate_hz", "Hz"),
        ("base.lyapunov_kp", "1/s"),  # from the doc's [unit]: the name has no suffix
        ("vision.classifier", "choice"),
        ("trace.enabled", "true/false"),
    ],
)
def test_units_come_from_the_suffix_or_the_doc(key, unit):
    assert config_keys()[key].unit == unit


def test_docs_are_the_sections_attribute_docs():
    assert field_docs(SimConfig)["physics_dt_s"] == "physics time step."
    assert config_keys()["sim.physics_dt_s"].doc == "physics time step."


def test_the_trace_writer_knows_every_image_format_the_config_allows():
    allowed = typing.get_args(typing.get_type_hints(TraceConfig)["image_format"])
    assert set(allowed) == set(IMAGE_FORMATS)


@pytest.mark.parametrize(
    "make, key",
    [
        (lambda: SimConfig(physics_dt_s=-1.0), "sim.physics_dt_s"),
        (lambda: SimConfig(control_dt_s=1 / 70), "sim.control_dt_s"),  # not a whole number of physics steps
        (lambda: SimConfig(solver_iterations=2.0), "sim.solver_iterations"),
        (lambda: SimConfig(steady_stride=3), "sim.steady_stride"),  # does not divide the 2 steps per control
        (lambda: BaseConfig(lyapunov_kp=float("nan")), "base.lyapunov_kp"),
        (lambda: BaseConfig(estimator_gain=0.0), "base.estimator_gain"),
        (lambda: VisionConfig(classifier="svm"), "vision.classifier"),
        (lambda: VisionConfig(gray_threshold=300), "vision.gray_threshold"),
        (lambda: MissionConfig(strategy="a b"), "mission.strategy"),
        (lambda: MissionConfig(strategy=""), "mission.strategy"),
        (lambda: MissionConfig(assignment=4), "mission.assignment"),
        (lambda: TraceConfig(image_format="gif"), "trace.image_format"),
        (lambda: TraceConfig(enabled=1), "trace.enabled"),
    ],
)
def test_sections_refuse_bad_values_naming_key_value_and_what_is_allowed(make, key):
    with pytest.raises(FieldError) as info:
        make()
    assert info.value.key == key and str(info.value).startswith(f"{key} = ") and "expected" in str(info.value)


@pytest.mark.parametrize("strategy", ["greedy", "plan", "my_pkg.routes:best", "routes/mine.py:shortest"])
def test_strategy_names_and_plugin_forms_are_accepted(strategy):
    assert MissionConfig(strategy=strategy).strategy == strategy


def test_a_float_field_takes_an_int_as_a_float():
    assert type(BaseConfig(lyapunov_kp=5).lyapunov_kp) is float
    assert Config().to_json() == config_from_dict(Config().to_dict()).to_json()


def test_recorded_configs_go_through_the_same_checks():
    data = Config().to_dict()
    data["vision"]["classifier"] = "svm"
    with pytest.raises(ConfigError, match="vision.classifier"):
        config_from_dict(data)
    data = Config().to_dict()
    data["base"]["nonsense"] = 1
    with pytest.raises(ConfigError, match="nonsense"):
        config_from_dict(data)


def test_basket_outer_size_is_one_property():
    b = Config().baskets
    assert b.outer_half_size_m == pytest.approx(0.16)
    assert b.outer_radius_m == pytest.approx(0.16 * math.sqrt(2))


def _read_back(text: str, tmp_path) -> Config:
    path = tmp_path / "c.toml"
    path.write_text(text)
    return apply(Config(), read_file(path))


def test_toml_round_trip_of_the_defaults_and_of_a_changed_config(tmp_path):
    assert _read_back(dump_toml(Config()), tmp_path) == Config()
    sets = ["base.lyapunov_kp=5", "mission.strategy=plan", "vision.cnn_weights=w.pt", "sim.solver_iterations=20"]
    changed, _ = load_config(Config(), sets=sets)
    text = dump_toml(changed, explain=True)
    tomllib.loads(text)  # --explain's comments keep it TOML
    assert _read_back(text, tmp_path) == changed
    assert dump_toml(_read_back(text, tmp_path)) == dump_toml(changed)


def test_explain_gives_every_key_its_unit_and_meaning():
    text = dump_toml(Config(), explain=True)
    assert "lyapunov_kp = 10.0  # [1/s] gain of the Lyapunov law on the position error" in text
    assert 'classifier = "fused"  # [choice]' in text and 'Allowed: one of "geometry", "cnn", "fused".' in text
    lines = [line for line in text.splitlines() if " = " in line and not line.startswith("#")]
    assert len(lines) == len(config_keys()) and all("  # [" in line for line in lines)


@pytest.mark.parametrize(
    "text, key, value",
    [
        ("base.lyapunov_kp=5", "base.lyapunov_kp", 5.0),
        ("base.lyapunov_kp = 5.5", "base.lyapunov_kp", 5.5),
        ("mission.strategy=plan", "mission.strategy", "plan"),
        ('mission.strategy="plan"', "mission.strategy", "plan"),
        ("vision.classifier=cnn", "vision.classifier", "cnn"),
        ("trace.enabled=false", "trace.enabled", False),
        ("cameras.upper.width_px=128", "cameras.upper.width_px", 128),
        ("vision.cnn_weights=", "vision.cnn_weights", None),
        ("mission.assignment=3", "mission.assignment", 3),
    ],
)
def test_set_values_are_parsed_to_the_fields_type(text, key, value):
    override = parse_set(text)
    assert override.key == key and override.value == value and type(override.value) is type(value)


@pytest.mark.parametrize(
    "text, message",
    [
        ("nonsense.key=1", "--set nonsense.key=1: unknown key 'nonsense.key'; there is no section 'nonsense'"),
        ("base.lyapunov_kp=abc", "--set base.lyapunov_kp=abc: expected a number >= 0"),
        ("base.lyapunov_kp", "--set base.lyapunov_kp: expected KEY=VALUE"),
        ("sim.physics_dt_s=-1", "--set sim.physics_dt_s=-1: expected a number > 0"),
        ("base.lyapunov=3", "did you mean base.lyapunov_kp, base.lyapunov_ktheta?"),
        ("base.nothing_like_it=3", "base has base.wheel_radius_m, "),
        ("base=3", "base is a section, not a key"),
        ("vision.classifier=svm", 'expected one of "geometry", "cnn", "fused"'),
        ("cameras.upper.width_px=12.5", "expected a whole number >= 1"),
        ("trace.enabled=yes", "expected true or false"),
    ],
)
def test_bad_set_values_are_one_line_naming_the_problem(text, message):
    with pytest.raises(ConfigError) as info:
        load_config(Config(), sets=[text])
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_ratio_that_is_not_whole_names_the_set_that_broke_it():
    with pytest.raises(ConfigError, match=r"^--set sim.physics_dt_s=0.007: sim.control_dt_s = .*whole multiple"):
        load_config(Config(), sets=["sim.physics_dt_s=0.007"])
    cfg, _ = load_config(Config(), sets=["sim.physics_dt_s=0.005", "sim.control_dt_s=0.02"])  # valid together
    assert cfg.sim.steps_per_control == 4


def test_the_assignment_comes_from_its_flag():
    with pytest.raises(ConfigError, match="choose it with --assignment"):
        load_config(Config(), sets=["mission.assignment=2"])
    assert load_config(Config(), sets=["mission.assignment=3"])[0] == Config()


def test_files_then_sets_later_wins_and_overrides_are_recorded(tmp_path):
    first, second = tmp_path / "a.toml", tmp_path / "b.toml"
    first.write_text("[base]\nlyapunov_kp = 1.0\nlyapunov_ktheta = 4\n")
    second.write_text("base.lyapunov_kp = 2.0\n[mission]\nstrategy = 'plan'\n")
    cfg, overrides = load_config(Config(), [first, second], ["base.lyapunov_kp=5"])
    assert (cfg.base.lyapunov_kp, cfg.base.lyapunov_ktheta, cfg.mission.strategy) == (5.0, 4.0, "plan")
    assert overrides == {"base.lyapunov_kp": 5.0, "base.lyapunov_ktheta": 4.0, "mission.strategy": "plan"}


def test_only_changes_are_recorded_so_a_whole_file_adds_what_it_changes(tmp_path):
    changed, _ = load_config(Config(), sets=["base.lyapunov_kp=5"])
    path = tmp_path / "all.toml"
    path.write_text(dump_toml(changed))
    cfg, overrides = load_config(Config(), [path], ["vision.classifier=fused"])  # the default: no change
    assert cfg == changed and overrides == {"base.lyapunov_kp": 5.0}
    assert apply(Config(), [parse_set(set_text(k, v)) for k, v in overrides.items()]) == cfg


@pytest.mark.parametrize(
    "text, message",
    [
        ("[base]\nlyapunov_kp = 1.0\nlyapunov_k = 2\n", "c.toml:3: unknown key 'base.lyapunov_k'; did you mean"),
        ("[sim]\n\nphysics_dt_s = -0.1\n", "c.toml:3: sim.physics_dt_s = -0.1: expected a number > 0"),
        ("[cameras.upper]\nwidth_px = 'wide'\n", 'c.toml:2: cameras.upper.width_px = "wide": expected a whole number'),
        ("[base\nlyapunov_kp = 1\n", "c.toml: not valid TOML: "),
        ("[base.lyapunov_kp]\nx = 1\n", "base.lyapunov_kp = "),
    ],
)
def test_bad_files_name_the_file_and_line(tmp_path, text, message):
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(Config(), [path])
    assert message in str(info.value).replace(str(tmp_path) + "/", ""), str(info.value)


def test_a_missing_file_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_config(Config(), [tmp_path / "nope.toml"])


def test_grid_values_are_parsed_and_checked():
    assert parse_grid("base.lyapunov_kp=5,10") == ("base.lyapunov_kp", (5.0, 10.0))
    assert parse_grid("mission.strategy=greedy,plan") == ("mission.strategy", ("greedy", "plan"))
    for bad, message in [
        ("base.lyapunov_kp=5,abc", "'abc' is not a number >= 0"),
        ("base.lyapunov_kp=5,5.0", "repeated"),
        ("base.lyapunov_kp=", "expected KEY=V1,V2"),
        ("base.lyapunv_kp=1,2", "did you mean base.lyapunov_kp"),
    ]:
        with pytest.raises(ConfigError, match=message):
            parse_grid(bad)


def _finite_values(key):
    """Hypothesis values a key accepts (numbers within its bounds, booleans, its choices)."""
    hint = key.hint
    bounds = next((m for m in typing.get_args(hint)[1:] if isinstance(m, Bounds)), Bounds())
    base = typing.get_args(hint)[0] if typing.get_origin(hint) is typing.Annotated else hint
    if base is float:
        low = bounds.ge if bounds.ge is not None else bounds.gt if bounds.gt is not None else -1e6
        high = bounds.le if bounds.le is not None else bounds.lt if bounds.lt is not None else 1e6
        return st.floats(low, high, exclude_min=bounds.gt is not None, exclude_max=bounds.lt is not None)
    if base is bool:
        return st.booleans()
    return None


FLOAT_KEYS = [k for k in config_keys().values() if _finite_values(k) is not None and not k.name.startswith("sim.")]


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_any_value_written_by_set_text_reads_back_the_same(data):
    key = data.draw(st.sampled_from(FLOAT_KEYS))
    value = data.draw(_finite_values(key))
    override = parse_set(set_text(key.name, value))
    assert override.value == value and type(override.value) is type(value)
    try:
        cfg = apply(Config(), [override])
    except ConfigError:
        return  # a value valid alone, refused with the others (reach_max <= reach_min, far <= near ...)
    assert value_of(cfg, key.name) == value
    assert as_dict([override]) == {key.name: value}


def test_flat_lists_every_key_with_its_value():
    values = flat(Config())
    assert values["base.lyapunov_kp"] == 10.0 and values["cameras.lower.name"] == "lower"
    assert list(values) == list(config_keys())
    assert dataclasses.asdict(Config())["cameras"]["upper"]["width_px"] == values["cameras.upper.width_px"]
