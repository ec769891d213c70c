"""Writing a trace: an MCAP file of JSON messages with JSON Schemas, zstd-compressed chunks.

The file is written by :class:`legocli.trace.mcapfile.LeanMcapWriter` (the ``mcap`` package's
records, a cheaper path per message) and read with the ``mcap`` package.

Every message's log time (and publish time) is the run's simulated time in nanoseconds, and nothing
in the file comes from the wall clock, so the same run writes the same bytes. The fixed topics are
registered when the file is opened, so even a run that stops early leaves a trace with all of them.
"""

from __future__ import annotations

import base64
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from legocli.trace import messages as msg
from legocli.trace.channels import (
    CAMERA_TOPICS,
    MESSAGE_ENCODING,
    SCHEMA_ENCODING,
    TOPIC_SCHEMAS,
    camera_topic,
    schema_data,
)
from legocli.trace.schemas import LOG_LEVELS

FORMAT_NAME = "legocli-trace"
"""Value of the ``format`` key of the trace's ``legocli`` metadata record."""
FORMAT_VERSION = "1"
"""Value of its ``format_version`` key."""
METADATA_NAME = "legocli"
"""Name of the MCAP metadata record describing the run."""

IMAGE_FORMATS = {"png": ".png", "jpeg": ".jpg"}
"""Image formats Foxglove decodes and OpenCV encodes, with OpenCV's extension."""


