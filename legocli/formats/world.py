"""World files (JSON): which bricks lie where, with the map they belong to.

A world file holds everything needed to rebuild a scene anywhere: the assignment, the seed it was
generated from (or null for a hand-made world), the map's path *and* its full text, the area
radius and every brick's class, area, pose and colour. Layout (keys sorted when written)::

    {"format": "legocli-world", "version": 1, "assignment": 3, "seed": 7,
     "map": "maps/assignment3.txt", "map_text": "0.0 0.0\\n...", "area_radius_m": 0.15,
     "settled": false, "note": "optional: where the world comes from",
     "bricks": [{"class": 0, "name": "X1_Y1_Z2", "area": 1, "position": [x, y, z],
                 "orientation_xyzw": [x, y, z, w], "pose": "standing",
                 "colour_rgba": [r, g, b, a]}]}

Positions are metres in the world frame, the brick frame's origin (centre of the bottom face, see
:mod:`legocli.catalog`); orientations are unit quaternions ``(x, y, z, w)``. ``settled`` tells
whether the poses were recorded after the physics let the bricks come to rest; ``note`` (optional) where it comes from.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from legocli.catalog import NUM_CLASSES, brick
from legocli.errors import MapFormatError, WorldFormatError
from legocli.formats.atomic import dumps_json, write_text_atomic
from legocli.formats.mapfile import COORDINATE_LIMIT_M, NUM_AREAS, MapSpec, parse_map
from legocli.formats.textfile import read_text
from legocli.formats.world_checks import AREA_SLACK_M, area_capacity, capacity_reason, physical_problem

FORMAT_NAME = "legocli-world"
"""Value of the ``format`` key."""
FORMAT_VERSION = 1
"""Value of the ``version`` key."""
POSES = ("standing", "lying", "upside_down")
"""How a brick rests on the ground."""
ASSIGNMENTS = (1, 2, 3)
"""The course's assignments."""
QUATERNION_NORM_TOLERANCE = 1e-6
"""Allowed deviation of an orientation's norm from 1."""
AREA_RADIUS_MAX_M = 0.5
"""Largest area radius, metres: from its stop pose (0.9 m from the centre) the upper camera sees
about 0.5 m across, so an area much wider could not be explored whole."""

_TOP_KEYS = (
    "area_radius_m",
    "assignment",
    "bricks",
    "format",
    "map",
    "map_text",
    "seed",
    "settled",
    "version",
)
_OPTIONAL_TOP_KEYS = ("note",)
_BRICK_KEYS = ("area", "class", "colour_rgba", "name", "orientation_xyzw", "pose", "position")


@dataclass(frozen=True)
class BrickPlacement:
    """One brick of a world.

    Attributes:
        brick_class: class index 0-10 (see :mod:`legocli.catalog`).
        area: the area 1-4 it lies in.
        position_m: brick origin (x, y, z) in the world frame, metres.
        orientation_xyzw: unit quaternion of the brick frame in the world frame, xyzw.
        pose: ``standing``, ``lying`` or ``upside_down``.
        colour_rgba: colour, each channel 0-1.
    """

    brick_class: int
    area: int
    position_m: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float]
    pose: str
    colour_rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class WorldSpec:
    """A whole world.

    Attributes:
        assignment: the assignment's number (a mission of :mod:`legocli.mission.missions` runs it).
        seed: the seed it was generated from, or None for a hand-made world.
        map_path: path of the map file, as given when the world was made (informative).
        map_text: the map file's content; the authority, so the world can be rebuilt anywhere.
        area_radius_m: radius of every area, metres.
        settled: True when the poses were recorded after the bricks came to rest.
        bricks: the bricks.
        note: where the world comes from, in words ("" for none; the file's optional ``note``).
    """

    assignment: int
    seed: int | None
    map_path: str
    map_text: str
    area_radius_m: float
    settled: bool
    bricks: tuple[BrickPlacement, ...]
    note: str = ""

    def map_spec(self) -> MapSpec:
        """The map parsed from :attr:`map_text`.

        Raises:
            MapFormatError: when the text is not a valid map (a loaded world never has that).
        """
        return parse_map(self.map_text, self.map_path)


def _fail(path: str, where: str, message: str) -> WorldFormatError:
    return WorldFormatError(path, None, f"{where}: {message}" if where else message)


def _check_keys(obj: Any, keys: tuple[str, ...], where: str, path: str, optional: tuple = ()) -> dict[str, Any]:
    label = where or "the top level"
    if not isinstance(obj, dict):
        raise _fail(path, where, f"expected a JSON object, got {_type_name(obj)}")
    unknown = sorted(set(obj) - set(keys) - set(optional))
    if unknown:
        expected = ", ".join(sorted((*keys, *optional)))
        raise _fail(path, where, f"unknown key {unknown[0]!r} in {label}; expected only {expected}")
    missing = [k for k in keys if k not in obj]
    if missing:
        raise _fail(path, where, f"missing key {missing[0]!r} in {label}")
    return obj


