"""Localization of bricks in a top view from the upper depth camera (report ch. 5.1).

Pipeline: gray image, threshold (united with the pixels the depth puts above the floor, so a face
too dark for the threshold still belongs to its brick), outer contours
(:mod:`legocli.perception.detection.segment`); then, unlike the report's pixel centroid with hand-tuned scale
factors, every blob is measured in 3-D: its pixels are back-projected with their depth, points on
the floor are dropped, and the footprint rectangle is fitted to the world xy of the rest
(:mod:`legocli.perception.fitting.footprint`), then sharpened with the floor rays that just missed the
brick. A brick off the optical axis shows one side face; its points lie on the footprint's side, so
the centre is not biased. Heights are measured above the floor, whose height is estimated from the
dark pixels (median), so the floor need not be exactly at z = 0.

The profiles along the long and short axes of the footprint (low and high percentile of the height
in short bins, from interior points only) describe a standing brick's top: the body (low
percentile: between studs, on slopes) and the studs (high percentile). For bricks in any pose the
detection also carries its samples (the points, the floor rays around the blob, the rays near its
outline) for the template fits of :mod:`legocli.perception.classification.geometric`.

A brick lying on its side is not a rectangle from above; before a non-rectangular blob is split as
several touching bricks, it is checked against the lying and tipped templates, and kept whole if
one of them explains it (:func:`legocli.perception.fitting.hypotheses.fits_a_free_form_template`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from legocli.config import VisionConfig
from legocli.perception.camera import CameraModel
from legocli.perception.detection.segment import Blob, find_blobs, threshold
from legocli.perception.fitting.footprint import Footprint, bounding_box, fit_footprint, refine_with_misses
from legocli.perception.fitting.hypotheses import fits_a_free_form_template
from legocli.perception.fitting.match import BrickSamples

PROFILE_BIN_M = 0.004
"""Width of one profile bin along an axis, metres (two pixels at 3 m)."""
PROFILE_INSET_M = 0.003
"""Points this close to the side walls are left out of the profiles (side faces, outline pixels)."""
LOW_PERCENTILE = 10.0
"""Percentile of a bin's heights taken for the body top: below the studs (up to ~75 % of a bin)."""
HIGH_PERCENTILE = 90.0
"""Percentile of a bin's heights taken for the top of what stands on the body (studs)."""
MAX_BRICK_HEIGHT_M = 0.1
"""Bright pixels higher than this above the floor are not bricks (the tallest is 0.057 m)."""
MIN_BRICK_POINTS = 12
"""A blob with fewer points above the floor than this is not reported."""
RAY_WINDOW_PX = 3
"""Pixels on either side of a blob's outline kept for ray-cast comparisons (walls seen off-axis are ~1-2 px)."""


