"""The perception pipeline: from one look's images to located and classified bricks.

::

    upper RGB-D + its estimated pose ──> detection.localize.detect_bricks ──> Detection per brick
        (blobs, back-projected through the camera model, footprint fit, samples)
    each Detection ──> classification.geometric.classify_geometry ──> class scores, pose, grasp
    classifier cnn or fused: upper and lower RGB-D ──> classification.cnn (crops of both cameras)
    classification.fusion.class_probabilities ──> the configured classifier's probabilities

:func:`perceive` is the one place where these steps are chained: the mission
(:class:`legocli.mission.look.Eyes`) and the classifier evaluation (:mod:`legocli.learning.evaluate`)
both call it, so the evaluation judges exactly what the robot runs. The poses given are the ones
the robot ESTIMATES for its cameras (report ch. 5.1): estimation error shows up as localization
error, as on a real robot. Arrays only, no simulator, no torch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from legocli.catalog import NUM_CLASSES
from legocli.config import Config
from legocli.errors import ConfigError
from legocli.perception.camera import CameraModel
from legocli.perception.classification.crops import CameraView
from legocli.perception.classification.fusion import MODES, class_probabilities
from legocli.perception.classification.geometric import Classification, classify_geometry
from legocli.perception.detection.localize import Detection, detect_bricks
from legocli.perception.fitting.template_cache import all_templates

if TYPE_CHECKING:
    from legocli.perception.classification.cnn import CnnClassifier


@dataclass(frozen=True)
class CameraImages:
    """What the two cameras captured at one look.

    Attributes:
        upper_rgb: (H, W, 3) uint8 image of the upper camera (looking down on the area).
        upper_depth_m: (H, W) its depth along the optical axis, metres.
        lower_rgb: (h, w, 3) uint8 image of the lower camera (on the base, looking ahead and down);
            read only by the CNN.
        lower_depth_m: (h, w) its depth, metres.
    """

    upper_rgb: np.ndarray
    upper_depth_m: np.ndarray
    lower_rgb: np.ndarray
    lower_depth_m: np.ndarray


@dataclass(frozen=True)
class CameraPoses:
    """The cameras' optical frames in the world at the look, as the robot estimates them (4x4)."""

    T_world_upper: np.ndarray
    T_world_lower: np.ndarray


@dataclass(frozen=True)
class PerceivedBrick:
    """One brick found in a look.

    Attributes:
        detection: where it is and what was measured of it (world frame of the given poses).
        geometry: the geometric classification (class scores, pose, grasp).
        cnn_probabilities: (11,) the CNN's class probabilities, or None with classifier ``geometry``.
        probabilities: (11,) the configured classifier's class probabilities.
    """

    detection: Detection
    geometry: Classification
    cnn_probabilities: np.ndarray | None
    probabilities: np.ndarray


def check_classifier(mode: str) -> None:
    """Refuse a classifier name that is not one of :data:`~legocli.perception.classification.fusion.MODES`.

    Raises:
        ConfigError: naming the modes.
    """
    if mode not in MODES:
        raise ConfigError(f"vision.classifier must be one of {', '.join(MODES)}, got {mode!r}")


def load_models(cfg: Config) -> CnnClassifier | None:
    """Build, once per process, what :func:`perceive` needs: the top-view templates and the CNN.

    The templates are read from their cache file or built here (see
    :mod:`~legocli.perception.fitting.template_cache`), which keeps that cost out of the first look.
    The CNN is loaded from ``cfg.vision.cnn_weights`` (the shipped weights when None) unless the
    classifier is ``geometry``; it runs in numpy, so no torch is imported.

    Returns:
        The CNN, or None with classifier ``geometry``.

    Raises:
        ConfigError: an unknown classifier.
        WeightsError: the weights file is missing, damaged or made for another network.
    """
    check_classifier(cfg.vision.classifier)
    all_templates()
    if cfg.vision.classifier == "geometry":
        return None
    from legocli.perception.classification.cnn import CnnClassifier

    return CnnClassifier.load(cfg.vision.cnn_weights)


def perceive(
    images: CameraImages, poses: CameraPoses, cfg: Config, cnn: CnnClassifier | None = None
) -> list[PerceivedBrick]:
    """Detect, localize and classify the bricks of one look.

    Args:
        images: both cameras' images.
        poses: both cameras' estimated poses; detections are in their world frame.
        cfg: the run's configuration (cameras, vision thresholds, ``vision.classifier``).
        cnn: the CNN (from :func:`load_models`); needed unless the classifier is ``geometry``.

    Returns:
        One :class:`PerceivedBrick` per detection, in the detector's order (top-most blob first).
    """
    mode = cfg.vision.classifier
    check_classifier(mode)
    vision = cfg.vision
    upper_model = CameraModel.from_config(cfg.cameras.upper)
    # The upper image's world points, back-projected once for the detector and the CNN's top view.
    upper_points = upper_model.backproject(np.asarray(images.upper_depth_m, dtype=np.float64), poses.T_world_upper)
    upper_points.setflags(write=False)
    detections = detect_bricks(
        images.upper_rgb, images.upper_depth_m, upper_model, poses.T_world_upper, vision, upper_points
    )
    geometry = [classify_geometry(d) for d in detections]
    scores = np.array([g.scores for g in geometry]).reshape(-1, NUM_CLASSES)
    cnn_probabilities = None
    if mode != "geometry" and detections:
        if cnn is None:
            raise ValueError(f"classifier {mode!r}: perceive needs the CNN (see load_models)")
        lower_model = CameraModel.from_config(cfg.cameras.lower)
        top = CameraView.from_images(
            images.upper_rgb,
            images.upper_depth_m,
            upper_model,
            poses.T_world_upper,
            vision.gray_threshold,
            points_world=upper_points,
        )
        side = CameraView.from_images(
            images.lower_rgb, images.lower_depth_m, lower_model, poses.T_world_lower, vision.gray_threshold
        )
        cnn_probabilities = cnn.predict_detections(top, detections, side)
    probabilities = class_probabilities(mode, scores, cnn_probabilities) if detections else scores
    return [
        PerceivedBrick(d, g, None if cnn_probabilities is None else cnn_probabilities[i], probabilities[i])
        for i, (d, g) in enumerate(zip(detections, geometry, strict=True))
    ]


def locate(rgb: np.ndarray, depth_m: np.ndarray, camera: CameraModel, T_world_camera: np.ndarray, cfg: Config):
    """Where the bricks of one RGB-D view are (world x, y, metres), without classifying them.

    For a camera whose view places bricks but measures them too little to classify them (the
    lower camera's oblique, wide view, when the mission searches for a brick).
    """
    found = detect_bricks(rgb, depth_m, camera, T_world_camera, cfg.vision)
    return [(float(d.xy_world_m[0]), float(d.xy_world_m[1])) for d in found]
