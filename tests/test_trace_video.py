"""Kinematic playback: capturing states from PyBullet, re-posing them, and MP4s that decode to N frames."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from click.testing import CliRunner
from trace_synth import world_and_map, write_synthetic_trace

from legocli.cli import cli
from legocli.config import ROBOT_URDF, Config
from legocli.geometry.transforms import quat_to_matrix, se3
from legocli.sim.playback import KinematicPlayer, StateCapture
from legocli.sim.robot import ARM_JOINTS
from legocli.sim.scene import Scene
from legocli.trace import video as video_module
from legocli.trace.reader import TraceEvent, read_trace
from legocli.trace.state import JointTree, joint_frames
from legocli.trace.video import FOURCC, NO_H264_NOTE, fit, frame_times, latest_event, overlay, states_at, write_video

needs_av = pytest.mark.skipif(not video_module._h264_available(), reason="PyAV with libx264 is not installed")


def _codec_and_frames(path) -> tuple[str, int, tuple]:
    import av

    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        frames = [f.to_ndarray(format="rgb24") for f in container.decode(stream)]
        return stream.codec_context.name, len(frames), frames[0].shape


def _count_frames(path) -> int:
    cap = cv2.VideoCapture(str(path))
    assert cap.isOpened()
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return n


@pytest.fixture(scope="module")
def trace(tmp_path_factory):
    path = tmp_path_factory.mktemp("trace") / "trace.mcap"
    write_synthetic_trace(path, duration_s=2.0)
    return read_trace(path)


def test_frame_times():
    assert len(frame_times(2.0, 10.0, 1.0)) == 21
    assert len(frame_times(2.0, 15.0, 4.0)) == 8
    assert np.allclose(frame_times(1.0, 4.0, 2.0), [0.0, 0.5, 1.0])
    with pytest.raises(ValueError):
        frame_times(1.0, 0.0, 1.0)


def test_opencv_writes_mp4v_that_it_decodes(tmp_path):
    path = tmp_path / "v.mp4"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*FOURCC), 10.0, (64, 48))
    assert w.isOpened()
    for k in range(7):
        w.write(np.full((48, 64, 3), 30 * k, np.uint8))
    w.release()
    assert _count_frames(path) == 7


def test_states_at_hold_the_latest_sample(trace):
    states = list(states_at(trace, np.array([0.0, 0.05, 1.99, 5.0])))
    assert np.allclose(states[1].base_position_m, trace.base_true[1, 1:4])  # t = 1/30 <= 0.05 < 2/30
    assert np.allclose(states[3].base_position_m, trace.base_true[-1, 1:4])
    assert states[0].joint_names == trace.joint_names and states[0].brick_positions_m.shape == (4, 3)
    # Brick 0 is carried in the second half of the synthetic run.
    assert not np.allclose(states[0].brick_positions_m[0], states[2].brick_positions_m[0])


def test_video_of_n_frames_decodes_to_n_frames(tmp_path, trace):
    path = tmp_path / "replay.mp4"
    with KinematicPlayer(Config(), trace.world(), trace.map_spec(), 96, 72) as player:
        video = write_video(trace, path, player.show, fps=10.0, speed=1.0)
    assert video.frames == 21
    assert _count_frames(path) == 21


@needs_av
def test_video_is_h264_that_pyav_decodes(tmp_path, trace):
    path = tmp_path / "replay.mp4"
    with KinematicPlayer(Config(), trace.world(), trace.map_spec(), 96, 72) as player:
        video = write_video(trace, path, player.show, fps=10.0, speed=1.0)
    assert video.codec == "h264" and video.note is None
    assert _codec_and_frames(path) == ("h264", 21, (72, 96, 3))


def test_without_pyav_the_video_is_mp4v_with_a_note(tmp_path, trace, monkeypatch):
    monkeypatch.setattr(video_module, "_h264_available", lambda: False)
    path = tmp_path / "replay.mp4"
    with KinematicPlayer(Config(), trace.world(), trace.map_spec(), 64, 48) as player:
        video = write_video(trace, path, player.show, fps=5.0, speed=1.0)
    assert video.codec == "mp4v" and video.note == NO_H264_NOTE and "legocli[video]" in video.note
    assert _count_frames(path) == 11
    res = CliRunner().invoke(cli, ["replay", trace.path, "-q", "--video", str(tmp_path / "c.mp4"), "--fps", "2"])
    assert res.exit_code == 0 and f"note: {NO_H264_NOTE}" in " ".join(res.output.split())


def test_overlay_shows_time_and_the_current_event():
    events = [TraceEvent(0.0, "INFO", "start", "go"), TraceEvent(2.0, "WARNING", "failed", "area 2: no brick")]
    assert latest_event(events, 1.99).kind == "start" and latest_event(events, 2.0).kind == "failed"
    assert latest_event(events[1:], 1.0) is None
    frame = np.full((120, 200, 3), 90, np.uint8)
    out = overlay(frame, 2.5, events[1])
    assert out.shape == frame.shape and not np.array_equal(out[:20], frame[:20])  # the clock
    assert not np.array_equal(out[-20:], frame[-20:])  # the event line
    assert np.array_equal(out[50:70], frame[50:70])  # the middle is left alone
    assert np.array_equal(overlay(frame, 0.0, None)[-20:], frame[-20:])
    long = TraceEvent(1.0, "INFO", "classified", "x" * 500)
    assert overlay(frame, 1.0, long).shape == frame.shape


def test_fit_keeps_the_aspect_on_black():
    square = np.full((64, 64, 3), 200, np.uint8)
    out = fit(square, 160, 80)
    assert out.shape == (80, 160, 3)
    assert out[:, 40:120].min() == 200 and out[:, :39].max() == 0 and out[:, 121:].max() == 0
    assert fit(square, 64, 64) is square


@pytest.mark.parametrize("camera", ["upper", "lower"])
def test_replay_video_from_a_robot_camera(tmp_path, trace, camera):
    out = tmp_path / f"{camera}.mp4"
    res = CliRunner().invoke(
        cli, ["replay", trace.path, "-q", "--video", str(out), "--video-size", "96x64", "--camera", camera]
    )
    assert res.exit_code == 0, res.output
    cap = cv2.VideoCapture(str(out))
    ok, frame = cap.read()
    assert ok and frame.shape == (64, 96, 3)
    # A square camera image in a wider frame: black bars left and right.
    assert frame[20:44, :8].max() < 20 and frame[20:44, -8:].max() < 20  # (rows clear of the overlay)


def test_replay_video_command(tmp_path, trace):
    out = tmp_path / "cli.mp4"
    res = CliRunner().invoke(
        cli, ["replay", trace.path, "-q", "--video", str(out), "--video-size", "80x60", "--fps", "5", "--speed", "2"]
    )
    assert res.exit_code == 0, res.output
    assert _count_frames(out) == 6
    cap = cv2.VideoCapture(str(out))
    ok, frame = cap.read()
    assert ok and frame.shape == (60, 80, 3) and frame.max() > 40


def _world_poses(state, frames):
    """World pose of every URDF link, composing the trace's joint transforms from the base."""
    local_t, local_q = JointTree(frames, state.joint_names).local_poses(state.joint_positions)
    poses = {"base_link": se3(quat_to_matrix(state.base_quat_xyzw), np.asarray(state.base_position_m))}
    pending = list(zip(frames, local_t[0], local_q[0], strict=True))
    while pending:
        f, t, q = pending.pop(0)
        if f.parent not in poses:
            pending.append((f, t, q))
            continue
        poses[f.child] = poses[f.parent] @ se3(quat_to_matrix(q), t)
    return poses