@dataclass(frozen=True)
class HeightProfile:
    """Heights above the floor along one axis of a footprint.

    Attributes:
        positions_m: bin centres along the axis from the footprint centre, metres (ascending).
        low_m: low percentile height of each bin, metres (the body's top surface).
        high_m: high percentile height of each bin, metres (stud tops where studs are).
        counts: number of points in each bin.
    """

    positions_m: tuple[float, ...]
    low_m: tuple[float, ...]
    high_m: tuple[float, ...]
    counts: tuple[int, ...]

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(positions_m, low_m, high_m, counts)`` as numpy arrays."""
        return (
            np.asarray(self.positions_m),
            np.asarray(self.low_m),
            np.asarray(self.high_m),
            np.asarray(self.counts),
        )


@dataclass(frozen=True)
class Detection:
    """One brick found in a top view.

    Attributes:
        xy_world_m: centre of the footprint in the world, metres (the rectangle fit of the blob: a
            standing brick's centre; for any pose use ``Classification.centre_xy_world_m``).
        yaw_rad: direction of the footprint's long side in the world, in [-pi/2, pi/2); arbitrary
            between the two sides of a square footprint.
        size_short_m: short side of the footprint, metres.
        size_long_m: long side of the footprint, metres.
        height_m: top of the brick above the floor, metres.
        profile: heights along the long axis (direction ``yaw_rad``), positions from the centre.
        cross_profile: heights along the short axis (direction ``yaw_rad + pi/2``).
        pixel_centroid: centroid (u, v) of the blob's contour, image coordinates in pixels (report ch. 5.1).
        n_pixels: pixels of the blob.
        polygon_vertices: vertices of the contour's polygon approximation (4 for a standing brick).
        floor_z_m: floor height used for the heights, metres in the world.
        touches_border: the blob reaches the image border, so the brick may be cut off.
        silhouette: oriented bounding box of everything seen of the brick (for a lying brick,
            studs and slopes included; for a standing one, about the footprint), or None for a
            detection made by hand.
        samples: the brick's points and the floor rays around it, for template fits in
            :mod:`legocli.perception.classification.geometric`; None for a detection made by hand.
    """

    xy_world_m: tuple[float, float]
    yaw_rad: float
    size_short_m: float
    size_long_m: float
    height_m: float
    profile: HeightProfile
    cross_profile: HeightProfile
    pixel_centroid: tuple[float, float]
    n_pixels: int
    polygon_vertices: int
    floor_z_m: float
    touches_border: bool
    silhouette: Footprint | None = None
    samples: BrickSamples | None = field(default=None, compare=False, repr=False)


def estimate_floor_z(points_world: np.ndarray, floor_mask: np.ndarray, default_z_m: float = 0.0) -> float:
    """Height of the floor: median world z of the floor pixels, metres (``default_z_m`` if none)."""
    z = points_world[..., 2][floor_mask]
    z = z[np.isfinite(z)]
    return float(np.median(z)) if z.size else default_z_m


def _percentiles(values: np.ndarray, q: tuple[float, ...]) -> tuple[float, ...]:
    """``np.percentile(values, q)`` of a small 1-D array, to the bit, without its set-up (4 us, not 80).

    The same computation as numpy's default (linear) method: the virtual index ``(n - 1) * q / 100``
    between two sorted values, their interpolation from the nearer one, and NaN if any value is NaN.
    """
    ordered = np.sort(values)
    n = ordered.shape[0]
    if np.isnan(ordered[-1]):  # NaN sorts last
        return tuple(math.nan for _ in q)
    out = []
    for percent in q:
        virtual = (n - 1) * (percent / 100)
        i = math.floor(virtual)
        gamma = virtual - i
        below, above = float(ordered[i]), float(ordered[min(i + 1, n - 1)])
        step = above - below
        out.append(above - step * (1 - gamma) if gamma >= 0.5 else below + step * gamma)
    return tuple(out)


def _profile(along: np.ndarray, height: np.ndarray, half_length_m: float) -> HeightProfile:
    """Low/high percentile heights in bins of :data:`PROFILE_BIN_M` centred on the footprint centre."""
    n_half = max(1, int(round(half_length_m / PROFILE_BIN_M)))
    edges = (np.arange(-n_half, n_half + 1)) * PROFILE_BIN_M
    idx = np.searchsorted(edges, along, side="right") - 1
    positions, lows, highs, counts = [], [], [], []
    for k in range(edges.size - 1):
        h = height[idx == k]
        if h.size == 0:
            continue
        positions.append(float((edges[k] + edges[k + 1]) / 2))
        low, high = _percentiles(h, (LOW_PERCENTILE, HIGH_PERCENTILE))
        lows.append(low)
        highs.append(high)
        counts.append(int(h.size))
    return HeightProfile(tuple(positions), tuple(lows), tuple(highs), tuple(counts))


def _missed_floor_points(
    blob: Blob,
    floor: np.ndarray,
    height_m: np.ndarray,
    camera_model: CameraModel,
    T_world_camera: np.ndarray,
    floor_z_m: float,
) -> np.ndarray:
    """World xy known to lie outside a brick: the rays of floor pixels touching the blob.

    Such a ray passed the brick without hitting it, so it is outside the footprint both where it
    meets the floor and at the height of the brick's top next to it (the top edge it just missed
    when the wall faces away from the camera): as long as that height is not above the wall, both
    points are outside.

    Returns:
        ``(xy, at_top)``: (M, 2) world xy, metres, and (M,) True for the points at the height of the
        nearby top (the others are where the rays meet the floor).
    """
    kernel = np.ones((3, 3), np.uint8)
    # The filled outline, not the mask: a floor pixel seen through a crack of the mesh inside the
    # brick must not count as a ray that missed it.
    filled = np.zeros(blob.mask.shape, np.uint8)
    cv2.drawContours(filled, [blob.contour], -1, 1, thickness=cv2.FILLED)
    filled |= blob.mask.astype(np.uint8)
    ring = (cv2.dilate(filled, kernel) > 0) & (filled == 0) & floor
    if not ring.any():
        return np.empty((0, 2)), np.empty(0, dtype=bool)
    # The lowest neighbouring top, not the highest: on a slope the wall next to a pixel may be
    # lower than its neighbours, and a height too low only weakens the constraint.
    blob_height = np.where(blob.mask & np.isfinite(height_m), height_m, np.inf).astype(np.float32)
    nearby_top_m = cv2.erode(blob_height, kernel, borderValue=np.inf)
    nearby_top_m = np.where(np.isfinite(nearby_top_m), np.maximum(nearby_top_m, 0.0), 0.0)
    rows, cols = np.nonzero(ring)
    u, v = cols + 0.5, rows + 0.5
    at_floor = camera_model.points_at_height(u, v, np.full(u.shape, floor_z_m), T_world_camera)
    at_top = camera_model.points_at_height(u, v, floor_z_m + nearby_top_m[rows, cols], T_world_camera)
    xy = np.concatenate([at_floor[:, :2], at_top[:, :2]])
    at_top_mask = np.r_[np.zeros(len(at_floor), dtype=bool), np.ones(len(at_top), dtype=bool)]
    finite = np.all(np.isfinite(xy), axis=1)
    return xy[finite], at_top_mask[finite]


def _pixel_centroid(contour: np.ndarray) -> tuple[float, float]:
    m = cv2.moments(contour)
    if m["m00"] <= 0:
        pts = contour.reshape(-1, 2).astype(np.float64)
        cx, cy = pts.mean(axis=0)
    else:
        cx, cy = m["m10"] / m["m00"], m["m01"] / m["m00"]
    # Contour points are pixel indices; a pixel's centre is at +0.5 in image coordinates.
    return float(cx + 0.5), float(cy + 0.5)


def _samples(
    blob: Blob,
    floor: np.ndarray,
    points_world: np.ndarray,
    height_m: np.ndarray,
    depth_m: np.ndarray,
    camera_model: CameraModel,
    T_world_camera: np.ndarray,
    vision_cfg: VisionConfig,
    floor_z_m: float,
) -> BrickSamples | None:
    """The blob's points above the floor and the floor rays around it; None if too few points."""
    keep = blob.mask & (height_m > vision_cfg.min_height_above_ground_m) & np.isfinite(height_m)
    if np.count_nonzero(keep) < MIN_BRICK_POINTS:
        return None
    spacing_m = camera_model.ground_spacing_m(float(np.median(depth_m[keep])))
    missed_xy, missed_at_top = _missed_floor_points(blob, floor, height_m, camera_model, T_world_camera, floor_z_m)
    size = 2 * RAY_WINDOW_PX + 1
    square = np.ones((size, size), np.uint8)
    mask_u8 = blob.mask.astype(np.uint8)
    window = (cv2.dilate(mask_u8, square) > 0) & ~(cv2.erode(mask_u8, square) > 0)
    window &= (blob.mask | floor) & np.isfinite(height_m)
    rows, cols = np.nonzero(window)
    rays = camera_model.pixel_to_ray(cols + 0.5, rows + 0.5) @ T_world_camera[:3, :3].T
    return BrickSamples(
        xy_m=points_world[keep][:, :2],
        height_m=height_m[keep],
        missed_xy_m=missed_xy,
        missed_at_top=missed_at_top,
        spacing_m=spacing_m,
        floor_z_m=floor_z_m,
        ray_origin_m=np.array(T_world_camera[:3, 3], dtype=np.float64),
        ray_directions=rays,
        ray_height_m=np.where(blob.mask[rows, cols], height_m[rows, cols], 0.0),
    )


