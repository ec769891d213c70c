"""Simulator side of the classifier's dataset: settle bricks, then photograph them under random light.

A scene is built with :class:`legocli.sim.scene.Scene` (the same black floor, brick URDFs and
physics settings as a mission), the bricks are dropped and settled exactly as
:func:`legocli.mission.worldgen.settle` does, and then each requested view is rendered with
PyBullet's TinyRenderer. Lighting is the one thing :func:`legocli.sim.camera.render` leaves at the
renderer's default; :func:`render_lit` exposes it (``getCameraImage``'s ``lightDirection``,
``lightColor``, ``lightDistance``, ``shadow`` and the ambient, diffuse and specular coefficients)
so the dataset can randomise it. With ``lighting=None`` it renders exactly what ``render`` does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from legocli.config import CameraConfig, Config
from legocli.sim.camera import render
from legocli.sim.scene import Scene


@dataclass(frozen=True)
class Lighting:
    """TinyRenderer lighting of one image.

    Attributes:
        direction: direction towards the light in the world (any length; PyBullet normalises it).
        colour_rgb: light colour, each channel 0-1.
        distance_m: distance of the light along ``direction`` (matters for shadows only), metres.
        ambient: ambient coefficient (0-1).
        diffuse: diffuse coefficient (0-1).
        specular: specular coefficient (0-1).
        shadow: cast shadows (costs ~50 % more render time).
    """

    direction: tuple[float, float, float]
    colour_rgb: tuple[float, float, float]
    distance_m: float
    ambient: float
    diffuse: float
    specular: float
    shadow: bool

    def as_kwargs(self) -> dict:
        """Keyword arguments of ``pybullet.getCameraImage``."""
        return {
            "lightDirection": list(self.direction),
            "lightColor": list(self.colour_rgb),
            "lightDistance": self.distance_m,
            "lightAmbientCoeff": self.ambient,
            "lightDiffuseCoeff": self.diffuse,
            "lightSpecularCoeff": self.specular,
            "shadow": int(self.shadow),
        }


def sample_lighting(rng: np.random.Generator) -> Lighting:
    """Random lighting: a light anywhere in the upper hemisphere above 20 deg, warm to cool white.

    Args:
        rng: the generator to draw from (seven draws, always the same number).
    """
    azimuth = float(rng.uniform(-math.pi, math.pi))
    elevation = float(rng.uniform(math.radians(20.0), math.radians(90.0)))
    direction = (
        math.cos(elevation) * math.cos(azimuth),
        math.cos(elevation) * math.sin(azimuth),
        math.sin(elevation),
    )
    tint = rng.uniform(0.75, 1.0, size=3)
    return Lighting(
        direction=direction,
        colour_rgb=tuple(float(v) for v in tint / tint.max()),
        distance_m=10.0,
        ambient=float(rng.uniform(0.3, 0.8)),
        diffuse=float(rng.uniform(0.3, 0.8)),
        specular=float(rng.uniform(0.0, 0.5)),
        shadow=bool(rng.random() < 0.3),
    )


def render_lit(
    client: int, T_world_camera: np.ndarray, camera: CameraConfig, lighting: Lighting | None
) -> tuple[np.ndarray, np.ndarray]:
    """Render RGB and metric depth from a camera pose under the given lighting.

    Args:
        client: PyBullet client id.
        T_world_camera: 4x4 pose of the optical frame in the world (see :mod:`legocli.sim.camera`).
        camera: image size, vertical field of view and clipping planes.
        lighting: the light, or None for the renderer's default (as in a mission).

    Returns:
        ``(rgb, depth_m)``: uint8 (H, W, 3) and float32 (H, W) depth along the optical axis, metres.
    """
    return render(client, T_world_camera, camera, lighting.as_kwargs() if lighting is not None else None)


@dataclass(frozen=True)
class Photo:
    """One rendered view of a settled scene.

    Attributes:
        rgb: (H, W, 3) uint8 image.
        depth_m: (H, W) float32 depth along the optical axis, metres.
        T_world_camera: 4x4 pose of the optical frame it was rendered from.
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    T_world_camera: np.ndarray


def settle_and_photograph(
    bricks: Sequence,
    views: Sequence[tuple[np.ndarray, CameraConfig, Lighting | None]],
    cfg: Config,
) -> tuple[list[np.ndarray], list[Photo]]:
    """Drop bricks on the black floor, let physics settle them, and render the views.

    Args:
        bricks: placements with ``brick_class``, ``position_m``, ``orientation_xyzw`` and
            ``colour_rgba`` attributes (e.g. ``formats.world.BrickPlacement``).
        views: ``(T_world_camera, camera, lighting)`` of each image to render.
        cfg: physics settings (time step, solver) and the settling time ``cfg.world.settle_time_s``.

    Returns:
        ``(T_world_brick, photos)``: the settled 4x4 pose of each brick (its URDF frame, the centre
        of the bottom face) and one :class:`Photo` per view.
    """
    steps = max(1, round(cfg.world.settle_time_s / cfg.sim.physics_dt_s))
    with Scene(cfg, bricks) as scene:
        scene.step(steps)
        poses = [scene.T_world_brick(i) for i in range(len(bricks))]
        photos = [
            Photo(*render_lit(scene.client, T_world_camera, camera, lighting), T_world_camera)
            for T_world_camera, camera, lighting in views
        ]
    return poses, photos
