"""Known answers for angles and transforms."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocli.geometry.angles import angle_diff, sinc, wrap_angle
from legocli.geometry.transforms import (
    apply,
    invert,
    matrix_to_quat,
    quat_from_yaw,
    quat_multiply,
    quat_rotate,
    quat_to_matrix,
    rpy_to_matrix,
    se2,
    se3_from_se2,
    yaw_of_quat,
)


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [
        (0.0, 0.0),
        (math.pi, -math.pi),
        (-math.pi, -math.pi),
        (3 * math.pi / 2, -math.pi / 2),
        (7.0, 7.0 - 2 * math.pi),
    ],
)
def test_wrap_angle_known(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped)


def test_angle_diff_is_the_reports_shortest_rotation():
    # (alpha - theta + 540) mod 360 - 180 in degrees: from 350 deg to 10 deg is +20 deg.
    assert math.degrees(angle_diff(math.radians(10), math.radians(350))) == pytest.approx(20.0)
    assert math.degrees(angle_diff(math.radians(350), math.radians(10))) == pytest.approx(-20.0)


@given(st.floats(-100, 100))
def test_wrap_angle_range_and_equivalence(a):
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)


def test_sinc():
    assert sinc(0.0) == 1.0
    assert sinc(math.pi / 2) == pytest.approx(2 / math.pi)


def test_se2_composition_is_the_reports_homogeneous_transform():
    # Report ch. 5.1: p0 = A01 p1 with the robot at (1, 2) facing +y.
    T = se2(1.0, 2.0, math.pi / 2)
    assert T @ np.array([0.9, 0.0, 1.0]) == pytest.approx([1.0, 2.9, 1.0])


def test_invert_and_apply():
    T = se3_from_se2(0.3, -0.2, 1.1, 0.5) @ np.block([[rpy_to_matrix(0.1, 0.2, 0.3), np.zeros((3, 1))], [0, 0, 0, 1]])
    p = np.array([[0.1, 0.2, 0.3], [-1.0, 2.0, 0.5]])
    assert apply(invert(T), apply(T, p)) == pytest.approx(p)
    assert invert(T) @ T == pytest.approx(np.eye(4))


def test_rpy_is_urdf_convention():
    # URDF: yaw about z applied last, so a pure yaw of 90 deg maps x to y.
    assert rpy_to_matrix(0, 0, math.pi / 2) @ np.array([1.0, 0, 0]) == pytest.approx([0, 1, 0], abs=1e-12)
    assert rpy_to_matrix(math.pi / 2, 0, 0) @ np.array([0, 1.0, 0]) == pytest.approx([0, 0, 1], abs=1e-12)


@given(st.floats(-math.pi, math.pi))
def test_quaternion_round_trip(yaw):
    q = quat_from_yaw(yaw)
    assert yaw_of_quat(q) == pytest.approx(wrap_angle(yaw), abs=1e-9) or abs(abs(yaw) - math.pi) < 1e-9
    R = quat_to_matrix(q)
    q2 = matrix_to_quat(R)
    assert quat_to_matrix(q2) == pytest.approx(R, abs=1e-12)


unit_quats = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: 0.1 < np.linalg.norm(q))


@settings(max_examples=60, deadline=None)
@given(unit_quats, unit_quats, st.lists(st.floats(-5, 5), min_size=3, max_size=3))
def test_quaternion_helpers_match_matrices(qa, qb, v):
    a = np.array(qa) / np.linalg.norm(qa)
    b = np.array(qb) / np.linalg.norm(qb)
    assert np.allclose(quat_to_matrix(quat_multiply(a, b)), quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-9)
    assert np.allclose(quat_rotate(a, v), quat_to_matrix(a) @ np.array(v), atol=1e-9)
