"""``legocli run --gui``: PyBullet's own window on the run, its camera following the robot.

The scene connects with ``pybullet.GUI`` instead of ``DIRECT`` (see :class:`~legocli.sim.scene.Scene`);
the physics engine, its time step and the robot's cameras (TinyRenderer, chosen explicitly) are the
same either way. :class:`GuiView` is an observer on the control loop: it moves the window's camera
to the base and pauses the run while the space bar has it paused. It only reads poses and keys, and
turns off mouse picking, so nothing a viewer does reaches the physics.

Without a display (no ``DISPLAY`` on Linux, or one that does not answer), :func:`check_display`
raises one clear error before any window is tried: PyBullet would otherwise end the process.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
import sys
import time
from collections.abc import Callable

import pybullet as pb

from legocli.errors import LegoError

WINDOW_OPTIONS = "--width=1280 --height=800"
"""PyBullet GUI window size."""
FOLLOW_DISTANCE_M = 2.2
FOLLOW_YAW_DEG = 30.0
FOLLOW_PITCH_DEG = -35.0
MAP_RGB = (0.35, 0.55, 1.0)
"""Colour of the areas' outlines and labels drawn over the floor."""
BASKET_RGB = (0.3, 0.85, 0.35)
CIRCLE_SEGMENTS = 24
PAUSE_KEY = ord(" ")
PAUSE_POLL_S = 0.05
"""How often the keys are read while paused."""
FOLLOW_PERIOD_S = 1 / 30
"""Least wall-clock time between two camera moves (each call to the window costs its thread a turn)."""


def _x_display_answers(name: str) -> bool | None:
    """Whether X display ``name`` accepts a connection; None when libX11 cannot be found to ask."""
    path = ctypes.util.find_library("X11")
    if path is None:
        return None
    try:
        x11 = ctypes.CDLL(path)
    except OSError:
        return None
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    display = x11.XOpenDisplay(name.encode())
    if not display:
        return False
    x11.XCloseDisplay(display)
    return True


def check_display() -> None:
    """Raise LegoError (one line) when no window can be opened here.

    On Linux PyBullet's window needs an X display (``DISPLAY``, e.g. a desktop session, or
    ``xvfb-run``); macOS and Windows always have one.
    """
    if not sys.platform.startswith("linux"):
        return
    name = os.environ.get("DISPLAY", "")
    if not name:
        raise LegoError("--gui needs a display, and DISPLAY is not set (run it on a desktop, or under xvfb-run)")
    if _x_display_answers(name) is False:
        raise LegoError(f"--gui needs a display, and DISPLAY={name} does not answer")


def connect(options: str = WINDOW_OPTIONS) -> int:
    """Open PyBullet's GUI window and return its client id (call :func:`check_display` first).

    The side panel (its synthetic camera previews cost rendering time) and mouse picking (a drag
    would push bodies) are turned off.
    """
    client = pb.connect(pb.GUI, options=options)
    for flag in (pb.COV_ENABLE_GUI, pb.COV_ENABLE_MOUSE_PICKING):
        pb.configureDebugVisualizer(flag, 0, physicsClientId=client)
    pb.resetDebugVisualizerCamera(
        FOLLOW_DISTANCE_M, FOLLOW_YAW_DEG, FOLLOW_PITCH_DEG, [0, 0, 0], physicsClientId=client
    )
    return client


def draw_map(client: int, areas_xy, area_radius_m: float, baskets_xy) -> None:
    """Outline the areas and label them and the baskets (by the class each takes) in the window.

    These are debug drawings of the window only: they are no bodies, take no part in the physics and
    do not appear in the robot's camera images.
    """
    for k, (x, y) in enumerate(areas_xy, start=1):
        ring = [
            (x + area_radius_m * math.cos(a), y + area_radius_m * math.sin(a), 0.003)
            for a in (2 * math.pi * i / CIRCLE_SEGMENTS for i in range(CIRCLE_SEGMENTS + 1))
        ]
        for a, b in zip(ring[:-1], ring[1:], strict=True):
            pb.addUserDebugLine(a, b, MAP_RGB, 2.0, physicsClientId=client)
        pb.addUserDebugText(f"area {k}", (x, y, 0.35), MAP_RGB, 1.4, physicsClientId=client)
    for c, (x, y) in enumerate(baskets_xy):
        pb.addUserDebugText(f"basket {c}", (x, y, 0.45), BASKET_RGB, 1.2, physicsClientId=client)


class GuiView:
    """Keeps the window's camera on the robot's base; the space bar pauses and resumes the run.

    The viewer may still turn and zoom the view with the mouse: only the point looked at follows the
    base. While paused the loop waits here, and ``on_resume(seconds)`` is told how long (so pacing
    to real time does not rush to catch up).

    Args:
        client: the scene's PyBullet client (connected with :func:`connect`).
        body: the robot's body id.
        on_resume: called with the paused wall time, s, when the run resumes.
        sleep: waits, s (a parameter for tests).
    """

    def __init__(
        self,
        client: int,
        body: int,
        on_resume: Callable[[float], None] | None = None,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self._client = client
        self._body = body
        self._on_resume = on_resume
        self._sleep = sleep
        self._followed_at = -math.inf
        self.paused = False

    def _space_pressed(self) -> bool:
        keys = pb.getKeyboardEvents(physicsClientId=self._client)
        return bool(keys.get(PAUSE_KEY, 0) & pb.KEY_WAS_TRIGGERED)

    def on_control_step(self, loop) -> None:
        """Control loop hook: follow the base, and hold the run while it is paused."""
        now = time.perf_counter()
        if now - self._followed_at < FOLLOW_PERIOD_S or not pb.isConnected(self._client):
            return
        self._followed_at = now
        c = self._client
        position, _ = pb.getBasePositionAndOrientation(self._body, physicsClientId=c)
        camera = pb.getDebugVisualizerCamera(physicsClientId=c)
        yaw_deg, pitch_deg, distance_m = camera[8], camera[9], camera[10]
        target = [position[0], position[1], 0.5]
        pb.resetDebugVisualizerCamera(distance_m, yaw_deg, pitch_deg, target, physicsClientId=c)
        if self._space_pressed():
            self._hold()

    def _hold(self) -> None:
        """Wait until the space bar is pressed again (or the window is closed)."""
        self.paused = True
        start = time.perf_counter()
        while pb.isConnected(self._client) and not self._space_pressed():
            self._sleep(PAUSE_POLL_S)
        self.paused = False
        if self._on_resume is not None:
            self._on_resume(time.perf_counter() - start)
