"""Perception of bricks in every pose of assignment 3, on PyBullet renders of physically settled bricks.

Each brick is put in its pose (standing; lying on its +x or -x long face, a quarter turn about its
long axis y; upside down, a half turn about x) 3 mm above the floor at a random yaw and position
within 0.2 m of the point below the upper camera, and dropped: 1 s of physics at 240 Hz settles it
as the simulator would (upside-down chamfer and fillet bricks tip onto their slopes). The ground
truth is the settled pose: the label from where the brick's z axis points, the centre of its
catalogue bounding box, the direction of its y axis. Figures per pose are printed with ``pytest -s``.
"""

import math
from collections import defaultdict

import numpy as np
import pybullet as pb
import pytest
from perception_synth import upper_camera_pose

from legocli.assets.brick_mesh import collision_points_m, visual_mesh
from legocli.catalog import BRICKS
from legocli.config import BRICK_URDF_DIR, CamerasConfig, VisionConfig
from legocli.geometry.transforms import invert, matrix_to_quat, quat_to_matrix, rot_x, rot_y, rot_z, se3
from legocli.perception import CameraModel, classify_geometry, detect_bricks
from legocli.perception.fitting.templates import template
from legocli.sim.bodies import com_to_link
from legocli.sim.camera import render

CAMERA = CamerasConfig().upper
MODEL = CameraModel.from_config(CAMERA)
DROP_M = 0.003
SETTLE_STEPS = 240  # 1 s at PyBullet's default 240 Hz
REPEATS = 4
START = {  # brick orientation before the drop, at yaw 0
    "standing": np.eye(3),
    "lying_px": rot_y(math.pi / 2),
    "lying_mx": rot_y(-math.pi / 2),
    "upside_down": rot_x(math.pi),
}
COLOURS = ((0.90, 0.10, 0.10, 1.0), (0.95, 0.75, 0.05, 1.0), (0.10, 0.45, 0.90, 1.0), (0.15, 0.75, 0.25, 1.0))
PARKED = ([0.0, 0.0, -10.0], [0.0, 0.0, 0.0, 1.0])

pytestmark = pytest.mark.skipif(
    not all((BRICK_URDF_DIR / f"{b.name}.urdf").exists() for b in BRICKS), reason="brick URDFs not generated"
)


def _label(R_world_brick):
    """Ground-truth pose label: brick z axis up, down or (within 60 deg of) horizontal."""
    z = R_world_brick[2, 2]
    return "standing" if z > 0.5 else "upside_down" if z < -0.5 else "lying"


class _World:
    """A physics client (plane, free bricks) to settle drops and a render client (black floor)."""

    def __init__(self):
        self.phys = pb.connect(pb.DIRECT)
        pb.setGravity(0, 0, -9.81, physicsClientId=self.phys)
        plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=self.phys)
        pb.createMultiBody(0, plane, physicsClientId=self.phys)
        self.view = pb.connect(pb.DIRECT)
        floor = pb.createVisualShape(
            pb.GEOM_BOX,
            halfExtents=[50, 50, 0.0005],
            visualFramePosition=[0, 0, -0.0005],
            rgbaColor=[0, 0, 0, 1],
            physicsClientId=self.view,
        )
        pb.createMultiBody(0, -1, floor, physicsClientId=self.view)
        self.shown = {}
        for b in BRICKS:
            body = pb.loadURDF(self._path(b), *PARKED, useFixedBase=True, physicsClientId=self.view)
            self.shown[b.index] = (body, com_to_link(self.view, body))

    @staticmethod
    def _path(b):
        return str(BRICK_URDF_DIR / f"{b.name}.urdf")

    def close(self):
        pb.disconnect(self.phys)
        pb.disconnect(self.view)

    def settle(self, b, R_start, x_m, y_m):
        """Drop a brick from DROP_M above the floor; returns its settled T_world_brick."""
        # One free body at a time: parked free bodies would keep falling, and cost every step.
        body = pb.loadURDF(self._path(b), *PARKED, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.phys)
        T_com_link = com_to_link(self.phys, body)
        z_m = DROP_M - float((collision_points_m(b) @ R_start.T)[:, 2].min())
        T = se3(R_start, np.array([x_m, y_m, z_m])) @ invert(T_com_link)
        pb.resetBasePositionAndOrientation(
            body, T[:3, 3].tolist(), matrix_to_quat(T[:3, :3]).tolist(), physicsClientId=self.phys
        )
        for _ in range(SETTLE_STEPS):
            pb.stepSimulation(physicsClientId=self.phys)
        pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=self.phys)
        pb.removeBody(body, physicsClientId=self.phys)
        return se3(quat_to_matrix(orn), np.asarray(pos)) @ T_com_link

    def show(self, placed, T_world_camera):
        """Render the bricks ``[(brick, T_world_brick, colour)]`` with the upper camera."""
        for b, T_world_brick, colour in placed:
            body, T_com_link = self.shown[b.index]
            T = T_world_brick @ invert(T_com_link)
            pb.resetBasePositionAndOrientation(
                body, T[:3, 3].tolist(), matrix_to_quat(T[:3, :3]).tolist(), physicsClientId=self.view
            )
            pb.changeVisualShape(body, -1, rgbaColor=list(colour), physicsClientId=self.view)
        rgb, depth = render(self.view, T_world_camera, CAMERA)
        for b, _, _ in placed:
            pb.resetBasePositionAndOrientation(self.shown[b.index][0], *PARKED, physicsClientId=self.view)
        return rgb, depth


