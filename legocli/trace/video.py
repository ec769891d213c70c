"""``replay --video``: kinematic playback of a trace into an MP4, frame by frame.

This module picks the recorded state at each frame's simulated time and writes the frames; the
rendering itself is a callable supplied by the caller (``legocli.sim.playback.KinematicPlayer.show``),
so the trace package stays free of the simulator.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from pathlib import Path

import cv2
import numpy as np

from legocli.trace.reader import Trace
from legocli.trace.state import KinematicState

FOURCC = "mp4v"
"""MPEG-4 part 2: the MP4 codec every OpenCV build can write without extra libraries."""


def frame_times(duration_s: float, fps: float, speed: float) -> np.ndarray:
    """Simulated times of the frames: every ``speed / fps`` seconds from 0 to ``duration_s``.

    Raises:
        ValueError: for a non-positive ``fps`` or ``speed``.
    """
    if not fps > 0 or not speed > 0:
        raise ValueError("fps and speed must be positive")
    step_s = speed / fps
    count = math.floor(max(0.0, duration_s) / step_s + 1e-9) + 1
    return np.arange(count) * step_s


def _latest(times_s: np.ndarray, t: float) -> int:
    """Index of the last sample at or before ``t`` (the first one if ``t`` comes before all)."""
    return max(0, int(np.searchsorted(times_s, t, side="right")) - 1)


def states_at(trace: Trace, times_s: np.ndarray) -> Iterator[KinematicState]:
    """The recorded state at each time (the latest sample at or before it).

    Raises:
        ValueError: when the trace has no base pose samples.
    """
    if len(trace.base_true) == 0:
        raise ValueError("the trace has no /tf samples of base_link to play back")
    base_t = trace.base_true[:, 0]
    bricks = [trace.brick_poses[k] for k in sorted(trace.brick_poses, key=lambda k: int(k.split("_")[-1]))]
    for t in times_s:
        b = trace.base_true[_latest(base_t, t)]
        joints = np.empty(0)
        if len(trace.joint_times_s):
            joints = trace.joint_positions[_latest(trace.joint_times_s, t)]
        rows = [poses[_latest(poses[:, 0], t)] for poses in bricks]
        yield KinematicState(
            b[1:4],
            b[4:8],
            trace.joint_names if len(joints) else (),
            joints,
            np.array([r[1:4] for r in rows]).reshape(-1, 3) if rows else None,
            np.array([r[4:8] for r in rows]).reshape(-1, 4) if rows else None,
        )


def write_video(
    trace: Trace,
    path: str | Path,
    render: Callable[[KinematicState], np.ndarray],
    fps: float = 15.0,
    speed: float = 4.0,
    progress: Callable[[int, int], None] | None = None,
) -> int:
    """Render the trace's states and write them to an MP4 file.

    Args:
        trace: the trace.
        path: the ``.mp4`` file to write.
        render: state -> RGB image (H, W, 3) uint8; every frame must have the same size.
        fps: frames per second of the video.
        speed: simulated seconds per second of video.
        progress: called with (frames done, frames in all) after each frame.

    Returns:
        The number of frames written.

    Raises:
        OSError: when the video file cannot be opened for writing.
    """
    times = frame_times(trace.duration_s, fps, speed)
    writer = None
    try:
        for k, state in enumerate(states_at(trace, times)):
            rgb = render(state)
            if writer is None:
                h, w = rgb.shape[:2]
                writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*FOURCC), float(fps), (w, h))
                if not writer.isOpened():
                    raise OSError(f"cannot write the video {path}")
            writer.write(np.ascontiguousarray(rgb[:, :, ::-1]))
            if progress is not None:
                progress(k + 1, len(times))
    finally:
        if writer is not None:
            writer.release()
    return len(times)
