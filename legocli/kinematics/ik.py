"""Inverse kinematics of the arm: the UR5's closed form, damped least squares where it cannot serve.

For frames carried by the flange (``tool0``, ``tcp_link``), the up to eight closed-form solutions of
:mod:`legocli.kinematics.ur5_analytic` are the attempts: each is shifted by whole turns towards the
seed within the joint limits and checked with Pinocchio's forward kinematics (an attempt that
misses the tolerance, say after clipping to a limit, is polished by the descent below).

When no closed-form attempt reaches the target (out of reach, or another frame), the damped least
squares takes over: each attempt iterates ``dq = J^T (J J^T + lambda^2 I)^-1 e`` (Wampler 1986;
Siciliano et al. ch. 3.7) where ``e = log6(T_current^-1 T_target)`` is the 6-D pose error in the
current frame and ``J`` the frame Jacobian corrected by ``Jlog6`` so that the Newton step is exact
for the log error. Joint limits are kept by clipping every iterate. Attempts start from the seed
(the current configuration), from the seed with the UR wrist flipped to its other branch (q4 + pi,
-q5, q6 + pi), and from both of these with the last joint pre-turned by the orientation error about
its axis (the gripper's yaw); then random restarts from the caller's generator cover the remaining
solution families.

Among the attempts that reach the target and keep clear of the base body and of the ground, the one
closest to the seed wins: the largest joint move first (it sets a synchronised trajectory's duration),
then the Euclidean distance. Failure is a value: :class:`IKResult` with ``success=False`` and the
attempt with the smallest pose error (a tiny error then means "reachable, but only by colliding":
the closed form lists every solution family, so no descent is tried then).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from legocli.geometry.transforms import rot_x, rot_z
from legocli.kinematics.model import ArmModel
from legocli.kinematics.names import TCP_LINK
from legocli.kinematics.ur5_analytic import inverse as ur5_inverse

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, eq=False)
class IKResult:
    """Outcome of an IK query; never None.

    Attributes:
        q: joint angles, rad, shape (6,): the solution, or the best attempt when ``success`` is False.
        position_error_m: distance between the reached and the target frame origins, m.
        orientation_error_rad: angle of the rotation between reached and target orientations, rad.
        iterations: total damped-least-squares iterations over all attempts.
        success: the target is reached within tolerance, within joint limits and with clearance.
    """

    q: np.ndarray
    position_error_m: float
    orientation_error_rad: float
    iterations: int
    success: bool


@dataclass(frozen=True)
class IKOptions:
    """Settings of :func:`solve_ik`.

    Attributes:
        position_tolerance_m: success threshold on the position error, m.
        orientation_tolerance_rad: success threshold on the orientation error, rad.
        max_iterations: iterations per attempt.
        restarts: random restarts after the attempts from the seed and from its wrist flip.
        damping: lambda of the damped least squares (in units of the error: m and rad).
        max_step_rad: largest joint-space step per iteration (2-norm), rad.
        base_margin_m: smallest allowed distance between the moving arm and the base body, m.
        ground_margin_m: smallest allowed distance between the moving arm and the ground, m.
    """

    position_tolerance_m: float = 1e-5
    orientation_tolerance_rad: float = 1e-4
    max_iterations: int = 100
    restarts: int = 12
    damping: float = 1e-3
    max_step_rad: float = 0.5
    base_margin_m: float = 0.02
    ground_margin_m: float = 0.0


@dataclass(frozen=True, eq=False)
class _Attempt:
    q: np.ndarray
    position_error_m: float
    orientation_error_rad: float
    miss: float
    move_key: tuple[float, float]


def top_down_rotation(yaw_rad: float) -> np.ndarray:
    """Orientation of a gripper pointing straight down, turned by ``yaw_rad`` about the vertical.

    The tool's z axis points to ``-z`` of the base; its x axis is the base's x turned by ``yaw_rad``.

    Returns:
        3x3 rotation ``R_base_tool``.
    """
    return rot_z(yaw_rad) @ rot_x(math.pi)


def _errors(T_current: pin.SE3, T_target: pin.SE3) -> tuple[float, float]:
    position_error = float(np.linalg.norm(T_current.translation - T_target.translation))
    R_err = T_current.rotation.T @ T_target.rotation
    cos_angle = max(-1.0, min(1.0, (np.trace(R_err) - 1.0) / 2.0))
    return position_error, math.acos(cos_angle)


def _closest_turn(q: np.ndarray, seed: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Shift each angle by whole turns towards the seed, staying within limits (same pose, shorter move)."""
    out = q.copy()
    for j in range(q.size):
        shifted = q[j] + _TWO_PI * np.round((seed[j] - q[j]) / _TWO_PI)
        for candidate in (shifted, shifted - _TWO_PI, shifted + _TWO_PI):
            if lower[j] <= candidate <= upper[j] and abs(candidate - seed[j]) < abs(out[j] - seed[j]):
                out[j] = candidate
    return out