class TraceWriter:
    """Context manager over :class:`~legocli.trace.mcapfile.LeanMcapWriter` for the trace's topics.

    Args:
        path: the ``.mcap`` file to create (overwritten).
        metadata: the run's description (legocli version, config, seed, ...); values that are not
            strings are stored as JSON. ``format`` and ``format_version`` are added.
        attachments: files stored whole in the trace, by name (e.g. ``map.txt``, ``world.json``).
        chunk_size_bytes: uncompressed size of a chunk before it is compressed and written.
        tap: called with ``(topic, time_ns, data)`` of every message written (e.g. the live server's
            ``publish``); it sees the very bytes the file gets.
    """

    def __init__(
        self,
        path: str | Path,
        metadata: Mapping[str, Any],
        attachments: Mapping[str, bytes],
        chunk_size_bytes: int = 1 << 20,
        tap: Callable[[str, int, bytes], None] | None = None,
    ) -> None:
        from legocli.trace.mcapfile import LeanMcapWriter

        self.path = Path(path)
        self._stream = open(self.path, "wb")  # closed by close()
        self._mcap = LeanMcapWriter(self._stream, chunk_size_bytes)
        self._mcap.start(profile="", library="legocli")
        self._schema_ids: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._tf_encoders: dict[tuple, msg.TfEncoder] = {}
        self._joints: msg.JointStatesEncoder | None = None
        self._pose = msg.PoseEncoder("world")
        self._pose_error = msg.PoseErrorEncoder()
        self._closed = False
        self._tap = tap
        self.last_time_ns = 0
        for name, data in attachments.items():
            media = "application/json" if name.endswith(".json") else "text/plain"
            self._mcap.add_attachment(create_time=0, log_time=0, name=name, media_type=media, data=bytes(data))
        record = {k: v if isinstance(v, str) else msg.dumps(v).decode("utf-8") for k, v in metadata.items()}
        record.update(format=FORMAT_NAME, format_version=FORMAT_VERSION)
        self._mcap.add_metadata(METADATA_NAME, dict(sorted(record.items())))
        for topic, schema in TOPIC_SCHEMAS.items():
            self._channel(topic, schema)

    # --- plumbing ---------------------------------------------------------------------------
    def _channel(self, topic: str, schema_name: str) -> int:
        if topic not in self._channels:
            if schema_name not in self._schema_ids:
                self._schema_ids[schema_name] = self._mcap.register_schema(
                    name=schema_name, encoding=SCHEMA_ENCODING, data=schema_data(schema_name)
                )
            self._channels[topic] = self._mcap.register_channel(
                topic=topic, message_encoding=MESSAGE_ENCODING, schema_id=self._schema_ids[schema_name]
            )
        return self._channels[topic]

    def _write(self, topic: str, schema_name: str, time_ns: int, data: bytes) -> None:
        if self._closed:
            raise ValueError(f"trace {self.path} is closed")
        # Three messages per sample come through here: the channel lookup is the cheap one first.
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._channel(topic, schema_name)
        self._mcap.add_message(channel, time_ns, data, time_ns)
        if time_ns > self.last_time_ns:
            self.last_time_ns = time_ns
        if self._tap is not None:
            self._tap(topic, time_ns, data)

    def write_encoded(self, topic: str, time_ns: int, data: bytes) -> None:
        """Write a message already encoded (by an encoder of this writer) on one of the fixed topics."""
        self._write(topic, TOPIC_SCHEMAS[topic], time_ns, data)

    def channel_id(self, topic: str) -> int:
        """The channel of one of the fixed topics (registered when the file was opened), for :meth:`write_many`."""
        return self._channel(topic, TOPIC_SCHEMAS[topic])

    def write_many(self, channel_ids: Sequence[int], times_ns: Sequence[int], datas: Sequence[bytes]) -> None:
        """Write encoded messages in order, as :meth:`write_encoded` would one by one, on channels of
        :meth:`channel_id`: the same bytes, without the per-message calls (a trace has tens of thousands)."""
        if self._closed:
            raise ValueError(f"trace {self.path} is closed")
        if not datas:
            return
        self._mcap.add_messages(channel_ids, times_ns, datas)
        latest = max(times_ns)
        if latest > self.last_time_ns:
            self.last_time_ns = latest
        if self._tap is not None:
            topics = {c: t for t, c in self._channels.items()}
            for c, t, data in zip(channel_ids, times_ns, datas, strict=True):
                self._tap(topics[c], t, data)

    def tf_encoder(
        self, parents: Sequence[str], children: Sequence[str], constant: np.ndarray | None = None
    ) -> msg.TfEncoder:
        """The (cached) ``/tf`` encoder of a list of parent and child frames (see :class:`~messages.TfEncoder`)."""
        key = (tuple(parents), tuple(children), None if constant is None else np.asarray(constant).tobytes())
        encoder = self._tf_encoders.get(key)
        if encoder is None:
            encoder = self._tf_encoders[key] = msg.TfEncoder(key[0], key[1], constant)
        return encoder

    def joints_encoder(self, names: Sequence[str]) -> msg.JointStatesEncoder:
        """The ``/joint_states`` encoder of a list of joints (the last one is cached)."""
        names = tuple(names)
        if self._joints is None or self._joints.names != names:
            self._joints = msg.JointStatesEncoder(names)
        return self._joints

    def base_pose_messages(self, times_ns: Sequence[int], x_y_yaw: np.ndarray) -> list[bytes]:
        """Encoded ``/base/pose`` messages of planar poses (S, 3): x_m, y_m, yaw_rad."""
        p = np.asarray(x_y_yaw, dtype=float).reshape(-1, 3)
        positions = np.column_stack([p[:, 0], p[:, 1], np.zeros(len(p))])
        half = p[:, 2] / 2.0
        quats = np.column_stack([np.zeros(len(p)), np.zeros(len(p)), np.sin(half), np.cos(half)])
        return self._pose.encode_many(times_ns, positions, quats)

    def pose_error_messages(self, times_ns: Sequence[int], errors: np.ndarray) -> list[bytes]:
        """Encoded ``/base/pose_error`` messages of (S, 2) rows: position_m, yaw_rad."""
        return self._pose_error.encode_many(times_ns, errors)

    # --- topics -----------------------------------------------------------------------------
    def tf(
        self,
        time_s: float,
        parents: Sequence[str],
        children: Sequence[str],
        translations_m: np.ndarray,
        quats_xyzw: np.ndarray,
    ) -> None:
        """``/tf``: child frames' poses in their parents at one time.

        Args:
            time_s: simulated time, s.
            parents, children: frame names, one pair per transform.
            translations_m: (N, 3) child origins in the parent frames.
            quats_xyzw: (N, 4) child orientations in the parent frames.
        """
        t = msg.ns_of(time_s)
        n = len(children)
        encoded = self.tf_encoder(parents, children).encode_many(
            [t], np.reshape(translations_m, (1, n, 3)), np.reshape(quats_xyzw, (1, n, 4))
        )
        self._write("/tf", "foxglove.FrameTransforms", t, encoded[0])

    def scene(self, time_s: float, entities: list[dict[str, Any]], deletions: list[dict[str, Any]] | None = None):
        """``/scene``: entities to add or replace (see :func:`legocli.trace.messages.entity`)."""
        t = msg.ns_of(time_s)
        self._write("/scene", "foxglove.SceneUpdate", t, msg.dumps(msg.scene_update(entities, deletions)))

    def image(
        self, time_s: float, camera: str, rgb_uint8: np.ndarray, fmt: str = "png", frame_id: str | None = None
    ) -> None:
        """``/camera/<camera>/image``: an RGB image (H, W, 3) uint8, encoded by OpenCV as PNG or JPEG.

        ``frame_id`` is the camera's optical frame, by default ``<camera>_camera_link``.
        """
        import cv2

        if fmt not in IMAGE_FORMATS:
            raise ValueError(f"image format must be one of {sorted(IMAGE_FORMATS)}, got {fmt!r}")
        rgb = np.asarray(rgb_uint8)
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"expected an (H, W, 3) uint8 image, got {rgb.dtype} {rgb.shape}")
        ok, encoded = cv2.imencode(IMAGE_FORMATS[fmt], np.ascontiguousarray(rgb[:, :, ::-1]))
        if not ok:
            raise ValueError(f"OpenCV could not encode a {fmt} image")
        t = msg.ns_of(time_s)
        body = {
            "timestamp": msg.stamp(t),
            "frame_id": frame_id or f"{camera}_camera_link",
            "data": base64.b64encode(encoded.tobytes()).decode("ascii"),
            "format": fmt,
        }
        self._write(camera_topic(camera, "image"), CAMERA_TOPICS["image"], t, msg.dumps(body))

    def calibration(
        self, time_s: float, camera: str, K: np.ndarray, width_px: int, height_px: int, frame_id: str
    ) -> None:
        """``/camera/<camera>/calibration``: pinhole intrinsics K (3x3, pixels) of an undistorted camera."""
        t = msg.ns_of(time_s)
        body = msg.camera_calibration(t, frame_id, K, width_px, height_px)
        self._write(camera_topic(camera, "calibration"), CAMERA_TOPICS["calibration"], t, msg.dumps(body))

    def log(self, time_s: float, level: str, name: str, message: str) -> None:
        """``/events``: a log line; ``level`` is a Foxglove level name (INFO, WARNING, ...)."""
        t = msg.ns_of(time_s)
        self._write("/events", "foxglove.Log", t, msg.dumps(msg.log(t, LOG_LEVELS.index(level), name, message)))

    def joint_states(self, time_s: float, names: Sequence[str], positions: Sequence[float]) -> None:
        """``/joint_states``: joint positions (rad or m) by joint name."""
        t = msg.ns_of(time_s)
        encoded = self.joints_encoder(names).encode_many([t], np.reshape(np.asarray(positions, dtype=float), (1, -1)))
        self._write("/joint_states", "foxglove.JointStates", t, encoded[0])

    def base_pose(self, time_s: float, x_m: float, y_m: float, yaw_rad: float) -> None:
        """``/base/pose``: a planar base pose (the robot's estimate) as a ``foxglove.PoseInFrame`` in ``world``."""
        t = msg.ns_of(time_s)
        self._write("/base/pose", "foxglove.PoseInFrame", t, self.base_pose_messages([t], [(x_m, y_m, yaw_rad)])[0])

    def kpi(self, time_s: float, record: Mapping[str, Any]) -> None:
        """``/kpi``: the ``legocli.Kpi`` record (timestamp added here)."""
        t = msg.ns_of(time_s)
        self._write("/kpi", "legocli.Kpi", t, msg.dumps({"timestamp": msg.stamp(t), **record}))

    # --- lifetime ---------------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    def close(self) -> None:
        """Write the summary section and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._mcap.finish()
        finally:
            self._stream.close()

    def __enter__(self) -> TraceWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
