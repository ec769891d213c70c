"""``legocli run --gui``: PyBullet's window under Xvfb, and a run that is the same with it or without."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from xvfb import have_xvfb, screenshot, xvfb_display

from legocli.cli import cli

needs_xvfb = pytest.mark.skipif(not have_xvfb(), reason="Xvfb (Debian package xvfb) is not installed")
TESTS = Path(__file__).resolve().parent


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="a display is always there off Linux")
def test_gui_without_a_display_is_one_line_and_exit_2(tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    result = CliRunner().invoke(cli, ["run", "-a", "1", "--gui", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "--gui needs a display" in lines[0], result.output
    assert not (tmp_path / "o").exists()


def test_gui_with_a_display_that_does_not_answer_is_one_line(tmp_path, monkeypatch):
    from legocli.sim import gui

    if gui._x_display_answers(":0") is None:
        pytest.skip("libX11 is not installed")
    monkeypatch.setenv("DISPLAY", ":987")
    result = CliRunner().invoke(cli, ["run", "-a", "1", "--gui", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert "DISPLAY=:987 does not answer" in result.output


_SCENE_SCRIPT = textwrap.dedent(
    """
    import hashlib, sys
    import numpy as np
    from trace_synth import world_and_map
    from legocli.config import Config
    from legocli.sim.camera import render
    from legocli.sim.scene import Scene

    gui = sys.argv[1] == "gui"
    cfg = Config()
    spec, _, world = world_and_map()
    with Scene(cfg, world.bricks, gui=gui) as scene:
        scene.add_baskets(spec.baskets_xy)
        robot = scene.add_robot(-3.0, 1.7, 1.5708)
        robot.set_wheel_speeds(1.7, 1.5)
        scene.step(240)
        robot.brake()
        scene.step(60)
        T = robot.T_world_link("upper_camera_link")
        rgb, depth = render(scene.client, T, cfg.cameras.upper)
        h = hashlib.sha256()
        for a in (np.array(robot.true_base_pose()), robot.arm_angles(), T, rgb, depth):
            h.update(np.ascontiguousarray(a).tobytes())
        print("STATE", h.hexdigest(), int(rgb.max()))
    """
)


@pytest.mark.slow
@needs_xvfb
def test_window_changes_neither_the_physics_nor_the_camera_images():
    """Driving a scene in the window and without one gives the same poses and camera images, bit for bit."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS), str(TESTS.parent)]))
    results = {}
    with xvfb_display() as display:
        for mode in ("gui", "direct"):
            run = subprocess.run(
                [sys.executable, "-c", _SCENE_SCRIPT, mode],
                env=dict(env, DISPLAY=display),
                capture_output=True,
                text=True,
                timeout=300,
            )
            assert run.returncode == 0, run.stderr[-2000:]
            results[mode] = next(line for line in run.stdout.splitlines() if line.startswith("STATE"))
    assert results["gui"] == results["direct"]
    assert int(results["gui"].split()[2]) > 0  # the camera saw something


def _png_bytes(rgb: np.ndarray) -> int:
    """Size of the screenshot as a PNG: a detailed scene compresses less than an empty one."""
    import cv2

    ok, png = cv2.imencode(".png", np.ascontiguousarray(rgb[:, :, ::-1]))
    return len(png) if ok else 0


def _not_blank(rgb: np.ndarray) -> bool:
    """A window showing the scene: the black floor, the sky, and the robot and bricks in other colours."""
    pixels = rgb.reshape(-1, 3).astype(int)
    floor = (pixels.max(axis=1) < 20).mean()
    colours = len(np.unique(pixels // 16, axis=0))
    return 0.2 < floor < 0.98 and colours >= 20


@pytest.mark.slow
@needs_xvfb
def test_gui_run_shows_the_robot_in_a_window(tmp_path):
    """``legocli run --gui`` under Xvfb: a screenshot of the window shows the scene (saved beside the test's files)."""
    shot = tmp_path / "gui.png"
    with xvfb_display() as display:
        proc = subprocess.Popen(
            [sys.executable, "-m", "legocli", "run", "-a", "1", "--gui", "--speed", "0", "-q", "--out", str(tmp_path)],
            env=dict(os.environ, DISPLAY=display, PYTHONPATH=str(TESTS.parent)),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )
        try:
            deadline = time.monotonic() + 240
            rgb = None
            while time.monotonic() < deadline and proc.poll() is None:
                time.sleep(2.0)
                rgb = screenshot(display)
                # the first frames may show the floor and sky before the robot and bricks are drawn
                if _not_blank(rgb) and _png_bytes(rgb) > 10_000:
                    break
            assert rgb is not None and _not_blank(rgb), proc.stderr.read().decode()[-2000:] if proc.poll() else ""
        finally:
            proc.terminate()
            proc.wait(60)
    import cv2

    assert cv2.imwrite(str(shot), np.ascontiguousarray(rgb[:, :, ::-1]))
    assert shot.stat().st_size > 10_000


def test_space_bar_holds_the_run_until_pressed_again(monkeypatch):
    """GuiView's pause, on a window-less client (the keys are scripted)."""
    import pybullet as pb

    from legocli.sim import gui

    client = pb.connect(pb.DIRECT)
    try:
        body = pb.createMultiBody(1.0, -1, -1, [1.0, 2.0, 0.0], physicsClientId=client)
        resumed, sleeps = [], []
        view = gui.GuiView(client, body, on_resume=resumed.append, sleep=sleeps.append)
        presses = iter([True, False, False, True])
        monkeypatch.setattr(view, "_space_pressed", lambda: next(presses))
        view.on_control_step(None)
        assert len(sleeps) == 2 and not view.paused  # held for two polls, then resumed
        assert len(resumed) == 1 and resumed[0] >= 0.0
        view.on_control_step(None)  # within FOLLOW_PERIOD_S of the last: nothing is asked of the window
        assert len(sleeps) == 2
    finally:
        pb.disconnect(client)
