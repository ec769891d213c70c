"""Kinematic state in and out of PyBullet: capturing it for the trace, re-posing it for replay videos.

:class:`StateCapture` reads the robot's true base pose, its joint positions and the bricks' poses
(positions and xyzw quaternions, no matrix conversions) fast enough to run at the trace's 30 Hz, and
without side effects on the simulation. :class:`KinematicPlayer` rebuilds a run's scene without
physics (never stepped) and renders it from recorded states with a camera that follows the robot.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from legocli.config import Config
from legocli.geometry.transforms import matrix_to_quat, quat_multiply, quat_rotate
from legocli.sim.bodies import com_to_link
from legocli.sim.scene import Scene
from legocli.trace.state import KinematicState

_AREA_RGBA = (0.15, 0.3, 0.8, 1.0)
VIEWS = ("follow", "upper", "lower")
"""What a :class:`KinematicPlayer` shows: a camera following the robot, or one of the robot's cameras."""
SCAN_EVERY = 6
"""Samples between two reads of every brick; a brick seen moving is read at every sample until it has
rested for this many samples. At the trace's 30 Hz a brick that starts to move is caught within 0.2 s."""


def _offsets(client: int, bodies: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """(B, 3) translations and (B, 4) rotations of each body's fixed ``T_com_link``."""
    mats = [com_to_link(client, b) for b in bodies]
    return (
        np.array([T[:3, 3] for T in mats], dtype=float).reshape(-1, 3),
        np.array([matrix_to_quat(T[:3, :3]) for T in mats], dtype=float).reshape(-1, 4),
    )


def _frames_from_com(positions, quats, off_t: np.ndarray, off_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World poses of URDF base frames from PyBullet's centre-of-mass poses: T_world_com @ T_com_link."""
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    q = np.asarray(quats, dtype=float).reshape(-1, 4)
    return p + quat_rotate(q, off_t), quat_multiply(q, off_q)


def _compose(p, q, t_off, q_off) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """One pose times a fixed offset, in plain floats (numpy costs more than it saves for one pose)."""
    x, y, z, w = q
    ox, oy, oz = t_off
    # Rotate the offset by q: v + w t + u x t with t = 2 u x v.
    tx, ty, tz = 2 * (y * oz - z * oy), 2 * (z * ox - x * oz), 2 * (x * oy - y * ox)
    pos = (
        p[0] + ox + w * tx + (y * tz - z * ty),
        p[1] + oy + w * ty + (z * tx - x * tz),
        p[2] + oz + w * tz + (x * ty - y * tx),
    )
    bx, by, bz, bw = q_off
    quat = (
        w * bx + x * bw + y * bz - z * by,
        w * by - x * bz + y * bw + z * bx,
        w * bz + x * by - y * bx + z * bw,
        w * bw - x * bx - y * by - z * bz,
    )
    return pos, quat


class StateCapture:
    """Reads :class:`KinematicState` samples of one scene (robot added); build once, call every sample.

    Bricks at rest are not read at every call (see :data:`SCAN_EVERY`): most of them stay put for
    the whole run, and reading them was most of a sample's cost.

    Args:
        scene: the episode's scene.
        scan_every: calls between two reads of every brick (1: read all of them every call).
    """

    def __init__(self, scene: Scene, scan_every: int = SCAN_EVERY) -> None:
        if scan_every < 1:
            raise ValueError(f"scan_every must be at least 1, got {scan_every!r}")
        robot = scene.robot
        if robot is None:
            raise ValueError("the scene has no robot")
        c = scene.client
        self._client = c
        self._robot = robot
        self.joint_names = tuple(
            pb.getJointInfo(robot.body, j, physicsClientId=c)[1].decode() for j in robot.movable_joints
        )
        base_t, base_q = _offsets(c, [robot.body])
        self._base_off = (tuple(base_t[0].tolist()), tuple(base_q[0].tolist()))
        self._bricks = list(scene.brick_bodies)
        off_t, off_q = _offsets(c, self._bricks)
        self._brick_off = [(tuple(t), tuple(q)) for t, q in zip(off_t.tolist(), off_q.tolist(), strict=True)]
        self._brick_raw: list = [None] * len(self._bricks)
        self._brick_frames: list = [None] * len(self._bricks)
        self._brick_poses: tuple[np.ndarray, np.ndarray] | tuple[None, None] = (None, None)
        self._scan_every = scan_every
        self._calls = 0
        self._moving: dict[int, int] = {}  # brick index -> calls left before it counts as resting again

    @property
    def base_offset(self) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """The robot's fixed ``T_com_link`` (translation, xyzw): :meth:`read` gives centre-of-mass poses."""
        return self._base_off

    def read(self, scene: Scene) -> tuple[tuple, tuple, tuple[float, ...], list]:
        """The raw readings of one sample, for a caller that converts whole batches (the recorder).

        Returns:
            ``(com_position, com_xyzw, joint_positions, changed)``: the base's centre-of-mass pose
            as PyBullet gives it (see :attr:`base_offset`), the movable joints' positions in
            :attr:`joint_names` order, and ``(index, (frame_position, frame_xyzw))`` of every brick
            whose pose changed since the previous read (all of them at the first read).

        Only base, joint and brick states are read: they never change the simulation (link states
        would need PyBullet's forward-kinematics pass, which does).
        """
        c = self._client
        # The robot reads its base pose and joints once per physics step (the pose sensor and the
        # encoders have asked already).
        pos, orn = self._robot.base_com_pose()
        joints = tuple([s[0] for s in self._robot.joint_states()])
        changed = []
        if self._bricks:
            # PyBullet hands back identical numbers for a brick at rest, so only moved ones are converted.
            scan = self._calls % self._scan_every == 0
            self._calls += 1
            for k in range(len(self._bricks)) if scan else list(self._moving):
                raw = pb.getBasePositionAndOrientation(self._bricks[k], physicsClientId=c)
                if raw != self._brick_raw[k]:
                    self._brick_raw[k] = raw
                    frame = self._brick_frames[k] = _compose(*raw, *self._brick_off[k])
                    changed.append((k, frame))
                    self._moving[k] = self._scan_every
                elif k in self._moving:
                    self._moving[k] -= 1
                    if self._moving[k] <= 0:
                        del self._moving[k]
        return pos, orn, joints, changed

    def __call__(self, scene: Scene) -> KinematicState:
        """The scene's current true state (the brick arrays are the same objects while no brick moves)."""
        pos, orn, joints, changed = self.read(scene)
        base_p, base_q = _compose(pos, orn, *self._base_off)
        if changed:
            self._brick_poses = (
                np.array([f[0] for f in self._brick_frames]),
                np.array([f[1] for f in self._brick_frames]),
            )
        return KinematicState(base_p, base_q, self.joint_names, list(joints), *self._brick_poses)


class KinematicPlayer:
    """A run's scene re-posed from recorded states and rendered from a camera following the robot.

    Args:
        cfg: the run's configuration (scene settings).
        world: the run's world (bricks with their colours).
        map_spec: the map; its areas are drawn as flat discs, its baskets as in the mission's scene.
        width_px, height_px: image size.
        distance_m, pitch_deg, yaw_deg: the camera's distance from the robot and its fixed direction
            (PyBullet's yaw/pitch convention, degrees).
        view: ``follow`` (that camera), or ``upper`` / ``lower``: what the robot's camera of that
            name sees, at its own resolution and field of view (the areas are then not drawn, as in
            the run, where the floor holds no marks).
    """

    def __init__(
        self,
        cfg: Config,
        world,
        map_spec,
        width_px: int = 480,
        height_px: int = 360,
        distance_m: float = 4.5,
        pitch_deg: float = -45.0,
        yaw_deg: float = 0.0,
        view: str = "follow",
    ) -> None:
        if view not in VIEWS:
            raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
        self.view = view
        self._cameras = cfg.cameras
        self.scene = Scene(cfg, world.bricks)
        sx, sy = map_spec.start_xy
        self.robot = self.scene.add_robot(sx, sy, cfg.base.start_yaw_rad)
        c = self.scene.client
        self._base_off = _offsets(c, [self.robot.body])
        self._brick_off = _offsets(c, self.scene.brick_bodies)
        self._size = (int(width_px), int(height_px))
        self._camera = (float(distance_m), float(pitch_deg), float(yaw_deg))
        self._proj = pb.computeProjectionMatrixFOV(60.0, width_px / height_px, 0.05, 50.0, physicsClientId=c)
        self.scene.add_baskets(map_spec.baskets_xy)
        if view != "follow":
            return
        disc = pb.createVisualShape(
            pb.GEOM_CYLINDER, radius=world.area_radius_m, length=0.002, rgbaColor=_AREA_RGBA, physicsClientId=c
        )
        for x, y in map_spec.areas_xy:
            pb.createMultiBody(0, -1, disc, [x, y, 0.001], physicsClientId=c)

    def _to_com(self, positions, quats, off_t, off_q) -> tuple[np.ndarray, np.ndarray]:
        # Inverse of T_com_link: T_world_com = T_world_link @ inv(T_com_link).
        inv_q = off_q * np.array([-1.0, -1.0, -1.0, 1.0])
        inv_t = -quat_rotate(inv_q, off_t)
        return _frames_from_com(positions, quats, inv_t, inv_q)

    def show(self, state: KinematicState) -> np.ndarray:
        """Pose the robot and bricks as in ``state`` and render; returns an (H, W, 3) uint8 RGB image."""
        c, robot = self.scene.client, self.robot
        p, q = self._to_com(state.base_position_m, state.base_quat_xyzw, *self._base_off)
        pb.resetBasePositionAndOrientation(robot.body, p[0].tolist(), q[0].tolist(), physicsClientId=c)
        robot.moved_by_hand()
        for name, value in zip(state.joint_names, state.joint_positions, strict=True):
            index = robot.joint_index.get(name)
            if index is not None:
                robot.reset_joint(index, float(value))
        if state.brick_positions_m is not None and len(self.scene.brick_bodies):
            bp, bq = self._to_com(state.brick_positions_m, state.brick_quats_xyzw, *self._brick_off)
            for body, pos, orn in zip(self.scene.brick_bodies, bp.tolist(), bq.tolist(), strict=True):
                pb.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=c)
        if self.view != "follow":
            return self.scene.render_camera(f"{self.view}_camera_link", getattr(self._cameras, self.view))[0]
        distance, pitch, yaw = self._camera
        target = [float(state.base_position_m[0]), float(state.base_position_m[1]), 0.6]
        view = pb.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0.0, 2, physicsClientId=c)
        w, h = self._size
        _, _, rgba, _, _ = pb.getCameraImage(
            w,
            h,
            viewMatrix=view,
            projectionMatrix=self._proj,
            renderer=pb.ER_TINY_RENDERER,
            flags=pb.ER_NO_SEGMENTATION_MASK,
            physicsClientId=c,
        )
        return np.ascontiguousarray(np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3])

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        self.scene.close()

    def __enter__(self) -> KinematicPlayer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
