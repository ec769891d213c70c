"""``replay --video``: kinematic playback of a trace into an MP4, frame by frame.

This module picks the recorded state at each frame's simulated time, overlays the simulated time and
the latest mission event, and writes the frames; the rendering itself is a callable supplied by the
caller (``legocli.sim.playback.KinematicPlayer.show``), so the trace package stays free of the
simulator.

The video is H.264 (``libx264`` through PyAV, the optional ``video`` extra: ``pip install
'legocli[video]'``), in an MP4 with its index at the front, which browsers, GitHub and VS Code play.
Without PyAV (or a PyAV built without libx264), OpenCV writes MPEG-4 Part 2 (``mp4v``) instead, which
desktop players decode but browsers do not; :attr:`VideoFile.note` says so in one line.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

from legocli.trace.reader import Trace, TraceEvent
from legocli.trace.state import KinematicState

FOURCC = "mp4v"
"""MPEG-4 part 2: the fallback codec every OpenCV build can write without extra libraries."""
H264_ENCODER = "libx264"
"""PyAV's H.264 encoder (its wheels carry libx264)."""
H264_OPTIONS = {"crf": "23", "preset": "medium"}
"""x264's default quality; the frames of a kinematic replay compress well."""
NO_H264_NOTE = (
    "PyAV with libx264 is not installed: wrote MPEG-4 Part 2 (mp4v), which browsers do not play; "
    "pip install 'legocli[video]' for H.264"
)
_FONT = cv2.FONT_HERSHEY_SIMPLEX


def _h264_available() -> bool:
    try:
        import av
    except ImportError:
        return False
    return H264_ENCODER in av.codecs_available


class VideoFile:
    """An MP4 being written: H.264 through PyAV when it is there, else OpenCV's mp4v.

    Args:
        path: the ``.mp4`` to write.
        fps: frames per second.
        width_px, height_px: frame size (even, for H.264's 4:2:0 chroma).
        h264: use PyAV's H.264 when available (False: always mp4v).

    Attributes:
        codec: ``"h264"`` or ``"mp4v"``.
        note: one line for the user when the fallback was taken, else None.
        frames: frames written so far.

    Raises:
        OSError: when the file cannot be opened for writing.
    """

    def __init__(self, path: str | Path, fps: float, width_px: int, height_px: int, h264: bool = True) -> None:
        self.path = Path(path)
        self.size = (int(width_px), int(height_px))
        self._av = None
        self._cv = None
        self.frames = 0
        if h264 and _h264_available():
            import av

            try:
                self._av = av.open(str(path), mode="w", options={"movflags": "+faststart"})
            except (OSError, av.FFmpegError) as err:
                raise OSError(f"cannot write the video {path}: {err}") from None
            stream = self._av.add_stream(H264_ENCODER, rate=Fraction(fps).limit_denominator(1001))
            stream.width, stream.height, stream.pix_fmt = *self.size, "yuv420p"
            stream.options = dict(H264_OPTIONS)
            self._stream = stream
            self.codec, self.note = "h264", None
        else:
            self._cv = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*FOURCC), float(fps), self.size)
            if not self._cv.isOpened():
                raise OSError(f"cannot write the video {path}")
            self.codec, self.note = "mp4v", NO_H264_NOTE if h264 else None

    def write(self, rgb: np.ndarray) -> None:
        """Append one RGB frame (H, W, 3) uint8 of the file's size."""
        if rgb.shape[:2] != self.size[::-1]:
            raise ValueError(f"frame of {rgb.shape[1]}x{rgb.shape[0]} px in a {self.size[0]}x{self.size[1]} video")
        if self._av is not None:
            import av

            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")
            for packet in self._stream.encode(frame):
                self._av.mux(packet)
        else:
            self._cv.write(np.ascontiguousarray(rgb[:, :, ::-1]))
        self.frames += 1

    def close(self) -> None:
        """Flush the encoder and finish the file (idempotent)."""
        if self._av is not None:
            for packet in self._stream.encode(None):
                self._av.mux(packet)
            self._av.close()
            self._av = None
        if self._cv is not None:
            self._cv.release()
            self._cv = None