@pytest.fixture(scope="module")
def world():
    w = _World()
    yield w
    w.close()


def _posed_mesh(b, T_world_brick):
    return visual_mesh(b).vertices_m @ T_world_brick[:3, :3].T + T_world_brick[:3, 3]


def _in_view(vertices_world, T_world_camera, margin_px=2.0):
    u, v = MODEL.project(np.vstack([vertices_world, vertices_world * [1, 1, 0]]), T_world_camera)
    inside = (u > margin_px) & (u < MODEL.width_px - margin_px) & (v > margin_px) & (v < MODEL.height_px - margin_px)
    return bool(np.all(inside))


def _angle_error_deg(estimate, truth, period):
    return abs(math.degrees((estimate - truth + period / 2) % period - period / 2))


def _axis_period(b, label):
    """Symmetry of the y axis seen from above: a square plain brick standing or flat upside down."""
    return math.pi / 2 if b.slope == "none" and b.studs_x == b.studs_y and label != "lying" else math.pi


def _cases(world):
    rng = np.random.default_rng(2025)
    cases = []
    for repeat in range(REPEATS):
        for b in BRICKS:
            for k, (rest, R_start) in enumerate(START.items()):
                T = upper_camera_pose(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-math.pi, math.pi))
                while True:
                    r, a = 0.2 * math.sqrt(rng.uniform()), rng.uniform(0, 2 * math.pi)
                    R = rot_z(rng.uniform(-math.pi, math.pi)) @ R_start
                    T_world_brick = world.settle(b, R, T[0, 3] + r * math.cos(a), T[1, 3] + r * math.sin(a))
                    if _in_view(_posed_mesh(b, T_world_brick), T):
                        break
                cases.append((b, rest, T_world_brick, T, COLOURS[(repeat + k) % len(COLOURS)]))
    return cases


