"""Perception on arrays only (NumPy + OpenCV; no simulator): bricks in the upper camera's top view.

:func:`detect_bricks` finds and measures bricks in an RGB-D image (report ch. 5.1) and
:func:`classify_geometry` names their class from the measured geometry (ch. 5.2).
"""

from legocli.perception.camera import CameraModel
from legocli.perception.classify import Classification, classify_geometry
from legocli.perception.localize import Detection, HeightProfile, detect_bricks

__all__ = [
    "CameraModel",
    "Classification",
    "Detection",
    "HeightProfile",
    "classify_geometry",
    "detect_bricks",
]
