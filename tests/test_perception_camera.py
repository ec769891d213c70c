"""Known answers of the pinhole camera model (perception/camera.py)."""

import math

import numpy as np
import pytest

from legocli.config import CameraConfig, CamerasConfig
from legocli.geometry.transforms import rot_z, se3
from legocli.perception.camera import RENDERER_PRINCIPAL_SHIFT_PX, CameraModel

UPPER = CamerasConfig().upper


def _looking_down(x_m=0.3, y_m=-0.2, z_m=3.0, heading_rad=0.7) -> np.ndarray:
    R = rot_z(heading_rad) @ np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    return se3(R, np.array([x_m, y_m, z_m]))


def test_from_config_intrinsics():
    m = CameraModel.from_config(UPPER)
    f = 128.0 / math.tan(0.085)
    assert m.fx_px == pytest.approx(f) and m.fy_px == pytest.approx(f)
    assert (m.width_px, m.height_px) == (256, 256)
    assert (m.cx_px, m.cy_px) == (128.0 + RENDERER_PRINCIPAL_SHIFT_PX[0], 128.0 + RENDERER_PRINCIPAL_SHIFT_PX[1])
    ideal = CameraModel.from_config(CameraConfig("c", 160, 120, 1.0, 0.1, 5.0), (0.0, 0.0))
    assert (ideal.cx_px, ideal.cy_px) == (80.0, 60.0)


def test_principal_point_maps_to_the_optical_axis():
    m = CameraModel.from_config(UPPER)
    T = _looking_down()
    assert np.allclose(m.pixel_to_ray(m.cx_px, m.cy_px), [0.0, 0.0, 1.0])
    p = m.backproject_pixels(m.cx_px, m.cy_px, 3.0, T)
    assert np.allclose(p, T[:3, 3] + 3.0 * T[:3, 2])
    assert np.allclose(p, [0.3, -0.2, 0.0])


def test_pixel_right_is_optical_x():
    m = CameraModel.from_config(UPPER, (0.0, 0.0))
    ray = m.pixel_to_ray(m.cx_px + m.fx_px, m.cy_px - m.fy_px / 2)
    assert np.allclose(ray, [1.0, -0.5, 1.0])


def test_project_then_backproject_returns_the_point():
    m = CameraModel.from_config(UPPER)
    T = _looking_down(heading_rad=-2.1)
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(0.1, 0.5, 50), rng.uniform(-0.4, 0.0, 50), rng.uniform(0.0, 0.06, 50)])
    u, v = m.project(points, T)
    depth = m.depth_of(points, T)
    assert np.allclose(m.backproject_pixels(u, v, depth, T), points, atol=1e-12)


def test_backproject_image_and_points_at_height_agree():
    m = CameraModel.from_config(UPPER)
    T = _looking_down()
    floor_depth = np.full((256, 256), 3.0)  # a fronto-parallel floor 3 m below the camera
    pts = m.backproject(floor_depth, T)
    assert pts.shape == (256, 256, 3)
    assert np.allclose(pts[..., 2], 0.0)
    u, v = m.pixel_grid()
    assert np.allclose(m.points_at_height(u, v, 0.0, T), pts)
    # Neighbouring pixels are one ground-spacing apart.
    assert np.linalg.norm(pts[0, 1] - pts[0, 0]) == pytest.approx(m.ground_spacing_m(3.0))


def test_points_behind_the_camera_do_not_project():
    m = CameraModel.from_config(UPPER)
    u, v = m.project(np.array([[0.3, -0.2, 4.0]]), _looking_down())
    assert np.isnan(u[0]) and np.isnan(v[0])


def test_backproject_rejects_a_wrong_shape():
    with pytest.raises(ValueError):
        CameraModel.from_config(UPPER).backproject(np.ones((10, 10)), np.eye(4))
