"""Angles: the one wrap function of legocli."""

from __future__ import annotations

import math


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi).

    The report's ``(a - t + 540) mod 360 - 180`` in radians: the shortest signed rotation.
    """
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def angle_diff(target_rad: float, current_rad: float) -> float:
    """Shortest signed rotation from ``current_rad`` to ``target_rad``, radians, in [-pi, pi)."""
    return wrap_angle(target_rad - current_rad)


def sinc(x: float) -> float:
    """Unnormalised sinc, sin(x)/x, with sinc(0) = 1 (used by the Lyapunov law)."""
    if abs(x) < 1e-9:
        return 1.0 - x * x / 6.0
    return math.sin(x) / x