def fit(rgb: np.ndarray, width_px: int, height_px: int) -> np.ndarray:
    """An image scaled to fit ``width_px`` x ``height_px``, keeping its aspect, centred on black."""
    h, w = rgb.shape[:2]
    if (w, h) == (width_px, height_px):
        return rgb
    scale = min(width_px / w, height_px / h)
    new_w, new_h = max(1, round(w * scale)), max(1, round(h * scale))
    resized = cv2.resize(rgb, (new_w, new_h), interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
    out = np.zeros((height_px, width_px, 3), np.uint8)
    x0, y0 = (width_px - new_w) // 2, (height_px - new_h) // 2
    out[y0 : y0 + new_h, x0 : x0 + new_w] = resized
    return out


def latest_event(events: list[TraceEvent], time_s: float) -> TraceEvent | None:
    """The last event at or before ``time_s`` (events in time order), or None before the first."""
    current = None
    for e in events:
        if e.time_s > time_s + 1e-9:
            break
        current = e
    return current


def overlay(rgb: np.ndarray, time_s: float, event: TraceEvent | None) -> np.ndarray:
    """The frame with the simulated time at the top left and the current event along the bottom."""
    out = np.ascontiguousarray(rgb).copy()
    h, w = out.shape[:2]
    scale = max(0.35, h / 720.0)
    thick = max(1, round(scale * 1.5))
    pad = max(4, round(8 * scale))
    bar = round(28 * scale) + pad

    def band(y0: int, y1: int) -> None:
        out[y0:y1] = (out[y0:y1].astype(np.uint16) * 2 // 5).astype(np.uint8)  # darkened for contrast

    clock = f"t = {time_s:7.2f} s"
    band(0, bar)
    cv2.putText(out, clock, (pad, bar - pad), _FONT, scale, (255, 255, 255), thick, cv2.LINE_AA)
    if event is not None:
        text = f"{event.time_s:.1f} s  {event.kind}: {event.message}"
        room = w - 2 * pad
        if cv2.getTextSize(text, _FONT, scale, thick)[0][0] > room:
            while len(text) > 1 and cv2.getTextSize(text + "...", _FONT, scale, thick)[0][0] > room:
                text = text[:-1]
            text += "..."
        colour = (255, 170, 60) if event.level == "WARNING" else (255, 255, 255)
        band(h - bar, h)
        cv2.putText(out, text, (pad, h - pad), _FONT, scale, colour, thick, cv2.LINE_AA)
    return out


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
    size: tuple[int, int] | None = None,
    h264: bool = True,
) -> VideoFile:
    """Render the trace's states, overlay time and events, and write them to an MP4 file.

    Args:
        trace: the trace.
        path: the ``.mp4`` file to write.
        render: state -> RGB image (H, W, 3) uint8, every frame of one size.
        fps: frames per second of the video.
        speed: simulated seconds per second of video.
        progress: called with (frames done, frames in all) after each frame.
        size: (width, height) of the video, px; rendered images of another size are fitted into
            it (a camera view); None: the rendered size.
        h264: H.264 when PyAV has it (False: mp4v).

    Returns:
        The closed :class:`VideoFile` (its ``codec``, ``note`` and ``frames``).

    Raises:
        OSError: when the video file cannot be opened for writing.
    """
    times = frame_times(trace.duration_s, fps, speed)
    video = None
    try:
        for k, state in enumerate(states_at(trace, times)):
            rgb = render(state)
            if video is None:
                w, h = size if size is not None else (rgb.shape[1], rgb.shape[0])
                video = VideoFile(path, fps, w, h, h264)
            frame = fit(rgb, *video.size)
            video.write(overlay(frame, float(times[k]), latest_event(trace.events, float(times[k]))))
            if progress is not None:
                progress(k + 1, len(times))
    finally:
        if video is not None:
            video.close()
    return video
