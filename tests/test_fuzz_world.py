"""Property tests of the world parser: a WorldSpec or a WorldFormatError, never a traceback, never a hang."""

import copy
import json
import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from time_limit import within

from legocli.catalog import NUM_CLASSES, brick
from legocli.errors import WorldFormatError
from legocli.formats.mapfile import COORDINATE_LIMIT_M, parse_map
from legocli.formats.world import POSES, WorldSpec, parse_world, world_from_dict, world_to_json
from legocli.formats.world_checks import area_capacity, first_overlap
from legocli.mission.runner import default_map

FUZZ = settings(
    max_examples=600, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)
MAP_TEXT = default_map(3).read_text(encoding="utf-8")
AREAS = parse_map(MAP_TEXT).areas_xy


def _valid_world() -> dict:
    bricks = []
    for k, (cx, cy) in enumerate(AREAS):
        bricks.append(
            {
                "class": k,
                "name": brick(k).name,
                "area": k + 1,
                "position": [cx + 0.01, cy - 0.02, 0.0],
                "orientation_xyzw": [0.0, 0.0, 0.0, 1.0],
                "pose": "standing",
                "colour_rgba": [0.8, 0.1, 0.1, 1.0],
            }
        )
    return {
        "format": "legocli-world",
        "version": 1,
        "assignment": 3,
        "seed": 7,
        "map": "maps/assignment3.txt",
        "map_text": MAP_TEXT,
        "area_radius_m": 0.15,
        "settled": True,
        "bricks": bricks,
    }


VALID = _valid_world()
assert isinstance(world_from_dict(VALID, "fuzz.json"), WorldSpec)

SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=10),
    st.sampled_from(["legocli-world", "standing", "lying", "upside_down", MAP_TEXT[:50], "X1_Y1_Z2"]),
)
JSON = st.recursive(
    SCALARS,
    lambda children: st.one_of(
        st.lists(children, max_size=5), st.dictionaries(st.text(max_size=8), children, max_size=5)
    ),
    max_leaves=20,
)


def _check(data, limit_s: float = 5.0) -> WorldSpec | None:
    """world_from_dict within ``limit_s``: a WorldSpec that could be real, or a WorldFormatError."""
    try:
        with within(limit_s):
            spec = world_from_dict(data, "fuzz.json")
    except WorldFormatError as err:
        assert err.path == "fuzz.json" and str(err).startswith("fuzz.json")
        assert "\n" not in str(err)
        return None
    # Whatever passes validation is in range, fits its areas, and can be written and read back unchanged.
    assert all(abs(v) <= COORDINATE_LIMIT_M for b in spec.bricks for v in b.position_m)
    capacity = area_capacity(spec.area_radius_m)
    assert all(sum(b.area == a for b in spec.bricks) <= capacity for a in range(1, 5))
    assert first_overlap(spec.bricks) is None
    assert parse_world(world_to_json(spec), "fuzz.json") == spec
    return spec


@FUZZ
@given(JSON)
def test_any_json_value(data):
    _check(data)


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for key, value in obj.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(obj, list):
        for k, value in enumerate(obj):
            yield from _paths(value, (*prefix, k))


VALID_PATHS = [p for p in _paths(VALID) if p]


@st.composite
def mutated_world(draw):
    """The valid world with a few values replaced, keys removed or added, items dropped or repeated."""
    data = copy.deepcopy(VALID)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(VALID_PATHS))
        parent = data
        try:
            for key in path[:-1]:
                parent = parent[key]
            last = path[-1]
            parent[last]  # noqa: B018 - the path may be gone after an earlier edit
        except (KeyError, IndexError, TypeError):
            continue
        op = draw(st.sampled_from(["replace", "delete", "add", "repeat", "nudge"]))
        if op == "replace":
            parent[last] = draw(JSON)
        elif op == "delete":
            del parent[last]
        elif op == "add" and isinstance(parent, dict):
            parent[draw(st.text(max_size=8))] = draw(SCALARS)
        elif op == "repeat" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[last]))
        elif op == "nudge" and isinstance(parent[last], int | float) and not isinstance(parent[last], bool):
            parent[last] = parent[last] + draw(st.sampled_from([-1, 1, 0.5, -0.5, 1e-7, 1e300]))
    return data


@FUZZ
@given(mutated_world())
def test_mutated_valid_world(data):
    _check(data)


@FUZZ
@given(st.text(max_size=300))
def test_any_text(text):
    try:
        parse_world(text, "fuzz.json")
    except WorldFormatError:
        pass


@FUZZ
@given(mutated_world(), st.integers(0, 10**6), st.sampled_from(["", "}", ",", "\x00", "[", "\ufeff"]))
def test_damaged_json_text(data, cut, junk):
    text = json.dumps(data, indent=1)
    cut %= len(text) + 1
    try:
        parse_world(text[:cut] + junk + text[cut:], "fuzz.json")
    except WorldFormatError:
        pass