def _descend(
    arm: ArmModel, T_target: pin.SE3, q0: np.ndarray, frame: str, opts: IKOptions
) -> tuple[np.ndarray, float, float, int]:
    """One damped-least-squares attempt from ``q0``; returns (q, position error, angle error, iterations)."""
    q = np.clip(q0, arm.lower_rad, arm.upper_rad)
    damping_sq = opts.damping**2
    position_error = orientation_error = math.inf
    for iteration in range(1, opts.max_iterations + 1):
        T_current, J = arm.fk_and_jacobian(q, frame)
        position_error, orientation_error = _errors(T_current, T_target)
        if position_error <= opts.position_tolerance_m and orientation_error <= opts.orientation_tolerance_rad:
            return q, position_error, orientation_error, iteration - 1
        T_err = T_current.actInv(T_target)
        err = pin.log6(T_err).vector
        J_err = pin.Jlog6(T_err) @ J
        dq = J_err.T @ np.linalg.solve(J_err @ J_err.T + damping_sq * np.eye(6), err)
        step = float(np.linalg.norm(dq))
        if step > opts.max_step_rad:
            dq *= opts.max_step_rad / step
        q = np.clip(q + dq, arm.lower_rad, arm.upper_rad)
    T_current, _ = arm.fk_and_jacobian(q, frame)
    position_error, orientation_error = _errors(T_current, T_target)
    return q, position_error, orientation_error, opts.max_iterations


def _restart_seed(arm: ArmModel, rng: np.random.Generator) -> np.ndarray:
    # One turn around zero covers every pose; wider limits only add copies of the same solutions.
    lower = np.maximum(arm.lower_rad, -math.pi)
    upper = np.minimum(arm.upper_rad, math.pi)
    return rng.uniform(lower, upper)


def _wrist_flip(q: np.ndarray, arm: ArmModel) -> np.ndarray:
    """``q`` with the UR wrist on its other branch: (q4 + pi, -q5, q6 + pi).

    A start from which the descent reaches the family where the wrist hangs on the other side of the
    tool axis (the seed's own family may be the one that hits the base).
    """
    flipped = q.copy()
    flipped[3] += math.pi
    flipped[4] = -q[4]
    flipped[5] += math.pi
    return np.clip(_closest_turn(flipped, q, arm.lower_rad, arm.upper_rad), arm.lower_rad, arm.upper_rad)


def _align_last_joint(arm: ArmModel, q: np.ndarray, T_target: pin.SE3, frame: str) -> np.ndarray:
    """``q`` with the last joint turned by the part of the orientation error about its own axis.

    A gripper yaw far from the seed's would otherwise be corrected by all joints at once, which can
    carry the descent into another solution family; the last joint alone can take it out exactly.
    """
    T_current, J = arm.fk_and_jacobian(q, frame)
    axis = J[3:, -1]
    norm = float(np.linalg.norm(axis))
    if norm < 1e-9:
        return q.copy()
    axis = axis / norm
    R = T_current.rotation.T @ T_target.rotation
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    angle = math.atan2(float(axis @ w), float(np.trace(R) - axis @ R @ axis))
    aligned = q.copy()
    aligned[-1] += angle
    return np.clip(_closest_turn(aligned, q, arm.lower_rad, arm.upper_rad), arm.lower_rad, arm.upper_rad)


def _closed_form_starts(arm: ArmModel, T_base_target: np.ndarray, frame: str, seed: np.ndarray) -> list[np.ndarray]:
    """The closed-form solutions for ``frame`` at the target, each the nearest turn to the seed within limits."""
    T_tool0_frame = arm.flange_offset(frame)
    if T_tool0_frame is None:
        return []
    T_mount_tool0 = np.linalg.solve(arm.T_base_mount, T_base_target) @ np.linalg.inv(T_tool0_frame)
    lower, upper = arm.lower_rad, arm.upper_rad
    return [np.clip(_closest_turn(q, seed, lower, upper), lower, upper) for q in ur5_inverse(T_mount_tool0, seed[5])]


