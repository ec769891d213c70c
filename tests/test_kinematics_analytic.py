"""Closed-form UR5 kinematics: equal to Pinocchio's FK to 1e-9, every IK solution exact, used by solve_ik."""

import math

import numpy as np
import pytest

from legocli.kinematics import ArmModel, solve_ik, top_down_rotation
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.kinematics.ur5_analytic import forward, inverse


@pytest.fixture(scope="module")
def arm():
    return ArmModel.from_urdf()


def _wrapped(q):
    return np.arctan2(np.sin(q), np.cos(q))


@pytest.mark.parametrize("frame", ["tool0", "tcp_link"])
def test_forward_through_mount_and_flange_equals_pinocchio(arm, frame):
    rng = np.random.default_rng(21)
    T_tool0_frame = arm.flange_offset(frame)
    for _ in range(50):
        q = rng.uniform(arm.lower_rad, arm.upper_rad)
        T = arm.T_base_mount @ forward(q) @ T_tool0_frame
        assert np.max(np.abs(T - arm.fk(q, frame))) <= 1e-9


def test_frames_not_on_the_flange_have_no_offset(arm):
    assert arm.flange_offset("wrist_2_link") is None
    assert arm.flange_offset("upper_camera_link") is None
    assert np.allclose(arm.flange_offset("tool0"), np.eye(4), atol=1e-15)


def test_every_inverse_solution_reaches_the_pose_and_one_is_the_original(arm):
    rng = np.random.default_rng(4)
    counts = []
    for _ in range(300):
        q = rng.uniform(-math.pi, math.pi, 6)
        T_0_6 = forward(q)
        solutions = inverse(T_0_6)
        counts.append(len(solutions))
        T_base = arm.T_base_mount @ T_0_6
        for s in solutions:
            assert np.all(np.abs(s) <= math.pi)
            assert np.max(np.abs(arm.fk(s, "tool0") - T_base)) <= 1e-9
        assert min(np.max(np.abs(_wrapped(s - q))) for s in solutions) <= 1e-7
    # Most random poses have all eight (shoulder x wrist x elbow branches).
    assert counts.count(8) > 200


def test_out_of_reach_has_no_solution():
    T = np.eye(4)
    T[:3, 3] = (2.0, 0.0, 0.3)
    assert inverse(T) == []


def test_wrist_singularity_keeps_the_hinted_last_joint(arm):
    q = np.array([0.3, -1.2, 1.4, -0.5, 0.0, 0.7])  # q5 = 0: joints 4 and 6 are aligned
    T_0_6 = forward(q)
    solutions = inverse(T_0_6, q6_hint_rad=0.7)
    assert solutions
    for s in solutions:
        assert np.max(np.abs(forward(s) - T_0_6)) <= 1e-9
    assert any(abs(s[5] - 0.7) <= 1e-12 for s in solutions if abs(math.sin(s[4])) < 1e-6)


def test_solve_ik_takes_the_exact_closed_form_without_drawing_from_the_generator(arm):
    T = np.eye(4)
    T[:3, :3] = top_down_rotation(0.4)
    T[:3, 3] = (0.7, 0.05, 0.1)
    rng = np.random.default_rng(9)
    state = rng.bit_generator.state
    result = solve_ik(arm, T, CARRY_Q_RAD, rng)
    assert result.success and result.iterations == 0
    assert result.position_error_m <= 1e-9 and result.orientation_error_rad <= 1e-7
    assert rng.bit_generator.state == state
    assert arm.within_limits(result.q)


def test_solve_ik_picks_the_solution_nearest_the_seed(arm):
    rng = np.random.default_rng(2)
    checked = 0
    while checked < 20:
        seed = rng.uniform(-3.0, 3.0, 6)
        goal = seed + rng.uniform(-0.05, 0.05, 6)
        clearance = arm.clearance(goal)
        if clearance.base_m < 0.02 or clearance.ground_m < 0.0:
            continue  # a random pose may put the arm through the base or the floor
        result = solve_ik(arm, arm.fk(goal), seed, np.random.default_rng(0))
        assert result.success and np.max(np.abs(result.q - goal)) <= 1e-7
        checked += 1
