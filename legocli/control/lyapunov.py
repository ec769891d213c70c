"""Lyapunov-based tracking of a reference unicycle (report ch. 4.2).

With the tracking error ``e = (x - xd, y - yd)``, ``e_theta = wrap(theta - theta_d)``, its direction
``psi = atan2(e_y, e_x)`` and length ``|e|``, the law

    v     = v_d - k_p |e| cos(psi - theta)
    omega = omega_d - k_theta e_theta - v_d sinc(e_theta / 2) |e| sin(psi - (theta + theta_d) / 2)

makes ``V = |e|^2 / 2 + e_theta^2 / 2`` decrease along the closed loop (the course's derivation; the
gains of the original are k_p = k_theta = 10).
"""

from __future__ import annotations

import math

from legocli.geometry.angles import sinc, wrap_angle


def lyapunov_command(
    x_m: float,
    y_m: float,
    yaw_rad: float,
    x_ref_m: float,
    y_ref_m: float,
    yaw_ref_rad: float,
    v_ref_mps: float,
    omega_ref_radps: float,
    kp: float,
    ktheta: float,
) -> tuple[float, float]:
    """Linear and angular velocity that steer the robot onto the reference pose.

    Args:
        x_m, y_m, yaw_rad: the robot's (estimated) pose in the world.
        x_ref_m, y_ref_m, yaw_ref_rad: the reference robot's pose at this instant.
        v_ref_mps, omega_ref_radps: the reference robot's velocities.
        kp, ktheta: gains (1/s).

    Returns:
        ``(v_mps, omega_radps)`` commands for the unicycle.
    """
    ex = x_m - x_ref_m
    ey = y_m - y_ref_m
    e_yaw = wrap_angle(yaw_rad - yaw_ref_rad)
    e_norm = math.hypot(ex, ey)
    psi = math.atan2(ey, ex)
    v = v_ref_mps - kp * e_norm * math.cos(psi - yaw_rad)
    omega = (
        omega_ref_radps
        - ktheta * e_yaw
        - v_ref_mps * sinc(e_yaw / 2.0) * e_norm * math.sin(psi - (yaw_rad + yaw_ref_rad) / 2.0)
    )
    return v, omega
