"""How well a template, placed in the world, explains the samples of one detection.

A placement puts a :class:`~legocli.perception.fitting.templates.Template` on the floor at a world
position and yaw. Its misfit is a chi-square of

* the silhouette box (long and short side) and the top height against the measured ones, and
* the surface: every measured point's height against the template's height bounds at its xy
  (:class:`~legocli.perception.fitting.templates.HeightMap`: the lowest and highest top within 1.5 mm, so a
  point on a wall or a millimetre off fits), and every floor ray that just missed the brick
  against the template's lowest height there (it must be floor).

Points are counted with the weight of the area they sample over a correlation area, so the
surface term is a number of independent pieces of evidence, comparable between templates and with
the size terms. A Huber loss keeps a few stray points (a neighbour's, an outline pixel) from
outvoting the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from legocli.perception.fitting.templates import CELL_M, Template

SIZE_SIGMA_M = 0.005
"""Tolerance of a measured silhouette side, metres."""
HEIGHT_SIGMA_M = 0.005
"""Tolerance of the measured top height, metres."""
SURFACE_SIGMA_M = 0.004
"""Tolerance of a point's height outside the template's bounds, metres."""
CORRELATION_AREA_M2 = 0.008**2
"""Area over which neighbouring points are not independent evidence, square metres."""
HUBER_K = 2.5
"""Residuals (in sigmas) beyond which a point's loss grows linearly, not quadratically."""


@dataclass(frozen=True, eq=False)
class BrickSamples:
    """What a detection saw of one brick, for template fits.

    Attributes:
        xy_m: (N, 2) world xy of the brick's points (top and visible side faces), metres.
        height_m: (N,) their heights above the floor, metres.
        missed_xy_m: (M, 2) world xy known to lie outside the brick (floor rays that just missed
            it, where they meet the floor and the height of its nearby top), metres.
        missed_at_top: (M,) True for the points of ``missed_xy_m`` at the nearby top's height;
            the others, where the rays meet the floor, are outside only if the brick's walls
            reach the floor (not under an upside-down brick's overhanging bottom).
        spacing_m: pixel size on the brick, metres.
        floor_z_m: height of the floor in the world, metres.
        ray_origin_m: (3,) camera centre in the world, metres.
        ray_directions: (K, 3) world directions of the rays of the pixels near the blob's outline
            (a few pixels of brick and of floor), scaled so that the depth is the ray parameter.
        ray_height_m: (K,) measured height above the floor where each ray met the scene, metres.
    """

    xy_m: np.ndarray = field(repr=False)
    height_m: np.ndarray = field(repr=False)
    missed_xy_m: np.ndarray = field(repr=False)
    missed_at_top: np.ndarray = field(repr=False)
    spacing_m: float
    floor_z_m: float
    ray_origin_m: np.ndarray = field(repr=False)
    ray_directions: np.ndarray = field(repr=False)
    ray_height_m: np.ndarray = field(repr=False)

    @cached_property
    def hit_and_missed_xy_m(self) -> tuple[np.ndarray, np.ndarray]:
        """World x and y (N + M,) of ``xy_m`` then ``missed_xy_m``, for one template lookup of both."""
        both = np.concatenate([self.xy_m, self.missed_xy_m])
        return np.ascontiguousarray(both[:, 0]), np.ascontiguousarray(both[:, 1])

    @cached_property
    def hit_and_missed_xy_rows_m(self) -> np.ndarray:
        """(2, N + M) world x and y of ``xy_m`` then ``missed_xy_m`` as rows, for lookups done on both
        coordinates at once."""
        rows = np.stack(self.hit_and_missed_xy_m)
        rows.setflags(write=False)
        return rows

    @cached_property
    def _memo(self) -> dict:
        return {}

    def memoized(self, key, compute):
        """``compute()``, computed once per ``key`` for these samples, then remembered.

        The template fits of one detection are pure functions of its samples, and some are asked for
        twice: the detector's one-brick test and the classifier fit the same templates on the same
        boxes, the view comparison starts several searches from one placement. ``key`` must name
        everything else the result depends on (templates by identity, placements and boxes by value).
        """
        memo = self._memo
        if key not in memo:
            memo[key] = compute()
        return memo[key]


