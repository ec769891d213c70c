"""Tests of legocli.formats.world and legocli.formats.atomic."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import stat

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocli.config import MAPS_DIR
from legocli.errors import WorldFormatError
from legocli.formats.atomic import dumps_json, write_json_atomic, write_text_atomic
from legocli.formats.world import (
    BrickPlacement,
    WorldSpec,
    load_world,
    parse_world,
    save_world,
    world_from_dict,
    world_to_json,
)

MAP_TEXT = (MAPS_DIR / "assignment3.txt").read_text()
S = math.sqrt(0.5)


def _world() -> WorldSpec:
    return WorldSpec(
        assignment=3,
        seed=7,
        map_path="maps/assignment3.txt",
        map_text=MAP_TEXT,
        area_radius_m=0.15,
        settled=False,
        bricks=(
            BrickPlacement(0, 1, (1.946, 1.886, 0.0), (0.0, 0.0, 0.0, 1.0), "standing", (1.0, 0.0, 0.0, 1.0)),
            BrickPlacement(8, 1, (1.916, 2.086, 0.0315), (S, 0.0, 0.0, S), "lying", (0.2, 0.4, 0.6, 1.0)),
            BrickPlacement(10, 3, (0.118, -1.962, 0.057), (1.0, 0.0, 0.0, 0.0), "upside_down", (1, 1, 1, 1.0)),
        ),
    )


def _data() -> dict:
    return json.loads(world_to_json(_world()))


def test_round_trip(tmp_path):
    spec = _world()
    path = tmp_path / "world.json"
    save_world(path, spec)
    loaded = load_world(path)
    assert loaded.bricks[0] == spec.bricks[0]
    assert loaded.bricks[2].colour_rgba == (1.0, 1.0, 1.0, 1.0)
    assert loaded.map_spec().areas_xy[0] == (2.0, 2.0)
    assert world_to_json(loaded) == path.read_text()


def test_json_layout_and_byte_stability():
    text = world_to_json(_world())
    assert text == world_to_json(_world())
    data = json.loads(text)
    assert data["format"] == "legocli-world" and data["version"] == 1
    assert data["map"] == "maps/assignment3.txt"
    assert data["bricks"][1]["name"] == "X1_Y4_Z2"
    assert data["bricks"][0]["position"] == [1.946, 1.886, 0.0]
    assert list(data) == sorted(data)
    assert text.endswith("}\n") and '  "area_radius_m": 0.15,' in text


def test_seed_may_be_null_and_bricks_empty():
    data = _data()
    data["seed"] = None
    data["bricks"] = []
    spec = world_from_dict(data)
    assert spec.seed is None and spec.bricks == ()


# (mutation applied to the valid dict, text the message must contain)
_CASES = {
    "not_object": (lambda d: [d], "expected a JSON object"),
    "unknown_top_key": (lambda d: d.update(extra=1), "unknown key 'extra'"),
    "missing_top_key": (lambda d: d.pop("settled"), "missing key 'settled'"),
    "format": (lambda d: d.update(format="world"), "format: expected 'legocli-world'"),
    "version": (lambda d: d.update(version=2), "version: expected version 1"),
    "version_type": (lambda d: d.update(version="1"), "version: expected an integer, got a string"),
    "assignment_range": (lambda d: d.update(assignment=0), "assignment: expected an integer >= 1, got 0"),
    "assignment_bool": (
        lambda d: d.update(assignment=True),
        "assignment: expected an integer, got a boolean",
    ),
    "seed_negative": (lambda d: d.update(seed=-1), "seed: expected an integer >= 0"),
    "seed_float": (lambda d: d.update(seed=1.5), "seed: expected an integer, got a number"),
    "map_type": (lambda d: d.update(map=3), "map: expected a string"),
    "map_text_bad": (lambda d: d.update(map_text="0 0\n"), "map_text: not a valid map"),
    "radius_zero": (lambda d: d.update(area_radius_m=0), "area_radius_m: expected a radius above 0"),
    "radius_nan": (lambda d: d.update(area_radius_m=float("nan")), "area_radius_m: expected a finite number"),
    "settled_type": (lambda d: d.update(settled=1), "settled: expected true or false"),
    "bricks_type": (lambda d: d.update(bricks={}), "bricks: expected a list"),
    "brick_not_object": (lambda d: d["bricks"].append(3), "bricks[3]: expected a JSON object"),
    "brick_unknown_key": (lambda d: d["bricks"][0].update(yaw=0), "unknown key 'yaw' in bricks[0]"),
    "brick_missing_key": (lambda d: d["bricks"][1].pop("pose"), "missing key 'pose' in bricks[1]"),
    "class_range": (
        lambda d: d["bricks"][0].update({"class": 11}),
        "bricks[0].class: expected an integer 0-10",
    ),
    "class_name": (lambda d: d["bricks"][0].update(name="X1_Y2_Z1"), "class 0 is named 'X1_Y1_Z2'"),
    "area_range": (lambda d: d["bricks"][0].update(area=0), "bricks[0].area: expected an integer 1-4"),
    "position_length": (
        lambda d: d["bricks"][0].update(position=[1, 2]),
        "position: expected a list of 3 numbers, got 2 items",
    ),
    "position_string": (
        lambda d: d["bricks"][0]["position"].__setitem__(2, "0"),
        "position[2]: expected a number",
    ),
    "position_inf": (
        lambda d: d["bricks"][0]["position"].__setitem__(0, float("inf")),
        "position[0]: expected a finite number",
    ),
    "position_outside_area": (
        lambda d: d["bricks"][0].update(position=[2.5, 2.0, 0.0]),
        "expected a brick of area 1 within 0.25 m",
    ),
    "wrong_area": (lambda d: d["bricks"][0].update(area=2), "expected a brick of area 2"),
    "quaternion_norm": (
        lambda d: d["bricks"][0].update(orientation_xyzw=[0, 0, 0, 1.00001]),
        "expected a unit quaternion",
    ),
    "quaternion_length": (
        lambda d: d["bricks"][0].update(orientation_xyzw=[0, 0, 1]),
        "orientation_xyzw: expected a list of 4 numbers",
    ),
    "pose": (lambda d: d["bricks"][0].update(pose="flying"), "expected one of standing, lying, upside_down"),
    "colour_range": (
        lambda d: d["bricks"][0]["colour_rgba"].__setitem__(1, 1.5),
        "colour_rgba[1]: expected a value 0-1",
    ),
}


@pytest.mark.parametrize("case", sorted(_CASES))
def test_every_validation_error(case):
    mutate, fragment = _CASES[case]
    data = _data()
    replaced = mutate(data)
    if isinstance(replaced, list):
        data = replaced
    with pytest.raises(WorldFormatError) as info:
        world_from_dict(data, "w.json")
    assert fragment in info.value.message
    assert info.value.line is None and info.value.path == "w.json"


def test_json_syntax_error_has_line():
    text = world_to_json(_world())
    broken = text.replace('"settled": false', '"settled": fals')
    line = text[: text.index('"settled"')].count("\n") + 1
    with pytest.raises(WorldFormatError) as info:
        parse_world(broken, "w.json")
    assert info.value.line == line
    assert "expected JSON" in info.value.message


def test_nan_literal_and_duplicate_keys_refused():
    data = _data()
    text = dumps_json(data).replace('"area_radius_m": 0.15', '"area_radius_m": NaN')
    with pytest.raises(WorldFormatError, match="finite"):
        parse_world(text)
    text = dumps_json(data).replace('"seed": 7', '"seed": 7, "seed": 8')
    with pytest.raises(WorldFormatError, match="appears twice"):
        parse_world(text)


def test_deep_nesting_refused():
    with pytest.raises(WorldFormatError):
        parse_world("[" * 100000 + "]" * 100000)


def test_file_errors(tmp_path):
    with pytest.raises(WorldFormatError, match="file not found") as info:
        load_world(tmp_path / "missing.json")
    assert info.value.line is None
    bad = tmp_path / "bad.json"
    bad.write_bytes(b'{\n"format":\n"\xff"}')
    with pytest.raises(WorldFormatError, match="UTF-8") as info:
        load_world(bad)
    assert info.value.line == 3


def test_invalid_spec_is_not_saved(tmp_path):
    spec = _world()
    bad = dataclasses.replace(spec, bricks=(dataclasses.replace(spec.bricks[0], brick_class=11),))
    path = tmp_path / "w.json"
    with pytest.raises(WorldFormatError, match="class"):
        save_world(path, bad)
    assert os.listdir(tmp_path) == []


_JSONISH = st.text(alphabet=st.sampled_from('{}[]":,0123456789.-eE truefalsnNaIfiy\n\\"abc_'), max_size=200)


@settings(max_examples=600, deadline=None, derandomize=True, database=None)
@given(_JSONISH | st.text(max_size=100))
def test_random_jsonish_text_only_raises_world_format_error(text):
    try:
        parse_world(text, "random")
    except WorldFormatError:
        pass


def _json_values():
    scalars = st.none() | st.booleans() | st.integers(-20, 20) | st.floats(allow_nan=True) | st.text(max_size=5)
    return st.recursive(scalars, lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=5), kids))


@settings(max_examples=400, deadline=None, derandomize=True, database=None)
@given(
    st.sampled_from(sorted(_data())) | st.sampled_from(["bricks.0." + k for k in _data()["bricks"][0]]),
    _json_values(),
)
def test_random_field_values_only_raise_world_format_error(key, value):
    data = copy.deepcopy(_data())
    if key.startswith("bricks.0."):
        data["bricks"][0][key.removeprefix("bricks.0.")] = value
    else:
        data[key] = value
    try:
        spec = world_from_dict(data)
    except WorldFormatError:
        return
    assert world_from_dict(json.loads(world_to_json(spec))) == spec


def test_dumps_json_is_canonical_and_refuses_nan():
    assert dumps_json({"b": 0.1, "a": [1, 2.5e-10]}) == '{\n  "a": [\n    1,\n    2.5e-10\n  ],\n  "b": 0.1\n}\n'
    with pytest.raises(ValueError):
        dumps_json({"x": float("nan")})


def test_atomic_writes(tmp_path):
    path = tmp_path / "out.txt"
    write_text_atomic(path, "a\r\nb\n")
    assert path.read_bytes() == b"a\r\nb\n"
    write_text_atomic(path, "new")
    assert path.read_text() == "new"
    reference = tmp_path / "reference.txt"
    reference.write_text("plain open() for the usual permissions")
    assert stat.S_IMODE(path.stat().st_mode) == stat.S_IMODE(reference.stat().st_mode)
    reference.unlink()
    write_json_atomic(tmp_path / "x.json", {"k": [1.0, 2]})
    assert (tmp_path / "x.json").read_text() == '{\n  "k": [\n    1.0,\n    2\n  ]\n}\n'
    with pytest.raises(ValueError):
        write_json_atomic(tmp_path / "y.json", {"k": float("inf")})
    assert sorted(os.listdir(tmp_path)) == ["out.txt", "x.json"]  # no temporary files left


def test_atomic_write_into_missing_folder_fails(tmp_path):
    with pytest.raises(OSError):
        write_text_atomic(tmp_path / "no" / "f.txt", "x")
