"""Closed-form forward and inverse kinematics of the UR5 from its standard Denavit-Hartenberg table.

Pure numpy. Frames are the DH ones: frame 0 is the arm's mount (``ur5_base_link``), frame 6 the
flange (``tool0``), and ``T_0_6 = prod_i Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.

The inverse has up to eight solutions (Hawkins 2013, "Analytic inverse kinematics for the
Universal Robots UR-5/UR-10 arms"; the same steps as in Siciliano et al. ch. 2.12 for a 6R arm
with three parallel axes):

1. the wrist centre ``p_0_5 = p_0_6 - d6 z_6`` lies in the plane of joints 2-4, at distance d4
   from joint 1's axis along joint 2's: ``p05_x sin q1 - p05_y cos q1 = d4`` gives q1 (two
   branches: shoulder left or right);
2. the flange's height along joint 2's axis is ``d4 + d6 cos q5``, which gives q5 (wrist up or
   down);
3. the flange's orientation about joint 6 gives q6 (free when sin q5 = 0, the wrist singularity:
   then the hint is kept);
4. joints 2, 3, 4 form a planar 3R arm in frame 1: the elbow's law of cosines gives q3 (elbow up or
   down), then q2, and q4 closes the planar angle ``q2 + q3 + q4``.

Angles come out in (-pi, pi]; choosing whole turns within the joint limits is the caller's job.
"""

from __future__ import annotations

import math

import numpy as np

from legocli.kinematics.names import UR5_DH_A_M, UR5_DH_ALPHA_RAD, UR5_DH_D_M

_D1, _, _, _D4, _D5, _D6 = UR5_DH_D_M
_A2, _A3 = UR5_DH_A_M[1], UR5_DH_A_M[2]
_ROUNDING = 1e-10
"""How far past +-1 a cosine may fall from rounding alone and still count as the boundary."""
_SINGULAR_SIN_Q5 = 1e-9


def dh_transform(theta_rad: float, d_m: float, a_m: float, alpha_rad: float) -> np.ndarray:
    """One standard DH link transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``, 4x4."""
    ct, st = math.cos(theta_rad), math.sin(theta_rad)
    ca, sa = math.cos(alpha_rad), math.sin(alpha_rad)
    return np.array(
        [
            [ct, -st * ca, st * sa, a_m * ct],
            [st, ct * ca, -ct * sa, a_m * st],
            [0.0, sa, ca, d_m],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _link(i: int, theta_rad: float) -> np.ndarray:
    return dh_transform(theta_rad, UR5_DH_D_M[i], UR5_DH_A_M[i], UR5_DH_ALPHA_RAD[i])


def _inverse(T: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def forward(q_rad) -> np.ndarray:
    """``T_0_6``: the flange in the arm's mount frame, 4x4, for six joint angles (rad)."""
    T = np.eye(4)
    for i, theta in enumerate(q_rad):
        T = T @ _link(i, float(theta))
    return T


def _acos_branches(cosine: float) -> tuple[float, ...]:
    """Both angles with this cosine (one at the boundary), none when it is out of range."""
    if abs(cosine) > 1.0 + _ROUNDING:
        return ()
    angle = math.acos(max(-1.0, min(1.0, cosine)))
    return (angle,) if angle == 0.0 or angle == math.pi else (angle, -angle)


def inverse(T_0_6: np.ndarray, q6_hint_rad: float = 0.0) -> list[np.ndarray]:
    """Every joint configuration that puts the flange at ``T_0_6``.

    Args:
        T_0_6: target pose of the flange (``tool0``) in the mount frame, 4x4.
        q6_hint_rad: the last joint's angle where it is free (wrist singularity, sin q5 = 0).

    Returns:
        Up to eight arrays of six angles in (-pi, pi], rad; empty when the pose is out of reach.
    """
    T = np.asarray(T_0_6, dtype=float)
    R, p = T[:3, :3], T[:3, 3]
    p05 = p - _D6 * R[:, 2]
    radius = math.hypot(p05[0], p05[1])
    if radius < abs(_D4):
        return []
    phi = math.atan2(p05[1], p05[0])
    offset = math.asin(max(-1.0, min(1.0, _D4 / radius)))
    solutions = []
    for q1 in (phi + offset, phi + math.pi - offset):
        s1, c1 = math.sin(q1), math.cos(q1)
        for q5 in _acos_branches((p[0] * s1 - p[1] * c1 - _D4) / _D6):
            s5 = math.sin(q5)
            if abs(s5) < _SINGULAR_SIN_Q5:
                q6 = q6_hint_rad
            else:
                q6 = math.atan2((-R[0, 1] * s1 + R[1, 1] * c1) / s5, (R[0, 0] * s1 - R[1, 0] * c1) / s5)
            # Frame 4 in frame 1: strip joint 1 off the front and joints 6, 5 off the back.
            T_1_4 = _inverse(_link(0, q1)) @ T @ _inverse(_link(5, q6)) @ _inverse(_link(4, q5))
            x, y = T_1_4[0, 3], T_1_4[1, 3]
            for q3 in _acos_branches((x * x + y * y - _A2 * _A2 - _A3 * _A3) / (2.0 * _A2 * _A3)):
                q2 = math.atan2(y, x) - math.atan2(_A3 * math.sin(q3), _A2 + _A3 * math.cos(q3))
                q234 = math.atan2(T_1_4[1, 0], T_1_4[0, 0])
                q = np.array([q1, q2, q3, q234 - q2 - q3, q5, q6])
                solutions.append(np.arctan2(np.sin(q), np.cos(q)))
    return solutions
