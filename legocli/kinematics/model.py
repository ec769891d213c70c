"""The UR5 + gripper as a reduced Pinocchio model, built from the same URDF that PyBullet loads.

The full URDF model also has the wheels and the fingers; they are locked (wheels at zero, fingers
closed) so the reduced model has exactly the six arm joints. The URDF root is ``base_link`` with no
floating joint, so Pinocchio's world frame *is* the base frame: every pose here is ``T_base_*``.

Collision geometry (the URDF's primitive shapes, through Coal) gives the arm's clearance from the
base body and from the ground, which the IK uses to reject solutions that would hit the robot
itself or the floor.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from legocli.config import ROBOT_URDF
from legocli.kinematics.names import ARM_JOINT_NAMES, BASE_LINK, TCP_LINK, TOOL0_LINK

_GROUND_THICKNESS_M = 1.0
_GROUND_HALF_SIZE_M = 50.0


@dataclass(frozen=True)
class Clearance:
    """Smallest distances between the moving arm (links from the upper arm on) and obstacles.

    Attributes:
        base_m: to the base's body box, m (negative when penetrating).
        ground_m: to the ground plane z = 0 of the base frame, m (negative below ground).
    """

    base_m: float
    ground_m: float


class ArmModel:
    """Forward kinematics, Jacobians, limits and clearance of the arm, in the ``base_link`` frame.

    Build with :meth:`from_urdf`. Configurations ``q`` are arrays of 6 joint angles in the order of
    :attr:`joint_names`, radians. Not thread-safe: one Pinocchio data buffer is reused per call.
    """

    def __init__(self, model: pin.Model, geom_model: pin.GeometryModel, urdf_path: Path) -> None:
        self._model = model
        self._data = model.createData()
        self._geom_model = geom_model
        self._pairs_base, self._pairs_ground = self._add_obstacles()
        self._geom_data = geom_model.createData()
        self.urdf_path = urdf_path
        self.joint_names = tuple(model.names[1:])
        self.lower_rad = np.array(model.lowerPositionLimit, dtype=float)
        self.upper_rad = np.array(model.upperPositionLimit, dtype=float)
        self.velocity_limit_radps = np.array(model.velocityLimit, dtype=float)
        self.effort_limit_nm = np.array(model.effortLimit, dtype=float)
        # The DH chain's ends: frame 0 is the first joint's placement (the arm's mount), frame 6 is tool0.
        self.T_base_mount = model.jointPlacements[1].homogeneous.copy()
        for array in (
            self.lower_rad,
            self.upper_rad,
            self.velocity_limit_radps,
            self.effort_limit_nm,
            self.T_base_mount,
        ):
            array.setflags(write=False)

    @classmethod
    def from_urdf(cls, urdf_path: str | Path = ROBOT_URDF, joint_names: tuple[str, ...] = ARM_JOINT_NAMES) -> ArmModel:
        """Load the robot URDF and keep only ``joint_names`` movable.

        Args:
            urdf_path: the robot description (default: the project's ``urdf/robot.urdf``).
            joint_names: the arm joints, base to tip; every other joint is locked at its neutral value.

        Returns:
            The arm model.
        """
        path = Path(urdf_path)
        full = pin.buildModelFromUrdf(str(path))
        full_geom = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.COLLISION)
        missing = [name for name in joint_names if not full.existJointName(name)]
        if missing:
            raise ValueError(f"{path}: no joints named {missing}")
        lock = [j for j in range(1, full.njoints) if full.names[j] not in joint_names]
        model, geom_model = pin.buildReducedModel(full, full_geom, lock, pin.neutral(full))
        if tuple(model.names[1:]) != tuple(joint_names):
            raise ValueError(f"{path}: arm joints {tuple(model.names[1:])} are not {tuple(joint_names)}")
        return cls(model, geom_model, path)

    def _add_obstacles(self) -> tuple[list[int], list[int]]:
        """Add a ground slab and collision pairs (moving arm geometry vs base body box and ground)."""
        gm = self._geom_model
        base_frame = self._model.getFrameId(BASE_LINK)
        body = [
            i
            for i, g in enumerate(gm.geometryObjects)
            if g.parentFrame == base_frame and isinstance(g.geometry, coal.Box)
        ]
        if not body:
            raise ValueError("base_link has no box collision shape (the body)")
        ground_pose = pin.SE3(np.eye(3), np.array([0.0, 0.0, -_GROUND_THICKNESS_M / 2]))
        ground_shape = coal.Box(2 * _GROUND_HALF_SIZE_M, 2 * _GROUND_HALF_SIZE_M, _GROUND_THICKNESS_M)
        ground = gm.addGeometryObject(pin.GeometryObject("ground", 0, 0, ground_pose, ground_shape))
        # Links on the shoulder-pan joint never move relative to the mount; from the upper arm on they can.
        moving = [i for i, g in enumerate(gm.geometryObjects) if g.parentJoint >= 2]
        pairs_base, pairs_ground = [], []
        for i in moving:
            for obstacle, bucket in ((body[0], pairs_base), (ground, pairs_ground)):
                gm.addCollisionPair(pin.CollisionPair(i, obstacle))
                bucket.append(len(gm.collisionPairs) - 1)
        return pairs_base, pairs_ground

    @property
    def nq(self) -> int:
        """Number of arm joints (6)."""
        return self._model.nq

    def has_frame(self, frame: str) -> bool:
        """Whether the URDF has a link or joint frame of that name."""
        return self._model.existFrame(frame)

    def _frame_id(self, frame: str) -> int:
        if not self._model.existFrame(frame):
            raise ValueError(f"no frame named {frame!r}")
        return self._model.getFrameId(frame)

    def _q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self.nq,):
            raise ValueError(f"expected {self.nq} joint angles, got shape {q.shape}")
        return q

    def flange_offset(self, frame: str) -> np.ndarray | None:
        """``T_tool0_frame`` of a frame carried rigidly by the flange (the last joint's body), else None.

        With :attr:`T_base_mount` it turns the closed-form UR5 kinematics of ``tool0`` into those of
        ``frame``: ``T_base_frame = T_base_mount @ T_mount_tool0 @ T_tool0_frame``.
        """
        model = self._model
        last_joint = model.njoints - 1
        target = model.frames[self._frame_id(frame)]
        flange = model.frames[self._frame_id(TOOL0_LINK)]
        if target.parentJoint != last_joint or flange.parentJoint != last_joint:
            return None
        return flange.placement.actInv(target.placement).homogeneous

    def fk(self, q: np.ndarray, frame: str = TCP_LINK) -> np.ndarray:
        """Pose of a frame in the base frame.

        Args:
            q: joint angles, rad, shape (6,).
            frame: a link of the URDF on the arm (``tcp_link``, ``tool0``, ``wrist_3_link``, ...).

        Returns:
            ``T_base_frame``, 4x4.
        """
        fid = self._frame_id(frame)
        pin.framesForwardKinematics(self._model, self._data, self._q(q))
        return self._data.oMf[fid].homogeneous.copy()

    def fk_and_jacobian(self, q: np.ndarray, frame: str = TCP_LINK) -> tuple[pin.SE3, np.ndarray]:
        """Pose and body Jacobian of a frame, for the IK.

        Args:
            q: joint angles, rad, shape (6,).
            frame: frame name.

        Returns:
            ``(T_base_frame as pin.SE3, J)`` with ``J`` of shape (6, 6) mapping joint velocities to the
            frame's twist (linear first, then angular) expressed in the frame itself.
        """
        fid = self._frame_id(frame)
        # computeJointJacobians also runs the forward kinematics that the frame placement needs.
        pin.computeJointJacobians(self._model, self._data, self._q(q))
        T = pin.updateFramePlacement(self._model, self._data, fid)
        J = pin.getFrameJacobian(self._model, self._data, fid, pin.ReferenceFrame.LOCAL)
        return T.copy(), J

    def clearance(self, q: np.ndarray) -> Clearance:
        """Smallest distance of the moving arm to the base body and to the ground.

        Args:
            q: joint angles, rad, shape (6,).
        """
        q = self._q(q)
        pin.updateGeometryPlacements(self._model, self._data, self._geom_model, self._geom_data, q)
        distances = {}
        for name, pairs in (("base", self._pairs_base), ("ground", self._pairs_ground)):
            distances[name] = min(pin.computeDistance(self._geom_model, self._geom_data, k).min_distance for k in pairs)
        return Clearance(base_m=float(distances["base"]), ground_m=float(distances["ground"]))

    def within_limits(self, q: np.ndarray, tolerance_rad: float = 1e-9) -> bool:
        """Whether every joint angle lies within the URDF's position limits."""
        q = self._q(q)
        return bool(np.all(q >= self.lower_rad - tolerance_rad) and np.all(q <= self.upper_rad + tolerance_rad))
