"""Sharpening a template's placement with the rays that hit and missed the brick.

The idea of :func:`legocli.perception.fitting.footprint.refine_with_misses`, for a box of known size whose
sides the silhouette touches only in places: a lying brick's stud side is touched only by the
studs, a sloped brick's lip end by a few millimetres of lip. Along each side, within the stretches
where the template's silhouette reaches it (:attr:`Template.spans_m`, shortened by two pixels at a
box corner, which may see the neighbouring side), the brick's samples bound the side from inside
and the floor rays from outside. With the catalogue size, opposite sides also bound each other.
Over a fine grid of small rotations, the rotations that keep every bound are an interval; its
middle is taken, and the box is put in the middle of what its sides allow. Under an upside-down
brick's overhang a floor ray can pass inside the silhouette, so there only the rays' points at the
height of the brick's nearby top count as outside.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from functools import cache

import numpy as np

from legocli.perception.fitting.match import BrickSamples, Placement

SEARCH_RAD = math.radians(6.0)
"""Half-width of the rotation search: the minimum-area box of a lying brick is within ~4 deg."""
COARSE_STEP_RAD = math.radians(0.5)
"""Step of the first, coarse rotation grid."""
SEARCH_STEP_RAD = math.radians(0.02)
"""Step of the fine rotation grid around the coarse grid's feasible rotations."""
MAX_SEARCHES = 3
"""Searches at most, each from where the previous one ended."""
STILL_M = 0.0001
STILL_RAD = math.radians(0.05)
"""A search that moves the placement less than these is not repeated."""
CORNER_PITCHES = 2.0
"""Span ends this close (in pixel spacings) to a box corner are skipped: they see the neighbouring side."""
NEAR_PITCHES = 4.0
"""Points farther inside the box than this (in pixel spacings) do not bear on a side."""
COARSE = np.arange(-SEARCH_RAD, SEARCH_RAD + COARSE_STEP_RAD / 2, COARSE_STEP_RAD)
"""The coarse rotation grid, radians."""
COARSE.setflags(write=False)


def _side_mask(
    across: np.ndarray, along: np.ndarray, half: np.ndarray, axis: int, sign: float, spans, spacing_m: float
) -> np.ndarray:
    """Which points lie within the side's spans and near the side.

    ``across`` and ``along`` are the points' template-frame coordinates along the side's axis and
    along the side. Span ends at a corner of the box are trimmed by :data:`CORNER_PITCHES` pixels,
    ends inside the side (where the outline leaves it) by one.
    """
    corner = half[1 - axis] - 1e-4
    within = None
    for lo, hi in spans:
        lo_trim = CORNER_PITCHES * spacing_m if lo <= -corner else spacing_m
        hi_trim = CORNER_PITCHES * spacing_m if hi >= corner else spacing_m
        if hi - hi_trim > lo + lo_trim:
            stretch = (along > lo + lo_trim) & (along < hi - hi_trim)
            within = stretch if within is None else within | stretch
    if within is None:
        return np.zeros(across.shape[0], dtype=bool)
    # sign * across > limit, without the product: negation is exact, so -x > t is x < -t.
    limit = half[axis] - NEAR_PITCHES * spacing_m
    near = across > limit if sign > 0 else across < -limit
    near &= within
    return near


def _outward(points: np.ndarray, axis: int, sign: float, cos_d: np.ndarray, sin_d: np.ndarray) -> np.ndarray:
    """Outward coordinate (rotations x points) of points in the frame turned by each rotation."""
    if axis == 0:
        return sign * (points[None, :, 0] * cos_d + points[None, :, 1] * sin_d)
    return sign * (-points[None, :, 0] * sin_d + points[None, :, 1] * cos_d)


def fit_placement(placement: Placement, samples: BrickSamples) -> Placement:
    """Refine a placement's centre and yaw so the template's box fits between hits and misses.

    Which samples bear on which side depends on the placement, so the search starts again from
    where it ended (also when the first yaw was more than :data:`SEARCH_RAD` off) until it stops
    moving, up to :data:`MAX_SEARCHES` times.

    Args:
        placement: a first placement, yaw within a few degrees of the truth.
        samples: the detection's points and floor rays.

    Returns:
        The refined placement, or ``placement`` unchanged when fewer than two sides have samples
        on both sides of them.
    """
    # Templates of one outline (an upside-down X1_Y2_Z1, X1_Y2_Z2 and twin fillet: about one fit in
    # six) get the same fit from the same start, so the fit is remembered by outline, not template.
    key = ("fit_placement", _outline(placement.template), placement.centre_xy_m, placement.yaw_rad)
    fitted = samples.memoized(key, lambda: _fit_placement(placement, samples))
    if fitted.template is placement.template:
        return fitted
    return dataclasses.replace(fitted, template=placement.template)