def test_every_pose_is_classified_localized_and_graspable(world):
    results = defaultdict(list)
    for b, rest, T_world_brick, T, colour in _cases(world):
        rgb, depth = world.show([(b, T_world_brick, colour)], T)
        dets = detect_bricks(rgb, depth, MODEL, T, VisionConfig())
        assert len(dets) == 1, (b.name, rest)
        c = classify_geometry(dets[0])
        label = _label(T_world_brick[:3, :3])
        centre = (T_world_brick @ np.array([0.0, 0.0, b.height_m / 2, 1.0]))[:2]
        y_axis = T_world_brick[:3, 1]
        mesh = _posed_mesh(b, T_world_brick)
        across = np.array([math.cos(c.grasp_yaw_rad), math.sin(c.grasp_yaw_rad)])
        width = float(np.ptp(mesh[:, :2] @ across))
        results[label].append(
            {
                "name": b.name,
                "class_ok": c.class_index == b.index,
                "pose_ok": c.pose == label,
                "confidence": c.confidence,
                "centre_mm": 1000 * math.dist(c.centre_xy_world_m, centre),
                "yaw_deg": _angle_error_deg(c.axis_yaw_rad, math.atan2(y_axis[1], y_axis[0]), _axis_period(b, label)),
                "width_mm": 1000 * abs(c.grasp_width_m - width),
                "top_mm": 1000 * abs(c.grasp_height_m - mesh[:, 2].max()),
            }
        )
        assert c.grasp_width_m <= 0.085
    lines = []
    for label, rows in sorted(results.items()):
        width = max(r["width_mm"] for r in rows)
        top = max(r["top_mm"] for r in rows)
        class_rate = np.mean([r["class_ok"] for r in rows])
        pose_rate = np.mean([r["pose_ok"] for r in rows])
        centre = [r["centre_mm"] for r in rows]
        yaw = [r["yaw_deg"] for r in rows if r["class_ok"]]
        lines.append(
            f"{label:11s} n={len(rows):3d}: classes {100 * class_rate:.1f} %, pose {100 * pose_rate:.1f} %,"
            f" centre median {np.median(centre):.2f} max {max(centre):.2f} mm,"
            f" long-axis yaw median {np.median(yaw):.2f} max {max(yaw):.2f} deg,"
            f" grasp width max {width:.2f} mm, top max {top:.2f} mm"
        )
        assert pose_rate >= 0.98, label
        assert max(centre) <= 3.0, label
        assert max(yaw) <= 3.0, label
        assert width <= 3.0, label
        assert top <= 3.0, label
    print("\n" + "\n".join(lines))
    rows = [r for rs in results.values() for r in rs]
    assert np.mean([r["class_ok"] for r in rows]) >= 0.98
    assert np.mean([r["class_ok"] for r in results["standing"]]) == 1.0
    assert np.mean([r["class_ok"] for r in results["lying"]]) >= 0.98
    # Upside down, X1_Y2_Z2 and X1_Y2_Z2_TWINFILLET show the same flat bottom; only the walls seen
    # off the optical axis tell them apart, so near the axis the two are a coin toss, and say so.
    for r in results["upside_down"]:
        if not r["class_ok"]:
            assert r["name"] in ("X1_Y2_Z2", "X1_Y2_Z2_TWINFILLET") and r["confidence"] < 0.7, r
    assert np.mean([r["class_ok"] for r in results["upside_down"]]) >= 0.95


def test_upside_down_sloped_bricks_tip_as_the_templates_predict(world):
    rng = np.random.default_rng(3)
    for b in BRICKS:
        settled = world.settle(b, rot_z(rng.uniform(-math.pi, math.pi)) @ START["upside_down"], 1.0, 1.0)
        expected = template(b.index, "upside_down").R_frame_brick
        tilt = math.degrees(math.acos(np.clip(settled[2, 2], -1.0, 1.0)))
        assert tilt == pytest.approx(math.degrees(math.acos(np.clip(expected[2, 2], -1.0, 1.0))), abs=1.5), b.name
        assert _label(settled[:3, :3]) == "upside_down"


def test_bricks_in_different_poses_in_one_area(world):
    T = upper_camera_pose(0.7, -0.3, 1.1)
    cx, cy = T[0, 3], T[1, 3]
    layout = [  # class, start, offset from the point below the camera, yaw
        (8, "lying_px", (-0.07, 0.07), 0.4),
        (3, "upside_down", (0.10, -0.01), -1.2),
        (6, "lying_mx", (0.03, -0.10), 2.5),
        (9, "standing", (-0.08, -0.05), 0.9),
    ]
    placed = []
    for k, rest, (dx, dy), yaw in layout:
        b = BRICKS[k]
        placed.append((b, world.settle(b, rot_z(yaw) @ START[rest], cx + dx, cy + dy), COLOURS[k % len(COLOURS)]))
    rgb, depth = world.show(placed, T)
    dets = detect_bricks(rgb, depth, MODEL, T, VisionConfig())
    assert len(dets) == len(layout)
    for b, T_world_brick, _ in placed:
        centre = (T_world_brick @ np.array([0.0, 0.0, b.height_m / 2, 1.0]))[:2]
        cs = [classify_geometry(d) for d in dets]
        c = min(cs, key=lambda c: math.dist(c.centre_xy_world_m, centre))
        assert math.dist(c.centre_xy_world_m, centre) < 0.003
        assert c.class_index == b.index
        assert c.pose == _label(T_world_brick[:3, :3])
        # The full orientation: the studs (z) and, for a sloped brick, the slope (+y) point the right way.
        R = c.R_world_brick
        assert R[:, 2] @ T_world_brick[:3, 2] > math.cos(math.radians(5.0)), b.name
        if b.slope in ("chamfer", "fillet"):
            assert R[:, 1] @ T_world_brick[:3, 1] > math.cos(math.radians(5.0)), b.name
