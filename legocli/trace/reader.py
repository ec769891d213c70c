"""Reading a trace back, checking first that it is a complete MCAP file written by legocli.

A file that is not MCAP, is cut short (a run that was killed leaves no summary section), is
corrupt, or lacks the legocli metadata, attachments or topics raises
:class:`~legocli.errors.TraceFormatError` with one line saying which.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from legocli.errors import TraceFormatError
from legocli.trace.channels import LATER_TOPICS, TOPIC_SCHEMAS
from legocli.trace.writer import FORMAT_NAME, FORMAT_VERSION, METADATA_NAME

MCAP_MAGIC = b"\x89MCAP0\r\n"
"""The 8 bytes that start and end every MCAP file."""
REQUIRED_ATTACHMENTS = ("map.txt", "world.json")
"""Attachments every legocli trace holds."""
REQUIRED_METADATA = ("legocli_version", "assignment", "seed", "command", "map_path", "config")
"""Keys of the ``legocli`` metadata record every trace holds."""


@dataclass(frozen=True)
class TraceEvent:
    """One ``/events`` message: simulated time (s), Foxglove level name, event kind, text."""

    time_s: float
    level: str
    kind: str
    message: str


@dataclass
class Trace:
    """What a trace holds, decoded (images are only counted).

    Attributes:
        path: the file.
        metadata: the ``legocli`` metadata record (strings).
        attachments: attachment bytes by name.
        topics: message count by topic.
        events: the ``/events`` log in time order.
        kpi: the ``/kpi`` record, or None when the run stopped before its end.
        base_true: (N, 8) ``t_s, x, y, z, qx, qy, qz, qw`` of ``base_link`` (``/tf``, ground truth).
        base_estimate: (M, 4) ``t_s, x, y, yaw``: the robot's estimate (``/base/pose``).
        joint_names: joint names of ``/joint_states`` (from its first message).
        joint_times_s: (K,) times of ``/joint_states``.
        joint_positions: (K, J) positions, columns in ``joint_names`` order.
        brick_poses: per brick frame ``brick_<i>``: (P, 8) ``t_s, x, y, z, qx, qy, qz, qw`` rows, one
            per recorded move (a brick at rest has its first pose only).
        entities: the latest ``/scene`` entity of every id.
        plans: the planned paths (lists of world (x, y)), in the order they were planned.
        estimates: every brick estimate of every look: ``(time_s, x_m, y_m, label)``.
    """

    path: str
    metadata: dict[str, str]
    attachments: dict[str, bytes]
    topics: dict[str, int]
    events: list[TraceEvent] = field(default_factory=list)
    kpi: dict[str, Any] | None = None
    base_true: np.ndarray = field(default_factory=lambda: np.empty((0, 8)))
    base_estimate: np.ndarray = field(default_factory=lambda: np.empty((0, 4)))
    joint_names: tuple[str, ...] = ()
    joint_times_s: np.ndarray = field(default_factory=lambda: np.empty(0))
    joint_positions: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    brick_poses: dict[str, np.ndarray] = field(default_factory=dict)
    entities: dict[str, dict[str, Any]] = field(default_factory=dict)
    plans: list[list[tuple[float, float]]] = field(default_factory=list)
    estimates: list[tuple[float, float, float, str]] = field(default_factory=list)

    @property
    def seed(self) -> int:
        """The run's seed."""
        return int(self.metadata["seed"])

    @property
    def assignment(self) -> int:
        """The run's assignment."""
        return int(self.metadata["assignment"])

    @property
    def config(self) -> dict[str, Any]:
        """The run's configuration as a nested dict (``Config.to_dict`` form)."""
        return json.loads(self.metadata["config"])

    @property
    def overrides(self) -> dict[str, Any]:
        """``{key: value}`` the run's config files and ``--set`` gave ({} for older traces, which lack it)."""
        return json.loads(self.metadata.get("overrides", "{}"))

    @property
    def cell(self) -> dict[str, Any] | None:
        """The sweep cell of the run (``{"index", "overrides"}``), or None when it was not a grid sweep's."""
        return json.loads(self.metadata["cell"]) if "cell" in self.metadata else None

    @property
    def map_text(self) -> str:
        """Content of the map file the run used."""
        return self.attachments["map.txt"].decode("utf-8")

    @property
    def world_text(self) -> str:
        """Content of the run's ``world.json``."""
        return self.attachments["world.json"].decode("utf-8")

    @property
    def duration_s(self) -> float:
        """Simulated time of the last recorded state sample, s."""
        ends = [self.base_true[-1, 0] if len(self.base_true) else 0.0]
        ends += [e.time_s for e in self.events[-1:]]
        return float(max(ends))

    def map_spec(self):
        """The map, parsed from the attachment (a :class:`~legocli.formats.mapfile.MapSpec`)."""
        from legocli.errors import MapFormatError
        from legocli.formats.mapfile import parse_map

        try:
            return parse_map(self.map_text, self.metadata["map_path"])
        except MapFormatError as exc:
            raise TraceFormatError(self.path, None, f"its map.txt attachment is not a valid map: {exc}") from None

    def world(self):
        """The world, parsed from the attachment (a :class:`~legocli.formats.world.WorldSpec`)."""
        from legocli.errors import WorldFormatError
        from legocli.formats.world import parse_world

        try:
            return parse_world(self.world_text, "world.json")
        except WorldFormatError as exc:
            raise TraceFormatError(self.path, None, f"its world.json attachment is not valid: {exc}") from None