@cache
def _outline(template) -> tuple:
    """All that :func:`_fit_placement` reads of a template: its box, the spans of its sides (in their
    order, as they are searched) and whether its walls reach the floor."""
    return (template.size_long_m, template.size_short_m, tuple(template.spans_m.items()), template.walls_reach_floor)


def _fit_placement(placement: Placement, samples: BrickSamples) -> Placement:
    for _ in range(MAX_SEARCHES):
        refined = _fit_once(placement, samples)
        moved_m = math.dist(refined.centre_xy_m, placement.centre_xy_m)
        turned_rad = abs(refined.yaw_rad - placement.yaw_rad)
        placement = refined
        if moved_m < STILL_M and turned_rad < STILL_RAD:
            break
    return placement


@cache
def _rotations(first: int, last: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rotations searched between two of :data:`COARSE`'s (the fine grid over them and a coarse
    step around), and their cosines and sines as columns; ``(-1, -1)`` is the coarse grid itself.
    The same few grids recur in every fit, so they are made once."""
    if first < 0:
        deltas = COARSE
    else:
        deltas = np.arange(COARSE[first] - COARSE_STEP_RAD, COARSE[last] + COARSE_STEP_RAD * 1.001, SEARCH_STEP_RAD)
    cos_d, sin_d = np.cos(deltas)[:, None], np.sin(deltas)[:, None]
    for a in (deltas, cos_d, sin_d):
        a.setflags(write=False)
    return deltas, cos_d, sin_d


def _bounds(groups: dict, cos_d: np.ndarray, sin_d: np.ndarray) -> dict:
    """Per side, the outermost inside and innermost outside coordinate at each rotation.

    ``groups`` are the sides' points per axis (:func:`_by_axis`); ``cos_d`` and ``sin_d`` are
    columns of the rotations' cosines and sines.
    """
    out = {}
    for axis, group in groups.items():
        keys, x, y, starts = group
        # One product for all of an axis's sides, then each stretch's extreme (reduceat): the same
        # rounded operations as per side. A - side's outward coordinate is minus this one, so its
        # bounds are the negated opposite extremes (negation is exact).
        if axis == 0:
            along = x * cos_d
            along += y * sin_d
        else:
            along = y * cos_d
            along -= x * sin_d
        highest = np.maximum.reduceat(along, starts, axis=1)
        lowest = np.minimum.reduceat(along, starts, axis=1)
        for i, (axis_, sign) in enumerate(keys):
            if sign > 0:
                out[(axis_, sign)] = (highest[:, 2 * i], lowest[:, 2 * i + 1])
            else:
                out[(axis_, sign)] = (-lowest[:, 2 * i], -highest[:, 2 * i + 1])
    return out


def _by_axis(sides, u: np.ndarray, v: np.ndarray) -> dict:
    """Per axis: its sides' keys, their points' u and v end to end, and where each side's inside
    and outside points start (every stretch has points: a side has some of each).

    ``sides`` holds each side's point indices into ``u`` and ``v``; the points' coordinates are
    gathered into contiguous arrays, which the rotations' products run over faster than strided ones.
    """
    groups = {}
    for axis in (0, 1):
        keys = [key for key in sides if key[0] == axis]
        if not keys:
            continue
        starts, at = [], 0
        for key in keys:
            index, n_inside = sides[key]
            starts += [at, at + n_inside]
            at += index.shape[0]
        index = np.concatenate([sides[key][0] for key in keys])
        groups[axis] = (keys, u[index], v[index], np.array(starts))
    return groups


def _worst_slack(bounds: dict, half: np.ndarray) -> np.ndarray:
    """Smallest slack of all bounds at each rotation (negative where some bound is broken).

    A side lies between its samples; for an axis seen on both sides, the known size lies between
    the two sides' bounds.
    """
    slacks = [high - low for low, high in bounds.values()]
    for axis in (0, 1):
        if (axis, 1.0) in bounds and (axis, -1.0) in bounds:
            (lo_p, hi_p), (lo_m, hi_m) = bounds[(axis, 1.0)], bounds[(axis, -1.0)]
            slacks += [hi_p + hi_m - 2 * half[axis], 2 * half[axis] - lo_p - lo_m]
    # Minimum is exact in any order: pairwise, without stacking the slacks into one array first.
    return functools.reduce(np.minimum, slacks)


def _choose(worst: np.ndarray) -> tuple[int, int, int]:
    """Index of the middle of the feasible rotations (or of the least broken one), and the feasible range."""
    feasible = np.nonzero(worst >= 0.0)[0]
    if feasible.size:
        # np.mean of the indices to the bit: their sum is exact in float64, and one division of two
        # integers is rounded correctly by numpy and by Python alike.
        return round(int(feasible.sum()) / feasible.size), int(feasible[0]), int(feasible[-1])
    k = int(np.argmax(worst))
    return k, k, k


def _bounding_xy(template, samples: BrickSamples) -> tuple[np.ndarray, np.ndarray]:
    """World x and y of the brick's points, then of the floor rays' that bound the template from outside."""
    x_m, y_m = samples.hit_and_missed_xy_m
    if not template.walls_reach_floor:
        keep = np.concatenate([np.ones(samples.xy_m.shape[0], dtype=bool), samples.missed_at_top])
        x_m, y_m = x_m[keep], y_m[keep]
    return x_m, y_m


def _local_columns(placement: Placement, x_m: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World x and y to template-frame u and v, as two arrays: the operations of
    :meth:`~legocli.perception.fitting.match.Placement.to_local_xy`, without interleaving the columns."""
    c, s = math.cos(placement.yaw_rad), math.sin(placement.yaw_rad)
    dx, dy = x_m - placement.centre_xy_m[0], y_m - placement.centre_xy_m[1]
    return dx * c + dy * s, -dx * s + dy * c


