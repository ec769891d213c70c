"""Differential-drive kinematics: the one mapping between body twist and wheel speeds."""

from __future__ import annotations


def wheel_speeds(
    v_mps: float, omega_radps: float, wheel_radius_m: float, wheel_separation_m: float
) -> tuple[float, float]:
    """Wheel angular speeds (left, right), rad/s, for a body twist (v forward, omega about z)."""
    half = wheel_separation_m / 2.0
    return (v_mps - omega_radps * half) / wheel_radius_m, (v_mps + omega_radps * half) / wheel_radius_m


def body_twist(
    left_radps: float, right_radps: float, wheel_radius_m: float, wheel_separation_m: float
) -> tuple[float, float]:
    """Body twist (v, omega) from wheel angular speeds; the inverse of :func:`wheel_speeds`."""
    v_left = left_radps * wheel_radius_m
    v_right = right_radps * wheel_radius_m
    return (v_left + v_right) / 2.0, (v_right - v_left) / wheel_separation_m


def saturate_twist(
    v_mps: float, omega_radps: float, max_speed_mps: float, max_turn_rate_radps: float
) -> tuple[float, float]:
    """Clamp a twist to the base's limits, each component on its own."""
    v = max(-max_speed_mps, min(max_speed_mps, v_mps))
    w = max(-max_turn_rate_radps, min(max_turn_rate_radps, omega_radps))
    return v, w


def rate_limit(previous: float, target: float, max_step: float) -> float:
    """Move from ``previous`` towards ``target`` by at most ``max_step`` (acceleration limiting)."""
    return previous + max(-max_step, min(max_step, target - previous))
