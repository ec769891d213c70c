"""Pinocchio arm model: FK equals the UR5 DH product and PyBullet; IK reaches grasp poses or says it cannot."""

import dataclasses
import math

import numpy as np
import pybullet as p
import pytest

from legocli.config import ROBOT_URDF
from legocli.geometry.transforms import quat_to_matrix, rot_z, se3
from legocli.kinematics import ArmModel, IKResult, solve_ik, top_down_rotation
from legocli.kinematics.names import (
    ARM_JOINT_NAMES,
    CARRY_Q_RAD,
    UR5_DH_A_M,
    UR5_DH_ALPHA_RAD,
    UR5_DH_D_M,
)

T_BASE_UR5 = se3(rot_z(-math.pi / 2), np.array([0.30, 0.0, 0.42]))


@pytest.fixture(scope="module")
def arm():
    return ArmModel.from_urdf(ROBOT_URDF)


def _dh(theta, d, a, alpha):
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1.0]])


def _dh_fk(q):
    T = np.eye(4)
    for theta, d, a, alpha in zip(q, UR5_DH_D_M, UR5_DH_A_M, UR5_DH_ALPHA_RAD, strict=True):
        T = T @ _dh(theta, d, a, alpha)
    return T


def _random_q(arm, rng):
    return rng.uniform(arm.lower_rad, arm.upper_rad)


def test_model_has_the_six_arm_joints_and_limits(arm):
    assert arm.joint_names == ARM_JOINT_NAMES
    assert arm.nq == 6
    assert np.allclose(arm.upper_rad, [2 * math.pi, 2 * math.pi, math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi])
    assert np.allclose(arm.velocity_limit_radps, math.pi)
    assert np.allclose(arm.effort_limit_nm, [150, 150, 150, 28, 28, 28])


def test_fk_of_tool0_equals_the_dh_product(arm):
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = _random_q(arm, rng)
        expected = T_BASE_UR5 @ _dh_fk(q)
        assert np.max(np.abs(arm.fk(q, "tool0") - expected)) <= 1e-9


def test_fk_of_tcp_equals_pybullet_link_frame(arm):
    cid = p.connect(p.DIRECT)
    try:
        yaw = 0.7
        T_world_base = se3(rot_z(yaw), np.array([1.0, -2.0, 0.0]))
        rid = p.loadURDF(
            str(ROBOT_URDF),
            [1.0, -2.0, 0.0],
            p.getQuaternionFromEuler([0, 0, yaw]),
            useFixedBase=True,
            flags=p.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=cid,
        )
        index = {}
        for j in range(p.getNumJoints(rid, physicsClientId=cid)):
            info = p.getJointInfo(rid, j, physicsClientId=cid)
            index[info[1].decode()] = j
            index[info[12].decode()] = j
        rng = np.random.default_rng(11)
        for _ in range(10):
            q = _random_q(arm, rng)
            for name, value in zip(ARM_JOINT_NAMES, q, strict=True):
                p.resetJointState(rid, index[name], value, physicsClientId=cid)
            state = p.getLinkState(rid, index["tcp_link"], computeForwardKinematics=True, physicsClientId=cid)
            T_pybullet = se3(quat_to_matrix(state[5]), np.array(state[4]))
            T_pin = T_world_base @ arm.fk(q, "tcp_link")
            assert np.linalg.norm(T_pybullet[:3, 3] - T_pin[:3, 3]) <= 1e-6
            assert np.max(np.abs(T_pybullet[:3, :3] - T_pin[:3, :3])) <= 1e-6
    finally:
        p.disconnect(cid)


def _target(x_m, y_m, z_m, yaw_rad):
    return se3(top_down_rotation(yaw_rad), np.array([x_m, y_m, z_m]))


def _rotation_angle(R):
    return math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0)))


