"""JSON Schemas of the trace's messages, named by Foxglove's well-known schema names.

Foxglove's panels recognise a channel by its schema *name* (``foxglove.FrameTransforms``, ...); the
schema text travels with the file so other tools can validate it. These definitions follow the
JSON Schemas Foxglove publishes for its SDK (``schemas/jsonschema/*.json`` of foxglove-sdk, and the
schema reference at docs.foxglove.dev): same field names, types, enums and required lists; times are
``{sec, nsec}`` objects. The optional provenance fields newer releases add (``message_id``,
``lineage``) are left out, as the trace never writes them.

``foxglove.JointStates`` is a recent addition to Foxglove's set; ``legocli.Kpi`` and
``legocli.PoseError`` are our own.
"""

from __future__ import annotations

from typing import Any

Schema = dict[str, Any]


def _time(description: str) -> Schema:
    return {
        "type": "object",
        "title": "time",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
        },
        "description": description,
    }


def _duration(description: str) -> Schema:
    return {
        "type": "object",
        "title": "duration",
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
        },
        "description": description,
    }


def _object(title: str, description: str, properties: Schema, required: list[str] | None = None) -> Schema:
    schema: Schema = {"title": title, "description": description, "type": "object", "properties": properties}
    schema["required"] = list(properties) if required is None else required
    return schema


def _numbers(title: str, description: str, names: str) -> Schema:
    return _object(title, description, {n: {"type": "number"} for n in names})


def _vector3(description: str) -> Schema:
    return _numbers("foxglove.Vector3", description, "xyz")


def _point3() -> Schema:
    return _numbers("foxglove.Point3", "A point representing a position in 3D space", "xyz")


def _quaternion(description: str) -> Schema:
    return _numbers("foxglove.Quaternion", description, "xyzw")


def _color(description: str) -> Schema:
    return _numbers("foxglove.Color", description, "rgba")


def _pose(description: str) -> Schema:
    return _object(
        "foxglove.Pose",
        description,
        {
            "position": _vector3("Point denoting position in 3D space"),
            "orientation": _quaternion("Quaternion denoting orientation in 3D space"),
        },
    )


def _enum(title: str, description: str, values: list[str]) -> Schema:
    return {
        "title": title,
        "description": description,
        "oneOf": [{"title": name, "const": k} for k, name in enumerate(values)],
    }


def _array(items: Schema, description: str) -> Schema:
    return {"type": "array", "items": items, "description": description}


