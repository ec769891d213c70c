"""Property tests of the world parser: a WorldSpec or a WorldFormatError, never a traceback."""

import copy
import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocli.catalog import brick
from legocli.errors import WorldFormatError
from legocli.formats.mapfile import parse_map
from legocli.formats.world import WorldSpec, parse_world, world_from_dict, world_to_json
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


def _check(data) -> None:
    try:
        spec = world_from_dict(data, "fuzz.json")
    except WorldFormatError as err:
        assert err.path == "fuzz.json" and str(err).startswith("fuzz.json")
        return
    # Whatever passes validation can be written and read back unchanged.
    assert parse_world(world_to_json(spec), "fuzz.json") == spec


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
