"""Oriented rectangle fit of a brick's footprint from world points seen from above.

The points are the back-projected pixels of one brick (top surface and visible side faces) in world
xy, sampled roughly on the camera's pixel grid. Two stages:

1. :func:`fit_footprint`: ``cv2.minAreaRect`` gives a first rectangle, but its angle comes from one
   convex-hull edge of a jagged sampled outline (several degrees off for a 15-pixel side). Along
   each side the outermost point of every short bin is kept and a line is fitted through them by
   least squares; the four tilts (opposite sides parallel, neighbours perpendicular) are averaged
   with their inverse variances. The centre is the midpoint of opposite sides, so it is not pulled
   by where the pixels fall inside the brick.
2. :func:`refine_with_misses`: the rays that reached the floor next to the brick bound every side
   from outside as the brick's samples bound it from inside; the rotations and offsets consistent
   with both are the preimage of a digitised straight line, usually far narrower than the
   uncertainty of the least-squares line (about 0.03 deg against 0.1 deg median on the renders).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

_BIN_PITCHES = 1.5
"""Bin width along a side in pixel spacings: wide enough that every bin holds an outline sample."""
_CORNER_PITCHES = 2.0
"""Bins this close to a corner (in pixel spacings) are skipped: they see the neighbouring side."""
_MAX_ITERATIONS = 6


@dataclass(frozen=True)
class Footprint:
    """An oriented rectangle on the ground plane.

    Attributes:
        centre_xy_m: centre in the world, metres.
        yaw_rad: direction of the long side in the world, wrapped to [-pi/2, pi/2).
        size_short_m: length of the short side, metres.
        size_long_m: length of the long side, metres.
    """

    centre_xy_m: tuple[float, float]
    yaw_rad: float
    size_short_m: float
    size_long_m: float

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit vectors (long axis, short axis) in the world xy plane; short = long rotated +90 deg."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array([c, s]), np.array([-s, c])

    def to_local(self, xy_m: np.ndarray) -> np.ndarray:
        """World xy (N, 2) to rectangle coordinates (N, 2): (along long axis, along short axis), metres."""
        e_long, e_short = self.axes
        d = np.asarray(xy_m, dtype=np.float64) - np.asarray(self.centre_xy_m)
        return np.stack([d @ e_long, d @ e_short], axis=-1)


def wrap_half_turn(angle_rad: float) -> float:
    """Wrap an axis direction (defined modulo pi) to [-pi/2, pi/2)."""
    return (angle_rad + math.pi / 2) % math.pi - math.pi / 2


def _outline(normal: np.ndarray, along: np.ndarray, bin_m: float, margin_m: float):
    """Outermost point (largest ``normal``) of each bin along one side.

    Returns:
        ``(a, n)`` arrays: bin positions along the side and the outermost normal coordinates.
    """
    lo, hi = along.min() + margin_m, along.max() - margin_m
    if hi - lo < 2 * bin_m:
        return np.empty(0), np.empty(0)
    n_bins = int((hi - lo) // bin_m)
    idx = np.floor((along - lo) / ((hi - lo) / n_bins)).astype(np.int64)
    keep = (idx >= 0) & (idx < n_bins)
    idx, a, n = idx[keep], along[keep], normal[keep]
    order = np.lexsort((n, idx))  # by bin, then by normal: the last of each bin is its outermost point
    idx, a, n = idx[order], a[order], n[order]
    last = np.r_[np.nonzero(np.diff(idx))[0], idx.size - 1] if idx.size else np.empty(0, dtype=np.int64)
    # The along-position of the winning point, not the bin centre, so a tilted side is measured exactly.
    return a[last], n[last]


def _sides(local: np.ndarray, spacing_m: float):
    """Outline samples of the four sides: list of (sign, axis, a, n) with n the outward coordinate."""
    bin_m = _BIN_PITCHES * spacing_m
    margin_m = _CORNER_PITCHES * spacing_m
    sides = []
    for axis in (0, 1):
        other = 1 - axis
        for sign in (1.0, -1.0):
            a, n = _outline(sign * local[:, axis], local[:, other], bin_m, margin_m)
            sides.append((sign, axis, a, n))
    return sides


def _tilt_step(local: np.ndarray, spacing_m: float) -> float:
    """Rotation (rad) that best aligns the current axes with the fitted side lines."""
    num = 0.0
    den = 0.0
    for sign, axis, a, n in _sides(local, spacing_m):
        if a.size < 3:
            continue
        a_c = a - a.mean()
        sxx = float(a_c @ a_c)
        if sxx <= 0.0:
            continue
        slope = float(a_c @ (n - n.mean())) / sxx
        # A side across the long axis (axis 0) fitted as s = c + slope * t turns the rectangle by
        # -atan(slope); the opposite side flips the sign, and the long sides turn it the other way.
        tilt = -math.atan(slope) * sign if axis == 0 else math.atan(slope) * sign
        num += sxx * tilt  # inverse variance of a fitted slope is proportional to sum((a - mean)^2)
        den += sxx
    return num / den if den > 0.0 else 0.0


def _initial_angle(xy: np.ndarray) -> float:
    """Direction of one side of cv2.minAreaRect, radians (independent of OpenCV's angle convention)."""
    rect = cv2.minAreaRect(xy.astype(np.float32))
    corners = cv2.boxPoints(rect).astype(np.float64)
    edge = corners[1] - corners[0]
    return math.atan2(edge[1], edge[0])


def fit_footprint(xy_m: np.ndarray, spacing_m: float) -> Footprint:
    """Fit an oriented rectangle to points of one brick seen from above.

    Args:
        xy_m: (N, 2) world xy of the brick's points, metres (N >= 3).
        spacing_m: typical distance between neighbouring samples (the pixel size on the brick), metres.

    Returns:
        The rectangle. Sides are measured to the outermost samples plus half a sample spacing each,
        the expected gap between the last sample inside and the true edge.
    """
    xy = np.asarray(xy_m, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 3:
        raise ValueError(f"need (N >= 3, 2) points, got shape {xy.shape}")
    origin = xy.mean(axis=0)
    centred = xy - origin
    theta = _initial_angle(centred)
    for _ in range(_MAX_ITERATIONS):
        c, s = math.cos(theta), math.sin(theta)
        local = centred @ np.array([[c, -s], [s, c]])
        step = _tilt_step(local, spacing_m)
        theta += step
        if abs(step) < 1e-6:
            break
    c, s = math.cos(theta), math.sin(theta)
    local = centred @ np.array([[c, -s], [s, c]])
    bounds = {}
    for sign, axis, _a, n in _sides(local, spacing_m):
        outer = float(np.mean(n)) if n.size else float(np.max(sign * local[:, axis]))
        bounds[(axis, sign)] = sign * outer
    lo = np.array([bounds[(0, -1.0)], bounds[(1, -1.0)]])
    hi = np.array([bounds[(0, 1.0)], bounds[(1, 1.0)]])
    centre_local = (lo + hi) / 2
    sizes = hi - lo + spacing_m
    centre = origin + centre_local[0] * np.array([c, s]) + centre_local[1] * np.array([-s, c])
    if sizes[1] > sizes[0]:
        theta += math.pi / 2
        sizes = sizes[::-1]
    return Footprint(
        centre_xy_m=(float(centre[0]), float(centre[1])),
        yaw_rad=wrap_half_turn(theta),
        size_short_m=float(sizes[1]),
        size_long_m=float(sizes[0]),
    )


_SEARCH_RAD = math.radians(4.0)
"""Half-width of the yaw search around the least-squares fit (its error stays below ~2.5 deg)."""
_SEARCH_STEP_RAD = math.radians(0.02)


def _side_samples(local: np.ndarray, half: np.ndarray, axis: int, sign: float, spacing_m: float, near: bool):
    """Points of ``local`` that bear on one side: inside its span (corners excluded) and on its half."""
    other = 1 - axis
    span = np.abs(local[:, other]) < half[other] - _CORNER_PITCHES * spacing_m
    outer = sign * local[:, axis]
    keep = span & (outer > (half[axis] - 4.0 * spacing_m if near else 0.0))
    return local[keep]


def refine_with_misses(
    footprint: Footprint, inside_xy_m: np.ndarray, outside_xy_m: np.ndarray, spacing_m: float
) -> Footprint:
    """Sharpen a footprint with the rays that just missed the brick.

    Every brick sample lies inside the footprint and every ray that reached the floor next to the
    brick passes outside it (``outside_xy_m`` holds where such rays cross the floor and the height
    of the brick's nearby top edge: both points are outside). Each side therefore lies between its
    outermost inside sample and its innermost outside sample. Over a fine grid of small rotations the
    set of rotations keeping all four sides consistent is an interval (for small rotations the gap
    of each side is a concave function of the rotation); its midpoint is taken, and every side is
    put midway in its gap. With pixel-quantised samples the interval is the preimage of a digital
    straight segment: between 1/L and 1/L^2 radians for a side of L pixels, 1/L only when the side
    runs along the pixel grid. If no rotation is consistent (a stray pixel), the rotation with the
    largest worst gap is taken.

    Args:
        footprint: first fit, e.g. from :func:`fit_footprint` (yaw within a few degrees).
        inside_xy_m: (N, 2) world xy of the brick's samples, metres.
        outside_xy_m: (M, 2) world xy known to lie outside the footprint, metres.
        spacing_m: pixel size on the brick, metres.

    Returns:
        The refined footprint, or ``footprint`` unchanged when fewer than three sides have
        samples on both sides of them.
    """
    half = np.array([footprint.size_long_m, footprint.size_short_m]) / 2
    inside = footprint.to_local(inside_xy_m)
    outside = footprint.to_local(outside_xy_m)
    deltas = np.arange(-_SEARCH_RAD, _SEARCH_RAD + _SEARCH_STEP_RAD / 2, _SEARCH_STEP_RAD)
    cos_d, sin_d = np.cos(deltas)[:, None], np.sin(deltas)[:, None]
    sides = []
    for axis in (0, 1):
        for sign in (1.0, -1.0):
            pin = _side_samples(inside, half, axis, sign, spacing_m, near=True)
            pout = _side_samples(outside, half, axis, sign, spacing_m, near=False)
            if pin.shape[0] == 0 or pout.shape[0] == 0:
                continue

            def outward(p: np.ndarray, axis: int = axis, sign: float = sign) -> np.ndarray:
                # Coordinates along the axes turned by each delta: s' = s c + t s_, t' = -s s_ + t c.
                if axis == 0:
                    return sign * (p[None, :, 0] * cos_d + p[None, :, 1] * sin_d)
                return sign * (-p[None, :, 0] * sin_d + p[None, :, 1] * cos_d)

            low = outward(pin).max(axis=1)
            high = outward(pout).min(axis=1)
            sides.append((axis, sign, low, high))
    if len(sides) < 3:
        return footprint
    gap = np.min([high - low for _, _, low, high in sides], axis=0)
    feasible = gap >= 0.0
    k = int(round(np.mean(np.nonzero(feasible)[0]))) if feasible.any() else int(np.argmax(gap))
    delta = float(deltas[k])
    lo = -half.copy()
    hi = half.copy()
    for axis, sign, low, high in sides:
        edge = sign * (low[k] + high[k]) / 2
        if sign > 0:
            hi[axis] = edge
        else:
            lo[axis] = edge
    centre_local = (lo + hi) / 2
    sizes = hi - lo
    yaw = footprint.yaw_rad + delta
    c, s = math.cos(yaw), math.sin(yaw)
    centre = (
        np.asarray(footprint.centre_xy_m) + centre_local[0] * np.array([c, s]) + centre_local[1] * np.array([-s, c])
    )
    if sizes[1] > sizes[0]:
        yaw += math.pi / 2
        sizes = sizes[::-1]
    return Footprint((float(centre[0]), float(centre[1])), wrap_half_turn(yaw), float(sizes[1]), float(sizes[0]))


def bounding_box(xy_m: np.ndarray, spacing_m: float) -> Footprint:
    """Oriented bounding box of points of any outline (a lying brick's studs and slopes included).

    The box is OpenCV's minimum-area rectangle of the points; each side is put half a sample
    spacing beyond the outermost point (the expected gap to the true edge).

    Args:
        xy_m: (N, 2) world xy, metres (N >= 3).
        spacing_m: distance between neighbouring samples, metres.
    """
    xy = np.asarray(xy_m, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 3:
        raise ValueError(f"need (N >= 3, 2) points, got shape {xy.shape}")
    origin = xy.mean(axis=0)
    centred = xy - origin
    theta = _initial_angle(centred)
    c, s = math.cos(theta), math.sin(theta)
    local = centred @ np.array([[c, -s], [s, c]])
    lo, hi = local.min(axis=0), local.max(axis=0)
    centre_local = (lo + hi) / 2
    sizes = hi - lo + spacing_m
    centre = origin + centre_local[0] * np.array([c, s]) + centre_local[1] * np.array([-s, c])
    if sizes[1] > sizes[0]:
        theta += math.pi / 2
        sizes = sizes[::-1]
    return Footprint((float(centre[0]), float(centre[1])), wrap_half_turn(theta), float(sizes[1]), float(sizes[0]))


def candidate_boxes(xy_m: np.ndarray, spacing_m: float, min_edge_m: float = 0.012) -> list[Footprint]:
    """Bounding boxes of points along the minimum-area rectangle and every long edge of their hull.

    A lying brick's outline has one long straight side (its bottom face) but may be almost as wide
    as long, with studs and slopes on the other sides, so the minimum-area rectangle can be turned
    several degrees off; a box along each long hull edge gives a template fit other starts.

    Args:
        xy_m: (N, 2) world xy, metres (N >= 3).
        spacing_m: distance between neighbouring samples, metres.
        min_edge_m: hull edges shorter than this give no box, metres.

    Returns:
        The boxes (the minimum-area one first), no two within 1 deg of the same direction modulo a
        quarter turn.
    """
    xy = np.asarray(xy_m, dtype=np.float64)
    origin = xy.mean(axis=0)
    hull = cv2.convexHull((xy - origin).astype(np.float32)).reshape(-1, 2).astype(np.float64)
    edges = np.roll(hull, -1, axis=0) - hull
    angles = [_initial_angle(xy - origin)]
    angles += [math.atan2(e[1], e[0]) for e in edges if math.hypot(e[0], e[1]) >= min_edge_m]
    kept: list[float] = []
    for a in angles:
        if all(abs((a - b + math.pi / 4) % (math.pi / 2) - math.pi / 4) > math.radians(1.0) for b in kept):
            kept.append(a)
    boxes = []
    for theta in kept:
        c, s = math.cos(theta), math.sin(theta)
        local = (xy - origin) @ np.array([[c, -s], [s, c]])
        lo, hi = local.min(axis=0), local.max(axis=0)
        mid = (lo + hi) / 2
        sizes = hi - lo + spacing_m
        centre = origin + mid[0] * np.array([c, s]) + mid[1] * np.array([-s, c])
        yaw = theta + (math.pi / 2 if sizes[1] > sizes[0] else 0.0)
        boxes.append(
            Footprint((float(centre[0]), float(centre[1])), wrap_half_turn(yaw), float(min(sizes)), float(max(sizes)))
        )
    return boxes
