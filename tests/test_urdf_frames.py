"""URDF frame and limit reader: composition through fixed joints, limits, and clear errors."""

import math
import os

import numpy as np
import pytest

from legocli.config import ROBOT_URDF
from legocli.errors import InputFileError
from legocli.formats.urdf_frames import fixed_transform, joint_limits, joint_transform
from legocli.geometry.transforms import rot_x, rot_z, se3

URDF = """<?xml version="1.0"?>
<robot name="t">
  <link name="root"/><link name="a"/><link name="b"/><link name="c"/><link name="m"/>
  <joint name="root_a" type="fixed"><parent link="root"/><child link="a"/>
    <origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="a_b" type="fixed"><parent link="a"/><child link="b"/>
    <origin xyz="0 2 0" rpy="0.5 0 0"/></joint>
  <joint name="root_c" type="fixed"><parent link="root"/><child link="c"/><origin xyz="0 0 3"/></joint>
  <joint name="c_m" type="revolute"><parent link="c"/><child link="m"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="2" velocity="3" effort="4"/></joint>
</robot>
"""


@pytest.fixture()
def urdf(tmp_path):
    path = tmp_path / "t.urdf"
    path.write_text(URDF)
    return path


def test_joint_transform_reads_origin(urdf):
    assert np.allclose(joint_transform(urdf, "root_a"), se3(rot_z(math.pi / 2), np.array([1.0, 0, 0])))
    assert np.allclose(joint_transform(urdf, "c_m"), np.eye(4))  # no origin element


def test_fixed_transform_composes_down_up_and_across(urdf):
    T_root_a = se3(rot_z(math.pi / 2), np.array([1.0, 0, 0]))
    T_a_b = se3(rot_x(0.5), np.array([0.0, 2.0, 0]))
    T_root_b = T_root_a @ T_a_b
    assert np.allclose(fixed_transform(urdf, "root", "b"), T_root_b)
    assert np.allclose(fixed_transform(urdf, "b", "root"), np.linalg.inv(T_root_b))
    assert np.allclose(fixed_transform(urdf, "b", "c"), np.linalg.inv(T_root_b) @ se3(np.eye(3), [0, 0, 3]))
    assert np.allclose(fixed_transform(urdf, "a", "a"), np.eye(4))
    assert np.allclose(fixed_transform(urdf, "root", "b")[:3, 3], [-1.0, 0.0, 0.0])


def test_fixed_transform_refuses_movable_joints_and_unknown_links(urdf):
    with pytest.raises(InputFileError, match="not fixed"):
        fixed_transform(urdf, "root", "m")
    with pytest.raises(InputFileError, match="no link"):
        fixed_transform(urdf, "root", "nope")
    with pytest.raises(InputFileError):
        fixed_transform(urdf.parent / "missing.urdf", "root", "a")


def test_joint_limits(urdf):
    limits = joint_limits(urdf, "c_m")
    assert (limits.joint_type, limits.lower, limits.upper, limits.velocity, limits.effort) == (
        "revolute",
        -1.0,
        2.0,
        3.0,
        4.0,
    )
    fixed = joint_limits(urdf, "root_a")
    assert fixed.lower == -math.inf and fixed.velocity == math.inf
    with pytest.raises(InputFileError, match="no joint"):
        joint_limits(urdf, "nope")


def test_reloads_after_the_file_changes(urdf):
    assert np.allclose(joint_transform(urdf, "root_c")[:3, 3], [0, 0, 3])
    urdf.write_text(URDF.replace('xyz="0 0 3"', 'xyz="0 0 4"'))
    os.utime(urdf, ns=(1, 10**18))
    assert np.allclose(joint_transform(urdf, "root_c")[:3, 3], [0, 0, 4])


def test_robot_upper_camera_extrinsics():
    T = fixed_transform(ROBOT_URDF, "base_link", "upper_camera_link")
    assert np.allclose(T[:3, 3], [0.9, 0.0, 3.0])
    assert np.allclose(T[:3, 2], [0, 0, -1]) and np.allclose(T[:3, 0], [0, -1, 0])
