"""Seeing again: fresh frames after a camera outage, and a bounded search for a brick that got away.

A camera that drops frames delivers black images with zero depth, depth cameras' "no data"
(:class:`legocli.sim.fault_schedule.FaultScheduler` plays such outages). Taken for an empty floor,
such a frame would make the robot give up bricks that are there, so every frame is checked before
it is believed (:func:`has_data`); one without data is taken again after a short wait, for at most
``mission.camera_wait_s``, and the base re-localizes before the look that counts.

A brick that is not where the robot expects it (it slipped out, landed off its basket, was pushed)
is searched for from a few viewpoints: facing the point, standing at the stop distance from it (the
upper camera's view centred on it), turned to either side of it, and backed up for a wider view;
at most ``mission.search_looks`` of them, so the effort is bounded and a brick not found is given
up with its reason. From each, both cameras look: the upper camera's narrow top view (some 0.5 m
across) classifies what it sees; when it shows nothing that may be the brick, the lower camera's
wide forward view (up to some 1.5 m ahead) is searched for any brick near the point, and the base
goes to stand over the nearest one it shows for an upper look.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from legocli.mission.approach import approach_point
from legocli.mission.look import LookResult, Seen, in_area
from legocli.mission.task import SEEN
from legocli.perception.dropcheck import DropCheck, check_drop

NO_DATA_FRACTION = 0.5
"""A depth image with fewer valid (positive) pixels than this share holds no data: the floor fills
most of a working camera's view, so a real scene never comes near it."""
CAMERA_RETRY_S = 0.25
"""Wait between two tries of a camera that delivered no data, seconds."""


def has_data(depth_m: np.ndarray) -> bool:
    """Whether a depth image holds data (not the all-zero frame of a camera outage)."""
    return int(np.count_nonzero(depth_m > 0.0)) >= NO_DATA_FRACTION * depth_m.size


def fresh(rig, log, capture: Callable[[], object], depth_of: Callable[[object], np.ndarray]):
    """``capture()`` until its depth holds data, waiting up to ``mission.camera_wait_s``.

    After a wait the base re-localizes (the estimate drifted while standing) before the frame that
    counts is taken. Returns the last capture, with data or, after the wait, without.
    """
    shot = capture()
    if has_data(depth_of(shot)):
        return shot
    t0 = rig.loop.mission_time_s
    log.event("camera", "no image from the cameras; waiting for them")
    while rig.loop.mission_time_s - t0 < rig.cfg.mission.camera_wait_s:
        rig.loop.hold(CAMERA_RETRY_S)
        if has_data(depth_of(capture())):
            rig.loop.relocalize(rig.cfg.base.arrival_check_time_s)
            shot = capture()
            if has_data(depth_of(shot)):
                log.event("camera", f"images back after {rig.loop.mission_time_s - t0:.2f} s")
                return shot
    log.event("camera", f"still no image after {rig.loop.mission_time_s - t0:.2f} s")
    return shot


def fresh_look(rig, log, est_pose: tuple[float, float, float], lower: bool) -> LookResult:
    """A look from ``est_pose`` with both cameras (the lower one when ``lower``), taken again
    (from the re-localized estimate) while the cameras deliver no data."""
    first = [est_pose]

    def capture() -> LookResult:
        pose = first.pop() if first else rig.estimated_pose()
        return rig.eyes.look(rig.scene, pose, rig.faults.perturb_image, lower)

    return fresh(rig, log, capture, lambda look: look.upper_depth_m)


def fresh_upper_depth(rig, log) -> tuple[np.ndarray, np.ndarray]:
    """The upper camera's depth and estimated pose (the drop check's), taken again after an outage."""

    def capture():
        return rig.eyes.upper_depth(rig.scene, rig.estimated_pose(), rig.faults.perturb_image)

    return fresh(rig, log, capture, lambda shot: shot[0])


def check_landing(rig, log, before_m: np.ndarray, basket_xy: tuple[float, float]) -> DropCheck:
    """Where a released brick landed: the upper camera's depth now against ``before_m`` (taken at
    the same stop before the release), registered on the basket's rim."""
    after_m, T_world_upper_est = fresh_upper_depth(rig, log)
    v = rig.cfg.vision
    return check_drop(
        before_m,
        after_m,
        rig.eyes.upper_model,
        T_world_upper_est,
        basket_xy,
        rig.cfg.baskets.inner_size_m,
        v.drop_check_min_rise_m,
        v.drop_check_min_px,
    )


