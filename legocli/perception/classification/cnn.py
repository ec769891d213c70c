"""Running the brick CNN: loading and saving weights, class probabilities of crops and detections.

Weights file (``torch.save`` of a plain dict, read back without torch by
:mod:`~legocli.perception.classification.torchfile`, which like ``torch.load(..., weights_only=True)``
runs no pickled code)::

    {"format": "legocli-brick-cnn", "version": 1,
     "crop": {width_px, height_px, pixel_m, height_unit_m, channels},   # must match crops.py
     "classes": [11 names],                                            # must match the catalogue
     "info": {...},                                                    # training record (JSON-like)
     "state_dict": {name: tensor}}

The shipped weights are package data, :data:`DEFAULT_WEIGHTS`. Inference runs in numpy
(:mod:`~legocli.perception.classification.forward`), with probabilities that are the same bit for bit
on any thread count or sweep executor and equal torch's to ~1e-6; only :func:`save_weights` (training)
imports torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from legocli.catalog import BRICKS, NUM_CLASSES
from legocli.errors import WeightsError
from legocli.perception.classification import torchfile
from legocli.perception.classification.crops import CROP_SHAPE, SIDE_CROP_SHAPE, CameraView, crop_layout, detection_box
from legocli.perception.classification.forward import ExactBrickCnn, softmax
from legocli.resources import CNN_WEIGHTS

if TYPE_CHECKING:
    from legocli.perception.classification.network import BrickCnn

DEFAULT_WEIGHTS = CNN_WEIGHTS
"""The weights shipped with legocli (package data, see :mod:`legocli.resources`)."""
FORMAT = "legocli-brick-cnn"
VERSION = 1


def save_weights(path: Path, model: BrickCnn, info: dict) -> None:
    """Write a weights file (see the module docstring).

    Args:
        path: file to write; its folder is created.
        model: the trained network.
        info: JSON-like record of how it was trained (settings, data, accuracy).
    """
    import torch

    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "version": VERSION,
        "crop": crop_layout(),
        "classes": [b.name for b in BRICKS],
        "info": info,
        "state_dict": {k: v.detach().clone() for k, v in model.state_dict().items()},
    }
    torch.save(payload, path)


def _read(path: Path) -> dict:
    if not path.is_file():
        raise WeightsError(f"classifier weights not found: {path}")
    try:
        payload = torchfile.load(path)
    except (OSError, torchfile.TorchFileError) as err:
        raise WeightsError(f"classifier weights {path} cannot be read: {type(err).__name__}: {err}") from err
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise WeightsError(f"{path} is not a legocli brick CNN weights file")
    if payload.get("version") != VERSION:
        raise WeightsError(f"{path}: weights format version {payload.get('version')}, expected {VERSION}")
    if payload.get("crop") != crop_layout() or payload.get("classes") != [b.name for b in BRICKS]:
        raise WeightsError(f"{path}: weights made for another crop layout or class list")
    return payload


class CnnClassifier:
    """The brick CNN with its weights, in eval mode.

    Args:
        network: the network with its weights (numpy).
        info: the training record stored with the weights.
        path: where the weights came from.
    """

    def __init__(self, network: ExactBrickCnn, info: dict, path: Path) -> None:
        self.network = network
        self.info = info
        self.path = path

    @classmethod
    def load(cls, path: str | Path | None = None) -> CnnClassifier:
        """Load weights (the shipped ones by default).

        Raises:
            WeightsError: the file is missing, damaged, or made for another network or crop layout.
        """
        path = Path(path) if path is not None else DEFAULT_WEIGHTS
        payload = _read(path)
        state = payload.get("state_dict")
        if not isinstance(state, dict):
            raise WeightsError(f"{path}: weights do not fit the network: no state_dict")
        try:
            network = ExactBrickCnn(state)
        except (ValueError, TypeError) as err:
            raise WeightsError(f"{path}: weights do not fit the network: {err}") from err
        return cls(network, payload.get("info", {}), path)

    def predict(self, crops: np.ndarray, side: np.ndarray | None = None) -> np.ndarray:
        """Class probabilities of stored crops.

        Args:
            crops: (n, 4, 40, 64) uint8 top crops (see :mod:`legocli.perception.classification.crops`); one crop
                (4, 40, 64) is taken as a batch of one.
            side: the matching (n, 4, 32, 32) uint8 side crops, or None when there are none
                (the network then judges from the top crops alone).

        Returns:
            (n, 11) float64 probabilities, rows summing to 1.
        """
        top = np.asarray(crops)
        if top.ndim == 3:
            top = top[None]
        side = np.zeros((top.shape[0], *SIDE_CROP_SHAPE), np.uint8) if side is None else np.asarray(side)
        if side.ndim == 3:
            side = side[None]
        if side.shape != (top.shape[0], *SIDE_CROP_SHAPE) or top.shape[1:] != CROP_SHAPE:
            raise ValueError(f"crops of shapes {top.shape} and {side.shape} do not fit the network")
        if top.shape[0] == 0:
            return np.zeros((0, NUM_CLASSES))
        return softmax(self.network.logits(top, side))

    def predict_detections(self, top_view: CameraView, detections, side_view: CameraView | None = None) -> np.ndarray:
        """Class probabilities (n, 11) of detections, from crops around their boxes.

        Args:
            top_view: the upper camera's view the detections were made in.
            detections: :class:`legocli.perception.detection.localize.Detection` objects (world xy in the
                frame of ``top_view.T_world_camera``).
            side_view: the lower camera's view from the same stop, in the same world frame, or None.
        """
        if not detections:
            return np.zeros((0, NUM_CLASSES))
        boxes = [detection_box(d) for d in detections]
        top = np.stack([top_view.top_crop(centre, yaw) for centre, yaw in boxes])
        side = None if side_view is None else np.stack([side_view.side_crop(centre) for centre, _ in boxes])
        return self.predict(top, side)
