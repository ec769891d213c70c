"""Perception on PyBullet renders of the real brick meshes, seen by the upper camera.

Every class at random yaws and positions within 0.2 m of the point below the camera (the whole brick
in view), with the robot facing any heading; the figures are printed with ``pytest -s``.
"""

import math

import numpy as np
import pybullet as pb
import pytest
from perception_synth import upper_camera_pose

from legocli.catalog import BRICKS, BRIGHT_COLOURS, NUM_CLASSES
from legocli.config import BRICK_URDF_DIR, CameraConfig, CamerasConfig, VisionConfig
from legocli.geometry.transforms import invert, matrix_to_quat, se3_from_se2
from legocli.perception import CameraModel, classify_geometry, detect_bricks
from legocli.sim.bodies import com_to_link
from legocli.sim.camera import render

CAMERA = CamerasConfig().upper
MODEL = CameraModel.from_config(CAMERA)
CASES_PER_CLASS = 10
COLOURS = BRIGHT_COLOURS  # the world generator's palette; red is the darkest in gray (~52 on its shaded faces)
PARKED = ([0.0, 0.0, -10.0], [0.0, 0.0, 0.0, 1.0])

pytestmark = pytest.mark.skipif(
    not all((BRICK_URDF_DIR / f"{b.name}.urdf").exists() for b in BRICKS), reason="brick URDFs not generated"
)


@pytest.fixture(scope="module")
def world():
    client = pb.connect(pb.DIRECT)
    floor = pb.createVisualShape(
        pb.GEOM_BOX,
        halfExtents=[50, 50, 0.0005],
        visualFramePosition=[0, 0, -0.0005],
        rgbaColor=[0, 0, 0, 1],
        physicsClientId=client,
    )
    pb.createMultiBody(0, -1, floor, physicsClientId=client)
    bodies = {}
    for b in BRICKS:
        body = pb.loadURDF(str(BRICK_URDF_DIR / f"{b.name}.urdf"), *PARKED, useFixedBase=True, physicsClientId=client)
        bodies[b.index] = (body, com_to_link(client, body))
    yield client, bodies
    pb.disconnect(client)


def _place(client, bodies, index, x, y, yaw, colour):
    body, T_com_link = bodies[index]
    T_world_com = se3_from_se2(x, y, yaw) @ invert(T_com_link)
    pb.resetBasePositionAndOrientation(
        body, T_world_com[:3, 3].tolist(), matrix_to_quat(T_world_com[:3, :3]).tolist(), physicsClientId=client
    )
    pb.changeVisualShape(body, -1, rgbaColor=list(colour), physicsClientId=client)
    return body


def _in_view(T, b, x, y, yaw, margin_px=2.0):
    half = np.array([b.size_x_m, b.size_y_m]) / 2
    corners = np.array([[sx * half[0], sy * half[1]] for sx in (-1, 1) for sy in (-1, 1)])
    c, s = math.cos(yaw), math.sin(yaw)
    xy = corners @ np.array([[c, s], [-s, c]]) + [x, y]
    pts = np.column_stack([xy, np.full(4, b.height_m)])
    u, v = MODEL.project(np.vstack([pts, np.column_stack([xy, np.zeros(4)])]), T)
    return bool(np.all((u > margin_px) & (u < 256 - margin_px) & (v > margin_px) & (v < 256 - margin_px)))


def _cases():
    rng = np.random.default_rng(2024)
    cases = []
    for k in range(CASES_PER_CLASS * NUM_CLASSES):
        b = BRICKS[k % NUM_CLASSES]
        T = upper_camera_pose(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-math.pi, math.pi))
        while True:
            r, a, yaw = 0.2 * math.sqrt(rng.uniform()), rng.uniform(0, 2 * math.pi), rng.uniform(-math.pi, math.pi)
            x, y = T[0, 3] + r * math.cos(a), T[1, 3] + r * math.sin(a)
            if _in_view(T, b, x, y, yaw):
                break
        cases.append((b, T, x, y, yaw, COLOURS[k % len(COLOURS)]))
    return cases


def _angle_error_deg(estimate, truth, period):
    return abs(math.degrees((estimate - truth + period / 2) % period - period / 2))


