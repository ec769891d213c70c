"""Blobs of a thresholded top view: one pixel mask per brick.

Report ch. 5.1: gray image, threshold at L = 50 (bricks bright, floor black), outer contours. Bricks
of one area never overlap but may nearly touch, and a tall brick seen off-axis shows a side face
that can hide a gap of a few millimetres, so two bricks can form one blob. A blob that is clearly
not one rectangle (its area fills too little of its minimum-area rectangle) is cut along straight
lines through its concave corners (see :func:`split_blob`). Bricks side by side along a whole side,
with a gap narrower than the floor strip one pixel covers (~6 mm at the edge of the view, where a
side face hides part of the gap), stay one blob; the classifier then finds no class that fits them
(``Classification.plausible``).

A brick lying on its side is not a rectangle from above (its studs stick out of one side, a slope
cuts a corner), so the caller can pass a test that recognises such a blob as one brick; a blob
that passes it is never split.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

_RECTANGULARITY_MIN = 0.85
"""Blob area / minimum-area-rectangle area below which a blob is taken for several bricks."""
_MIN_DEFECT_DEPTH_PX = 2.0
"""A concave corner must be this deep (pixels) below the convex hull to propose a cut."""
_EDGE_RUN_PX = 6
"""Contour points on each side of a concave corner used for the direction of its sides."""
_MIN_GAIN = 0.03
"""A cut must raise the rectangularity by this much to be taken."""
_MAX_SPLIT_DEPTH = 3
"""Cuts applied to one blob at most (up to 2**3 pieces; an area holds a few bricks)."""


@dataclass(frozen=True)
class Blob:
    """One connected bright region.

    Attributes:
        mask: (H, W) bool array of the blob's pixels.
        contour: OpenCV contour (N, 1, 2) int32 of (col, row) pixel indices.
    """

    mask: np.ndarray
    contour: np.ndarray

    @property
    def n_pixels(self) -> int:
        """Number of pixels in the blob."""
        return int(np.count_nonzero(self.mask))


def threshold(rgb: np.ndarray, gray_threshold: int) -> np.ndarray:
    """Pixels brighter than ``gray_threshold`` (0-255) in the gray image, as a bool (H, W) array."""
    gray = cv2.cvtColor(np.ascontiguousarray(rgb, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
    return gray > gray_threshold


def rectangularity(contour: np.ndarray) -> float:
    """Contour area divided by the area of its minimum-area rectangle (1 for a rectangle)."""
    (_, _), (w, h), _ = cv2.minAreaRect(contour)
    box = w * h
    return float(cv2.contourArea(contour)) / box if box > 0 else 0.0


def _outer_contour(mask: np.ndarray) -> np.ndarray:
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return max(contours, key=cv2.contourArea)


def _edge_direction(points: np.ndarray) -> np.ndarray | None:
    """Unit direction of a short run of contour points (principal axis), or None if degenerate."""
    centred = points - points.mean(axis=0)
    if not np.any(centred):
        return None
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    return vt[0]


def _cut_candidates(contour: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Lines (point, direction) through the blob's concave corners, in pixel (x=col, y=row) units.

    Two touching rectangles meet along a line that starts at a concave corner of the outline and
    continues one of the two sides meeting there; with two concave corners, the line through both
    is a candidate too.
    """
    pts = contour.reshape(-1, 2).astype(np.float64)
    if pts.shape[0] < 8:
        return []
    hull = cv2.convexHull(contour, returnPoints=False)
    try:
        defects = cv2.convexityDefects(contour, hull)
    except cv2.error:  # self-intersecting outlines of one-pixel-wide spurs
        return []
    if defects is None:
        return []
    deep = [int(f) for _, _, f, depth in defects.reshape(-1, 4) if depth / 256.0 >= _MIN_DEFECT_DEPTH_PX]
    lines = []
    n = pts.shape[0]
    for f in deep:
        corner = pts[f]
        for run in (range(f - _EDGE_RUN_PX, f + 1), range(f, f + _EDGE_RUN_PX + 1)):
            direction = _edge_direction(pts[[i % n for i in run]])
            if direction is not None:
                lines.append((corner, direction))
    for i, f in enumerate(deep):
        for g in deep[i + 1 :]:
            d = pts[g] - pts[f]
            if np.hypot(*d) > 1.0:
                lines.append((pts[f], d / np.hypot(*d)))
    return lines