def _time_s(stamp: dict[str, int]) -> float:
    return stamp["sec"] + stamp["nsec"] * 1e-9


def _check_file(path: Path) -> bytes:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise TraceFormatError(str(path), None, "file not found; expected a trace.mcap") from None
    except IsADirectoryError:
        raise TraceFormatError(str(path), None, "is a folder; expected a trace.mcap file") from None
    except OSError as exc:
        raise TraceFormatError(str(path), None, f"cannot read the file: {exc.strerror or exc}") from None
    if not data.startswith(MCAP_MAGIC):
        raise TraceFormatError(str(path), None, "not an MCAP file (it does not start with the MCAP magic bytes)")
    if len(data) < 2 * len(MCAP_MAGIC) or not data.endswith(MCAP_MAGIC):
        raise TraceFormatError(
            str(path), None, "truncated MCAP file (no end magic; was the run interrupted while writing it?)"
        )
    return data


class _Collector:
    """Decodes messages topic by topic into a :class:`Trace`."""

    def __init__(self, trace: Trace) -> None:
        self.trace = trace
        self.base_true: list[list[float]] = []
        self.base_est: list[list[float]] = []
        self.joint_times: list[float] = []
        self.joint_rows: list[list[float]] = []
        self.bricks: dict[str, list[list[float]]] = {}

    def add(self, topic: str, data: bytes) -> None:
        t = self.trace
        obj = json.loads(data)
        if topic == "/tf":
            for tr in obj["transforms"]:
                child = tr["child_frame_id"]
                if tr["parent_frame_id"] != "world":
                    continue  # robot links relative to base_link: Foxglove's business, not replay's
                p, q = tr["translation"], tr["rotation"]
                row = [_time_s(tr["timestamp"]), p["x"], p["y"], p["z"], q["x"], q["y"], q["z"], q["w"]]
                if child == "base_link":
                    self.base_true.append(row)
                else:
                    self.bricks.setdefault(child, []).append(row)
            return
        if topic == "/events":
            from legocli.trace.schemas import LOG_LEVELS

            level = LOG_LEVELS[obj["level"]] if 0 <= obj["level"] < len(LOG_LEVELS) else "UNKNOWN"
            t.events.append(TraceEvent(_time_s(obj["timestamp"]), level, obj["name"], obj["message"]))
        elif topic == "/base/pose":
            from legocli.geometry.transforms import yaw_of_quat

            p, q = obj["pose"]["position"], obj["pose"]["orientation"]
            yaw = yaw_of_quat((q["x"], q["y"], q["z"], q["w"]))
            self.base_est.append([_time_s(obj["timestamp"]), p["x"], p["y"], yaw])
        elif topic == "/joint_states":
            names = tuple(j["name"] for j in obj["joints"])
            if not t.joint_names:
                t.joint_names = names
            if names == t.joint_names:
                self.joint_times.append(_time_s(obj["timestamp"]))
                self.joint_rows.append([j.get("position", float("nan")) for j in obj["joints"]])
        elif topic == "/scene":
            for ent in obj["entities"]:
                t.entities[ent["id"]] = ent
                if ent["id"].startswith("plan/"):
                    t.plans.append([(p["x"], p["y"]) for line in ent["lines"] for p in line["points"]])
                elif ent["id"].startswith("estimate/"):
                    when = _time_s(ent["timestamp"])
                    for cube, label in zip(ent["cubes"], ent["texts"], strict=False):
                        p = cube["pose"]["position"]
                        t.estimates.append((when, p["x"], p["y"], label["text"].split(" ")[0]))
        elif topic == "/kpi":
            t.kpi = obj

    def finish(self) -> Trace:
        t = self.trace
        t.base_true = np.array(self.base_true, dtype=float).reshape(-1, 8)
        t.base_estimate = np.array(self.base_est, dtype=float).reshape(-1, 4)
        t.joint_times_s = np.array(self.joint_times, dtype=float)
        t.joint_positions = np.array(self.joint_rows, dtype=float).reshape(len(self.joint_rows), len(t.joint_names))
        t.brick_poses = {k: np.array(v, dtype=float).reshape(-1, 8) for k, v in self.bricks.items()}
        return t


