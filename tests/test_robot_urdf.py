"""urdf/robot.urdf in PyBullet: it loads, rests level, drives straight; frames and limits as specified."""

import math

import numpy as np
import pybullet as p
import pytest

from legocli.config import ROBOT_URDF
from legocli.formats.urdf_frames import fixed_transform, joint_limits
from legocli.geometry.transforms import quat_to_matrix, se3
from legocli.kinematics.names import (
    ARM_JOINT_NAMES,
    CARRY_Q_RAD,
    FINGER_JOINT_NAMES,
    FINGER_OPEN_M,
    WHEEL_JOINT_NAMES,
)

DT_S = 1.0 / 240.0
ARM_EFFORT_NM = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
FLAGS = p.URDF_USE_INERTIA_FROM_FILE


@pytest.fixture()
def client():
    cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    p.setTimeStep(DT_S, physicsClientId=cid)
    yield cid
    p.disconnect(cid)


def _indices(cid, rid):
    joints, links = {}, {}
    for j in range(p.getNumJoints(rid, physicsClientId=cid)):
        info = p.getJointInfo(rid, j, physicsClientId=cid)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j
    return joints, links


def _robot_on_plane(cid):
    plane = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
    p.changeDynamics(plane, -1, lateralFriction=1.0, physicsClientId=cid)
    rid = p.loadURDF(str(ROBOT_URDF), [0, 0, 0], useFixedBase=False, flags=FLAGS, physicsClientId=cid)
    joints, _ = _indices(cid, rid)
    arm = [joints[n] for n in ARM_JOINT_NAMES]
    for j, q in zip(arm, CARRY_Q_RAD, strict=True):
        p.resetJointState(rid, j, q, physicsClientId=cid)
    p.setJointMotorControlArray(
        rid, arm, p.POSITION_CONTROL, targetPositions=list(CARRY_Q_RAD), forces=ARM_EFFORT_NM, physicsClientId=cid
    )
    fingers = [joints[n] for n in FINGER_JOINT_NAMES]
    p.setJointMotorControlArray(
        rid, fingers, p.POSITION_CONTROL, targetPositions=[FINGER_OPEN_M] * 2, forces=[100.0] * 2, physicsClientId=cid
    )
    wheels = [joints[n] for n in WHEEL_JOINT_NAMES]
    p.setJointMotorControlArray(
        rid, wheels, p.VELOCITY_CONTROL, targetVelocities=[0, 0], forces=[40, 40], physicsClientId=cid
    )
    return rid, arm, wheels


def _step(cid, seconds):
    for _ in range(round(seconds / DT_S)):
        p.stepSimulation(physicsClientId=cid)


def _base_pose(cid, rid):
    pos, orn = p.getBasePositionAndOrientation(rid, physicsClientId=cid)
    return np.array(pos), p.getEulerFromQuaternion(orn)


def test_loads_with_named_joints_links_and_masses(client):
    rid = p.loadURDF(str(ROBOT_URDF), useFixedBase=False, flags=FLAGS, physicsClientId=client)
    joints, links = _indices(client, rid)
    for name in ARM_JOINT_NAMES + WHEEL_JOINT_NAMES:
        assert p.getJointInfo(rid, joints[name], physicsClientId=client)[2] == p.JOINT_REVOLUTE
    for name in FINGER_JOINT_NAMES:
        assert p.getJointInfo(rid, joints[name], physicsClientId=client)[2] == p.JOINT_PRISMATIC
    for name in ("tool0", "tcp_link", "upper_camera_link", "lower_camera_link", "ur5_base_link"):
        assert name in links
    masses = {name: p.getDynamicsInfo(rid, j, physicsClientId=client)[0] for name, j in links.items()}
    assert p.getDynamicsInfo(rid, -1, physicsClientId=client)[0] == pytest.approx(70.0)
    arm_masses = [masses[n] for n in ("shoulder_link", "upper_arm_link", "forearm_link")]
    assert arm_masses == pytest.approx([3.7, 8.393, 2.275])
    assert masses["wrist_3_link"] == pytest.approx(0.1879)
    assert masses["left_wheel_link"] == pytest.approx(2.0)
    for frame in ("tool0", "tcp_link", "upper_camera_link", "lower_camera_link"):
        assert masses[frame] == 0.0


def test_base_has_frictionless_casters_touching_the_ground(client):
    rid = p.loadURDF(str(ROBOT_URDF), useFixedBase=True, flags=FLAGS, physicsClientId=client)
    assert p.getDynamicsInfo(rid, -1, physicsClientId=client)[1] == 0.0
    _, links = _indices(client, rid)
    assert p.getDynamicsInfo(rid, links["left_wheel_link"], physicsClientId=client)[1] == pytest.approx(1.0)
    com_z = p.getDynamicsInfo(rid, -1, physicsClientId=client)[3][2]
    spheres = [s for s in p.getCollisionShapeData(rid, -1, physicsClientId=client) if s[2] == p.GEOM_SPHERE]
    centres = sorted((round(s[5][0], 6), round(s[5][1], 6), round(s[5][2] + com_z, 6)) for s in spheres)
    assert centres == [(-0.35, -0.2, 0.03), (-0.35, 0.2, 0.03), (0.35, -0.2, 0.03), (0.35, 0.2, 0.03)]
    assert all(s[3][0] == pytest.approx(0.03) for s in spheres)


