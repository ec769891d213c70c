"""A synthetic episode written through the trace API (no simulator): for the trace tests."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from legocli.config import MAPS_DIR, Config
from legocli.formats.mapfile import parse_map
from legocli.formats.world import BrickPlacement, WorldSpec
from legocli.geometry.transforms import quat_from_yaw
from legocli.trace.recorder import Recorder
from legocli.trace.state import KinematicState

JOINTS = ("left_wheel_joint", "right_wheel_joint", "shoulder_pan_joint", "left_finger_joint")


@dataclass(frozen=True)
class FakeEvent:
    time_s: float
    kind: str
    message: str
    area: int | None = None


@dataclass
class FakeSeen:
    xy_world_m: tuple[float, float]
    yaw_rad: float
    class_index: int
    confidence: float


@dataclass
class FakeLook:
    upper_rgb: np.ndarray
    lower_rgb: np.ndarray
    seen: list


def world_and_map():
    """Assignment 1's shipped map and one standing brick at the centre of each area."""
    text = (MAPS_DIR / "assignment1.txt").read_text()
    spec = parse_map(text, "maps/assignment1.txt")
    bricks = tuple(
        BrickPlacement(k, a, (x, y, 0.0), (0.0, 0.0, 0.0, 1.0), "standing", (0.9, 0.2, 0.1, 1.0))
        for k, (a, (x, y)) in enumerate(zip(range(1, 5), spec.areas_xy, strict=True))
    )
    world = WorldSpec(1, 0, "maps/assignment1.txt", text, 0.15, True, bricks)
    return spec, text, world


def state_at(time_s: float, world: WorldSpec, carried: bool = False) -> tuple[KinematicState, tuple]:
    """A made-up state: the base drives +x at 0.2 m/s, the arm pans, brick 0 rides above the base when carried."""
    x, y, yaw = 0.2 * time_s, 0.1 * math.sin(time_s), 0.05 * time_s
    bricks_p = np.array([b.position_m for b in world.bricks], dtype=float)
    bricks_q = np.array([b.orientation_xyzw for b in world.bricks], dtype=float)
    if carried:
        bricks_p[0] = (x + 0.5 * math.cos(yaw), y + 0.5 * math.sin(yaw), 0.6)
    joints = np.array([time_s * 3.2, time_s * 3.1, 0.3 * math.sin(time_s), 0.02])
    state = KinematicState(np.array([x, y, 0.0]), np.array(quat_from_yaw(yaw)), JOINTS, joints, bricks_p, bricks_q)
    return state, (x + 0.01, y - 0.01, yaw + 0.002)


def summary_for(events: list[FakeEvent], mission_time_s: float) -> dict:
    """A summary.json-like dict (with wall-clock fields, which the trace must drop)."""
    return {
        "assignment": 1,
        "seed": 0,
        "command": "legocli run --seed 0",
        "completed": True,
        "failures": [],
        "mission_time_s": mission_time_s,
        "wall_time_s": 0.123,
        "setup_wall_time_s": 0.05,
        "real_time_factor": 10.0,
        "kpi": {
            "KPI-1-1_mission_time_s": mission_time_s,
            "KPI-1-2_localization_error_mean_m": 0.004,
            "KPI-1-2_localization_error_max_m": 0.006,
            "KPI-1-3_classification_error_rate": 0.0,
        },
        "events": [{"time_s": e.time_s, "kind": e.kind, "message": e.message, "area": e.area} for e in events],
    }


def write_synthetic_trace(path: Path, duration_s: float = 3.0, cfg: Config | None = None, recorder=Recorder) -> dict:
    """Write a trace of a made-up run of ``duration_s`` simulated seconds; returns its summary.

    ``recorder``: the class writing it (``Recorder`` or ``legocli.trace.process.RecorderProcess``)."""
    base = cfg or Config()
    # The synthetic world is assignment 1's, whatever the default assignment of the config is.
    cfg = base.replace(mission=dataclasses.replace(base.mission, assignment=1))
    spec, text, world = world_and_map()
    rng = np.random.default_rng(1)
    events: list[FakeEvent] = []
    control_dt = cfg.sim.control_dt_s
    steps = round(duration_s / control_dt)
    with recorder(
        path,
        cfg,
        seed=0,
        command="legocli run --seed 0",
        map_spec=spec,
        map_path="maps/assignment1.txt",
        map_text=text,
        world=world,
    ) as rec:
        ev = FakeEvent(0.0, "start", "assignment 1, seed 0")
        events.append(ev)
        rec.on_event(ev)
        rec.on_plan(0.0, [(0.0, 0.0), (-1.0, 2.0), (-3.0, 2.9)])
        for k in range(steps + 1):
            t = k * control_dt
            if rec.due(t):
                state, est = state_at(t, world, carried=t > duration_s / 2)
                rec.on_state(t, state, est)
            if k == steps // 2:
                ev = FakeEvent(round(t, 6), "arrived", "area 1 at (-3.000, 2.000)", 1)
                events.append(ev)
                rec.on_event(ev)
                upper = (rng.random((cfg.cameras.upper.height_px, cfg.cameras.upper.width_px, 3)) * 40).astype(np.uint8)
                upper[100:140, 110:130] = 230
                lower = np.zeros((cfg.cameras.lower.height_px, cfg.cameras.lower.width_px, 3), np.uint8)
                look = FakeLook(
                    upper, lower, [FakeSeen((-3.0, 2.0), 0.3, 0, 0.9), FakeSeen((-3.05, 2.02), 0.0, 2, 0.5)]
                )
                rec.on_look(t, 1, look, cfg.cameras)
                ev = FakeEvent(round(t, 6), "failed", "area 2: no brick detected", 2)
                events.append(ev)
                rec.on_event(ev)
        ev = FakeEvent(round(steps * control_dt, 6), "end", "mission finished")
        events.append(ev)
        rec.on_event(ev)
        summary = summary_for(events, steps * control_dt)
        rec.finish(summary)
    return summary


def rewrite_with_attachment(src: Path, dst: Path, name: str, data: bytes) -> None:
    """Copy a trace record by record, replacing one attachment (e.g. an edited ``world.json``)."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with open(src, "rb") as f_in, open(dst, "wb") as f_out:
        reader = make_reader(f_in)
        summary = reader.get_summary()
        out = Writer(f_out)
        out.start(profile="", library="legocli")
        for m in reader.iter_metadata():
            out.add_metadata(m.name, dict(m.metadata))
        for a in reader.iter_attachments():
            body = data if a.name == name else a.data
            out.add_attachment(a.create_time, a.log_time, a.name, a.media_type, body)
        schema_ids = {sid: out.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
        channel_ids = {
            cid: out.register_channel(c.topic, c.message_encoding, schema_ids[c.schema_id])
            for cid, c in summary.channels.items()
        }
        for _, channel, message in reader.iter_messages(log_time_order=True):
            out.add_message(channel_ids[channel.id], message.log_time, message.data, message.publish_time)
        out.finish()