def test_every_class_is_localized_and_classified(world):
    client, bodies = world
    position_mm, yaw_deg, correct = [], [], 0
    cases = _cases()
    for b, T, x, y, yaw, colour in cases:
        body = _place(client, bodies, b.index, x, y, yaw, colour)
        rgb, depth = render(client, T, CAMERA)
        pb.resetBasePositionAndOrientation(body, *PARKED, physicsClientId=client)
        dets = detect_bricks(rgb, depth, MODEL, T, VisionConfig())
        assert len(dets) == 1, b.name
        det = dets[0]
        c = classify_geometry(det)
        position_mm.append(1000 * math.hypot(det.xy_world_m[0] - x, det.xy_world_m[1] - y))
        square = b.studs_x == b.studs_y
        yaw_deg.append(_angle_error_deg(det.yaw_rad, yaw + math.pi / 2, math.pi / 2 if square else math.pi))
        correct += c.class_index == b.index
        assert c.class_index == b.index, (b.name, c.scores)
        assert c.plausible
        assert _angle_error_deg(c.brick_yaw_rad, yaw, c.yaw_period_rad) < 2.0, b.name
    print(
        f"\n{len(cases)} renders: position error median {np.median(position_mm):.2f} mm, max {max(position_mm):.2f} mm;"
        f" yaw error median {np.median(yaw_deg):.2f} deg, max {max(yaw_deg):.2f} deg;"
        f" classes {correct}/{len(cases)} correct"
    )
    assert max(position_mm) <= 3.0
    assert np.median(position_mm) <= 1.0
    assert max(yaw_deg) <= 2.0
    assert correct == len(cases)


def test_several_bricks_in_one_area(world):
    client, bodies = world
    T = upper_camera_pose(1.0, -0.5, 2.4)
    cx, cy = T[0, 3], T[1, 3]
    layout = [(8, -0.04, 0.03, 0.3), (10, 0.06, -0.05, 2.0), (3, 0.07, 0.08, -1.0), (0, -0.08, -0.08, 0.7)]
    placed = []
    for k, dx, dy, yaw in layout:
        placed.append(_place(client, bodies, k, cx + dx, cy + dy, yaw, COLOURS[k % len(COLOURS)]))
    rgb, depth = render(client, T, CAMERA)
    for body in placed:
        pb.resetBasePositionAndOrientation(body, *PARKED, physicsClientId=client)
    dets = detect_bricks(rgb, depth, MODEL, T, VisionConfig())
    assert len(dets) == len(layout)
    for k, dx, dy, _ in layout:
        det = min(dets, key=lambda d: math.hypot(d.xy_world_m[0] - cx - dx, d.xy_world_m[1] - cy - dy))
        assert math.hypot(det.xy_world_m[0] - cx - dx, det.xy_world_m[1] - cy - dy) < 0.002
        assert classify_geometry(det).class_index == k


@pytest.mark.parametrize("axis", ["u", "v"])
@pytest.mark.parametrize("fraction", [0.1, 0.9])
def test_the_camera_model_matches_the_renderer_to_a_tenth_of_a_pixel(world, axis, fraction):
    # A wide bright slab whose near edge falls `fraction` of a pixel past the centre of column (row)
    # k: with the model right, column (row) k is dark and k + 1 bright.
    client, _ = world
    camera = CameraConfig("probe", 96, 64, 0.17, 2.0, 3.5)
    model = CameraModel.from_config(camera)
    slab = pb.createVisualShape(
        pb.GEOM_BOX, halfExtents=[0.5, 0.5, 0.01], rgbaColor=[1, 1, 1, 1], physicsClientId=client
    )
    body = pb.createMultiBody(0, -1, slab, basePosition=PARKED[0], physicsClientId=client)
    T = upper_camera_pose(0.0, 0.0, 0.0)
    top_depth_m = T[2, 3] - 0.02
    k = 20  # before the image centre, where the slab's side face is hidden
    u, v = (k + 0.5 + fraction, model.cy_px) if axis == "u" else (model.cx_px, k + 0.5 + fraction)
    edge = T[:3, :3] @ (model.pixel_to_ray(u, v) * top_depth_m) + T[:3, 3]
    # The slab extends along the optical axis of the probe: optical x is world -y, optical y world -x.
    inward = T[:3, 0] if axis == "u" else T[:3, 1]
    centre = edge + 0.5 * inward
    pb.resetBasePositionAndOrientation(body, [centre[0], centre[1], 0.01], [0, 0, 0, 1], physicsClientId=client)
    rgb, _ = render(client, T, camera)
    pb.removeBody(body, physicsClientId=client)
    line = rgb[int(model.cy_px), :, 0] if axis == "u" else rgb[:, int(model.cx_px), 0]
    assert line[k] < 128 and line[k + 1] > 128