def _measure(blob: Blob, samples: BrickSamples, floor_z_m: float) -> Detection:
    xy, h, spacing_m = samples.xy_m, samples.height_m, samples.spacing_m
    footprint: Footprint = fit_footprint(xy, spacing_m)
    if samples.missed_xy_m.shape[0] > 0:
        footprint = refine_with_misses(footprint, xy, samples.missed_xy_m, spacing_m)
    local = footprint.to_local(xy)
    half_long, half_short = footprint.size_long_m / 2, footprint.size_short_m / 2
    inner_long = np.abs(local[:, 1]) < max(half_short - PROFILE_INSET_M, spacing_m)
    inner_short = np.abs(local[:, 0]) < max(half_long - PROFILE_INSET_M, spacing_m)
    perimeter = cv2.arcLength(blob.contour, True)
    polygon = cv2.approxPolyDP(blob.contour, 0.04 * perimeter, True)
    return Detection(
        xy_world_m=footprint.centre_xy_m,
        yaw_rad=footprint.yaw_rad,
        size_short_m=footprint.size_short_m,
        size_long_m=footprint.size_long_m,
        height_m=float(np.percentile(h, 99.0)),
        profile=_profile(local[inner_long, 0], h[inner_long], half_long),
        cross_profile=_profile(local[inner_short, 1], h[inner_short], half_short),
        pixel_centroid=_pixel_centroid(blob.contour),
        n_pixels=blob.n_pixels,
        polygon_vertices=int(len(polygon)),
        floor_z_m=floor_z_m,
        touches_border=bool(
            blob.mask[0].any() or blob.mask[-1].any() or blob.mask[:, 0].any() or blob.mask[:, -1].any()
        ),
        silhouette=bounding_box(xy, spacing_m),
        samples=samples,
    )


