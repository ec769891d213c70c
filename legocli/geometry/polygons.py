"""Convex planar polygons: rotated rectangles, convex hulls, overlap and gap between footprints.

Polygons are numpy arrays of shape (n, 2), vertices in counter-clockwise order, metres. The
overlap test is the separating axis theorem (Gottschalk, Lin and Manocha, "OBBTree", SIGGRAPH
1996): two convex polygons are disjoint iff some edge normal of one of them separates their
projections. The gap between two disjoint convex polygons is attained between a vertex of one and
an edge of the other, so the minimum over those pairs is exact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def rectangle(centre_xy: Sequence[float], size_x_m: float, size_y_m: float, yaw_rad: float) -> np.ndarray:
    """Corners (4, 2), counter-clockwise, of a rectangle of the given sides rotated by ``yaw_rad``."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    hx, hy = size_x_m / 2.0, size_y_m / 2.0
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.asarray(centre_xy, dtype=float)[:2]


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """Convex hull (m, 2) of points (n, 2), counter-clockwise, without collinear vertices.

    Andrew's monotone chain (A. M. Andrew, Information Processing Letters 9, 1979).
    """
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points_xy, dtype=float)[:, :2]})
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def _axes(poly: np.ndarray) -> np.ndarray:
    edges = np.roll(poly, -1, axis=0) - poly
    return np.stack([-edges[:, 1], edges[:, 0]], axis=1)


def polygons_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """True when two convex polygons share interior or boundary points (separating axis test)."""
    for axis in np.vstack([_axes(a), _axes(b)]):
        pa, pb = a @ axis, b @ axis
        if pa.max() < pb.min() or pb.max() < pa.min():
            return False
    return True


def _point_segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (n, m) from each point to each segment a[j]-b[j]."""
    ab = b - a
    length_sq = np.maximum((ab * ab).sum(axis=1), 1e-30)
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip((ap * ab[None]).sum(axis=2) / length_sq[None], 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2)


def polygon_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance between two convex polygons, metres; 0 when they overlap."""
    if polygons_overlap(a, b):
        return 0.0
    d_ab = _point_segment_distances(a, b, np.roll(b, -1, axis=0)).min()
    d_ba = _point_segment_distances(b, a, np.roll(a, -1, axis=0)).min()
    return float(min(d_ab, d_ba))


def polygon_inside_circle(poly: np.ndarray, centre_xy: Sequence[float], radius_m: float) -> bool:
    """True when every vertex, hence (a disc being convex) the whole polygon, is in the closed disc."""
    d = np.linalg.norm(np.asarray(poly, dtype=float) - np.asarray(centre_xy, dtype=float)[:2], axis=1)
    return bool(np.all(d <= radius_m))