@dataclass(frozen=True)
class Placement:
    """A template on the floor: its frame's origin at ``centre_xy_m``, its u axis at ``yaw_rad``.

    Attributes:
        template: the class and resting orientation.
        centre_xy_m: world xy of the template frame's origin (the silhouette box centre), metres.
        yaw_rad: world direction of the template's u axis (the box's long side), radians.
    """

    template: Template
    centre_xy_m: tuple[float, float]
    yaw_rad: float

    def to_local(self, xy_m: np.ndarray) -> np.ndarray:
        """World xy (N, 2) to template-frame (u, v) (N, 2), metres."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        d = np.asarray(xy_m, dtype=np.float64) - np.asarray(self.centre_xy_m)
        return np.stack([d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c], axis=-1)

    def to_local_xy(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        """World x and y (N,) to template-frame (u, v) (N, 2), metres: :meth:`to_local` of columns."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        dx, dy = x_m - self.centre_xy_m[0], y_m - self.centre_xy_m[1]
        out = np.empty((dx.shape[0], 2))
        out[:, 0] = dx * c + dy * s
        out[:, 1] = -dx * s + dy * c
        return out

    def to_world(self, uv_m: tuple[float, float]) -> tuple[float, float]:
        """Template-frame (u, v) to world xy, metres."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return (
            float(self.centre_xy_m[0] + c * uv_m[0] - s * uv_m[1]),
            float(self.centre_xy_m[1] + s * uv_m[0] + c * uv_m[1]),
        )

    def R_world_brick(self) -> np.ndarray:
        """3x3 orientation of the brick frame in the world."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ self.template.R_frame_brick

    def brick_centre_xy_m(self) -> tuple[float, float]:
        """World xy of the centre of the brick's catalogue bounding box, metres."""
        return self.to_world(self.template.centre_uv_m)


def huber(residual: np.ndarray) -> np.ndarray:
    """Huber loss of residuals in sigmas: quadratic up to :data:`HUBER_K`, linear beyond."""
    return np.where(residual < HUBER_K, residual**2, 2.0 * HUBER_K * residual - HUBER_K**2)


def _height_bounds(placement: Placement, xy_m: np.ndarray, n_high: int) -> tuple[np.ndarray, np.ndarray]:
    """The placed template's lowest and highest plausible heights at world points (0 off its grid).

    Args:
        placement: the template on the floor.
        xy_m: (2, K) world x and y of the points as rows, metres.
        n_high: the highest heights are looked up for the first ``n_high`` points only.

    Returns:
        (K,) lowest and (n_high,) highest heights, metres.
    """
    heights = placement.template.heights
    c, s = math.cos(placement.yaw_rad), math.sin(placement.yaw_rad)
    n_u, n_v = heights.top_m.shape
    # u and v as two rows of one array, each row the same rounded operations as on its own
    # (dx * c + dy * s and -dx * s + dy * c): half the calls, in place.
    d = xy_m - np.array(placement.centre_xy_m)[:, None]
    uv = d[0] * np.array([[c], [-s]])
    uv += d[1] * np.array([[s], [c]])
    uv -= np.asarray(heights.origin_uv_m)[:, None]
    uv /= CELL_M
    np.rint(uv, out=uv)
    # Cell index + 1 (exact: whole numbers), clipped into the zero border [0, n + 1]. Any index in
    # the border reads 0, so where it clips (and NaN, which np.fmax sends to 0) does not matter.
    uv += 1.0
    np.fmax(uv, 0.0, out=uv)
    np.fmin(uv, np.array([[n_u + 1.0], [n_v + 1.0]]), out=uv)
    uv[0] *= n_v + 2
    flat = (uv[0] + uv[1]).astype(np.int64)
    low, high = heights.bordered_bounds
    return low.take(flat), high.take(flat[:n_high])


def surface_chi2(placement: Placement, samples: BrickSamples) -> float:
    """Misfit of the measured points and floor rays to a placed template's surface, dimensionless."""
    n = samples.xy_m.shape[0]
    low, high = _height_bounds(placement, samples.hit_and_missed_xy_rows_m, n)
    # The residuals of the points, then of the floor rays (their lowest height), in ``low``'s place:
    # one Huber call for both; their losses are still summed apart, as the sums' order matters.
    residual, hit = low, low[:n]
    np.subtract(hit, samples.height_m, out=hit)
    np.maximum(hit, samples.height_m - high, out=hit)
    np.maximum(hit, 0.0, out=hit)
    residual /= SURFACE_SIGMA_M
    loss_each = huber(residual)
    loss = float(loss_each[:n].sum())
    if samples.missed_xy_m.shape[0]:
        loss += float(loss_each[n:].sum())
    return loss * samples.spacing_m**2 / CORRELATION_AREA_M2


def shape_chi2(template: Template, size_long_m: float, size_short_m: float, height_m: float) -> float:
    """Misfit of a measured silhouette box and top height to a template's, dimensionless."""
    return (
        ((size_long_m - template.size_long_m) / SIZE_SIGMA_M) ** 2
        + ((size_short_m - template.size_short_m) / SIZE_SIGMA_M) ** 2
        + ((height_m - template.top_m) / HEIGHT_SIGMA_M) ** 2
    )


def placement_chi2(
    placement: Placement, size_u_m: float, size_v_m: float, height_m: float, samples: BrickSamples
) -> float:
    """Misfit of a placement: box sides and top height (:func:`shape_chi2`) plus :func:`surface_chi2`.

    Args:
        placement: the template on the floor.
        size_u_m: measured box side facing the template's u sides, metres.
        size_v_m: measured box side facing its v sides, metres.
        height_m: measured top height above the floor, metres.
        samples: the detection's points and floor rays.
    """
    return shape_chi2(placement.template, size_u_m, size_v_m, height_m) + surface_chi2(placement, samples)