def _numeric_array(n: int, description: str) -> Schema:
    return {"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n, "description": description}


def _frame_transform() -> Schema:
    return _object(
        "foxglove.FrameTransform",
        "A transform between two reference frames in 3D space",
        {
            "timestamp": _time("Timestamp of transform"),
            "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
            "child_frame_id": {"type": "string", "description": "Name of the child frame"},
            "translation": _vector3("Translation component of the transform"),
            "rotation": _quaternion("Rotation component of the transform"),
        },
    )


def frame_transforms() -> Schema:
    """``foxglove.FrameTransforms``: an array of transforms."""
    return _object(
        "foxglove.FrameTransforms",
        "An array of FrameTransform messages",
        {"transforms": _array(_frame_transform(), "Array of transforms")},
    )


def _primitives() -> Schema:
    pose = _pose("Pose of the primitive")
    color = _color("Color")
    colors = _array(_color("A color in RGBA format"), "Per-point colors")
    indices = {"type": "array", "items": {"type": "integer", "minimum": 0}, "description": "Indices"}
    arrow = _object(
        "foxglove.ArrowPrimitive",
        "A primitive representing an arrow",
        {
            "pose": pose,
            "shaft_length": {"type": "number"},
            "shaft_diameter": {"type": "number"},
            "head_length": {"type": "number"},
            "head_diameter": {"type": "number"},
            "color": color,
        },
    )
    cube = _object(
        "foxglove.CubePrimitive",
        "A primitive representing a cube or rectangular prism",
        {"pose": pose, "size": _vector3("Size of the cube along each axis"), "color": color},
    )
    sphere = _object(
        "foxglove.SpherePrimitive",
        "A primitive representing a sphere or ellipsoid",
        {"pose": pose, "size": _vector3("Size (diameter) of the sphere along each axis"), "color": color},
    )
    cylinder = _object(
        "foxglove.CylinderPrimitive",
        "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
        {
            "pose": pose,
            "size": _vector3("Size of the cylinder's bounding box"),
            "bottom_scale": {"type": "number"},
            "top_scale": {"type": "number"},
            "color": color,
        },
    )
    line = _object(
        "foxglove.LinePrimitive",
        "A primitive representing a series of points connected by lines",
        {
            "type": _enum(
                "foxglove.LineType", "Drawing primitive to use for lines", ["LINE_STRIP", "LINE_LOOP", "LINE_LIST"]
            ),
            "pose": pose,
            "thickness": {"type": "number"},
            "scale_invariant": {"type": "boolean"},
            "points": _array(_point3(), "Points along the line"),
            "color": color,
            "colors": colors,
            "indices": indices,
        },
    )
    triangles = _object(
        "foxglove.TriangleListPrimitive",
        "A primitive representing a set of triangles or a surface tiled by triangles",
        {
            "pose": pose,
            "points": _array(_point3(), "Vertices"),
            "color": color,
            "colors": colors,
            "indices": indices,
        },
    )
    text = _object(
        "foxglove.TextPrimitive",
        "A primitive representing a text label",
        {
            "pose": pose,
            "billboard": {"type": "boolean"},
            "font_size": {"type": "number"},
            "scale_invariant": {"type": "boolean"},
            "color": color,
            "text": {"type": "string"},
        },
    )
    model = _object(
        "foxglove.ModelPrimitive",
        "A primitive representing a 3D model file loaded from an external URL or embedded data",
        {
            "pose": pose,
            "scale": _vector3("Scale factor to apply to the model along each axis"),
            "color": color,
            "override_color": {"type": "boolean"},
            "url": {"type": "string"},
            "media_type": {"type": "string"},
            "data": {"type": "string", "contentEncoding": "base64"},
        },
    )
    return {
        "arrows": _array(arrow, "Arrow primitives"),
        "cubes": _array(cube, "Cube primitives"),
        "spheres": _array(sphere, "Sphere primitives"),
        "cylinders": _array(cylinder, "Cylinder primitives"),
        "lines": _array(line, "Line primitives"),
        "triangles": _array(triangles, "Triangle list primitives"),
        "texts": _array(text, "Text primitives"),
        "models": _array(model, "Model primitives"),
    }


def scene_update() -> Schema:
    """``foxglove.SceneUpdate``: entities to add or replace, and deletions."""
    deletion = _object(
        "foxglove.SceneEntityDeletion",
        "Command to remove previously published entities",
        {
            "timestamp": _time("Timestamp of the deletion"),
            "type": _enum("foxglove.SceneEntityDeletionType", "Type of deletion action", ["MATCHING_ID", "ALL"]),
            "id": {"type": "string"},
        },
    )
    key_value = _object(
        "foxglove.KeyValuePair",
        "A key with its associated value",
        {"key": {"type": "string"}, "value": {"type": "string"}},
    )
    entity = _object(
        "foxglove.SceneEntity",
        "A visual element in a 3D scene",
        {
            "timestamp": _time("Timestamp of the entity"),
            "frame_id": {"type": "string", "description": "Frame of reference"},
            "id": {"type": "string", "description": "Identifier for the entity"},
            "lifetime": _duration("Zero: visible until replaced or deleted"),
            "frame_locked": {"type": "boolean"},
            "metadata": _array(key_value, "Additional user-provided metadata"),
            **_primitives(),
        },
    )
    return _object(
        "foxglove.SceneUpdate",
        "An update to the entities displayed in a 3D scene",
        {
            "deletions": _array(deletion, "Scene entities to delete"),
            "entities": _array(entity, "Scene entities to add or replace"),
        },
    )


def compressed_image() -> Schema:
    """``foxglove.CompressedImage``: a PNG or JPEG image, base64 in JSON."""
    return _object(
        "foxglove.CompressedImage",
        "A compressed image",
        {
            "timestamp": _time("Timestamp of image"),
            "frame_id": {"type": "string", "description": "Optical frame: +x right, +y down, +z forward"},
            "data": {"type": "string", "contentEncoding": "base64", "description": "Compressed image data"},
            "format": {"type": "string", "description": "Image format: jpeg, png, webp or avif"},
        },
    )


def camera_calibration() -> Schema:
    """``foxglove.CameraCalibration``: pinhole intrinsics of a camera."""
    return _object(
        "foxglove.CameraCalibration",
        "Camera calibration parameters",
        {
            "timestamp": _time("Timestamp of calibration data"),
            "frame_id": {"type": "string"},
            "width": {"type": "integer", "minimum": 0},
            "height": {"type": "integer", "minimum": 0},
            "distortion_model": {"type": "string"},
            "D": {"type": "array", "items": {"type": "number"}, "description": "Distortion parameters"},
            "K": _numeric_array(9, "Intrinsic camera matrix (3x3 row-major)"),
            "R": _numeric_array(9, "Rectification matrix (3x3 row-major)"),
            "P": _numeric_array(12, "Projection matrix (3x4 row-major)"),
        },
    )


LOG_LEVELS = ("UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL")
"""Names of ``foxglove.LogLevel`` values, by value."""


def log() -> Schema:
    """``foxglove.Log``: a log message."""
    return _object(
        "foxglove.Log",
        "A log message",
        {
            "timestamp": _time("Timestamp of log message"),
            "level": _enum("foxglove.LogLevel", "Log level", list(LOG_LEVELS)),
            "message": {"type": "string"},
            "name": {"type": "string", "description": "Process or node name"},
            "file": {"type": "string"},
            "line": {"type": "integer", "minimum": 0},
        },
    )


def pose_in_frame() -> Schema:
    """``foxglove.PoseInFrame``: a timestamped pose in a frame."""
    return _object(
        "foxglove.PoseInFrame",
        "A timestamped pose for an object or reference frame in 3D space",
        {
            "timestamp": _time("Timestamp of pose"),
            "frame_id": {"type": "string"},
            "pose": _pose("Pose in 3D space"),
        },
    )


def joint_states() -> Schema:
    """``foxglove.JointStates``: positions of named joints (rad for revolute, m for prismatic)."""
    joint = _object(
        "foxglove.JointState",
        "The state of a single joint (revolute or prismatic)",
        {
            "name": {"type": "string"},
            "position": {"type": "number"},
            "velocity": {"type": "number"},
            "acceleration": {"type": "number"},
            "effort": {"type": "number"},
        },
        required=["name"],
    )
    return _object(
        "foxglove.JointStates",
        "The state of a set of joints at a given time",
        {"timestamp": _time("Timestamp of the joint states"), "joints": _array(joint, "Joint states")},
    )


def pose_error() -> Schema:
    """``legocli.PoseError``: the robot's estimate of its base pose minus the true pose, at each sample."""
    return _object(
        "legocli.PoseError",
        "How far the estimated planar pose of base_link is from the true one (ground truth: for display only)",
        {
            "timestamp": _time("Simulated time of the sample"),
            "position_m": {"type": "number", "minimum": 0, "description": "Distance between the two positions, m"},
            "yaw_rad": {"type": "number", "description": "Estimated minus true heading, wrapped to [-pi, pi)"},
        },
    )


def kpi() -> Schema:
    """``legocli.Kpi``: the run's KPIs and the deterministic part of its summary, once at the end."""
    return _object(
        "legocli.Kpi",
        "KPIs of a legocli run (simulated time only, no wall clock)",
        {
            "timestamp": _time("Simulated time of the end of the run"),
            "assignment": {"type": "integer", "minimum": 1},
            "seed": {"type": "integer", "minimum": 0},
            "completed": {"type": "boolean"},
            "mission_time_s": {"type": "number", "minimum": 0},
            "kpi": {"type": "object", "additionalProperties": {"type": ["number", "null"]}},
            "failures": {"type": "array", "items": {"type": "string"}},
            "summary": {"type": "object", "description": "summary.json without its wall-clock fields"},
        },
    )


SCHEMAS: dict[str, Schema] = {
    s["title"]: s
    for s in (
        frame_transforms(),
        scene_update(),
        compressed_image(),
        camera_calibration(),
        log(),
        pose_in_frame(),
        joint_states(),
        pose_error(),
        kpi(),
    )
}
"""Every schema the trace uses, by schema name."""