def test_capture_and_joint_tree_reproduce_pybullet_kinematics():
    cfg = Config()
    spec, _, world = world_and_map()
    frames = joint_frames(ROBOT_URDF)
    with Scene(cfg, world.bricks) as scene:
        robot = scene.add_robot(0.3, -0.2, 0.7)
        robot.reset_arm((0.3, -1.2, 1.5, -1.0, -1.4, 0.2), 0.05)
        robot.set_wheel_speeds(2.0, 3.0)
        scene.step(30)
        state = StateCapture(scene)(scene)
        poses = _world_poses(state, frames)
        assert set(poses) >= {"upper_camera_link", "tcp_link", "left_finger_link", "wrist_3_link"}
        for name, T in poses.items():
            assert np.allclose(T, robot.T_world_link(name), atol=1e-6), name
        for k in range(len(world.bricks)):
            assert np.allclose(state.brick_positions_m[k], scene.T_world_brick(k)[:3, 3], atol=1e-9)
        joints = dict(zip(state.joint_names, state.joint_positions, strict=True))
    with KinematicPlayer(cfg, world, spec, 64, 48) as player:
        image = player.show(state)
        assert image.shape == (48, 64, 3) and image.dtype == np.uint8
        assert np.allclose(player.robot.T_world_base(), poses["base_link"], atol=1e-6)
        assert np.allclose(player.robot.arm_angles(), [joints[n] for n in ARM_JOINTS], atol=1e-9)
        for k in range(len(world.bricks)):
            assert np.allclose(player.scene.T_world_brick(k)[:3, 3], state.brick_positions_m[k], atol=1e-6)


def _run(capture_every_step: bool):
    cfg = Config()
    _, _, world = world_and_map()
    with Scene(cfg, world.bricks) as scene:
        robot = scene.add_robot(-2.9, 2.2, 1.5)
        capture = StateCapture(scene)
        for k in range(240):
            robot.command_arm((0.5 * np.sin(k / 30), -1.5, 1.8, -1.2, -1.57, 0.0), 0.06)
            robot.set_wheel_speeds(1.0, 1.2)
            scene.step(2)
            if capture_every_step:
                capture(scene)
        return robot.T_world_base(), robot.arm_angles(), [scene.T_world_brick(i) for i in range(len(world.bricks))]


def test_capturing_leaves_the_simulation_unchanged():
    a, b = _run(False), _run(True)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert all(np.array_equal(x, y) for x, y in zip(a[2], b[2], strict=True))
