"""Writing a synthetic trace and reading it back: contents, determinism, order, the pose helpers."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest
from mcap.reader import make_reader
from trace_synth import JOINTS, state_at, world_and_map, write_synthetic_trace

from legocli.config import ROBOT_URDF, Config, TraceConfig
from legocli.geometry.transforms import matrix_to_quat, quat_from_yaw, quat_to_matrix, se3
from legocli.mission.outputs import WALL_CLOCK_FIELDS as MISSION_WALL_CLOCK_FIELDS
from legocli.trace import messages as msg
from legocli.trace.reader import read_trace
from legocli.trace.recorder import WALL_CLOCK_FIELDS, Recorder
from legocli.trace.state import JointFrame, JointTree, KinematicState, joint_frames


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    path = tmp_path_factory.mktemp("trace") / "trace.mcap"
    summary = write_synthetic_trace(path, duration_s=3.0)
    return path, summary


def test_trace_reads_back(written):
    path, summary = written
    trace = read_trace(path)
    assert trace.metadata["format"] == "legocli-trace" and trace.seed == 0 and trace.assignment == 1
    assert trace.config["sim"] == Config().to_dict()["sim"] and trace.config["mission"]["assignment"] == 1
    assert trace.map_spec().areas_xy == world_and_map()[0].areas_xy
    assert len(trace.world().bricks) == 4
    assert [(e.kind, e.level) for e in trace.events] == [
        ("start", "INFO"),
        ("arrived", "INFO"),
        ("failed", "WARNING"),
        ("end", "INFO"),
    ]
    assert [e.time_s for e in trace.events] == [ev["time_s"] for ev in summary["events"]]
    # 3 s at 30 Hz, sampled on the 120 Hz control steps: t = 0, 1/30, ..., 3.
    assert len(trace.base_true) == 91 and len(trace.base_estimate) == 91
    assert np.allclose(np.diff(trace.base_true[:, 0]), 1 / 30, atol=1.5e-6)  # stamps on whole microseconds
    assert trace.joint_names == JOINTS and trace.joint_positions.shape == (91, len(JOINTS))
    assert trace.topics["/camera/upper/image"] == 1 and trace.topics["/camera/lower/calibration"] == 1
    assert trace.plans == [[(0.0, 0.0), (-1.0, 2.0), (-3.0, 2.9)]]
    assert {"map/areas", "map/baskets", "map/graph", "brick/0", "estimate/area1"} <= set(trace.entities)
    # Brick 0 is carried in the second half, the others never move: one pose each.
    assert len(trace.brick_poses["brick_0"]) > 40
    assert all(len(trace.brick_poses[f"brick_{i}"]) == 1 for i in (1, 2, 3))


def test_recorded_values_match_the_states(written):
    path, _ = written
    trace = read_trace(path)
    world = world_and_map()[2]
    for row, est in zip(trace.base_true[::10], trace.base_estimate[::10], strict=True):
        state, est_pose = state_at(row[0], world)
        assert np.allclose(row[1:4], state.base_position_m, atol=1e-6)
        assert np.allclose(row[4:8], state.base_quat_xyzw, atol=1e-6)
        assert np.allclose(est[1:], est_pose, atol=1e-5)
    last = trace.joint_times_s[-1]
    assert np.allclose(trace.joint_positions[-1], state_at(last, world)[0].joint_positions, atol=1e-6)


def test_tf_holds_the_urdf_tree_at_the_recorded_joint_positions(written):
    path, _ = written
    reader = make_reader(io.BytesIO(path.read_bytes()))
    world = world_and_map()[2]
    for _, _, message in reader.iter_messages(topics=["/tf"]):
        body = json.loads(message.data)["transforms"]
        if body[0]["child_frame_id"] == "base_link" and message.log_time > 0:
            break
    state, _ = state_at(message.log_time / 1e9, world)
    frames = joint_frames(ROBOT_URDF)
    assert [(tr["parent_frame_id"], tr["child_frame_id"]) for tr in body] == [("world", "base_link")] + [
        (f.parent, f.child) for f in frames
    ]
    local_t, local_q = JointTree(frames, state.joint_names).local_poses(state.joint_positions)
    for tr, t, q in zip(body[1:], local_t[0], local_q[0], strict=True):
        p, r = tr["translation"], tr["rotation"]
        assert np.allclose([p["x"], p["y"], p["z"]], t, atol=1e-6)
        assert np.allclose([r["x"], r["y"], r["z"], r["w"]], q, atol=1e-6)
    # Independently: the shoulder link turns about the pan joint's axis by the recorded angle.
    pan = next(f for f in frames if f.name == "shoulder_pan_joint")
    r = next(tr["rotation"] for tr in body if tr["child_frame_id"] == pan.child)
    R_motion = quat_to_matrix(pan.origin_xyzw).T @ quat_to_matrix([r["x"], r["y"], r["z"], r["w"]])
    angle = 0.3 * math.sin(message.log_time / 1e9)
    axis = np.array(pan.axis)
    expected = (
        np.cos(angle) * np.eye(3)
        + np.sin(angle) * np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        + (1 - np.cos(angle)) * np.outer(axis, axis)
    )
    assert np.allclose(R_motion, expected, atol=1e-5)


def test_joint_tree_rotates_and_slides():
    frames = (
        JointFrame("r", "revolute", "a", "b", (1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 1.0)),
        JointFrame("p", "prismatic", "b", "c", (0.0, 0.0, 0.5), tuple(quat_from_yaw(math.pi / 2)), (1.0, 0.0, 0.0)),
        JointFrame("f", "fixed", "c", "d", (0.0, 0.1, 0.0), (0.0, 0.0, 0.0, 1.0), (1.0, 0.0, 0.0)),
    )
    t, q = JointTree(frames, ["p", "r"]).local_poses(np.array([[0.2, math.pi / 2], [0.0, 0.0]]))
    assert np.allclose(t[0], [[1, 0, 0], [0, 0.2, 0.5], [0, 0.1, 0]])
    assert np.allclose(quat_to_matrix(q[0, 0]), quat_to_matrix(quat_from_yaw(math.pi / 2)))
    assert np.allclose(t[1, 1], [0, 0, 0.5]) and np.allclose(q[1, 0], [0, 0, 0, 1])


def test_kpi_record_drops_wall_clock_fields(written):
    path, summary = written
    record = read_trace(path).kpi
    assert record["kpi"] == summary["kpi"] and record["completed"] is True
    assert set(record["summary"]) == set(summary) - set(WALL_CLOCK_FIELDS)
    assert WALL_CLOCK_FIELDS == MISSION_WALL_CLOCK_FIELDS


def test_same_run_same_bytes_and_time_order(tmp_path):
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    write_synthetic_trace(a, duration_s=1.0)
    write_synthetic_trace(b, duration_s=1.0)
    assert a.read_bytes() == b.read_bytes()
    reader = make_reader(io.BytesIO(a.read_bytes()))
    times = [m.log_time for _, _, m in reader.iter_messages(log_time_order=False)]
    assert times == sorted(times), "messages are written in simulated-time order"
    assert max(times) == round(1.0 * 1e9)


def test_rate_follows_config(tmp_path):
    cfg = Config().replace(trace=TraceConfig(tf_rate_hz=10.0))
    write_synthetic_trace(tmp_path / "t.mcap", duration_s=2.0, cfg=cfg)
    assert len(read_trace(tmp_path / "t.mcap").base_true) == 21


def test_recorder_closed_without_finish_is_readable_without_kpi(tmp_path):
    spec, text, world = world_and_map()
    path = tmp_path / "t.mcap"
    with Recorder(path, Config(), seed=0, command="x", map_spec=spec, map_path="m", map_text=text, world=world) as rec:
        state, est = state_at(0.0, world)
        rec.on_state(0.0, state, est)
    trace = read_trace(path)
    assert trace.kpi is None and len(trace.base_true) == 1


def test_due_samples_every_fourth_control_step(tmp_path):
    spec, text, world = world_and_map()
    due = []
    with Recorder(
        tmp_path / "t.mcap", Config(), seed=0, command="x", map_spec=spec, map_path="m", map_text=text, world=world
    ) as rec:
        for k in range(13):
            t = k / 120
            if rec.due(t):
                due.append(k)
                rec.on_state(t, *state_at(t, world))
    assert due == [0, 4, 8, 12]


def test_encoders_escape_names_and_refuse_nan():
    enc = msg.TfEncoder(["world"], ['we"ird%frame'])
    body = json.loads(enc.encode_many([1_500_000_000], np.zeros((1, 1, 3)), np.array([[[0, 0, 0, 1.0]]]))[0])
    tr = body["transforms"][0]
    assert tr["child_frame_id"] == 'we"ird%frame' and tr["timestamp"] == {"sec": 1, "nsec": 500_000_000}
    with pytest.raises(ValueError, match="non-finite"):
        enc.encode_many([0], np.full((1, 1, 3), np.nan), np.zeros((1, 1, 4)))
    with pytest.raises(ValueError):
        msg.ns_of(-1.0)


def test_state_from_matrices():
    T = se3(quat_to_matrix(quat_from_yaw(0.4)), np.array([1.0, 2.0, 0.0]))
    s = KinematicState.from_matrices(T, ["j"], [0.5], [T])
    assert np.allclose(s.base_quat_xyzw, matrix_to_quat(T[:3, :3])) and s.joint_names == ("j",)
    assert np.allclose(s.brick_positions_m, [[1, 2, 0]]) and s.brick_quats_xyzw.shape == (1, 4)


def test_tf_rows_without_numpy_are_the_bytes_of_the_vectorised_encoder():
    from legocli.trace.messages import TfEncoder, join_transforms

    rng = np.random.default_rng(3)
    enc = TfEncoder(("world", "world"), ("brick_0", "brick_4"))
    rows = rng.uniform(-5, 5, (2, 7))
    rows[0, 0] = 0.0000005  # a tie: both round half to even
    one = enc.encode_rows(123_456_000, rows.tolist())
    assert one == enc.encode_many([123_456_000], rows[None, :, :3], rows[None, :, 3:])[0]
    joined = json.loads(join_transforms(one, one))
    assert [t["child_frame_id"] for t in joined["transforms"]] == ["brick_0", "brick_4"] * 2
    with pytest.raises(ValueError, match="non-finite"):
        enc.encode_rows(0, [[float("nan")] * 7, [0.0] * 7])
