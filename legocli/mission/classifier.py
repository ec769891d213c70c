"""Choosing a brick's class from what the cameras saw: geometry, the CNN, or both fused.

The geometric classifier (depth only) gives per-class scores; the CNN gives probabilities from
crops of both cameras around each detection; ``fused`` multiplies them (see
``legocli.learning.infer.fuse``). When the two disagree or the fused confidence is low, the
mission takes a second look from another viewpoint and multiplies in what it sees there.
"""

from __future__ import annotations

import numpy as np

from legocli.config import Config
from legocli.perception.camera import CameraModel

MODES = ("geometry", "cnn", "fused")


class BrickClassifier:
    """Class probabilities of a look's detections, by the configured mode."""

    def __init__(self, cfg: Config) -> None:
        mode = cfg.vision.classifier
        if mode not in MODES:
            from legocli.errors import ConfigError

            raise ConfigError(f"vision.classifier must be one of {', '.join(MODES)}, got {mode!r}")
        self.mode = mode
        self.cfg = cfg
        self.cnn = None
        if mode != "geometry":
            import torch

            from legocli.learning.infer import CnnClassifier

            torch.set_num_threads(1)  # one brick at a time: threads cost more than they give
            self.cnn = CnnClassifier.load(cfg.vision.cnn_weights)
        self.upper_model = CameraModel.from_config(cfg.cameras.upper)
        self.lower_model = CameraModel.from_config(cfg.cameras.lower)

    def probabilities(self, detections, geometry_scores: np.ndarray, images) -> np.ndarray:
        """(n, 11) class probabilities of the detections.

        Args:
            detections: the look's detections.
            geometry_scores: (n, 11) scores of the geometric classifier.
            images: ``(upper_rgb, upper_depth, T_world_upper, lower_rgb, lower_depth, T_world_lower)``
                with the cameras' poses as the robot estimates them.
        """
        if self.cnn is None or not detections:
            return geometry_scores
        from legocli.learning.crop import CameraView
        from legocli.learning.infer import fuse

        up_rgb, up_depth, T_up, low_rgb, low_depth, T_low = images
        top = CameraView.from_images(up_rgb, up_depth, self.upper_model, T_up, self.cfg.vision.gray_threshold)
        side = CameraView.from_images(low_rgb, low_depth, self.lower_model, T_low, self.cfg.vision.gray_threshold)
        cnn = self.cnn.predict_detections(top, detections, side)
        return cnn if self.mode == "cnn" else fuse(geometry_scores, cnn)
