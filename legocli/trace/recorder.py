"""The episode's recorder: turns the run's states, looks and events into the trace's topics.

It takes plain values (a :class:`~legocli.trace.state.KinematicState`, an estimated planar pose,
images as arrays, events with ``time_s``/``kind``/``message``), so it needs no simulator. Frames on
``/tf`` are ground truth: ``world -> base_link``, then the URDF's tree, ``<parent link> -> <child
link>`` for every joint at its recorded position (fixed ones constant: cameras, tool0, tcp, ...), and
``world -> brick_<i>`` (written only when a brick moved).
``/base/pose`` is the robot's *estimate* of its base pose, so Foxglove shows it as an arrow beside
the true robot model and the estimation error is visible. ``/scene`` holds the map (areas, baskets,
graph edges), the true bricks (drawn in their ``brick_<i>`` frames), the robot's brick estimates of
every look and the planned paths.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from legocli import __version__
from legocli.config import ROBOT_URDF, Config
from legocli.formats.mapfile import MapSpec
from legocli.formats.summary_fields import WALL_CLOCK_FIELDS
from legocli.formats.world import WorldSpec, world_to_json
from legocli.geometry.transforms import quat_multiply, quat_rotate
from legocli.trace import messages as msg
from legocli.trace.channels import CAMERAS
from legocli.trace.sampling import BrickTracker, RawSample, SampleClock, pose_errors
from legocli.trace.scene_entities import brick_frame, estimate_entity, map_entities, plan_entity
from legocli.trace.state import JointTree, KinematicState, joint_frames
from legocli.trace.writer import TraceWriter

SAMPLE_BATCH = 256
"""State samples buffered before they are converted and written together (8.5 s of the run at 30 Hz:
the numpy work of a batch costs about as much whatever its size, 64 samples cost 12 % more per sample)."""
POSE_ERROR_RATE_HZ = 10.0
"""Rate of ``/base/pose_error`` (simulated time); the state samples' rate when that is lower."""
_SAMPLE_TOPICS = ("/tf", "/joint_states", "/base/pose", "/base/pose_error")
"""The topics of a state sample, in the order each sample writes them."""


def kpi_record(summary: Mapping[str, Any], wall_clock_fields: Iterable[str] = WALL_CLOCK_FIELDS) -> dict[str, Any]:
    """The ``legocli.Kpi`` body of a run's summary (summary.json content), without wall-clock fields."""
    drop = set(wall_clock_fields)
    return {
        "assignment": int(summary["assignment"]),
        "seed": int(summary["seed"]),
        "completed": bool(summary["completed"]),
        "mission_time_s": float(summary["mission_time_s"]),
        "kpi": dict(summary["kpi"]),
        "failures": list(summary.get("failures", [])),
        "summary": {k: v for k, v in summary.items() if k not in drop},
    }


