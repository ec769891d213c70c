"""Accuracy per class and confusion matrices, as arrays, JSON and a PNG drawn with OpenCV."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from legocli.catalog import BRICKS, NUM_CLASSES

CELL_PX = 44
"""Side of one confusion-matrix cell in the PNG, pixels."""
LABEL_PX = 190
"""Width of the row labels (and height of the column labels) in the PNG, pixels."""


def confusion_matrix(true_labels: np.ndarray, predicted: np.ndarray, n: int = NUM_CLASSES) -> np.ndarray:
    """Counts (n, n): row = true class, column = predicted class."""
    m = np.zeros((n, n), np.int64)
    np.add.at(m, (np.asarray(true_labels, np.int64), np.asarray(predicted, np.int64)), 1)
    return m


def per_class_accuracy(confusion: np.ndarray) -> np.ndarray:
    """Share of each true class predicted right (NaN for a class with no samples)."""
    totals = confusion.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(totals > 0, np.diag(confusion) / np.maximum(totals, 1), np.nan)


def accuracy(confusion: np.ndarray) -> float:
    """Overall share predicted right (NaN when empty)."""
    total = confusion.sum()
    return float(np.trace(confusion) / total) if total else float("nan")


def confusion_report(confusion: np.ndarray) -> dict:
    """JSON-ready summary: classes, counts, per-class and overall accuracy (null for no samples)."""
    per_class = per_class_accuracy(confusion)
    return {
        "classes": [b.name for b in BRICKS],
        "confusion": confusion.astype(int).tolist(),
        "samples": confusion.sum(axis=1).astype(int).tolist(),
        "per_class_accuracy": [None if np.isnan(a) else float(a) for a in per_class],
        "accuracy": None if confusion.sum() == 0 else accuracy(confusion),
    }


def confusion_image(confusion: np.ndarray, title: str) -> np.ndarray:
    """A BGR picture of a confusion matrix: cells shaded by the share of their row, counts written in.

    Args:
        confusion: (11, 11) counts, row = true class.
        title: drawn above the matrix.
    """
    n = confusion.shape[0]
    top = LABEL_PX + 30
    img = np.full((top + n * CELL_PX + 10, LABEL_PX + n * CELL_PX + 10, 3), 255, np.uint8)
    font = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(img, f"{title} (rows: true, columns: predicted)", (10, 22), font, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    rows = np.maximum(confusion.sum(axis=1, keepdims=True), 1)
    share = confusion / rows
    names = [b.name for b in BRICKS][:n]
    for i in range(n):
        y = top + i * CELL_PX
        cv2.putText(img, names[i], (6, y + CELL_PX // 2 + 5), font, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
        for j in range(n):
            x = LABEL_PX + j * CELL_PX
            level = int(255 * (1.0 - share[i, j]))
            colour = (255, level, level) if i == j else (level, level, 255)
            cv2.rectangle(img, (x, y), (x + CELL_PX - 1, y + CELL_PX - 1), colour, cv2.FILLED)
            cv2.rectangle(img, (x, y), (x + CELL_PX - 1, y + CELL_PX - 1), (200, 200, 200), 1)
            if confusion[i, j]:
                text = str(int(confusion[i, j]))
                ink = (255, 255, 255) if share[i, j] > 0.6 else (0, 0, 0)
                cv2.putText(img, text, (x + 6, y + CELL_PX // 2 + 5), font, 0.42, ink, 1, cv2.LINE_AA)
    # Column labels, written sideways: draw them horizontally, then turn the strip.
    strip = np.full((CELL_PX * n, LABEL_PX, 3), 255, np.uint8)
    for j in range(n):
        cv2.putText(strip, names[j], (6, j * CELL_PX + CELL_PX // 2 + 5), font, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
    img[30 : 30 + LABEL_PX, LABEL_PX : LABEL_PX + n * CELL_PX] = cv2.rotate(strip, cv2.ROTATE_90_COUNTERCLOCKWISE)
    return img


def write_confusion_png(path: Path, confusion: np.ndarray, title: str) -> None:
    """Save :func:`confusion_image` as a PNG."""
    if not cv2.imwrite(str(path), confusion_image(confusion, title)):
        raise OSError(f"cannot write {path}")
