"""The black ground drawn as a plane by ``sim.camera.render`` gives the rasteriser's images.

Both cameras of the robot, at their mounts from the URDF, over a ground like the scene's with a few
boxes on it (one sunk a little into the ground, as a resting body sinks): the colours are the same
to the bit and the depth to the rasteriser's float32 rounding.
"""

import numpy as np
import pybullet as pb
import pytest

from legocli.config import ROBOT_URDF, CamerasConfig
from legocli.formats.urdf_frames import fixed_transform
from legocli.geometry.transforms import se3_from_se2
from legocli.sim.camera import plane_depth_m, render

CAMERAS = CamerasConfig()


def _ground(client: int, rgba) -> int:
    """A ground like the scene's: a thin box whose top is the plane z = 0."""
    visual = pb.createVisualShape(
        pb.GEOM_BOX,
        halfExtents=[50, 50, 0.0005],
        visualFramePosition=[0, 0, -0.0005],
        rgbaColor=list(rgba),
        physicsClientId=client,
    )
    return pb.createMultiBody(0, -1, visual, physicsClientId=client)


@pytest.fixture
def client():
    c = pb.connect(pb.DIRECT)
    yield c
    pb.disconnect(c)


def _boxes(client: int) -> None:
    for (x, y, z), rgba in [
        ((0.9, 0.0, 0.012), (1.0, 0.8, 0.1, 1.0)),
        ((0.95, 0.06, 0.009), (0.2, 0.4, 1.0, 1.0)),  # its bottom 1 mm below the ground's top
        ((1.3, -0.2, 0.02), (0.9, 0.1, 0.1, 1.0)),
    ]:
        visual = pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=[0.03, 0.01, 0.01], rgbaColor=rgba, physicsClientId=client
        )
        pb.createMultiBody(0, -1, visual, basePosition=[x, y, z], physicsClientId=client)


@pytest.mark.parametrize("name", ["upper", "lower"])
def test_the_ground_plane_renders_as_the_rasterised_ground(client, name):
    ground = _ground(client, (0.0, 0.0, 0.0, 1.0))
    _boxes(client)
    camera = getattr(CAMERAS, name)
    T = se3_from_se2(0.0, 0.0, 0.3) @ fixed_transform(ROBOT_URDF, "base_link", f"{name}_camera_link")
    rgb_raster, depth_raster = render(client, T, camera)
    rgb, depth = render(client, T, camera, ground=ground)
    assert np.array_equal(rgb, rgb_raster)
    assert np.all(np.isfinite(depth))
    # float32 depth buffer rounding of the rasteriser: ~1e-7 of the depth at the upper camera's
    # range ratio, ~1e-5 at the lower camera's 0.05-5 m.
    tolerance = 1e-6 if name == "upper" else 5e-5
    assert np.max(np.abs(depth.astype(float) - depth_raster) / depth_raster) < tolerance
    assert (rgb.sum(axis=2) > 0).any()  # the boxes are in view
    # The ground got its colour back.
    assert pb.getVisualShapeData(ground, physicsClientId=client)[0][7] == (0.0, 0.0, 0.0, 1.0)


def test_a_ground_that_is_not_black_is_rasterised(client):
    ground = _ground(client, (0.3, 0.3, 0.3, 1.0))
    _boxes(client)
    camera = CAMERAS.upper
    T = se3_from_se2(0.0, 0.0, 0.0) @ fixed_transform(ROBOT_URDF, "base_link", "upper_camera_link")
    rgb_raster, depth_raster = render(client, T, camera)
    rgb, depth = render(client, T, camera, ground=ground)
    assert np.array_equal(rgb, rgb_raster) and np.array_equal(depth, depth_raster)


def test_plane_depth_is_nan_where_the_rays_do_not_go_down_to_the_plane():
    camera = CAMERAS.lower
    # Looking straight up from 1 m: no ray meets the floor.
    T = np.eye(4)  # the optical z axis (the view's) along the world's z: up
    T[2, 3] = 1.0
    assert np.all(np.isnan(plane_depth_m(T, camera, 0.0)))