# 0.55 m is the nearest row: at 0.5 m the 0.13 m wide palm and the 0.045 m wrist radius reach back
# past the base's front face (x = 0.45 m) for most yaws, which the IK rightly refuses.
@pytest.mark.parametrize("x_m", [0.55, 0.65, 0.75, 0.9])
def test_ik_then_fk_reaches_top_down_grasp_poses_in_front(arm, x_m):
    rng = np.random.default_rng(3)
    for y_m in (-0.1, 0.0, 0.1):
        for z_m in (0.02, 0.1, 0.2, 0.3):
            for yaw_rad in (-1.2, 0.0, 0.8, 1.6, 3.0):
                T = _target(x_m, y_m, z_m, yaw_rad)
                result = solve_ik(arm, T, CARRY_Q_RAD, rng)
                assert result.success, (x_m, y_m, z_m, yaw_rad, result)
                reached = arm.fk(result.q)
                assert np.linalg.norm(reached[:3, 3] - T[:3, 3]) <= 1e-3
                assert _rotation_angle(reached[:3, :3].T @ T[:3, :3]) <= 0.01
                assert result.position_error_m <= 1e-3 and result.orientation_error_rad <= 0.01
                assert arm.within_limits(result.q)
                clearance = arm.clearance(result.q)
                assert clearance.base_m > 0.0 and clearance.ground_m >= 0.0


def test_unreachable_target_is_a_failure_value(arm):
    result = solve_ik(arm, _target(3.0, 0.0, 0.1, 0.0), CARRY_Q_RAD, np.random.default_rng(0))
    assert isinstance(result, IKResult)
    assert result.success is False
    assert result.position_error_m > 1.0
    assert result.q.shape == (6,) and np.all(np.isfinite(result.q)) and arm.within_limits(result.q)
    assert result.iterations > 0


def test_ik_is_deterministic_and_prefers_the_seed(arm):
    q_seed = np.array([-1.8, -0.7, 2.2, -3.1, -1.57, -0.2])
    T = arm.fk(q_seed + np.array([0.05, -0.03, 0.04, 0.02, -0.02, 0.1]))
    first = solve_ik(arm, T, q_seed, np.random.default_rng(5))
    second = solve_ik(arm, T, q_seed, np.random.default_rng(5))
    assert first.success and np.array_equal(first.q, second.q)
    assert np.max(np.abs(first.q - q_seed)) < 0.2
    with pytest.raises(dataclasses.FrozenInstanceError):
        first.success = False  # type: ignore[misc]


def test_tool0_target_and_tcp_offset(arm):
    q = CARRY_Q_RAD
    T_tool0, T_tcp = arm.fk(q, "tool0"), arm.fk(q, "tcp_link")
    assert np.allclose(np.linalg.inv(T_tool0) @ T_tcp, se3(np.eye(3), np.array([0, 0, 0.135])), atol=1e-12)
    result = solve_ik(arm, T_tool0, q + 0.1, np.random.default_rng(1), frame="tool0")
    assert result.success and np.allclose(arm.fk(result.q, "tool0"), T_tool0, atol=1e-4)


def test_clearance_detects_an_arm_inside_the_base(arm):
    down_into_base = np.array([-math.pi / 2, math.pi / 2, 0.0, 0.0, 0.0, 0.0])
    assert arm.clearance(down_into_base).base_m < 0.0


def test_carry_pose_is_compact_and_out_of_the_upper_cameras_view(arm):
    assert arm.within_limits(CARRY_Q_RAD)
    clearance = arm.clearance(CARRY_Q_RAD)
    assert clearance.base_m > 0.05 and clearance.ground_m > 0.4
    tcp = arm.fk(CARRY_Q_RAD)
    assert np.allclose(tcp[:3, 2], [0, 0, -1], atol=1e-9)  # gripper points down
    half_fov_rad = 0.17 / 2  # upper camera's field of view (config), square image
    for frame in ("upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link", "tcp_link"):
        x, y, z = arm.fk(CARRY_Q_RAD, frame)[:3, 3]
        assert -0.45 < x < 0.45 and z > 0.5  # above the base's footprint
        # outside the cone from the camera (0.9, 0, 3.0) looking straight down, with 0.2 m to spare
        assert math.hypot(x - 0.9, y) > (3.0 - z) * math.tan(half_fov_rad) * math.sqrt(2) + 0.2