def _type_name(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, numbers.Integral):
        return "an integer"
    if isinstance(value, numbers.Real):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def _int(value: Any, where: str, path: str, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise _fail(path, where, f"expected an integer, got {_type_name(value)}")
    value = int(value)
    if value < low or (high is not None and value > high):
        allowed = f"{low}-{high}" if high is not None else f">= {low}"
        raise _fail(path, where, f"expected an integer {allowed}, got {value}")
    return value


def _number(value: Any, where: str, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise _fail(path, where, f"expected a number, got {_type_name(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise _fail(path, where, f"expected a finite number, got {value}")
    return value


def _vector(value: Any, n: int, where: str, path: str) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != n:
        got = f"{len(value)} items" if isinstance(value, list | tuple) else _type_name(value)
        raise _fail(path, where, f"expected a list of {n} numbers, got {got}")
    return tuple(_number(v, f"{where}[{k}]", path) for k, v in enumerate(value))


def _string(value: Any, where: str, path: str) -> str:
    if not isinstance(value, str):
        raise _fail(path, where, f"expected a string, got {_type_name(value)}")
    return value


def _brick(obj: Any, where: str, path: str, spec_map: MapSpec, area_radius_m: float) -> BrickPlacement:
    obj = _check_keys(obj, _BRICK_KEYS, where, path)
    brick_class = _int(obj["class"], f"{where}.class", path, 0, NUM_CLASSES - 1)
    name = _string(obj["name"], f"{where}.name", path)
    expected_name = brick(brick_class).name
    if name != expected_name:
        raise _fail(path, f"{where}.name", f"class {brick_class} is named {expected_name!r}, got {name!r}")
    area = _int(obj["area"], f"{where}.area", path, 1, NUM_AREAS)
    position_m = _vector(obj["position"], 3, f"{where}.position", path)
    for k, v in enumerate(position_m):
        if abs(v) > COORDINATE_LIMIT_M:
            raise _fail(
                path,
                f"{where}.position[{k}]",
                f"expected a coordinate within {COORDINATE_LIMIT_M:g} m of the origin "
                f"(|x|, |y|, |z| <= {COORDINATE_LIMIT_M:g}), got {v!r}",
            )
    orientation = _vector(obj["orientation_xyzw"], 4, f"{where}.orientation_xyzw", path)
    norm = math.sqrt(sum(q * q for q in orientation))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise _fail(
            path,
            f"{where}.orientation_xyzw",
            f"expected a unit quaternion (norm within {QUATERNION_NORM_TOLERANCE:g} of 1), got norm {norm!r}",
        )
    pose = _string(obj["pose"], f"{where}.pose", path)
    if pose not in POSES:
        raise _fail(path, f"{where}.pose", f"expected one of {', '.join(POSES)}, got {pose!r}")
    colour = _vector(obj["colour_rgba"], 4, f"{where}.colour_rgba", path)
    for k, channel in enumerate(colour):
        if not 0.0 <= channel <= 1.0:
            raise _fail(path, f"{where}.colour_rgba[{k}]", f"expected a value 0-1, got {channel!r}")
    centre_x, centre_y = spec_map.areas_xy[area - 1]
    offset_m = math.hypot(position_m[0] - centre_x, position_m[1] - centre_y)
    if offset_m > area_radius_m + AREA_SLACK_M:
        raise _fail(
            path,
            f"{where}.position",
            f"expected a brick of area {area} within {area_radius_m + AREA_SLACK_M:g} m of its centre "
            f"({centre_x:g}, {centre_y:g}), got {offset_m:.3f} m",
        )
    return BrickPlacement(brick_class, area, position_m, orientation, pose, colour)  # type: ignore[arg-type]


def world_from_dict(data: Any, path: str | Path = "<world>") -> WorldSpec:
    """Validate a decoded world file and build its :class:`WorldSpec`.

    Raises:
        WorldFormatError: naming the offending key (as a JSON path such as ``bricks[2].area``) and
            what was expected; line None.
    """
    path = str(path)
    data = _check_keys(data, _TOP_KEYS, "", path, _OPTIONAL_TOP_KEYS)
    if _string(data["format"], "format", path) != FORMAT_NAME:
        raise _fail(path, "format", f"expected {FORMAT_NAME!r}, got {data['format']!r}")
    version = _int(data["version"], "version", path, 0)
    if version != FORMAT_VERSION:
        raise _fail(path, "version", f"expected version {FORMAT_VERSION}, got {version}")
    assignment = _int(data["assignment"], "assignment", path, 1)  # a mission of that number: the runner checks
    seed = None if data["seed"] is None else _int(data["seed"], "seed", path, 0)
    map_path = _string(data["map"], "map", path)
    map_text = _string(data["map_text"], "map_text", path)
    try:
        spec_map = parse_map(map_text, map_path)
    except MapFormatError as exc:
        raise _fail(path, "map_text", f"not a valid map: {exc}") from None
    area_radius_m = _number(data["area_radius_m"], "area_radius_m", path)
    if not 0.0 < area_radius_m <= AREA_RADIUS_MAX_M:
        raise _fail(
            path,
            "area_radius_m",
            f"expected a radius above 0 and at most {AREA_RADIUS_MAX_M:g} m, got {area_radius_m!r}",
        )
    settled = data["settled"]
    if not isinstance(settled, bool):
        raise _fail(path, "settled", f"expected true or false, got {_type_name(settled)}")
    bricks = data["bricks"]
    if not isinstance(bricks, list | tuple):
        raise _fail(path, "bricks", f"expected a list, got {_type_name(bricks)}")
    placements = _bricks(bricks, path, spec_map, area_radius_m)
    note = _string(data["note"], "note", path) if "note" in data else ""
    return WorldSpec(assignment, seed, map_path, map_text, area_radius_m, settled, placements, note)


def _bricks(bricks: list | tuple, path: str, spec_map: MapSpec, area_radius_m: float) -> tuple[BrickPlacement, ...]:
    """Validate every brick, then that no area holds more than fit and that no two interpenetrate.

    The total count is checked first, so a huge list is refused at once.
    """
    most = NUM_AREAS * area_capacity(area_radius_m)
    if len(bricks) > most:
        raise _fail(
            path,
            "bricks",
            f"expected at most {most} bricks ({most // NUM_AREAS} per area, {capacity_reason(area_radius_m)}), "
            f"got {len(bricks)}",
        )
    placements = tuple(_brick(b, f"bricks[{k}]", path, spec_map, area_radius_m) for k, b in enumerate(bricks))
    problem = physical_problem(placements, area_radius_m)
    if problem is not None:
        raise _fail(path, *problem)
    return placements


def _reject_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    obj: dict[str, Any] = {}
    for key, value in pairs:
        if key in obj:
            raise _DuplicateKey(key)
        obj[key] = value
    return obj


class _DuplicateKey(Exception):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def parse_world(text: str, path: str | Path = "<world>") -> WorldSpec:
    """Parse and validate the text of a world file.

    Raises:
        WorldFormatError: with the line of a JSON syntax error, or line None and the offending key
            for a validation error.
    """
    path = str(path)
    try:
        data = json.loads(text, object_pairs_hook=_reject_duplicates)
    except json.JSONDecodeError as exc:
        raise WorldFormatError(path, exc.lineno, f"expected JSON: {exc.msg} (column {exc.colno})") from None
    except _DuplicateKey as exc:
        raise WorldFormatError(path, None, f"key {exc.key!r} appears twice in one object") from None
    except RecursionError:
        raise WorldFormatError(path, None, "JSON nested too deeply") from None
    return world_from_dict(data, path)


def load_world(path: str | Path) -> WorldSpec:
    """Read, parse and validate a world file (UTF-8 JSON).

    Raises:
        WorldFormatError: for a missing or unreadable file, bytes that are not UTF-8, bad JSON or
            any inconsistency (see :func:`world_from_dict`).
    """
    text = read_text(path, WorldFormatError, "a world file")
    return parse_world(text, path)


def _name_of(brick_class: Any) -> str | None:
    # An invalid class gets no name here; validation then reports the class itself.
    if isinstance(brick_class, int) and not isinstance(brick_class, bool) and 0 <= brick_class < NUM_CLASSES:
        return brick(brick_class).name
    return None


def _as_list(value: Any) -> Any:
    return list(value) if isinstance(value, list | tuple) else value


def _to_dict(spec: WorldSpec) -> dict[str, Any]:
    return {
        **({"note": spec.note} if spec.note else {}),  # absent when empty: files without one stay as they were
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "assignment": spec.assignment,
        "seed": spec.seed,
        "map": spec.map_path,
        "map_text": spec.map_text,
        "area_radius_m": spec.area_radius_m,
        "settled": spec.settled,
        "bricks": [
            {
                "class": b.brick_class,
                "name": _name_of(b.brick_class),
                "area": b.area,
                "position": _as_list(b.position_m),
                "orientation_xyzw": _as_list(b.orientation_xyzw),
                "pose": b.pose,
                "colour_rgba": _as_list(b.colour_rgba),
            }
            for b in spec.bricks
        ],
    }


def check_world(spec: WorldSpec, path: str | Path = "<world>") -> None:
    """Validate a world built in memory (a generated one) exactly as :func:`load_world` would a file.

    Raises:
        WorldFormatError: naming ``path``, the offending key and what was expected.
    """
    world_from_dict(_to_dict(spec), path)


def world_to_json(spec: WorldSpec, path: str | Path = "<world>") -> str:
    """Canonical JSON text of ``spec`` (byte-stable: same world, same bytes).

    The spec is validated first, so a file that was written can always be loaded back.

    Raises:
        WorldFormatError: when ``spec`` would not pass :func:`load_world`.
    """
    checked = world_from_dict(_to_dict(spec), path)
    return dumps_json(_to_dict(checked))


def save_world(path: str | Path, spec: WorldSpec) -> None:
    """Validate ``spec`` and write it to ``path`` atomically.

    Raises:
        WorldFormatError: when ``spec`` is invalid (nothing is written).
        OSError: when the file cannot be written.
    """
    write_text_atomic(path, world_to_json(spec, path))
