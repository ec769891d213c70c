"""Perception on arrays only (NumPy, OpenCV; the CNN runs in numpy, torch only trains it; no simulator).

Where to look:

* :mod:`~legocli.perception.pipeline`: :func:`perceive`, the one pipeline from a look's images to
  located and classified bricks, used by the mission and by ``legocli evaluate-classifier``.
* :mod:`~legocli.perception.detection`: finding and measuring bricks in the upper camera's top
  view (report ch. 5.1): blobs, back-projection, footprint, :func:`detect_bricks`.
* :mod:`~legocli.perception.classification`: naming a detection's class (ch. 5.2): geometry
  measured in the depth image, the CNN on camera crops, and their fusion.
* :mod:`~legocli.perception.fitting`: the shapes fitted to a brick's points, which detection
  and classification share: rectangles and the catalogue's top-view templates.
* :mod:`~legocli.perception.camera` (the pinhole model) and :mod:`~legocli.perception.dropcheck`
  (did a dropped brick land in its basket).

Layers inside: ``pipeline -> classification -> detection -> fitting``, all over ``camera``.
What a faulty camera does to the images is the simulator's (:mod:`legocli.sim.camera_noise`).
"""

from legocli.perception.camera import CameraModel
from legocli.perception.classification.geometric import Classification, classify_geometry
from legocli.perception.detection.localize import Detection, HeightProfile, detect_bricks
from legocli.perception.fitting.templates import POSES, pose_of_rotation
from legocli.perception.pipeline import CameraImages, CameraPoses, PerceivedBrick, load_models, perceive

__all__ = [
    "POSES",
    "CameraImages",
    "CameraModel",
    "CameraPoses",
    "Classification",
    "Detection",
    "HeightProfile",
    "PerceivedBrick",
    "classify_geometry",
    "detect_bricks",
    "load_models",
    "perceive",
    "pose_of_rotation",
]
