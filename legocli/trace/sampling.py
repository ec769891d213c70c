"""When the trace samples the run's state, and which bricks moved since they were last written.

Plain arithmetic on simulated time and pose arrays; no simulator, no file.
"""

from __future__ import annotations

import math
import operator

import numpy as np

from legocli.geometry.angles import wrap_angle

BRICK_MOVED_M = 1e-4
"""A brick whose pose changed by more than this (metres, or quaternion units) gets a new ``/tf``."""
_MOVED_LT = BRICK_MOVED_M.__lt__  # _MOVED_LT(d): d > BRICK_MOVED_M (False for NaN, as the comparison)


def pose_errors(est_x_y_yaw: np.ndarray, base_p: np.ndarray, base_q: np.ndarray) -> np.ndarray:
    """(S, 2) distance between estimated and true positions, m, and estimated minus true heading, rad (wrapped).

    Args:
        est_x_y_yaw: (S, 3) the robot's estimates.
        base_p: (S, 3) true positions of base_link, world frame.
        base_q: (S, 4) its true orientations, xyzw.
    """
    est = np.asarray(est_x_y_yaw, dtype=float).reshape(-1, 3)
    p, q = np.asarray(base_p, dtype=float).reshape(-1, 3), np.asarray(base_q, dtype=float).reshape(-1, 4)
    x, y, z, w = q.T
    true_yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))  # geometry's yaw_of_quat, per row
    dx, dy = est[:, 0] - p[:, 0], est[:, 1] - p[:, 1]
    return np.column_stack([np.hypot(dx, dy), wrap_angle(est[:, 2] - true_yaw)])


class SampleClock:
    """When the trace's state samples fall: on multiples of ``1 / rate_hz`` of simulated time."""

    def __init__(self, rate_hz: float) -> None:
        self.rate_hz = rate_hz
        self._next = 0
        self._next_s = 0.0

    def due(self, time_s: float) -> bool:
        """Whether a sample is due at ``time_s``."""
        return math.floor(time_s * self.rate_hz + 1e-6) >= self._next

    def taken(self, time_s: float) -> None:
        """A sample was taken at ``time_s``: the next one is due at the next multiple."""
        self._next = math.floor(time_s * self.rate_hz + 1e-6) + 1
        # Slightly early, so that due() has the last word at the boundary.
        self._next_s = (self._next - 1e-5) / self.rate_hz

    def take(self, time_s: float) -> bool:
        """:meth:`due`, and :meth:`taken` when it is; cheap when it is not (called every control step)."""
        if time_s < self._next_s or not self.due(time_s):
            return False
        self.taken(time_s)
        return True


class RawSample:
    """One sample as ``StateCapture.read`` gives it (converted with the rest of its batch)."""

    __slots__ = ("com_position", "com_xyzw", "joints", "changed")

    def __init__(self, reading: tuple) -> None:
        self.com_position, self.com_xyzw, self.joints, self.changed = reading


class BrickTracker:
    """The bricks' last written poses, and which of them moved by more than :data:`BRICK_MOVED_M` since."""

    def __init__(self) -> None:
        self._last: np.ndarray | None = None
        self._last_source: object = None

    @property
    def poses(self) -> np.ndarray | None:
        """(B, 7) position + xyzw of every brick as last written, or None before the first."""
        return self._last

    def moved_arrays(self, positions_m: np.ndarray, quats_xyzw: np.ndarray) -> list[tuple[int, list[float]]]:
        """``(index, pose row)`` of the bricks in whole (B, 3) and (B, 4) arrays that moved."""
        # A capture that found every brick at rest hands back the very arrays it gave last time.
        if positions_m is self._last_source:
            return []
        self._last_source = positions_m
        data = np.concatenate([np.asarray(positions_m, dtype=float), np.asarray(quats_xyzw, dtype=float)], axis=1)
        last = self._last
        if last is None or last.shape != data.shape:
            self._last = data.copy()
            return list(enumerate(data.tolist()))
        moved = np.flatnonzero(np.abs(data - last).max(axis=1) > BRICK_MOVED_M)
        last[moved] = data[moved]
        return [(int(i), data[i].tolist()) for i in moved]

    def moved_rows(self, changed: list) -> list[tuple[int, list[float]]]:
        """``(index, pose row)`` of the bricks among ``(index, (position, xyzw))`` readings that moved."""
        last = self._last
        moved = []
        for k, (p, q) in changed:
            if last is None or k >= len(last):
                continue  # bricks unknown to the trace's world
            row = [*p, *q]
            # Any |row - before| > BRICK_MOVED_M, iterated in C: the carried brick moves at every sample.
            if any(map(_MOVED_LT, map(abs, map(operator.sub, row, last[k].tolist())))):
                last[k] = row
                moved.append((k, row))
        return moved