class _Search:
    """The attempts of one query: the closest one, and the clear solution nearest to the seed."""

    def __init__(self, arm: ArmModel, T_target: pin.SE3, seed: np.ndarray, frame: str, opts: IKOptions) -> None:
        self.arm, self.T_target, self.seed, self.frame, self.opts = arm, T_target, seed, frame, opts
        self.iterations = 0
        self.reached_any = False
        self.closest: _Attempt | None = None  # smallest pose error, whether clear or not
        self.chosen: _Attempt | None = None  # clear solution nearest to the seed

    def attempt(self, start: np.ndarray) -> None:
        """Descend from ``start`` (no iteration when it is already a solution) and keep what it gives."""
        arm, opts, seed = self.arm, self.opts, self.seed
        q, position_error, orientation_error, iterations = _descend(arm, self.T_target, start, self.frame, opts)
        self.iterations += iterations
        q = _closest_turn(q, seed, arm.lower_rad, arm.upper_rad)
        attempt = _Attempt(
            q=q,
            position_error_m=position_error,
            orientation_error_rad=orientation_error,
            miss=position_error + orientation_error,
            move_key=_move_key(q, seed),
        )
        if self.closest is None or attempt.miss < self.closest.miss:
            self.closest = attempt
        reached = position_error <= opts.position_tolerance_m and orientation_error <= opts.orientation_tolerance_rad
        self.reached_any = self.reached_any or reached
        if not reached or (self.chosen is not None and attempt.move_key >= self.chosen.move_key):
            return
        clearance = arm.clearance(q)
        if clearance.base_m >= opts.base_margin_m and clearance.ground_m >= opts.ground_margin_m:
            self.chosen = attempt


def solve_ik(
    arm: ArmModel,
    T_base_target: np.ndarray,
    q_seed: np.ndarray,
    rng: np.random.Generator,
    frame: str = TCP_LINK,
    options: IKOptions | None = None,
) -> IKResult:
    """Joint angles that put ``frame`` at ``T_base_target``.

    Args:
        arm: the arm model.
        T_base_target: target pose of ``frame`` in the base frame, 4x4.
        q_seed: current joint angles, rad, shape (6,): the reference for choosing among solutions
            (and the first descent's start).
        rng: the run's random generator, used for the descent's restarts only (not drawn from when
            the closed form reaches the target).
        frame: the frame to place (``tcp_link`` or ``tool0``).
        options: tolerances and limits; defaults to :class:`IKOptions`.

    Returns:
        An :class:`IKResult`; for an unreachable or colliding target ``success`` is False and ``q`` is
        the attempt that came closest.
    """
    opts = options or IKOptions()
    T_base_target = np.asarray(T_base_target, dtype=float)
    T_target = pin.SE3(T_base_target)
    seed = np.clip(np.asarray(q_seed, dtype=float).reshape(-1), arm.lower_rad, arm.upper_rad)
    search = _Search(arm, T_target, seed, frame, opts)
    # Nearest to the seed first, so the clearance of farther solutions is rarely computed.
    for start in sorted(_closed_form_starts(arm, T_base_target, frame, seed), key=lambda q: _move_key(q, seed)):
        search.attempt(start)
    if not search.reached_any:
        near = [seed, _wrist_flip(seed, arm)]
        near += [_align_last_joint(arm, q, T_target, frame) for q in near]
        for start in near + [_restart_seed(arm, rng) for _ in range(opts.restarts)]:
            search.attempt(start)
    best = search.chosen if search.chosen is not None else search.closest
    q = best.q.copy()
    q.setflags(write=False)
    return IKResult(
        q=q,
        position_error_m=float(best.position_error_m),
        orientation_error_rad=float(best.orientation_error_rad),
        iterations=search.iterations,
        success=search.chosen is not None,
    )


def _move_key(q: np.ndarray, seed: np.ndarray) -> tuple[float, float]:
    move = np.abs(q - seed)
    return float(move.max()), float(np.linalg.norm(move))
