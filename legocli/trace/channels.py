"""The trace's channels: topic, schema name and schema, defined once for every consumer.

The MCAP file (:mod:`legocli.trace.writer`) and the live Foxglove WebSocket server
(:mod:`legocli.trace.live`) both register their channels from :func:`channel_specs`, so a topic
cannot have one schema in the file and another on the wire. Every message is JSON
(``message_encoding`` "json") under a JSON Schema (``schema_encoding`` "jsonschema").
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from legocli.trace import messages as msg
from legocli.trace.schemas import SCHEMAS

MESSAGE_ENCODING = "json"
"""Encoding of every message of the trace."""
SCHEMA_ENCODING = "jsonschema"
"""Encoding of every schema of the trace."""
TOPIC_SCHEMAS = {
    "/tf": "foxglove.FrameTransforms",
    "/scene": "foxglove.SceneUpdate",
    "/events": "foxglove.Log",
    "/joint_states": "foxglove.JointStates",
    "/base/pose": "foxglove.PoseInFrame",
    "/base/pose_error": "legocli.PoseError",
    "/kpi": "legocli.Kpi",
}
"""The fixed topics of every trace and their schema names."""
LATER_TOPICS = ("/base/pose_error",)
"""Fixed topics that traces written by earlier versions of legocli lack (readers must not require them)."""
CAMERA_TOPICS = {"image": "foxglove.CompressedImage", "calibration": "foxglove.CameraCalibration"}
"""Per-camera topics ``/camera/<name>/<kind>`` and their schema names."""
CAMERAS = ("upper", "lower")
"""The robot's cameras: ``LookResult.<name>_rgb`` images, ``<name>_camera_link`` optical frames."""


def camera_topic(camera: str, kind: str) -> str:
    """Topic of a camera's images (``kind`` "image") or calibration (``kind`` "calibration")."""
    if kind not in CAMERA_TOPICS:
        raise ValueError(f"camera topic kind must be one of {sorted(CAMERA_TOPICS)}, got {kind!r}")
    return f"/camera/{camera}/{kind}"


@dataclass(frozen=True)
class ChannelSpec:
    """One channel: its topic, its schema's name and the schema's bytes (compact JSON)."""

    topic: str
    schema_name: str

    @property
    def schema_data(self) -> bytes:
        """The JSON Schema of the channel's messages, as written into the file and sent to clients."""
        return schema_data(self.schema_name)


@cache
def schema_data(schema_name: str) -> bytes:
    """Compact JSON bytes of a schema of :data:`~legocli.trace.schemas.SCHEMAS`, by name."""
    return msg.dumps(SCHEMAS[schema_name])


def schema_of_topic(topic: str) -> str:
    """The schema name of one of the trace's topics.

    Raises:
        KeyError: for a topic the trace does not have.
    """
    if topic in TOPIC_SCHEMAS:
        return TOPIC_SCHEMAS[topic]
    parts = topic.split("/")
    if len(parts) == 4 and parts[1] == "camera" and parts[2] in CAMERAS and parts[3] in CAMERA_TOPICS:
        return CAMERA_TOPICS[parts[3]]
    raise KeyError(topic)


def channel_specs(cameras: tuple[str, ...] = CAMERAS) -> list[ChannelSpec]:
    """Every channel of a trace: the fixed topics, then each camera's image and calibration."""
    specs = [ChannelSpec(topic, schema) for topic, schema in TOPIC_SCHEMAS.items()]
    for camera in cameras:
        specs += [ChannelSpec(camera_topic(camera, kind), schema) for kind, schema in CAMERA_TOPICS.items()]
    return specs