def test_deeply_nested_json_is_a_format_error():
    try:
        parse_world("[" * 100000 + "]" * 100000, "deep.json")
    except WorldFormatError as err:
        assert "deep.json" in str(err)


EXTREME = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([1e308, -1e308, 1000.0, -1000.0, 1000.0000001, 5e-324, 0.0, 1e-3, 0.05, 0.2]),
    st.floats(-0.3, 0.3),
)


@st.composite
def unit_quaternion(draw):
    """A pose the generator makes, or any unit quaternion, or (rarely) a bad one."""
    kind = draw(st.sampled_from(["standing", "lying", "upside_down", "any", "any", "bad"]))
    yaw = draw(st.floats(-math.pi, math.pi))
    c, s = math.cos(yaw / 2), math.sin(yaw / 2)
    if kind == "standing":
        return [0.0, 0.0, s, c]
    if kind == "upside_down":
        return [c, s, 0.0, 0.0]  # rot_z(yaw) @ rot_x(pi)
    if kind == "lying":
        h = math.sqrt(0.5)
        return [-s * h, c * h, s * h, c * h]  # rot_z(yaw) @ rot_y(pi / 2)
    if kind == "bad":
        return draw(st.lists(EXTREME, min_size=3, max_size=5))
    q = draw(st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: sum(v * v for v in q) > 0.01))
    n = math.sqrt(sum(v * v for v in q))
    return [v / n for v in q]


@st.composite
def brick_dict(draw, area=None):
    """A brick near (or far from) its area's centre, of a class and pose the generator may not make."""
    cls = draw(st.integers(0, NUM_CLASSES - 1))
    area = area or draw(st.integers(1, 4))
    cx, cy = AREAS[area - 1]
    near = st.floats(-0.25, 0.25)
    dx, dy = draw(st.one_of(st.tuples(near, near), st.tuples(EXTREME, EXTREME)))
    z = draw(st.one_of(st.floats(0.0, 0.06), EXTREME))
    return {
        "class": cls,
        "name": brick(cls).name,
        "area": area,
        "position": [cx + dx, cy + dy, z],
        "orientation_xyzw": draw(unit_quaternion()),
        "pose": draw(st.sampled_from(POSES)),
        "colour_rgba": [0.9, 0.1, 0.1, 1.0],
    }


@st.composite
def crowded_world(draw):
    """Few bricks or huge counts; copies (duplicates), near-copies (overlaps) and bricks apart."""
    data = copy.deepcopy(VALID)
    data["area_radius_m"] = draw(st.sampled_from([0.15, 0.15, 0.05, 0.5, 0.5000001, 1e300, 1e-300]))
    bricks = draw(st.lists(brick_dict(), max_size=8))
    how = draw(st.sampled_from(["as drawn", "copies", "near copies", "grid", "huge"]))
    if how == "copies" and bricks:
        bricks = bricks * draw(st.sampled_from([2, 50, 371, 400]))
    elif how == "near copies" and bricks:
        shift = draw(st.floats(-0.04, 0.04))
        moved = copy.deepcopy(bricks[0])
        moved["position"][0] += shift
        bricks.insert(draw(st.integers(0, len(bricks))), moved)
    elif how == "grid":
        # Standing 1x1 bricks on a grid in area 1: up to the capacity and beyond, touching or apart.
        pitch = draw(st.sampled_from([0.031, 0.0305, 0.032, 0.05]))
        n = draw(st.integers(1, 10))
        cx, cy = AREAS[0]
        cell = {**_valid_world()["bricks"][0], "area": 1}
        bricks = [
            {**cell, "position": [cx + pitch * (i - n / 2), cy + pitch * (j - n / 2), 0.0]}
            for i in range(n)
            for j in range(n)
        ]
    elif how == "huge":
        bricks = [draw(brick_dict(area=1))] * draw(st.sampled_from([1481, 20_000, 1_000_000]))
    data["bricks"] = bricks
    return data


@settings(FUZZ, max_examples=200)
@given(crowded_world())
def test_crowded_and_extreme_worlds(data):
    _check(data)


@settings(FUZZ, max_examples=20)
@given(crowded_world())
def test_crowded_worlds_as_json_text(data):
    """The whole loader, JSON text included (a million bricks is about 200 MB of text: not here)."""
    if len(data["bricks"]) > 2000:
        data["bricks"] = data["bricks"][:2000]
    text = json.dumps(data)
    try:
        with within(10.0):
            parse_world(text, "fuzz.json")
    except WorldFormatError as err:
        assert "\n" not in str(err)
