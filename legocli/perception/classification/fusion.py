"""Which class probabilities a look reports: the geometric scores, the CNN's, or both fused.

``geometry`` trusts the depth image alone (:mod:`~legocli.perception.classification.geometric`),
``cnn`` the learned classifier on crops of both cameras (:mod:`~legocli.perception.classification.cnn`),
``fused`` the normalised product of the two (:func:`fuse`). Pure numpy.
"""

from __future__ import annotations

import numpy as np

MODES = ("geometry", "cnn", "fused")
"""The classifiers a run can use (``vision.classifier``)."""
GEOMETRY_FLOOR = 1e-2
"""Least geometric score a class keeps in the fusion: a chi-square far off (a geometric misfit
such as a merged or tipped brick) must not veto what the CNN sees clearly."""
CNN_FLOOR = 1e-4
"""Least CNN probability a class keeps in the fusion."""


def fuse(geometry_scores, cnn_probabilities) -> np.ndarray:
    """Fused class probabilities: the normalised product of the geometric scores and the CNN's.

    Each factor is floored (:data:`GEOMETRY_FLOOR`, :data:`CNN_FLOOR`) so that neither can veto a
    class alone; when the two disagree firmly the result is split, and its low top probability
    says so.

    Args:
        geometry_scores: (..., 11) scores of the geometric classifier (rows summing to 1).
        cnn_probabilities: (..., 11) CNN probabilities, same shape.

    Returns:
        (..., 11) probabilities, summing to 1 along the last axis.
    """
    g = np.maximum(np.asarray(geometry_scores, dtype=np.float64), GEOMETRY_FLOOR)
    c = np.maximum(np.asarray(cnn_probabilities, dtype=np.float64), CNN_FLOOR)
    product = g * c
    return product / product.sum(axis=-1, keepdims=True)


def class_probabilities(mode: str, geometry_scores: np.ndarray, cnn_probabilities: np.ndarray | None) -> np.ndarray:
    """The (n, 11) class probabilities that the classifier ``mode`` reports.

    Args:
        mode: one of :data:`MODES`.
        geometry_scores: (n, 11) scores of the geometric classifier.
        cnn_probabilities: (n, 11) CNN probabilities; only read for ``cnn`` and ``fused``.
    """
    if mode == "geometry":
        return geometry_scores
    if cnn_probabilities is None:
        raise ValueError(f"classifier {mode!r} needs the CNN's probabilities")
    return cnn_probabilities if mode == "cnn" else fuse(geometry_scores, cnn_probabilities)