def _check_inputs(trace: Trace) -> None:
    """The recorded inputs must decode: MCAP has no checksum on metadata, and its Python reader skips
    the attachments' checksums, so bytes damaged there show up only here."""
    try:
        int(trace.metadata["seed"])
        int(trace.metadata["assignment"])
        if not isinstance(trace.config, dict):
            raise ValueError("the config is not a JSON object")
        if not isinstance(trace.overrides, dict) or not isinstance(trace.cell, dict | None):
            raise ValueError("the recorded overrides are not a JSON object")
        for name in REQUIRED_ATTACHMENTS:
            trace.attachments[name].decode("utf-8")
    except (ValueError, UnicodeDecodeError) as exc:
        raise TraceFormatError(trace.path, None, f"corrupt legocli metadata or attachment ({exc})") from None
    trace.map_spec()
    trace.world()


def read_trace(path: str | Path) -> Trace:
    """Read and check a trace file.

    Raises:
        TraceFormatError: not found, not MCAP, truncated, corrupt, not written by legocli, or
            lacking the expected metadata, attachments or topics.
    """
    from mcap.reader import SeekingReader

    path = Path(path)
    data = _check_file(path)
    where = str(path)
    # Bad bytes can fail anywhere in the MCAP, zstd or JSON decoders with many exception types;
    # at this file-format boundary every one of them means the same thing to the user.
    try:
        reader = SeekingReader(io.BytesIO(data), validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            raise TraceFormatError(where, None, "MCAP file without a summary section; not a legocli trace")
        records = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = {a.name: bytes(a.data) for a in reader.iter_attachments()}
    except TraceFormatError:
        raise
    except Exception as exc:
        raise TraceFormatError(where, None, f"corrupt MCAP file ({type(exc).__name__}: {exc})") from None
    meta = records.get(METADATA_NAME)
    if meta is None or meta.get("format") != FORMAT_NAME:
        raise TraceFormatError(where, None, "an MCAP file, but not a legocli trace (no legocli metadata record)")
    if meta.get("format_version") != FORMAT_VERSION:
        raise TraceFormatError(
            where, None, f"trace format version {meta.get('format_version')!r}; expected {FORMAT_VERSION}"
        )
    missing = [k for k in REQUIRED_METADATA if k not in meta]
    if missing:
        raise TraceFormatError(where, None, f"legocli metadata lacks {missing[0]!r}")
    for name in REQUIRED_ATTACHMENTS:
        if name not in attachments:
            raise TraceFormatError(where, None, f"lacks the {name} attachment")
    channels = {c.topic: c for c in summary.channels.values()}
    for topic, schema_name in TOPIC_SCHEMAS.items():
        channel = channels.get(topic)
        if channel is None and topic in LATER_TOPICS:
            continue
        if channel is None:
            raise TraceFormatError(where, None, f"lacks the {topic} topic")
        schema = summary.schemas.get(channel.schema_id)
        if schema is None or schema.name != schema_name:
            got = schema.name if schema is not None else "no schema"
            raise TraceFormatError(where, None, f"topic {topic} has schema {got!r}; expected {schema_name!r}")
    _check_inputs(Trace(where, meta, attachments, {}))
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    topics = {c.topic: int(counts.get(cid, 0)) for cid, c in summary.channels.items()}
    collector = _Collector(Trace(where, meta, attachments, topics))
    try:
        for _, channel, message in reader.iter_messages(log_time_order=True):
            collector.add(channel.topic, message.data)
    except Exception as exc:
        raise TraceFormatError(where, None, f"corrupt message data ({type(exc).__name__}: {exc})") from None
    return collector.finish()
