"""Scoring an episode against ground truth, and the course's KPIs.

This is the only place the true world meets the robot's beliefs; nothing here feeds back into a
decision of the robot.
"""

from __future__ import annotations

import math

import numpy as np

from legocli.catalog import brick
from legocli.formats.world import WorldSpec
from legocli.geometry.angles import wrap_angle
from legocli.geometry.transforms import quat_to_matrix
from legocli.mission.results import EpisodeResult


def true_centre(position_m, orientation_xyzw, brick_class: int) -> np.ndarray:
    """World position (3,) of a brick's bounding-box centre, whatever pose it rests in."""
    R = quat_to_matrix(orientation_xyzw)
    return np.asarray(position_m, dtype=float) + R @ np.array([0.0, 0.0, brick(brick_class).height_m / 2.0])


def true_centre_xy(position_m, orientation_xyzw, brick_class: int) -> tuple[float, float]:
    """World xy of a brick's bounding-box centre (whatever pose it rests in)."""
    c = true_centre(position_m, orientation_xyzw, brick_class)
    return float(c[0]), float(c[1])


def basket_containing(position_m, baskets_xy, inner_size_m: float, wall_height_m: float) -> int | None:
    """Class index of the basket whose inside holds the point, or None."""
    half = inner_size_m / 2.0
    x, y, z = position_m
    for c, (bx, by) in enumerate(baskets_xy):
        if abs(x - bx) <= half and abs(y - by) <= half and z <= wall_height_m:
            return c
    return None


PILED_ALLOWANCE_M = 0.10
"""How far above the walls' top a brick's centre may be and still count as in the basket. A brick
dropped onto another one of its class rests inside the walls but can stand higher than them (seen:
a 2x2x2 on another, its centre 2 cm above the rim); what keeps it in is its xy inside the inner
square. Nothing is held at the end of a mission, so only a brick stuck higher up is refused."""


def delivered_basket(final_pose: dict, brick_class: int, baskets_xy, basket_cfg) -> int | None:
    """The basket a brick rests in at the end (from its final ground-truth pose), or None.

    Args:
        final_pose: ``position`` (m) and ``orientation_xyzw`` of the brick's origin in the world.
        brick_class: its class (for the offset of its centre).
        baskets_xy: basket centres (x, y), metres, index = class.
        basket_cfg: :class:`legocli.config.BasketConfig`.
    """
    centre = true_centre(final_pose["position"], final_pose["orientation_xyzw"], brick_class)
    top_m = basket_cfg.wall_height_m + PILED_ALLOWANCE_M
    return basket_containing(centre, baskets_xy, basket_cfg.inner_size_m, top_m)


def match_reports(result: EpisodeResult, world: WorldSpec) -> list[tuple[int | None, int | None]]:
    """Pair reports with true bricks of the same area, closest pairs first (one to one).

    Returns:
        ``(report_index, brick_index)`` pairs; a report with no true brick has ``brick_index``
        None, a true brick never reported appears with ``report_index`` None.
    """
    candidates = []
    for ri, rep in enumerate(result.reports):
        for bi, b in enumerate(world.bricks):
            if b.area == rep.area:
                xy = true_centre_xy(b.position_m, b.orientation_xyzw, b.brick_class)
                candidates.append((math.dist(xy, rep.estimated_xy_m), ri, bi))
    used_r, used_b, pairs = set(), set(), []
    for _, ri, bi in sorted(candidates):
        if ri not in used_r and bi not in used_b:
            used_r.add(ri)
            used_b.add(bi)
            pairs.append((ri, bi))
    pairs += [(ri, None) for ri in range(len(result.reports)) if ri not in used_r]
    pairs += [(None, bi) for bi in range(len(world.bricks)) if bi not in used_b]
    # Report order (exploration order) first, then the bricks never reported, in world order.
    return sorted(pairs, key=lambda p: (p[0] is None, p[0] if p[0] is not None else p[1]))