class Recorder:
    """Writes one episode's ``trace.mcap``.

    Args:
        path: the trace file to create.
        cfg: the run's configuration (``cfg.trace`` sets the sampling rate and image format).
        seed: the run's seed.
        command: the command line, for the records.
        map_spec: the parsed map; ``map_text`` its file's content and ``map_path`` its path.
        world: the world as simulated (its JSON is attached as ``world.json``).
        capture: ``capture(scene) -> KinematicState``, used by :meth:`on_control_step`, e.g.
            ``legocli.sim.playback.StateCapture(scene)``; not needed when calling :meth:`on_state`.
        urdf_path: the robot's URDF, whose joints give the links' ``/tf`` transforms.
        overrides: ``{key: value}`` the config files and ``--set`` gave (recorded as metadata).
        cell: the sweep cell of the run (``{"index", "overrides"}``), or None (recorded when given).
        tap: sees every message written (see :class:`~legocli.trace.writer.TraceWriter`).
        batch: state samples converted and written together; 1 writes each as it is taken (a live
            view needs them then).

    ``cfg.trace`` (a positive rate, a known image format) was checked when the config was built.
    """

    def __init__(
        self,
        path: str | Path,
        cfg: Config,
        *,
        seed: int,
        command: str,
        map_spec: MapSpec,
        map_path: str,
        map_text: str,
        world: WorldSpec,
        capture: Callable[[Any], KinematicState] | None = None,
        urdf_path: str | Path = ROBOT_URDF,
        overrides: Mapping[str, Any] | None = None,
        cell: Mapping[str, Any] | None = None,
        tap: Callable[[str, int, bytes], None] | None = None,
        batch: int = SAMPLE_BATCH,
    ) -> None:
        if batch < 1:
            raise ValueError(f"batch must be at least 1, got {batch!r}")
        self._batch = batch
        self.cfg = cfg
        self._capture = capture
        self._capture_read = getattr(capture, "read", None)
        self._clock = SampleClock(cfg.trace.tf_rate_hz)
        self._error_clock = SampleClock(min(POSE_ERROR_RATE_HZ, cfg.trace.tf_rate_hz))
        self._plans = 0
        self._bricks_written = BrickTracker()
        self._brick_encoders: dict[tuple[int, ...], msg.TfEncoder] = {}
        self._pending: list[tuple[int, KinematicState, Sequence[float]]] = []
        self._joint_frames = joint_frames(urdf_path)
        self._trees: dict[tuple[str, ...], tuple[JointTree, msg.TfEncoder]] = {}
        self._fixed_channels: tuple[int, ...] | None = None
        self._with_bricks: dict[tuple, msg.TfEncoder] = {}  # (joint names, moved bricks) -> /tf encoder
        metadata = {
            "legocli_version": __version__,
            "assignment": str(cfg.mission.assignment),
            "seed": str(seed),
            "command": command,
            "map_path": map_path,
            "config": cfg.to_json(),
            "overrides": dict(overrides or {}),
            "strategy": cfg.mission.strategy,
        }
        if cell is not None:
            metadata["cell"] = dict(cell)
        attachments = {"map.txt": map_text.encode("utf-8"), "world.json": world_to_json(world).encode("utf-8")}
        self.writer = TraceWriter(path, metadata, attachments, tap=tap)
        self.writer.scene(0.0, map_entities(map_spec, world, cfg.baskets))
        if world.bricks:
            self._bricks(
                0,
                np.array([b.position_m for b in world.bricks], dtype=float),
                np.array([b.orientation_xyzw for b in world.bricks], dtype=float),
            )

    # --- sampling ---------------------------------------------------------------------------
    def due(self, time_s: float) -> bool:
        """Whether a state sample is due at ``time_s`` (samples fall on multiples of 1 / tf_rate_hz)."""
        return self._clock.due(time_s)

    def on_control_step(self, loop) -> None:
        """``ControlLoop.on_step`` hook: sample the state when due (needs ``capture``).

        Reads ``loop.mission_time_s``, ``loop.pose`` (x_m, y_m, yaw_rad) and ``loop.scene``. A
        capture with a ``read`` method (``StateCapture``) hands over raw readings, converted a batch
        at a time; any other is called for a :class:`KinematicState`.
        """
        time_s = loop.mission_time_s
        if not self._clock.take(time_s):
            return
        if self._capture is None:
            raise RuntimeError("Recorder.on_control_step needs capture=StateCapture(scene) (legocli.sim.playback)")
        p = loop.pose
        est = (p.x_m, p.y_m, p.yaw_rad)
        read = self._capture_read
        if read is None:
            self.on_state(time_s, self._capture(loop.scene), est)
            return
        # As _queue, less the clock (take has moved it on): this runs at every sample.
        self._pending.append((msg.ns_of(time_s), RawSample(read(loop.scene)), est))
        if len(self._pending) >= self._batch:
            self._flush()

    def on_raw(self, time_s: float, reading: tuple, est_pose: Sequence[float]) -> None:
        """Record one sample given as ``StateCapture.read`` returns it (needs ``capture`` for its
        ``joint_names`` and ``base_offset``; used by :mod:`legocli.trace.process`)."""
        self._queue(time_s, RawSample(reading), est_pose)

    def on_state(self, time_s: float, state: KinematicState, est_pose: Sequence[float]) -> None:
        """Record one sample: ``/tf`` (true poses), ``/joint_states``, ``/base/pose`` (the estimate) and
        ``/base/pose_error`` (estimate against truth, at :data:`POSE_ERROR_RATE_HZ`).

        Samples are buffered and written in batches (the pose arithmetic then runs on whole arrays),
        always before any later message, so the file stays in time order.

        Args:
            time_s: simulated mission time, s.
            state: true base pose, joint positions and (optionally) brick poses.
            est_pose: the robot's estimate (x_m, y_m, yaw_rad) of its base pose.
        """
        self._queue(time_s, state, est_pose)

    def _queue(self, time_s: float, sample, est_pose: Sequence[float]) -> None:
        self._clock.taken(time_s)
        self._pending.append((msg.ns_of(time_s), sample, est_pose))
        if len(self._pending) >= self._batch:
            self._flush()

    def _names(self, sample) -> tuple[str, ...]:
        return self._capture.joint_names if isinstance(sample, RawSample) else sample.joint_names

    def _flush(self) -> None:
        pending, self._pending = self._pending, []
        start = 0
        while start < len(pending):
            kind, names = type(pending[start][1]), self._names(pending[start][1])
            end = start + 1
            while end < len(pending) and type(pending[end][1]) is kind and self._names(pending[end][1]) == names:
                end += 1
            self._write_samples(pending[start:end], names)
            start = end

    def _write_samples(self, samples: list, names: tuple[str, ...]) -> None:
        times = [t for t, _, _ in samples]
        items = [s for _, s, _ in samples]
        if isinstance(items[0], RawSample):
            base_p, base_q, positions = self._raw_arrays(items, len(names))
        else:
            positions = np.array([s.joint_positions for s in items], dtype=float).reshape(len(items), len(names))
            base_p = np.array([s.base_position_m for s in items], dtype=float).reshape(-1, 3)
            base_q = np.array([s.base_quat_xyzw for s in items], dtype=float).reshape(-1, 4)
        cached = self._trees.get(names)
        if cached is None:
            tree = JointTree(self._joint_frames, names)
            constant = np.vstack([np.full((1, 7), np.nan), tree.constant_values()])
            encoder = self.writer.tf_encoder(("world", *tree.parents), ("base_link", *tree.children), constant)
            cached = self._trees[names] = (tree, encoder)
        tree, encoder = cached
        local_t, local_q = tree.local_poses(positions)
        translations = np.concatenate([base_p[:, None, :], local_t], axis=1)
        rotations = np.concatenate([base_q[:, None, :], local_q], axis=1)
        # Which bricks moved, sample by sample (each against what was last written), before any is encoded.
        if isinstance(items[0], RawSample):
            moved = [self._bricks_written.moved_rows(item.changed) if item.changed else None for item in items]
        else:
            moved = [
                self._bricks_written.moved_arrays(s.brick_positions_m, s.brick_quats_xyzw)
                if s.brick_positions_m is not None and s.brick_quats_xyzw is not None
                else None
                for s in items
            ]
        tf = self._tf_messages(names, tree, encoder, times, translations, rotations, moved)
        joints = self.writer.joints_encoder(names).encode_many(times, positions)
        est = np.array([e for _, _, e in samples], dtype=float)
        poses = self.writer.base_pose_messages(times, est)
        # The pose error is a plot's curve: a third of the samples draw it as well and cost a third.
        errors_at = [k for k, t in enumerate(times) if self._error_clock.take(t / 1e9)]
        errors = self.writer.pose_error_messages(
            [times[k] for k in errors_at], pose_errors(est[errors_at], base_p[errors_at], base_q[errors_at])
        )
        error_of = dict(zip(errors_at, errors, strict=True))
        ids = self._fixed_channels
        if ids is None:
            ids = self._fixed_channels = tuple(self.writer.channel_id(t) for t in _SAMPLE_TOPICS)
        tf_id, joints_id, pose_id, error_id = ids
        channels: list[int] = []
        stamps: list[int] = []
        datas: list[bytes] = []
        for k, t in enumerate(times):
            frames = tf[k]
            error = error_of.get(k)
            if error is None:
                channels += (tf_id, joints_id, pose_id)
                stamps += (t, t, t)
                datas += (frames, joints[k], poses[k])
            else:
                channels += (tf_id, joints_id, pose_id, error_id)
                stamps += (t, t, t, t)
                datas += (frames, joints[k], poses[k], error)
        self.writer.write_many(channels, stamps, datas)

    def _tf_messages(self, names, tree, encoder, times, translations, rotations, moved) -> list[bytes]:
        """``/tf`` of each sample: the robot's frames and, in the same message, the bricks that moved
        (``moved[k]``: ``(index, pose row)`` pairs or None), so that one instant has one message.

        Samples are encoded in groups of the same moved bricks (the carried one, mostly), each with
        one template of the robot's and those bricks' frames: the text of the robot's message with
        the bricks' transforms after its own.
        """
        groups: dict[tuple[int, ...], list[int]] = {}
        for k, m in enumerate(moved):
            groups.setdefault(tuple(i for i, _ in m) if m else (), []).append(k)
        out: list[bytes] = [b""] * len(times)
        for bricks, ks in groups.items():
            t, q = translations[ks], rotations[ks]
            enc = encoder
            if bricks:
                enc = self._with_bricks.get((names, bricks))
                if enc is None:
                    constant = np.vstack(
                        [np.full((1, 7), np.nan), tree.constant_values(), np.full((len(bricks), 7), np.nan)]
                    )
                    parents = ("world", *tree.parents, *("world",) * len(bricks))
                    children = ("base_link", *tree.children, *(brick_frame(i) for i in bricks))
                    enc = self._with_bricks[(names, bricks)] = msg.TfEncoder(parents, children, constant)
                rows = np.array([[row for _, row in moved[k]] for k in ks], dtype=float)
                t = np.concatenate([t, rows[:, :, :3]], axis=1)
                q = np.concatenate([q, rows[:, :, 3:]], axis=1)
            for k, data in zip(ks, enc.encode_many([times[k] for k in ks], t, q), strict=True):
                out[k] = data
        return out

    def _raw_arrays(self, items: list, num_joints: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Base link poses (S, 3), (S, 4) and joint positions (S, J) of raw readings, whole batch at once."""
        com_p = np.array([r.com_position for r in items], dtype=float).reshape(-1, 3)
        com_q = np.array([r.com_xyzw for r in items], dtype=float).reshape(-1, 4)
        off_t, off_q = self._capture.base_offset
        base_p = com_p + quat_rotate(com_q, np.asarray(off_t, dtype=float))
        base_q = quat_multiply(com_q, np.asarray(off_q, dtype=float))
        positions = np.array([r.joints for r in items], dtype=float).reshape(len(items), num_joints)
        return base_p, base_q, positions

    def _bricks(self, time_ns: int, positions_m: np.ndarray, quats_xyzw: np.ndarray) -> None:
        """``/tf`` of the bricks that moved since they were last written, as a message of its own."""
        moved = self._bricks_written.moved_arrays(positions_m, quats_xyzw)
        if moved:
            self.writer.write_encoded("/tf", time_ns, self._brick_message(time_ns, moved))

    def _brick_message(self, time_ns: int, moved: list[tuple[int, list[float]]]) -> bytes:
        """Encoded ``world -> brick_<i>`` transforms of ``(index, pose row)`` pairs."""
        key = tuple(k for k, _ in moved)
        encoder = self._brick_encoders.get(key)
        if encoder is None:
            children = tuple(brick_frame(i) for i in key)
            encoder = self._brick_encoders[key] = self.writer.tf_encoder(("world",) * len(key), children)
        return encoder.encode_rows(time_ns, [row for _, row in moved])

    # --- mission moments --------------------------------------------------------------------
    def on_event(self, event) -> None:
        """``/events``: one mission event (``time_s``, ``kind``, ``message``); ``failed`` is a WARNING."""
        self._flush()
        level = "WARNING" if event.kind == "failed" else "INFO"
        self.writer.log(event.time_s, level, event.kind, event.message)

    def on_look(self, time_s: float, area: int, look, cameras) -> None:
        """Images and calibrations of the cameras, and the look's brick estimates on ``/scene``.

        A camera whose image is None (the lower one when the classifier is ``geometry``: it is not
        rendered, whether traced or not, so the trace changes nothing) has no image and no calibration.

        Args:
            time_s: simulated time of the look, s.
            area: the area looked at (1-4).
            look: a ``LookResult`` (``upper_rgb``, ``lower_rgb`` or None, ``seen`` with ``xy_world_m``,
                ``yaw_rad``, ``class_index``, ``confidence``).
            cameras: a ``CamerasConfig`` (image sizes and focal lengths).
        """
        self._flush()
        for name in CAMERAS:
            rgb = getattr(look, f"{name}_rgb")
            if rgb is None:
                continue
            cam = getattr(cameras, name)
            K = np.array([[cam.fx_px, 0.0, cam.width_px / 2.0], [0.0, cam.fy_px, cam.height_px / 2.0], [0, 0, 1.0]])
            frame = f"{name}_camera_link"
            self.writer.calibration(time_s, name, K, cam.width_px, cam.height_px, frame)
            self.writer.image(time_s, name, rgb, self.cfg.trace.image_format, frame)
        self.writer.scene(time_s, [estimate_entity(msg.ns_of(time_s), area, look.seen)])

    def on_plan(self, time_s: float, waypoints_xy: Sequence[Sequence[float]]) -> None:
        """A planned base path (world x, y waypoints, m) as a line on ``/scene`` (id ``plan/<n>``)."""
        self._flush()
        self.writer.scene(time_s, [plan_entity(msg.ns_of(time_s), self._plans, waypoints_xy)])
        self._plans += 1

    def finish(
        self,
        summary: Mapping[str, Any],
        final_bricks: Sequence[Mapping[str, Any]] | None = None,
        wall_clock_fields: Iterable[str] = WALL_CLOCK_FIELDS,
    ) -> None:
        """Write the final brick poses and ``/kpi``, then close the file.

        Args:
            summary: the run's summary (summary.json content).
            final_bricks: ``EpisodeResult.final_bricks`` (``position``, ``orientation_xyzw``), if known.
            wall_clock_fields: summary keys left out of the trace.
        """
        self._flush()
        time_s = max(float(summary["mission_time_s"]), self.writer.last_time_ns / 1e9)
        if final_bricks:
            self._bricks(
                msg.ns_of(time_s),
                np.array([b["position"] for b in final_bricks], dtype=float),
                np.array([b["orientation_xyzw"] for b in final_bricks], dtype=float),
            )
        self.writer.kpi(time_s, kpi_record(summary, wall_clock_fields))
        self.close()

    def close(self) -> None:
        """Close the trace (also done by ``with``); a trace closed without :meth:`finish` has no ``/kpi``."""
        if not self.writer.closed:
            self._flush()
        self.writer.close()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
