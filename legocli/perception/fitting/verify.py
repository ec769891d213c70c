"""Ray-cast views of placed templates, compared pixel by pixel with the measured depth.

The template fit (:mod:`legocli.perception.fitting.match`) reads every point's height straight below it,
which cannot tell apart two bricks whose tops are the same: an upside-down X1_Y2_Z2 and an
upside-down X1_Y2_Z2_TWINFILLET both show a flat 31 x 63 mm bottom at 57 mm. Seen off the optical
axis they differ in the walls: the X1_Y2_Z2's end walls run 38 mm down to its studs, while the twin
fillet has an 8 mm lip and then its coves recede under the bottom, so rays that would hit the
X1_Y2_Z2's end wall pass under the twin's bottom and reach the floor. Casting the camera's rays at
the brick's exact mesh (the one the simulator renders) in each placement predicts those pixels.

A wall seen off-axis is one or two pixels wide, so the comparison needs each candidate placed to a
fraction of a pixel: before comparing, every candidate's placement is refined by a pattern search
on its own view misfit (the footprint fit alone is off by up to ~0.7 mm for an upside-down brick,
whose overhanging bottom lets floor rays pass under its edge; a 0.2 mm shift already flips a
dozen edge pixels, so the search goes down to 15 micrometres). Only rays within a few pixels of the
blob's outline are cast: where two templates tie, their tops agree, and the evidence is at the edges.

Rays are intersected with every camera-facing triangle (Moeller and Trumbore, "Fast, minimum
storage ray/triangle intersection", 1997).
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache, lru_cache

import numpy as np

from legocli.perception.fitting.match import CORRELATION_AREA_M2, SURFACE_SIGMA_M, BrickSamples, Placement, huber

TIE_CHI2 = 4.0
"""Classes whose template misfits are within this of the best are compared by their ray-cast views."""
SEARCH_START_M = 0.0003
"""First step of the placement search along u and v, metres (and its angle over the box's half length)."""
SEARCH_END_M = 0.000015
"""The search stops when its step is below this, metres."""
BOX_MARGIN_M = 0.001
"""Rays that pass farther than this from a placed mesh's bounding box are not intersected with its
triangles, metres: far more than the rounding of the intersection test, so they would miss anyway."""


def _world_triangles(placement: Placement, floor_z_m: float) -> np.ndarray:
    """(M, 3, 3) triangles of the placed brick's visual mesh in the world, metres."""
    return _turned_triangles(placement.template, placement.yaw_rad) + np.array([*placement.centre_xy_m, floor_z_m])


@lru_cache(maxsize=16)
def _turned_triangles(template, yaw_rad: float) -> np.ndarray:
    """(M, 3, 3) triangles of a template's mesh turned by ``yaw_rad`` about z: the view search moves
    a placement along u and v more often than it turns it, so the same turn recurs (5 casts in 6)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    turned = template.triangles_m @ R.T
    turned.setflags(write=False)
    return turned


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (M, 3) arrays: :func:`numpy.cross`'s operations, in its order and output
    layout (so the products below see the same operands), without its generic set-up (~30 us a call)."""
    out = np.empty((a.shape[0], 3))
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    np.multiply(a1, b2, out=out[:, 0])
    out[:, 0] -= a2 * b1
    np.multiply(a2, b0, out=out[:, 1])
    out[:, 1] -= a0 * b2
    np.multiply(a0, b1, out=out[:, 2])
    out[:, 2] -= a1 * b0
    return out


@cache
def _mesh_box(template) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest corner of a template's mesh in the template frame, widened by :data:`BOX_MARGIN_M`."""
    vertices = template.triangles_m.reshape(-1, 3)
    return vertices.min(axis=0) - BOX_MARGIN_M, vertices.max(axis=0) + BOX_MARGIN_M


def _rays_near(placement: Placement, samples: BrickSamples) -> np.ndarray:
    """Indices of the samples' rays that pass through the placed mesh's widened box (the others
    cannot meet the brick): a slab test in the template frame, keeping a ray where it is undecided."""
    lo, hi = _mesh_box(placement.template)
    c, s = math.cos(placement.yaw_rad), math.sin(placement.yaw_rad)
    # World to template frame; its rounding does not matter, the box is widened by far more.
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    origin = (samples.ray_origin_m - np.array([*placement.centre_xy_m, samples.floor_z_m])) @ R
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = np.divide(1.0, R.T @ _ray_rows(samples))
        to_lo = (lo - origin)[:, None] * inverse
        to_hi = (hi - origin)[:, None] * inverse
    # Where a ray enters and leaves each slab (rows x, y, z); NaN (a ray along a slab's face)
    # constrains nothing.
    first, last = np.minimum(to_lo, to_hi), np.maximum(to_lo, to_hi)
    enter = np.fmax(np.fmax(first[0], first[1]), first[2])
    leave = np.fmin(np.fmin(last[0], last[1]), last[2])
    np.maximum(enter, 0.0, out=enter)
    return np.flatnonzero(~(leave < enter))


def _ray_rows(samples: BrickSamples) -> np.ndarray:
    """(3, K) the samples' ray directions as rows x, y, z: the slab test's operations run along rows."""
    return samples.memoized("ray_rows", lambda: np.ascontiguousarray(samples.ray_directions.T))


def cast_heights(placement: Placement, samples: BrickSamples) -> np.ndarray:
    """Height above the floor where each of the samples' rays first meets the placed brick (0: floor).

    Args:
        placement: the template on the floor.
        samples: the detection's rays (``ray_origin_m``, ``ray_directions``) and floor height.

    Returns:
        (K,) heights, metres.
    """
    tri = _world_triangles(placement, samples.floor_z_m)
    origin = samples.ray_origin_m
    rays = samples.ray_directions
    e1 = tri[:, 1] - tri[:, 0]
    e2 = tri[:, 2] - tri[:, 0]
    normal = _cross(e1, e2)
    # Only faces turned towards the camera can be the first hit on a closed mesh.
    facing = normal @ rays.mean(axis=0) < 0.0
    e1, e2, normal = e1[facing], e2[facing], normal[facing]
    tvec = origin - tri[facing, 0]
    # Moeller-Trumbore with the per-ray triple products rewritten as dot products of the ray with
    # per-triangle vectors (a . (b x c) = b . (c x a)), so each is one matrix product. The products
    # are made for all rays and only then cut to the rays near the brick (about half of them): a
    # product of fewer rows can round an element differently (BLAS kernels differ at tile edges).
    # The (rays x triangles) arrays are updated in place: fewer temporaries, the same values.
    near = _rays_near(placement, samples)
    det = (rays @ normal.T).take(near, axis=0)
    np.negative(det, out=det)
    qvec = _cross(tvec, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.divide(1.0, det)
        u = (rays @ _cross(e2, tvec).T).take(near, axis=0)
        u *= inv
        v = (rays @ qvec.T).take(near, axis=0)
        v *= inv
        lam = (e2 * qvec).sum(axis=1)[None, :] * inv
        hit = np.abs(det) > 1e-15
        hit &= u >= 0.0
        hit &= v >= 0.0
        u += v
        hit &= u <= 1.0
        hit &= lam > 0.0
    np.copyto(lam, np.inf, where=~hit)
    lam = lam.min(axis=1)
    z = origin[2] + lam * rays[near, 2]
    heights = np.zeros(rays.shape[0])
    heights[near] = np.where(np.isfinite(lam), z - samples.floor_z_m, 0.0)
    return heights


def view_misfit(placement: Placement, samples: BrickSamples) -> float:
    """Misfit of a placement's ray-cast view to the measured heights of the samples' rays.

    Returns:
        A chi-square-like number, weighted like :func:`legocli.perception.fitting.match.surface_chi2`.
    """
    return samples.memoized(("view_misfit", placement), lambda: _view_misfit(placement, samples))


def _view_misfit(placement: Placement, samples: BrickSamples) -> float:
    residual = np.abs(cast_heights(placement, samples) - samples.ray_height_m) / SURFACE_SIGMA_M
    return float(huber(residual).sum()) * samples.spacing_m**2 / CORRELATION_AREA_M2


def _moved(placement: Placement, du_m: float, dv_m: float, dyaw_rad: float) -> Placement:
    centre = placement.to_world((du_m, dv_m))
    return dataclasses.replace(placement, centre_xy_m=centre, yaw_rad=placement.yaw_rad + dyaw_rad)


def refine_view(placement: Placement, samples: BrickSamples) -> tuple[float, Placement]:
    """Placement that best explains the measured view near ``placement``, and its view misfit.

    A pattern search over shifts along the template's u and v axes and a turn about its centre
    (the turn's step moves the ends of the box by the shift step); a step that improves nothing is
    halved.
    """
    best = view_misfit(placement, samples)
    step = SEARCH_START_M
    half_length_m = max(placement.template.size_long_m / 2, 0.01)
    while step >= SEARCH_END_M:
        improved = False
        for move in ((step, 0.0, 0.0), (0.0, step, 0.0), (0.0, 0.0, step / half_length_m)):
            for sign in (1.0, -1.0):
                candidate = _moved(placement, *(sign * m for m in move))
                misfit = view_misfit(candidate, samples)
                if misfit < best - 1e-9:
                    best, placement, improved = misfit, candidate, True
                    break
        if not improved:
            step /= 2
    return best, placement


def view_misfits(candidates: list[Placement], samples: BrickSamples) -> list[float]:
    """The view misfit of each candidate at its own refined placement (:func:`refine_view`)."""
    return [refine_view(placement, samples)[0] for placement in candidates]
