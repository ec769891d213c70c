"""One kinematic sample of the run, as plain values: what the trace records and playback re-poses.

A sample is the base pose (world position, metres, and unit quaternion ``(x, y, z, w)``), the joint
positions and the bricks' poses. The links' poses are not sampled: like ROS's robot_state_publisher,
the recorder derives each URDF joint's parent -> child transform from its origin and position
(:class:`JointTree`), vectorised over a batch of samples. Reading link poses from PyBullet would
need its forward-kinematics pass, which changes the simulation's later steps; joint positions do not.
The quaternion products and rotations work on whole stacks
(:func:`legocli.geometry.transforms.quat_multiply`, :func:`~legocli.geometry.transforms.quat_rotate`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from legocli.formats.urdf_frames import joint_transform
from legocli.geometry.transforms import matrix_to_quat, quat_multiply, quat_rotate


@dataclass(frozen=True)
class KinematicState:
    """Ground-truth pose of the robot and the bricks at one instant.

    The links' poses follow from the base pose and the joint positions through the URDF
    (:class:`JointTree`), exactly as the simulator's reduced-coordinate model computes them.

    Attributes:
        base_position_m: (3,) world position of ``base_link``.
        base_quat_xyzw: (4,) world orientation of ``base_link``.
        joint_names: names of the movable joints (wheels, arm, fingers).
        joint_positions: (J,) their positions, rad for revolute joints, m for prismatic ones.
        brick_positions_m: (B, 3) world positions of the bricks' frames (bottom-face centre), or None.
        brick_quats_xyzw: (B, 4) their orientations, or None.

    Arrays may be given as any array-like of those shapes (the recorder converts whole batches).
    """

    base_position_m: np.ndarray
    base_quat_xyzw: np.ndarray
    joint_names: tuple[str, ...]
    joint_positions: np.ndarray
    brick_positions_m: np.ndarray | None = None
    brick_quats_xyzw: np.ndarray | None = None

    @classmethod
    def from_matrices(
        cls,
        T_world_base: np.ndarray,
        joint_names: Sequence[str],
        joint_positions: Sequence[float],
        T_world_bricks: Sequence[np.ndarray] | None = None,
    ) -> KinematicState:
        """Build a state from 4x4 homogeneous poses of the base and the bricks."""
        T = np.asarray(T_world_base, dtype=float)
        bricks = None if T_world_bricks is None else [np.asarray(B, dtype=float) for B in T_world_bricks]
        return cls(
            T[:3, 3].copy(),
            matrix_to_quat(T[:3, :3]),
            tuple(joint_names),
            np.asarray(joint_positions, dtype=float),
            None if bricks is None else np.array([B[:3, 3] for B in bricks]).reshape(-1, 3),
            None if bricks is None else np.array([matrix_to_quat(B[:3, :3]) for B in bricks]).reshape(-1, 4),
        )


@dataclass(frozen=True)
class JointFrame:
    """One URDF joint: the transform from its parent link to its child link at position ``q``.

    ``T_parent_child(q) = origin * motion(q)``, the motion being a rotation by ``q`` about ``axis``
    (revolute, continuous), a translation by ``q`` along it (prismatic) or nothing (fixed).

    Attributes:
        name: joint name.
        kind: URDF joint type.
        parent, child: link names.
        origin_m: (3,) origin translation in the parent link frame.
        origin_xyzw: (4,) origin rotation.
        axis: (3,) unit axis in the child frame.
    """

    name: str
    kind: str
    parent: str
    child: str
    origin_m: tuple[float, float, float]
    origin_xyzw: tuple[float, float, float, float]
    axis: tuple[float, float, float]


def joint_frames(urdf_path: str | Path) -> tuple[JointFrame, ...]:
    """Every joint of a URDF in file order (origins from :func:`legocli.formats.urdf_frames.joint_transform`)."""
    frames = []
    for elem in ET.parse(urdf_path).getroot().findall("joint"):
        name = elem.get("name", "")
        T = joint_transform(urdf_path, name)
        axis_elem = elem.find("axis")
        axis = np.array([float(v) for v in (axis_elem.get("xyz") if axis_elem is not None else "1 0 0").split()])
        frames.append(
            JointFrame(
                name,
                elem.get("type", ""),
                elem.find("parent").get("link", ""),
                elem.find("child").get("link", ""),
                tuple(T[:3, 3].tolist()),
                tuple(matrix_to_quat(T[:3, :3]).tolist()),
                tuple((axis / np.linalg.norm(axis)).tolist()),
            )
        )
    return tuple(frames)


class JointTree:
    """Local transforms of all joints of a URDF for stacks of joint positions (vectorised over samples).

    Args:
        frames: the URDF's joints (:func:`joint_frames`).
        joint_names: the order of the joint positions that will be given; joints not named (fixed
            ones, or any not reported) are taken at position zero.
    """

    def __init__(self, frames: Sequence[JointFrame], joint_names: Sequence[str]) -> None:
        index = {n: k for k, n in enumerate(joint_names)}
        self.frames = tuple(frames)
        self.parents = tuple(f.parent for f in self.frames)
        self.children = tuple(f.child for f in self.frames)
        self._origin_t = np.array([f.origin_m for f in self.frames], dtype=float).reshape(-1, 3)
        self._origin_q = np.array([f.origin_xyzw for f in self.frames], dtype=float).reshape(-1, 4)
        self._axis = np.array([f.axis for f in self.frames], dtype=float).reshape(-1, 3)
        moving = [(k, index[f.name]) for k, f in enumerate(self.frames) if f.kind != "fixed" and f.name in index]
        self._revolute = [(k, j) for k, j in moving if self.frames[k].kind in ("revolute", "continuous")]
        self._prismatic = [(k, j) for k, j in moving if self.frames[k].kind == "prismatic"]

    def constant_values(self) -> np.ndarray:
        """(F, 7) translation + xyzw of each joint that never changes (NaN where it moves with ``q``).

        Fixed joints are constant throughout; revolute joints keep their translation, prismatic
        ones their rotation.
        """
        const = np.concatenate([self._origin_t, self._origin_q], axis=1)
        for k, _ in self._revolute:
            const[k, 3:] = np.nan
        for k, _ in self._prismatic:
            const[k, :3] = np.nan
        return const

    def local_poses(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(translations (S, F, 3), quats (S, F, 4))`` of every joint's child in its parent.

        Args:
            positions: (S, J) joint positions in the order given at construction, rad or m.
        """
        q = np.atleast_2d(np.asarray(positions, dtype=float))
        count = len(q)
        t = np.repeat(self._origin_t[None], count, axis=0)
        r = np.repeat(self._origin_q[None], count, axis=0)
        if self._revolute:
            k, j = (list(v) for v in zip(*self._revolute, strict=True))
            half = q[:, j] / 2.0
            motion = np.concatenate([self._axis[k] * np.sin(half)[..., None], np.cos(half)[..., None]], axis=-1)
            r[:, k] = quat_multiply(self._origin_q[k], motion)
        if self._prismatic:
            k, j = (list(v) for v in zip(*self._prismatic, strict=True))
            t[:, k] += quat_rotate(self._origin_q[k], self._axis[k] * q[:, j, None])
        return t, r