def score(result: EpisodeResult, world: WorldSpec, baskets_xy=(), basket_cfg=None) -> dict:
    """Per-brick and per-stop scores plus the KPI figures, JSON-ready (no wall-clock fields).

    With baskets (``basket_cfg`` given: missions that store bricks), each brick also gets
    ``delivered_basket`` (the class of the basket it rests in at the end, from ground truth, or
    None), ``arm_time_s`` and ``outcome``, and success is every brick in its right basket; without,
    success is every brick classified and localized within 10 mm. ``failures`` names each brick
    never detected (``area N: brick never detected``) when the mission recorded no failure itself.
    """
    with_baskets = basket_cfg is not None
    bricks = []
    for ri, bi in match_reports(result, world):
        row: dict = {"area": None, "true_class": None, "estimated_class": None}
        if bi is not None:
            b = world.bricks[bi]
            row["area"] = b.area
            row["true_class"] = b.brick_class
            row["true_name"] = brick(b.brick_class).name
            row["true_pose"] = b.pose
            row["true_xy"] = list(true_centre_xy(b.position_m, b.orientation_xyzw, b.brick_class))
            if with_baskets and bi < len(result.final_bricks):
                final = result.final_bricks[bi]
                row["delivered_basket"] = delivered_basket(final, b.brick_class, baskets_xy, basket_cfg)
                row["in_right_basket"] = row["delivered_basket"] == b.brick_class
        if ri is not None:
            rep = result.reports[ri]
            row["area"] = rep.area
            row["estimated_class"] = rep.estimated_class
            row["estimated_name"] = brick(rep.estimated_class).name
            row["class_confidence"] = rep.class_confidence
            row["estimated_xy"] = list(rep.estimated_xy_m)
            if with_baskets:
                row["arm_time_s"] = rep.arm_time_s
                row["outcome"] = rep.outcome
        row["localization_error_m"] = None
        if ri is not None and bi is not None:
            # Against where the brick was when the robot saw it: a brick nudged afterwards (a fault)
            # was reported rightly; the placement is the fallback for results without the record.
            seen_truth = result.truth_when_seen[ri] if ri < len(result.truth_when_seen) else None
            truth_xy = row["true_xy"]
            if seen_truth is not None:
                truth_xy = list(true_centre_xy(*seen_truth[bi], world.bricks[bi].brick_class))
            row["true_xy_when_seen"] = truth_xy
            row["localization_error_m"] = math.dist(truth_xy, row["estimated_xy"])
        row["correct_class"] = ri is not None and bi is not None and row["true_class"] == row["estimated_class"]
        bricks.append(row)
    stops = []
    for v in result.visits:
        stops.append(
            {
                "area": v.area,
                "arrival_time_s": v.arrival_time_s,
                "target_pose": list(v.target_pose),
                "estimated_pose": list(v.estimated_pose),
                "true_pose": list(v.true_pose),
                "position_error_m": math.dist(v.target_pose[:2], v.true_pose[:2]),
                "heading_error_rad": abs(wrap_angle(v.true_pose[2] - v.target_pose[2])),
                "estimate_error_m": math.dist(v.estimated_pose[:2], v.true_pose[:2]),
                "detections": v.detections,
            }
        )
    errors = [b["localization_error_m"] for b in bricks if b["localization_error_m"] is not None]
    truth = [b for b in bricks if b["true_class"] is not None]
    wrong = sum(1 for b in truth if not b["correct_class"])
    kpi = {
        "KPI-1-1_mission_time_s": result.mission_time_s,
        "KPI-1-2_localization_error_mean_m": float(np.mean(errors)) if errors else None,
        "KPI-1-2_localization_error_max_m": float(np.max(errors)) if errors else None,
        "KPI-1-3_classification_error_rate": wrong / len(truth) if truth else 0.0,
    }
    if with_baskets:
        arm_times = [b["arm_time_s"] for b in bricks if b.get("arm_time_s") is not None]
        kpi["KPI-2-1_arm_time_median_s"] = float(np.median(arm_times)) if arm_times else None
        kpi["bricks_in_right_basket"] = sum(
            1 for b in truth if b.get("delivered_basket") is not None and b["delivered_basket"] == b["true_class"]
        )
    if with_baskets:
        success = bool(truth) and all(b.get("in_right_basket") for b in truth) or not truth
    else:
        success = all(
            b["correct_class"] and b["localization_error_m"] is not None and b["localization_error_m"] <= 0.010
            for b in truth
        )
    # A brick the robot never saw is a failure nobody recorded during the mission (the robot cannot
    # know of it); say so, unless the mission already says why it stopped short.
    unseen = [] if result.failures else [b for b in truth if never_detected(b)]
    failures = [f"area {b['area']}: brick never detected" for b in unseen]
    return {"bricks": bricks, "stops": stops, "kpi": kpi, "success": success, "failures": failures}


def never_detected(row: dict) -> bool:
    """Whether a scored brick row is a world brick no report matched (never detected)."""
    return row["true_class"] is not None and row["estimated_class"] is None


def oracle_route_length(world: WorldSpec) -> float | None:
    """Best route length given full knowledge of the world (graph metres; scoring only)."""
    from legocli.planning.strategy import oracle_route_length_m

    by_area: dict[int, list[int]] = {}
    for b in world.bricks:
        by_area.setdefault(b.area, []).append(b.brick_class)
    try:
        return oracle_route_length_m(world.map_spec(), by_area)
    except Exception:  # noqa: BLE001 - a world the exact search cannot take is scored without it
        return None