def _fit_once(placement: Placement, samples: BrickSamples) -> Placement:
    """One search of :func:`fit_placement` within :data:`SEARCH_RAD` of the placement's yaw.

    The rotations are searched on a coarse grid, then on a fine one over the coarse grid's feasible
    rotations and a coarse step around them.
    """
    template = placement.template
    half = np.array([template.size_long_m, template.size_short_m]) / 2
    # The brick's points, then the floor rays' that bound it from outside, in the template frame.
    n_inside = samples.xy_m.shape[0]
    x_m, y_m = samples.memoized(("bounding_xy", template.walls_reach_floor), lambda: _bounding_xy(template, samples))
    u, v = _local_columns(placement, x_m, y_m)
    columns = (u, v)
    sides = {}
    for (axis, sign), spans in template.spans_m.items():
        near = _side_mask(columns[axis], columns[1 - axis], half, axis, sign, spans, samples.spacing_m)
        n_in = int(np.count_nonzero(near[:n_inside]))
        if 0 < n_in < np.count_nonzero(near):
            sides[(axis, sign)] = (np.flatnonzero(near), n_in)
    if len(sides) < 2:
        return placement
    groups = _by_axis(sides, u, v)
    _, first, last = _choose(_worst_slack(_bounds(groups, *_rotations(-1, -1)[1:]), half))
    deltas, cos_d, sin_d = _rotations(first, last)
    bounds = _bounds(groups, cos_d, sin_d)
    k, _, _ = _choose(_worst_slack(bounds, half))
    centre = np.zeros(2)
    for axis in (0, 1):
        plus, minus = bounds.get((axis, 1.0)), bounds.get((axis, -1.0))
        if plus is not None and minus is not None:
            # The + side's edge e lies in its own bounds and, through the known size, in the - side's.
            lo = max(plus[0][k], 2 * half[axis] - minus[1][k])
            hi = min(plus[1][k], 2 * half[axis] - minus[0][k])
            centre[axis] = (lo + hi) / 2 - half[axis]
        elif plus is not None:
            centre[axis] = (plus[0][k] + plus[1][k]) / 2 - half[axis]
        elif minus is not None:
            centre[axis] = half[axis] - (minus[0][k] + minus[1][k]) / 2
        else:
            # No side of this axis is seen (a lying slope's lip is too short): the samples' extent.
            c, s = np.cos(deltas[k : k + 1])[:, None], np.sin(deltas[k : k + 1])[:, None]
            inside = np.stack([u[:n_inside], v[:n_inside]], axis=-1)
            extent = [_outward(inside, axis, sign, c, s)[0].max() for sign in (1.0, -1.0)]
            centre[axis] = (extent[0] - extent[1]) / 2
    turned = dataclasses.replace(placement, yaw_rad=placement.yaw_rad + float(deltas[k]))
    return dataclasses.replace(turned, centre_xy_m=turned.to_world((float(centre[0]), float(centre[1]))))
