"""Perception on arrays only (NumPy + OpenCV; no simulator): bricks in the upper camera's top view.

:func:`detect_bricks` finds and measures bricks in an RGB-D image (report ch. 5.1) and
:func:`classify_geometry` names their class, their pose (standing, lying, upside down) and what a
grasp needs from the measured geometry (ch. 5.2, assignment 3).
"""

from legocli.perception.camera import CameraModel
from legocli.perception.classify import Classification, classify_geometry
from legocli.perception.localize import Detection, HeightProfile, detect_bricks
from legocli.perception.templates import POSES, pose_of_rotation

__all__ = [
    "POSES",
    "CameraModel",
    "Classification",
    "Detection",
    "HeightProfile",
    "classify_geometry",
    "detect_bricks",
    "pose_of_rotation",
]
