"""Averaging pose readings taken while the base stands still."""

from __future__ import annotations

import math
from collections.abc import Sequence


def mean_pose(readings: Sequence[tuple[float, float, float]]) -> tuple[float, float, float]:
    """Mean of planar poses (x, y, yaw); yaw is the circular mean, so readings around ±pi average right.

    Raises:
        ValueError: for no readings.
    """
    if not readings:
        raise ValueError("mean_pose needs at least one reading")
    n = len(readings)
    x = math.fsum(r[0] for r in readings) / n
    y = math.fsum(r[1] for r in readings) / n
    yaw = math.atan2(math.fsum(math.sin(r[2]) for r in readings), math.fsum(math.cos(r[2]) for r in readings))
    return x, y, yaw