def detect_bricks(
    rgb: np.ndarray,
    depth_m: np.ndarray,
    camera_model: CameraModel,
    T_world_camera: np.ndarray,
    vision_cfg: VisionConfig,
    points_world: np.ndarray | None = None,
) -> list[Detection]:
    """Find and measure the bricks in one RGB-D top view.

    Args:
        rgb: (H, W, 3) uint8 colour image.
        depth_m: (H, W) depth along the optical axis, metres.
        camera_model: the camera's intrinsics.
        T_world_camera: 4x4 pose of the camera's optical frame in the world.
        vision_cfg: gray threshold, minimum blob area and minimum height above the floor.
        points_world: ``camera_model.backproject(depth_m, T_world_camera)`` if the caller has
            it already (it is made here otherwise).

    Returns:
        One :class:`Detection` per brick, in a deterministic order (top-most blob first).
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    points = camera_model.backproject(depth, T_world_camera) if points_world is None else points_world
    bright = threshold(rgb, vision_cfg.gray_threshold)
    floor_z = estimate_floor_z(points, ~bright & np.isfinite(depth))
    height = points[..., 2] - floor_z
    raised = np.isfinite(height) & (height > vision_cfg.min_height_above_ground_m)
    floor = np.isfinite(height) & ~raised & ~bright
    # Depth also marks a brick face too dark for the threshold; anything far above the tallest
    # brick (the arm reaching into the view) is not a brick.
    candidate = (bright | raised) & ~(height > MAX_BRICK_HEIGHT_M)

    # A blob kept whole after the one-brick test is measured with the samples made for that test
    # (the same object: the template fits it memoizes are then reused by its classification).
    made: dict[int, tuple[Blob, BrickSamples | None]] = {}

    def samples_of(blob: Blob) -> BrickSamples | None:
        if id(blob) not in made:
            samples = _samples(blob, floor, points, height, depth, camera_model, T_world_camera, vision_cfg, floor_z)
            made[id(blob)] = (blob, samples)  # the blob is kept too, so its id is not reused
        return made[id(blob)][1]

    def is_one_brick(blob: Blob) -> bool:
        samples = samples_of(blob)
        return samples is not None and fits_a_free_form_template(samples)

    detections = []
    for blob in find_blobs(candidate, vision_cfg.min_blob_area_px, is_one_brick):
        samples = samples_of(blob)
        if samples is not None:
            detections.append(_measure(blob, samples, floor_z))
    return detections