def _cut(mask: np.ndarray, point: np.ndarray, direction: np.ndarray, min_area_px: int) -> list[np.ndarray]:
    """Split a mask by a straight line into its connected pieces; tiny pieces are dropped."""
    rows, cols = np.indices(mask.shape)
    side = (cols - point[0]) * direction[1] - (rows - point[1]) * direction[0] > 0
    parts = []
    for half in (mask & side, mask & ~side):
        n, labels, stats, _ = cv2.connectedComponentsWithStats(half.astype(np.uint8), connectivity=4)
        parts += [labels == k for k in range(1, n) if stats[k, cv2.CC_STAT_AREA] >= min_area_px]
    return parts


def _mean_rectangularity(parts: list[np.ndarray]) -> float:
    """Area-weighted rectangularity of the parts (1 when every part is a rectangle)."""
    total = sum(int(np.count_nonzero(p)) for p in parts)
    return sum(rectangularity(_outer_contour(p)) * np.count_nonzero(p) for p in parts) / total


def split_blob(mask: np.ndarray, min_area_px: int = 20, depth: int = 0) -> list[np.ndarray]:
    """Split a blob of several touching bricks into one mask per brick.

    Candidate cuts are straight lines through the outline's concave corners (see
    :func:`_cut_candidates`); the cut whose pieces are the most rectangular wins if it beats the
    blob as a whole, and pieces that are still not rectangular are split again.

    Args:
        mask: (H, W) bool mask of one connected blob.
        min_area_px: pieces smaller than this are slivers of the cut, not bricks.
        depth: recursion depth (callers leave it at 0).

    Returns:
        The masks of the parts; ``[mask]`` when no cut makes the pieces more rectangular (e.g. one
        brick of an unusual outline, or two bricks side by side along a whole side).
    """
    contour = _outer_contour(mask)
    score = rectangularity(contour)
    if score >= _RECTANGULARITY_MIN or depth >= _MAX_SPLIT_DEPTH:
        return [mask]
    best_parts, best_score = [mask], score
    for point, direction in _cut_candidates(contour):
        parts = _cut(mask, point, direction, min_area_px)
        if len(parts) < 2:
            continue
        part_score = _mean_rectangularity(parts)
        if part_score > best_score + _MIN_GAIN:
            best_parts, best_score = parts, part_score
    if len(best_parts) == 1:
        return best_parts
    out = []
    for part in best_parts:
        out += split_blob(part, min_area_px, depth + 1)
    return out


def find_blobs(bright: np.ndarray, min_area_px: int, is_one_brick: Callable[[Blob], bool] | None = None) -> list[Blob]:
    """Blobs of a bright-pixel mask, splitting those that look like several bricks.

    Args:
        bright: (H, W) bool mask of bright pixels.
        min_area_px: blobs smaller than this (pixels) are ignored as noise.
        is_one_brick: asked about every blob that is not a rectangle before it is split; True
            keeps it whole (e.g. it fits a lying brick).

    Returns:
        Blobs sorted by the row, then column, of their first pixel (deterministic order).
    """
    mask_u8 = bright.astype(np.uint8)
    contours, _ = cv2.findContours(mask_u8, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    blobs = []
    for contour in contours:
        if cv2.contourArea(contour) < min_area_px:
            continue
        filled = np.zeros_like(mask_u8)
        cv2.drawContours(filled, [contour], -1, 1, thickness=cv2.FILLED)
        mask = (filled > 0) & bright
        whole = Blob(mask, contour)
        if rectangularity(contour) >= _RECTANGULARITY_MIN or (is_one_brick is not None and is_one_brick(whole)):
            blobs.append(whole)
            continue
        for part in split_blob(mask, min_area_px):
            if np.count_nonzero(part) >= min_area_px:
                blobs.append(Blob(part, _outer_contour(part)))

    def first_pixel(blob: Blob) -> tuple[int, int]:
        rows, cols = np.nonzero(blob.mask)
        return int(rows[0]), int(cols[0])

    return sorted(blobs, key=first_pixel)
