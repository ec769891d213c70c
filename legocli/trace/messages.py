"""Building the trace's JSON messages (Foxglove well-known schemas, see :mod:`legocli.trace.schemas`).

Times are simulated time in integer nanoseconds (on whole microseconds), written as ``{sec, nsec}``.
Floats of geometry are rounded to 1e-6 (a micrometre, a micro-radian-sized quaternion step), which
keeps the files small and compressible and makes the bytes depend only on the run. The 30 Hz
messages, the bulk of a trace, are formatted from cached templates instead of ``json.dumps``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

DECIMALS = 6
"""Decimal places of geometry floats in messages."""


def ns_of(time_s: float) -> int:
    """Simulated time in seconds to integer nanoseconds, on whole microseconds (non-negative).

    Mission events carry their time rounded to the microsecond; stamping every message at that
    resolution gives one instant one stamp, so the file's write order is its time order.
    """
    if not math.isfinite(time_s) or time_s < 0:
        raise ValueError(f"trace times are simulated seconds >= 0, got {time_s!r}")
    return round(time_s * 1e6) * 1000


def stamp(time_ns: int) -> dict[str, int]:
    """Foxglove ``time`` object of a nanosecond count."""
    return {"sec": time_ns // 1_000_000_000, "nsec": time_ns % 1_000_000_000}


def dumps(obj: Any) -> bytes:
    """Compact JSON bytes (no NaN: Foxglove's JSON decoder would refuse them)."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False, ensure_ascii=False).encode("utf-8")


def _r(value: float) -> float:
    return round(float(value), DECIMALS)


def vector3(x: float, y: float, z: float) -> dict[str, float]:
    """Foxglove ``Vector3``/``Point3``, rounded."""
    return {"x": _r(x), "y": _r(y), "z": _r(z)}


def quaternion(q_xyzw: Sequence[float]) -> dict[str, float]:
    """Foxglove ``Quaternion`` of an xyzw sequence, rounded."""
    return {"x": _r(q_xyzw[0]), "y": _r(q_xyzw[1]), "z": _r(q_xyzw[2]), "w": _r(q_xyzw[3])}


def pose(position_m: Sequence[float], q_xyzw: Sequence[float] = (0.0, 0.0, 0.0, 1.0)) -> dict[str, Any]:
    """Foxglove ``Pose``."""
    return {"position": vector3(*position_m[:3]), "orientation": quaternion(q_xyzw)}


def color(rgba: Sequence[float]) -> dict[str, float]:
    """Foxglove ``Color`` (each channel 0-1)."""
    return {"r": _r(rgba[0]), "g": _r(rgba[1]), "b": _r(rgba[2]), "a": _r(rgba[3])}


_STAMP = "\x01"
"""Where a message's ``{sec, nsec}`` object goes in the templates: filled in once per message, after the numbers."""
_STAMP_BYTES = _STAMP.encode("ascii")
_STAMP_FORMAT = b'{"sec":%d,"nsec":%d}'
"""What a stamp mark becomes: the message's time as ``{sec, nsec}``."""
_MICRO = "%de-6"
"""A number slot of the templates: an integer count of millionths, e.g. ``1234567e-6`` for 1.234567.

JSON allows exponents, every JSON parser reads it as the float, and formatting integers costs half
as much as formatting floats, which matters at 30 messages per simulated second."""


def _literal(text: str) -> str:
    """A JSON string literal safe to embed in a %-format template."""
    # json.dumps escapes control characters, so a name never contains the stamp mark itself.
    return json.dumps(text, ensure_ascii=False).replace("%", "%%")


def _micro_literal(value: float) -> str:
    """A constant baked into a template, in the same millionths form as the slots."""
    return f"{round(value * 1e6)}e-6".replace("%", "%%")


class _Template:
    """A JSON text with integer slots (numbers in millionths) and stamp marks filled per message.

    The text is kept as UTF-8 bytes and filled with ``bytes %``: measured on the trace's ``/tf``
    message (45 slots in 3.6 kB), half the cost of formatting a ``str`` and encoding it. (In UTF-8,
    the bytes of a multi-byte character are all >= 0x80, so none is ``%`` or the stamp mark.)

    Args:
        template: the text, with ``%de-6`` slots and :data:`_STAMP` marks.
        variable: boolean mask over a message's flattened values: which of them have slots (the
            others are constants already in the text).
    """

    def __init__(self, template: str, variable: np.ndarray) -> None:
        self._template = template.encode("utf-8")
        self._variable = np.asarray(variable, dtype=bool).ravel()
        self._variable_list = self._variable.tolist()
        self._all_variable = bool(self._variable.all())

    def fill_many(self, times_ns: Sequence[int], values: np.ndarray) -> list[bytes]:
        """One message per time; ``values`` has shape (S, ...) with ``variable.size`` values per message."""
        if len(times_ns) == 0:
            return []
        data = np.asarray(values, dtype=float).reshape(len(times_ns), -1)
        if data.shape[1] != self._variable.size:
            raise ValueError(f"expected {self._variable.size} values per message, got {data.shape[1]}")
        if not self._all_variable:
            data = data[:, self._variable]
        if not np.isfinite(data).all():
            raise ValueError("message with a non-finite value")
        rows = np.rint(data * 1e6).astype(np.int64).tolist()
        template, mark = self._template, _STAMP_BYTES
        return [
            (template % tuple(row)).replace(mark, _STAMP_FORMAT % divmod(int(t), 1_000_000_000))
            for t, row in zip(times_ns, rows, strict=True)
        ]

    def fill_one(self, time_ns: int, values: Sequence[float]) -> bytes:
        """One message from a flat sequence of every value (constants included), in plain Python:
        for a single small message, numpy's per-call costs would be most of the work."""
        if len(values) != self._variable.size:
            raise ValueError(f"expected {self._variable.size} values per message, got {len(values)}")
        picked = (
            values if self._all_variable else [v for v, keep in zip(values, self._variable_list, strict=True) if keep]
        )
        try:
            numbers = tuple([round(v * 1e6) for v in picked])
        except (ValueError, OverflowError):  # round() of NaN or infinity
            raise ValueError("message with a non-finite value") from None
        return (self._template % numbers).replace(_STAMP_BYTES, _STAMP_FORMAT % divmod(int(time_ns), 1_000_000_000))


class TfEncoder:
    """Formats ``foxglove.FrameTransforms`` messages for fixed lists of parent and child frames.

    Args:
        parents: parent frame of each transform.
        children: child frame of each transform (same length).
        constant: optional (N, 7) translation + xyzw values known to stay the same in every message,
            NaN where a value varies; constants are written into the template once.
    """

    def __init__(self, parents: Sequence[str], children: Sequence[str], constant: np.ndarray | None = None) -> None:
        if len(parents) != len(children):
            raise ValueError("one parent per child frame")
        n = len(parents)
        const = np.full((n, 7), np.nan) if constant is None else np.asarray(constant, dtype=float).reshape(n, 7)
        keys = ("x", "y", "z", "x", "y", "z", "w")
        parts = []
        for p, c, row in zip(parents, children, const, strict=True):
            v = [_MICRO if np.isnan(x) else _micro_literal(x) for x in row]
            nums = [f'"{k}":{val}' for k, val in zip(keys, v, strict=True)]
            parts.append(
                '{"timestamp":'
                + _STAMP
                + ',"parent_frame_id":'
                + _literal(p)
                + ',"child_frame_id":'
                + _literal(c)
                + ',"translation":{'
                + ",".join(nums[:3])
                + '},"rotation":{'
                + ",".join(nums[3:])
                + "}}"
            )
        self._t = _Template('{"transforms":[' + ",".join(parts) + "]}", np.isnan(const))
        self.count = n

    def encode_many(self, times_ns: Sequence[int], translations_m: np.ndarray, quats_xyzw: np.ndarray) -> list[bytes]:
        """JSON bytes of one message per time.

        Args:
            times_ns: simulated times, ns.
            translations_m: (S, N, 3) child origins in their parents.
            quats_xyzw: (S, N, 4) child orientations in their parents.

        Raises:
            ValueError: for a shape mismatch or a non-finite value.
        """
        t = np.asarray(translations_m, dtype=float)
        q = np.asarray(quats_xyzw, dtype=float)
        if t.shape[1:] != (self.count, 3) or q.shape[1:] != (self.count, 4) or len(t) != len(q):
            raise ValueError(f"expected (S, {self.count}, 3) and (S, {self.count}, 4), got {t.shape} and {q.shape}")
        return self._t.fill_many(times_ns, np.concatenate([t, q], axis=2))

    def encode_rows(self, time_ns: int, rows: Sequence[Sequence[float]]) -> bytes:
        """One message from N rows of translation + xyzw (7 floats each), without numpy."""
        return self._t.fill_one(time_ns, [v for row in rows for v in row])


_TRANSFORMS_HEAD = b'{"transforms":['
_TRANSFORMS_TAIL = b"]}"


def join_transforms(first: bytes, second: bytes) -> bytes:
    """One ``foxglove.FrameTransforms`` message holding the transforms of two encoded ones (as :class:`TfEncoder`
    writes them), so transforms of one instant share a message."""
    if not (first.startswith(_TRANSFORMS_HEAD) and second.startswith(_TRANSFORMS_HEAD)):
        raise ValueError("not a FrameTransforms message of TfEncoder")
    if not (first.endswith(_TRANSFORMS_TAIL) and second.endswith(_TRANSFORMS_TAIL)):
        raise ValueError("not a FrameTransforms message of TfEncoder")
    return first[: -len(_TRANSFORMS_TAIL)] + b"," + second[len(_TRANSFORMS_HEAD) :]


class JointStatesEncoder:
    """Formats ``foxglove.JointStates`` messages (positions only) for a fixed list of joints."""

    def __init__(self, names: Sequence[str]) -> None:
        joints = ",".join('{"name":' + _literal(n) + ',"position":' + _MICRO + "}" for n in names)
        self._t = _Template('{"timestamp":' + _STAMP + ',"joints":[' + joints + "]}", np.ones(len(names), bool))
        self.names = tuple(names)

    def encode_many(self, times_ns: Sequence[int], positions: np.ndarray) -> list[bytes]:
        """JSON bytes of one message per time; ``positions`` (S, J) in rad or m, in ``names`` order."""
        return self._t.fill_many(times_ns, positions)


class PoseEncoder:
    """Formats ``foxglove.PoseInFrame`` messages in one frame."""

    def __init__(self, frame_id: str = "world") -> None:
        body = (
            '{"timestamp":' + _STAMP + ',"frame_id":' + _literal(frame_id) + ',"pose":{"position":'
            '{"x":M,"y":M,"z":M},"orientation":{"x":M,"y":M,"z":M,"w":M}}}'
        ).replace("M", _MICRO)
        self._t = _Template(body, np.ones(7, bool))

    def encode_many(self, times_ns: Sequence[int], positions_m: np.ndarray, quats_xyzw: np.ndarray) -> list[bytes]:
        """JSON bytes of one message per time: (S, 3) positions and (S, 4) orientations."""
        values = np.concatenate([np.asarray(positions_m, dtype=float), np.asarray(quats_xyzw, dtype=float)], axis=1)
        return self._t.fill_many(times_ns, values)


class PoseErrorEncoder:
    """Formats ``legocli.PoseError`` messages: the position error's length and the heading error."""

    def __init__(self) -> None:
        body = '{"timestamp":' + _STAMP + ',"position_m":M,"yaw_rad":M}'
        self._t = _Template(body.replace("M", _MICRO), np.ones(2, bool))

    def encode_many(self, times_ns: Sequence[int], errors: np.ndarray) -> list[bytes]:
        """JSON bytes of one message per time: (S, 2) rows of position_m, yaw_rad."""
        return self._t.fill_many(times_ns, np.asarray(errors, dtype=float).reshape(-1, 2))


def entity(
    time_ns: int,
    entity_id: str,
    frame_id: str = "world",
    *,
    frame_locked: bool = False,
    metadata: dict[str, str] | None = None,
    **primitives: list[dict[str, Any]],
) -> dict[str, Any]:
    """A ``foxglove.SceneEntity`` (lifetime zero: shown until replaced) with the given primitive lists.

    Args:
        time_ns: simulated time, ns.
        entity_id: replaces any earlier entity of the same id on the topic.
        frame_id: frame the primitives' poses are in.
        frame_locked: follow ``frame_id`` as it moves (True) or stay where first drawn (False).
        metadata: key/value strings shown by Foxglove.
        **primitives: ``cubes=[...]``, ``lines=[...]``, ... (the others are written empty).
    """
    kinds = ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models")
    unknown = set(primitives) - set(kinds)
    if unknown:
        raise ValueError(f"unknown primitive list {sorted(unknown)[0]!r}")
    out: dict[str, Any] = {
        "timestamp": stamp(time_ns),
        "frame_id": frame_id,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": frame_locked,
        "metadata": [{"key": k, "value": v} for k, v in (metadata or {}).items()],
    }
    for kind in kinds:
        out[kind] = list(primitives.get(kind, ()))
    return out


def cube(position_m, q_xyzw, size_m: Sequence[float], rgba: Sequence[float]) -> dict[str, Any]:
    """A ``CubePrimitive`` centred at ``position_m``."""
    return {"pose": pose(position_m, q_xyzw), "size": vector3(*size_m), "color": color(rgba)}


def cylinder(position_m, size_m: Sequence[float], rgba: Sequence[float]) -> dict[str, Any]:
    """An upright ``CylinderPrimitive`` centred at ``position_m`` (size: bounding box)."""
    return {
        "pose": pose(position_m),
        "size": vector3(*size_m),
        "bottom_scale": 1.0,
        "top_scale": 1.0,
        "color": color(rgba),
    }


def sphere(position_m, diameter_m: float, rgba: Sequence[float]) -> dict[str, Any]:
    """A ``SpherePrimitive``."""
    return {"pose": pose(position_m), "size": vector3(diameter_m, diameter_m, diameter_m), "color": color(rgba)}


LINE_STRIP = 0
LINE_LIST = 2


def line(points_m: Iterable[Sequence[float]], rgba: Sequence[float], thickness_m: float, kind: int) -> dict[str, Any]:
    """A ``LinePrimitive`` through world points (``kind``: :data:`LINE_STRIP` or :data:`LINE_LIST`)."""
    return {
        "type": kind,
        "pose": pose((0.0, 0.0, 0.0)),
        "thickness": _r(thickness_m),
        "scale_invariant": False,
        "points": [vector3(*p[:3]) for p in points_m],
        "color": color(rgba),
        "colors": [],
        "indices": [],
    }


def text(position_m, label: str, rgba: Sequence[float], font_size_m: float = 0.12) -> dict[str, Any]:
    """A billboard ``TextPrimitive``."""
    return {
        "pose": pose(position_m),
        "billboard": True,
        "font_size": _r(font_size_m),
        "scale_invariant": False,
        "color": color(rgba),
        "text": label,
    }


def scene_update(entities: list[dict[str, Any]], deletions: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """A ``foxglove.SceneUpdate``."""
    return {"deletions": list(deletions or ()), "entities": entities}


def camera_calibration(time_ns: int, frame_id: str, K: np.ndarray, width_px: int, height_px: int) -> dict[str, Any]:
    """A ``foxglove.CameraCalibration`` of an ideal pinhole (no distortion, R = I, P = [K | 0])."""
    K = np.asarray(K, dtype=float).reshape(3, 3)
    P = np.hstack([K, np.zeros((3, 1))])
    return {
        "timestamp": stamp(time_ns),
        "frame_id": frame_id,
        "width": int(width_px),
        "height": int(height_px),
        "distortion_model": "plumb_bob",
        "D": [0.0, 0.0, 0.0, 0.0, 0.0],
        "K": [_r(v) for v in K.ravel()],
        "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        "P": [_r(v) for v in P.ravel()],
    }


def log(time_ns: int, level: int, name: str, message: str) -> dict[str, Any]:
    """A ``foxglove.Log`` (``level`` 0-5, see :data:`legocli.trace.schemas.LOG_LEVELS`)."""
    return {"timestamp": stamp(time_ns), "level": int(level), "message": message, "name": name, "file": "", "line": 0}
