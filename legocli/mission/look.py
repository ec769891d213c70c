"""Looking at an area: render both cameras, then hand the images to the perception pipeline.

The camera pose used for rendering is the true one (that is what the simulated camera sees); the
pose used to turn pixels into world coordinates is the robot's ESTIMATE composed with the camera's
mount from the robot URDF (report ch. 5.1, homogeneous transforms), so estimation error shows up
in localization error as it would on a real robot. Detection, classification and fusion are
:func:`legocli.perception.pipeline.perceive`'s; this module turns its bricks into what the mission
uses (:class:`Seen`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from legocli.config import ROBOT_URDF, Config
from legocli.formats.urdf_frames import fixed_transform
from legocli.geometry.transforms import se3_from_se2
from legocli.perception.camera import CameraModel
from legocli.perception.pipeline import CameraImages, CameraPoses, PerceivedBrick, load_models, locate, perceive
from legocli.sim.scene import Scene


@dataclass(frozen=True)
class Seen:
    """One detected and classified brick."""

    xy_world_m: tuple[float, float]
    yaw_rad: float
    class_index: int
    confidence: float
    detection: object
    pose: str = "standing"
    grasp_yaw_rad: float = math.nan
    grasp_width_m: float = math.nan
    top_height_m: float = math.nan
    geometry_class: int = -1
    probabilities: tuple[float, ...] = ()


@dataclass
class LookResult:
    """Images and detections of one look (``lower_*`` None when the lower camera was not rendered)."""

    upper_rgb: np.ndarray
    upper_depth_m: np.ndarray
    lower_rgb: np.ndarray | None
    lower_depth_m: np.ndarray | None
    T_world_upper_est: np.ndarray
    seen: list[Seen]


class Eyes:
    """The robot's two cameras and its perception pipeline."""

    def __init__(self, cfg: Config) -> None:
        self.cfg = cfg
        self.T_base_upper = fixed_transform(ROBOT_URDF, "base_link", "upper_camera_link")
        self.T_base_lower = fixed_transform(ROBOT_URDF, "base_link", "lower_camera_link")
        self.upper_model = CameraModel.from_config(cfg.cameras.upper)
        self.lower_model = CameraModel.from_config(cfg.cameras.lower)
        # Templates and CNN weights are built once, while setting up, not at the first look in
        # the middle of the mission clock.
        self.cnn = load_models(cfg)

    def upper_depth(self, scene: Scene, est_pose: tuple[float, float, float], perturb=None):
        """The upper camera's depth image (metres) and its estimated pose (4x4), without detection.

        For comparisons of two views from one parked pose (the drop check); ``perturb`` as in :meth:`look`.
        """
        rgb, depth = scene.render_camera("upper_camera_link", self.cfg.cameras.upper)
        if perturb is not None:
            rgb, depth = perturb(rgb, depth)
        return depth, se3_from_se2(*est_pose) @ self.T_base_upper

    def lower_sightings(self, scene: Scene, est_pose: tuple[float, float, float], perturb=None):
        """Bricks the lower camera sees ahead (its wide view reaches some 1.5 m), for searching.

        Its oblique view places a brick to a few mm but measures it too little to classify it; the
        upper camera's look does that once the base stands over the place.

        Returns:
            ``(depth_m, [(x, y) world metres of each detection])``.
        """
        low = self.cfg.cameras.lower
        rgb, depth = scene.render_camera("lower_camera_link", low)
        if perturb is not None:
            rgb, depth = perturb(rgb, depth)
        T_world_lower_est = se3_from_se2(*est_pose) @ self.T_base_lower
        return depth, locate(rgb, depth, self.lower_model, T_world_lower_est, self.cfg)

    def look(self, scene: Scene, est_pose: tuple[float, float, float], perturb=None, lower: bool = True) -> LookResult:
        """Capture both cameras and detect bricks in the upper image.

        Args:
            scene: the scene with the robot.
            est_pose: the robot's estimated pose (x, y, yaw), used to place what is seen.
            perturb: optional ``(rgb, depth) -> (rgb, depth)`` applied to each image (camera faults).
            lower: also render the lower camera (for the CNN; otherwise the pipeline gets an empty
                image it does not read, the result holds None, and the run costs a tenth less).
        """
        upper_rgb, upper_depth = scene.render_camera("upper_camera_link", self.cfg.cameras.upper)
        low = self.cfg.cameras.lower
        if lower:
            lower_rgb, lower_depth = scene.render_camera("lower_camera_link", low)
        else:
            lower_rgb = np.zeros((low.height_px, low.width_px, 3), np.uint8)
            lower_depth = np.full((low.height_px, low.width_px), np.float32(low.far_m))
        if perturb is not None:
            upper_rgb, upper_depth = perturb(upper_rgb, upper_depth)
            if lower:
                lower_rgb, lower_depth = perturb(lower_rgb, lower_depth)
        T_world_base_est = se3_from_se2(*est_pose)
        T_world_upper_est = T_world_base_est @ self.T_base_upper
        images = CameraImages(upper_rgb, upper_depth, lower_rgb, lower_depth)
        poses = CameraPoses(T_world_upper_est, T_world_base_est @ self.T_base_lower)
        seen = [_seen(brick) for brick in perceive(images, poses, self.cfg, self.cnn)]
        if not lower:
            lower_rgb = lower_depth = None
        return LookResult(upper_rgb, upper_depth, lower_rgb, lower_depth, T_world_upper_est, seen)


def _finite(value: float, fallback: float) -> float:
    return value if math.isfinite(value) else fallback


def _seen(brick: PerceivedBrick) -> Seen:
    """A perceived brick as the mission uses it (centre, long axis, grasp)."""
    det, cls, probabilities = brick.detection, brick.geometry, brick.probabilities
    centre = cls.centre_xy_world_m if all(math.isfinite(v) for v in cls.centre_xy_world_m) else det.xy_world_m
    seen = Seen(
        (float(centre[0]), float(centre[1])),
        float(_finite(cls.axis_yaw_rad, det.yaw_rad)),
        int(cls.class_index),
        float(cls.confidence),
        det,
        str(cls.pose),
        float(cls.grasp_yaw_rad),
        float(cls.grasp_width_m),
        float(cls.grasp_height_m),
        int(cls.class_index),
        tuple(float(v) for v in probabilities),
    )
    return with_probabilities(seen, np.asarray(probabilities, dtype=float))


def with_probabilities(seen: Seen, probabilities: np.ndarray) -> Seen:
    """The same brick with new class probabilities; the grasp measured for the geometric class is
    kept only while that is still the chosen class (else the catalogue's grasp for the pose is used)."""
    cls = int(np.argmax(probabilities))
    same = cls == seen.geometry_class
    return replace(
        seen,
        class_index=cls,
        confidence=float(probabilities[cls]),
        probabilities=tuple(float(v) for v in probabilities),
        grasp_yaw_rad=seen.grasp_yaw_rad if same else math.nan,
        grasp_width_m=seen.grasp_width_m if same else math.nan,
        top_height_m=seen.top_height_m if same else math.nan,
    )


def in_area(xy_m: tuple[float, float], centre_xy_m: tuple[float, float], radius_m: float, margin_m: float) -> bool:
    """Whether a detected centre lies in an area of ``radius_m``, with ``margin_m`` for a brick's half-length."""
    return math.dist(xy_m, centre_xy_m) <= radius_m + margin_m
