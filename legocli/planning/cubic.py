"""Cubic joint-space trajectories with position and velocity imposed at both ends (report §3.1).

``q(t) = a0 + a1 t + a2 t^2 + a3 t^3`` on local time ``t in [0, T]`` with ``q(0) = q0``,
``q'(0) = v0``, ``q(T) = q1``, ``q'(T) = v1`` (Siciliano et al., *Robotics*, §4.2.1). Solving the four
conditions gives ``a0 = q0``, ``a1 = v0``, ``a2 = (3 dq - (2 v0 + v1) T) / T^2`` and
``a3 = (-2 dq + (v0 + v1) T) / T^3`` with ``dq = q1 - q0``.

For zero end velocities the speed peaks at mid-time, ``1.5 |dq| / T``, and the acceleration at both
ends, ``6 |dq| / T^2``; :func:`min_duration_s` inverts these two bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _vector(values, n: int | None, name: str, scalar_ok: bool = False) -> np.ndarray:
    """A finite float vector of n values (a scalar is repeated when ``scalar_ok``)."""
    array = np.atleast_1d(np.asarray(values, dtype=float)).reshape(-1)
    if scalar_ok and n is not None and array.size == 1 and n != 1:
        array = np.full(n, float(array[0]))
    if n is not None and array.shape != (n,):
        raise ValueError(f"{name}: expected {n} values, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: values must be finite")
    return array


@dataclass(frozen=True, eq=False)
class CubicSegment:
    """One cubic per joint over a common duration.

    Build with :meth:`fit`. Time ``t`` is local to the segment, seconds; it is clamped to
    ``[0, duration_s]``, so before the start the segment holds ``q0`` and after the end ``q1``.

    Attributes:
        coefficients: array (4, n): rows ``a0, a1, a2, a3`` (units of q, q/s, q/s^2, q/s^3).
        duration_s: T, seconds (> 0).
    """

    coefficients: np.ndarray
    duration_s: float

    @classmethod
    def fit(cls, q0, q1, duration_s: float, v0=0.0, v1=0.0) -> CubicSegment:
        """The cubic through ``q0`` at time 0 and ``q1`` at ``duration_s`` with end velocities v0, v1.

        Args:
            q0: start positions, shape (n,) (rad for joints).
            q1: end positions, shape (n,).
            duration_s: segment duration T, seconds, > 0.
            v0: start velocities (scalar or shape (n,)), units of q per second.
            v1: end velocities (scalar or shape (n,)).

        Raises:
            ValueError: non-positive duration or mismatched shapes.
        """
        if not duration_s > 0.0 or not math.isfinite(duration_s):
            raise ValueError(f"duration_s must be positive and finite, got {duration_s}")
        q0 = _vector(q0, None, "q0")
        n = q0.size
        q1 = _vector(q1, n, "q1")
        v0 = _vector(v0, n, "v0", scalar_ok=True)
        v1 = _vector(v1, n, "v1", scalar_ok=True)
        T = float(duration_s)
        dq = q1 - q0
        a2 = (3.0 * dq - (2.0 * v0 + v1) * T) / T**2
        a3 = (-2.0 * dq + (v0 + v1) * T) / T**3
        coefficients = np.stack([q0, v0, a2, a3])
        coefficients.setflags(write=False)
        return cls(coefficients=coefficients, duration_s=T)

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return self.coefficients.shape[1]

    def _t(self, t_s) -> np.ndarray:
        return np.clip(np.asarray(t_s, dtype=float), 0.0, self.duration_s)

    def position(self, t_s):
        """Positions at local time(s) ``t_s``: shape (n,) for a scalar time, (m, n) for m times."""
        t = self._t(t_s)[..., None]
        a0, a1, a2, a3 = self.coefficients
        return a0 + t * (a1 + t * (a2 + t * a3))

    def velocity(self, t_s):
        """Velocities at local time(s) ``t_s`` (units of q per second); same shapes as :meth:`position`."""
        t = self._t(t_s)[..., None]
        _, a1, a2, a3 = self.coefficients
        return a1 + t * (2.0 * a2 + t * 3.0 * a3)

    def acceleration(self, t_s):
        """Accelerations at local time(s) ``t_s`` (units of q per second squared)."""
        t = self._t(t_s)[..., None]
        _, _, a2, a3 = self.coefficients
        return 2.0 * a2 + 6.0 * a3 * t

    def sample(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions every ``dt_s`` from 0 up to and including the end.

        The last interval is shorter when ``dt_s`` does not divide the duration, so the final sample
        is always exactly ``q1``.

        Args:
            dt_s: sampling period, seconds, > 0.

        Returns:
            ``(times_s, positions)`` of shapes (m,) and (m, n).
        """
        if not dt_s > 0.0:
            raise ValueError(f"dt_s must be positive, got {dt_s}")
        steps = int(math.floor(self.duration_s / dt_s + 1e-9))
        times = np.arange(steps + 1, dtype=float) * dt_s
        if self.duration_s - times[-1] > 1e-12:
            times = np.append(times, self.duration_s)
        else:
            times[-1] = self.duration_s
        return times, self.position(times)


def min_duration_s(q0, q1, vmax, amax, floor_s: float = 0.0) -> float:
    """Shortest duration of a rest-to-rest cubic that respects joint speed and acceleration limits.

    A rest-to-rest cubic over T peaks at ``1.5 |dq| / T`` in speed and ``6 |dq| / T^2`` in acceleration,
    so ``T = max_j max(1.5 |dq_j| / vmax_j, sqrt(6 |dq_j| / amax_j))``.

    Args:
        q0: start positions, shape (n,).
        q1: end positions, shape (n,).
        vmax: speed limits (scalar or shape (n,)), units of q per second, > 0.
        amax: acceleration limits (scalar or shape (n,)), units of q per second squared, > 0.
        floor_s: smallest duration returned, seconds (a zero move would otherwise take 0 s).

    Returns:
        Duration in seconds.
    """
    q0 = _vector(q0, None, "q0")
    n = q0.size
    dq = np.abs(_vector(q1, n, "q1") - q0)
    vmax = _vector(vmax, n, "vmax", scalar_ok=True)
    amax = _vector(amax, n, "amax", scalar_ok=True)
    if np.any(vmax <= 0.0) or np.any(amax <= 0.0):
        raise ValueError("vmax and amax must be positive")
    duration = float(np.max(np.maximum(1.5 * dq / vmax, np.sqrt(6.0 * dq / amax)))) if n else 0.0
    return max(duration, float(floor_s))