def test_rests_level_with_the_arm_held_in_the_carry_pose(client):
    rid, arm, _ = _robot_on_plane(client)
    _step(client, 2.0)
    pos, (roll, pitch, _) = _base_pose(client, rid)
    assert abs(roll) < 1e-3 and abs(pitch) < 1e-3
    assert pos[2] == pytest.approx(0.18, abs=1e-3)  # the base's centre of mass, 0.18 m above its frame
    q = [s[0] for s in p.getJointStates(rid, arm, physicsClientId=client)]
    assert np.allclose(q, CARRY_Q_RAD, atol=0.01)


def test_positive_wheel_speed_drives_forward_straight(client):
    rid, _, wheels = _robot_on_plane(client)
    _step(client, 1.0)
    p.setJointMotorControlArray(
        rid, wheels, p.VELOCITY_CONTROL, targetVelocities=[8.0, 8.0], forces=[40, 40], physicsClientId=client
    )
    _step(client, 1.0)
    start, (_, _, yaw0) = _base_pose(client, rid)
    _step(client, 2.0)
    end, (roll, pitch, yaw1) = _base_pose(client, rid)
    speed_mps = (end[0] - start[0]) / 2.0
    assert speed_mps == pytest.approx(8.0 * 0.0625, rel=0.02)
    assert abs(end[1] - start[1]) < 0.01
    assert abs(yaw1 - yaw0) < 0.01
    assert abs(roll) < 1e-3 and abs(pitch) < 1e-3


def _link_pose(cid, rid, link):
    state = p.getLinkState(rid, link, computeForwardKinematics=True, physicsClientId=cid)
    return se3(quat_to_matrix(state[5]), np.array(state[4]))


def test_camera_frames_are_optical_frames_where_specified(client):
    rid = p.loadURDF(str(ROBOT_URDF), [0, 0, 0], useFixedBase=True, flags=FLAGS, physicsClientId=client)
    _, links = _indices(client, rid)
    upper = _link_pose(client, rid, links["upper_camera_link"])
    assert np.allclose(upper[:3, 3], [0.9, 0.0, 3.0], atol=1e-9)
    # columns: x_opt, y_opt, z_opt in base coordinates
    assert np.allclose(upper[:3, :3], [[0, -1, 0], [-1, 0, 0], [0, 0, -1]], atol=1e-6)
    lower = _link_pose(client, rid, links["lower_camera_link"])
    assert np.allclose(lower[:3, 3], [0.5, 0.0, 0.3], atol=1e-9)
    s, c = math.sin(0.6), math.cos(0.6)
    assert np.allclose(lower[:3, 0], [0, -1, 0], atol=1e-6)
    assert np.allclose(lower[:3, 2], [c, 0, -s], atol=1e-6)  # forward, 0.6 rad below the horizon
    assert lower[2, 1] < 0  # image bottom points down
    for name, T in (("upper_camera_link", upper), ("lower_camera_link", lower)):
        assert np.allclose(fixed_transform(ROBOT_URDF, "base_link", name), T, atol=1e-6)
        assert p.getCollisionShapeData(rid, links[name], physicsClientId=client) == ()
    drawn = {v[1] for v in p.getVisualShapeData(rid, physicsClientId=client)}
    assert links["upper_camera_link"] not in drawn and links["lower_camera_link"] not in drawn


def test_tcp_lies_midway_between_the_finger_pads(client):
    rid = p.loadURDF(str(ROBOT_URDF), [0, 0, 0], useFixedBase=True, flags=FLAGS, physicsClientId=client)
    joints, links = _indices(client, rid)
    for j, q in zip([joints[n] for n in ARM_JOINT_NAMES], CARRY_Q_RAD, strict=True):
        p.resetJointState(rid, j, q, physicsClientId=client)
    for name in FINGER_JOINT_NAMES:
        p.resetJointState(rid, joints[name], 0.03, physicsClientId=client)
    T_tcp = _link_pose(client, rid, links["tcp_link"])
    T_tool0 = _link_pose(client, rid, links["tool0"])
    assert np.allclose(np.linalg.inv(T_tool0) @ T_tcp, se3(np.eye(3), [0, 0, 0.135]), atol=1e-6)
    left = np.linalg.inv(T_tcp) @ _link_pose(client, rid, links["left_finger_link"])
    right = np.linalg.inv(T_tcp) @ _link_pose(client, rid, links["right_finger_link"])
    assert left[1, 3] == pytest.approx(0.03, abs=1e-6) and right[1, 3] == pytest.approx(-0.03, abs=1e-6)


def test_joint_limits_match_the_ur5_and_the_gripper(client):
    rid = p.loadURDF(str(ROBOT_URDF), useFixedBase=True, flags=FLAGS, physicsClientId=client)
    joints, _ = _indices(client, rid)
    two_pi = 2 * math.pi
    for name, effort in zip(ARM_JOINT_NAMES, ARM_EFFORT_NM, strict=True):
        limits = joint_limits(ROBOT_URDF, name)
        bound = math.pi if name == "elbow_joint" else two_pi
        assert (limits.lower, limits.upper) == pytest.approx((-bound, bound))
        assert limits.velocity == pytest.approx(math.pi) and limits.effort == effort
        info = p.getJointInfo(rid, joints[name], physicsClientId=client)
        assert info[8:12] == pytest.approx((limits.lower, limits.upper, limits.effort, limits.velocity))
    for name in FINGER_JOINT_NAMES:
        limits = joint_limits(ROBOT_URDF, name)
        assert (limits.lower, limits.upper, limits.effort) == pytest.approx((0.0, FINGER_OPEN_M, 100.0))
        assert limits.velocity == pytest.approx(0.1)
    for name in WHEEL_JOINT_NAMES:
        limits = joint_limits(ROBOT_URDF, name)
        assert limits.joint_type == "continuous" and limits.lower == -math.inf
        assert limits.velocity > 8.0 and limits.effort > 0
