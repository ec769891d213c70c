"""Control/physics step arithmetic: time is counted in integer physics steps."""

from __future__ import annotations

from legocli.errors import ConfigError


def steps_per_control(physics_dt_s: float, control_dt_s: float) -> int:
    """Number of physics steps per control step.

    Raises:
        ConfigError: when either period is not positive or the ratio is not a whole number.
    """
    if physics_dt_s <= 0 or control_dt_s <= 0:
        raise ConfigError("physics_dt_s and control_dt_s must be positive")
    ratio = control_dt_s / physics_dt_s
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ConfigError(
            f"control_dt_s / physics_dt_s must be a whole number, got {control_dt_s}/{physics_dt_s} = {ratio:.6g}"
        )
    return n


def duration_to_steps(duration_s: float, dt_s: float) -> int:
    """Whole number of steps of ``dt_s`` closest to ``duration_s`` (never negative)."""
    return max(0, round(duration_s / dt_s))
