"""Every way the templates can explain one detection: placements and their misfits.

A template is laid on a measured box with its long side along either end of the box's long side
(and along the short side too when template or box is square). Rectangular templates (standing,
flat upside down) are laid on the detection's footprint fit, which is sharp for a standing brick.
The others are laid on bounding boxes of the samples, along the minimum-area rectangle and along
every long edge of their convex hull (the minimum-area rectangle of a lying brick can be several
degrees off). Every placement that is not standing is then sharpened with
:func:`legocli.perception.fitting.posefit.fit_placement` (an upside-down brick's overhang spoils the
footprint fit by up to ~0.7 mm and ~3 deg), and a free-form silhouette's sides are measured again
along the sharpened axes.
"""

from __future__ import annotations

import math

import numpy as np

from legocli.catalog import NUM_CLASSES
from legocli.perception.fitting.footprint import Footprint, candidate_boxes
from legocli.perception.fitting.match import BrickSamples, Placement, placement_chi2, shape_chi2, surface_chi2
from legocli.perception.fitting.posefit import fit_placement
from legocli.perception.fitting.template_cache import all_templates
from legocli.perception.fitting.templates import Template

ONE_BRICK_CHI2 = 20.0
"""Misfit up to which a blob is taken for one brick of a template (as ``Classification.plausible``)."""
FIT_SHAPE_CHI2 = 40.0
"""Templates whose box and height misfit exceeds this are not worth a placement fit."""
NEAR_SQUARE_M = 0.004
"""A measured box whose sides differ by less than this may meet a template turned by a quarter turn."""
REFINED = 2
"""Placements of a template, best first, that are sharpened by the placement fit."""
TOP_PERCENTILE = 99.0
"""Percentile of the points' heights taken for the top (as ``Detection.height_m``)."""


def box_sizes(placement: Placement, samples: BrickSamples) -> tuple[float, float]:
    """Extent of the samples along the placement's u and v axes, plus one spacing, metres."""
    local = placement.to_local(samples.xy_m)
    sizes = local.max(axis=0) - local.min(axis=0) + samples.spacing_m
    return float(sizes[0]), float(sizes[1])


def _initial(template: Template, box: Footprint) -> list[tuple[Placement, float, float]]:
    """Placements on a box, with the measured sizes facing the template's u and v sides."""
    out = [
        (Placement(template, box.centre_xy_m, box.yaw_rad + turn), box.size_long_m, box.size_short_m)
        for turn in (0.0, math.pi)
    ]
    if template.square or box.size_long_m - box.size_short_m < NEAR_SQUARE_M:
        out += [
            (Placement(template, box.centre_xy_m, box.yaw_rad + turn), box.size_short_m, box.size_long_m)
            for turn in (math.pi / 2, -math.pi / 2)
        ]
    return out


def scored_placements(
    template: Template, boxes: list[Footprint], height_m: float, samples: BrickSamples
) -> list[tuple[float, Placement]]:
    """The placements of a template on measured boxes with their misfits (chi-square).

    Placements whose box and height alone misfit by more than :data:`FIT_SHAPE_CHI2` are not
    compared point by point, except the best of them when no placement is closer (their misfit is
    then a bad one anyway, and only its order matters). A standing template's placement on the
    footprint is final; otherwise the :data:`REFINED` best placements are sharpened with
    :func:`legocli.perception.fitting.posefit.fit_placement` (and kept unsharpened too, should the
    sharpening make them worse).

    Args:
        template: the class and resting orientation.
        boxes: the footprint fit for a rectangular template; for the others, the samples' boxes
            from :func:`legocli.perception.fitting.footprint.candidate_boxes`.
        height_m: measured top height above the floor, metres.
        samples: the detection's points and floor rays.
    """
    key = ("scored_placements", template, tuple(boxes), height_m)
    return list(samples.memoized(key, lambda: tuple(_scored_placements(template, boxes, height_m, samples))))


def _scored_placements(
    template: Template, boxes: list[Footprint], height_m: float, samples: BrickSamples
) -> list[tuple[float, Placement]]:
    initial = [
        (shape_chi2(template, size_u, size_v, height_m), placement, size_u, size_v)
        for box in boxes
        for placement, size_u, size_v in _initial(template, box)
    ]
    close = [c for c in initial if c[0] <= FIT_SHAPE_CHI2]
    if not close:
        shape, placement, _, _ = min(initial, key=lambda c: c[0])
        return [(shape + surface_chi2(placement, samples), placement)]
    scored = sorted(
        ((placement_chi2(p, size_u, size_v, height_m, samples), p, size_u, size_v) for _, p, size_u, size_v in close),
        key=lambda c: c[0],
    )
    out = [(chi2, p) for chi2, p, _, _ in scored]
    if template.pose == "standing":
        return out
    for _, placement, size_u, size_v in scored[:REFINED]:
        refined = fit_placement(placement, samples)
        if not template.rectangular:
            size_u, size_v = box_sizes(refined, samples)
        out.append((placement_chi2(refined, size_u, size_v, height_m, samples), refined))
    return out


def _candidate_boxes(samples: BrickSamples) -> list[Footprint]:
    return samples.memoized("candidate_boxes", lambda: candidate_boxes(samples.xy_m, samples.spacing_m))


def best_per_class(footprint: Footprint, height_m: float, samples: BrickSamples) -> list[tuple[float, Placement]]:
    """The best placement of every class over its resting orientations, with its misfit.

    Args:
        footprint: the detection's rectangle fit (for rectangular templates; the others are laid
            on :func:`legocli.perception.fitting.footprint.candidate_boxes` of the samples).
        height_m: measured top height above the floor, metres.
        samples: the detection's points and floor rays.

    Returns:
        One ``(chi2, placement)`` per class, in class order.
    """
    best: list[tuple[float, Placement] | None] = [None] * NUM_CLASSES
    boxes = _candidate_boxes(samples)
    for template in all_templates():
        for chi2, placement in scored_placements(
            template, [footprint] if template.rectangular else boxes, height_m, samples
        ):
            k = template.brick.index
            if best[k] is None or chi2 < best[k][0]:
                best[k] = (chi2, placement)
    return [b for b in best if b is not None]


def fits_a_free_form_template(samples: BrickSamples) -> bool:
    """Whether the samples fit one brick whose silhouette is not a rectangle (lying, tipped over)."""
    boxes = _candidate_boxes(samples)
    height_m = float(np.percentile(samples.height_m, TOP_PERCENTILE))
    for template in all_templates():
        if template.rectangular:
            continue
        if any(chi2 <= ONE_BRICK_CHI2 for chi2, _ in scored_placements(template, boxes, height_m, samples)):
            return True
    return False