def search(
    rig,
    log,
    look: Callable[[tuple[float, float, float]], LookResult],
    near_xy: tuple[float, float],
    radius_m: float,
    accept: Callable[[Seen], bool],
    known_xy: Sequence[tuple[float, float]] = (),
) -> Seen | None:
    """Look for a brick around a point from a few viewpoints; the detection nearest the point.

    Args:
        rig: the run's rig (its base moves).
        log: the mission's log (one event per viewpoint).
        look: one look from an estimated pose (the handler's, with its outage check).
        near_xy: where the brick is thought to be (world x, y, metres).
        radius_m: detections farther than this from ``near_xy`` do not count.
        accept: which detections may be the brick.
        known_xy: where other bricks the robot knows of lie (world x, y): the lower camera's
            sightings of them are not gone to.

    Returns:
        The detection taken for the brick, or None when no viewpoint showed it.
    """
    cfg = rig.cfg
    turn = cfg.mission.search_turn_rad
    rate = cfg.base.turn_rate_final_radps

    def face() -> None:
        x, y, _ = rig.estimated_pose()
        rig.driver.turn_to(math.atan2(near_xy[1] - y, near_xy[0] - x), rate)

    def revisit() -> None:
        approach_point(rig, near_xy, cfg.base.stop_distance_m)

    def turned(sign: float) -> Callable[[], None]:
        def go() -> None:
            x, y, _ = rig.estimated_pose()
            rig.driver.turn_to(math.atan2(near_xy[1] - y, near_xy[0] - x) + sign * turn, rate)

        return go

    def back_up() -> None:  # the lower camera sees the floor from some 0.65 m ahead of the base on
        face()
        rig.driver.reverse(cfg.mission.slip_backup_m)

    views = [("facing it", face), ("backed up", back_up), ("from its stop distance", revisit)]
    views += [("turned left", turned(1.0)), ("turned right", turned(-1.0))]
    for name, go in views[: cfg.mission.search_looks]:
        go()
        est = rig.loop.relocalize(cfg.base.arrival_check_time_s)
        found = nearest(look((est.x_m, est.y_m, est.yaw_rad)), near_xy, radius_m, accept)
        if found is None:
            found = _with_lower_camera(rig, log, look, near_xy, radius_m, accept, known_xy)
        log.event("search", f"looked {name} near ({near_xy[0]:.3f}, {near_xy[1]:.3f}): {'found' if found else 'no'}")
        if found is not None:
            return found
    return None


def _with_lower_camera(rig, log, look, near_xy, radius_m: float, accept, known_xy) -> Seen | None:
    """The lower camera's nearest sighting near the point (not on a basket nor a known brick),
    looked at from above."""
    cfg = rig.cfg
    same_m = 2.0 * cfg.mission.relook_radius_m
    half = cfg.baskets.outer_half_size_m

    def capture():
        return rig.eyes.lower_sightings(rig.scene, rig.estimated_pose(), rig.faults.perturb_image)

    _, sightings = fresh(rig, log, capture, lambda shot: shot[0])
    off_baskets = [
        xy
        for xy in sightings
        if math.dist(xy, near_xy) < radius_m
        and all(max(abs(xy[0] - bx), abs(xy[1] - by)) > half for bx, by in rig.map.baskets_xy)
        and all(math.dist(xy, k) > same_m for k in known_xy)
    ]
    if not off_baskets:
        return None
    xy = min(off_baskets, key=lambda p: math.dist(p, near_xy))
    log.event("search", f"the lower camera shows a brick at ({xy[0]:.3f}, {xy[1]:.3f}); looking from above")
    approach_point(rig, xy, cfg.base.stop_distance_m)
    est = rig.loop.relocalize(cfg.base.arrival_check_time_s)
    return nearest(look((est.x_m, est.y_m, est.yaw_rad)), xy, same_m, accept)


def nearest(look: LookResult, near_xy, radius_m: float, accept: Callable[[Seen], bool]) -> Seen | None:
    """The detection of ``look`` nearest ``near_xy`` within ``radius_m`` that ``accept`` takes."""
    found = [s for s in look.seen if math.dist(s.xy_world_m, near_xy) < radius_m and accept(s)]
    return min(found, key=lambda s: math.dist(s.xy_world_m, near_xy)) if found else None


def in_an_area(rig, xy_m: tuple[float, float]) -> bool:
    """Whether a point lies in one of the map's areas (``mission.area_margin_m`` beyond its radius)."""
    r, margin = rig.world.area_radius_m, rig.cfg.mission.area_margin_m
    return any(in_area(xy_m, c, r, margin) for c in rig.map.areas_xy)


def known_bricks(tasks, task) -> list[tuple[float, float]]:
    """Where the bricks reported and not yet handled lie, other than ``task``'s (world x, y)."""
    return [t.last_seen_xy_m for t in tasks if t is not task and t.state == SEEN]
