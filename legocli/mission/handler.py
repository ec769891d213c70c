"""Handling bricks: look at an area, pick a brick, store it, recover it when it got away.

Every brick the robot reports becomes a :class:`BrickTask`, which owns what happens to it: its
latest sighting (the next grasp is planned from it), its drops, its arm time and its outcome.
:class:`BrickHandler`'s operations move a task along ``seen -> held -> stored``; when one cannot,
the task ends ``failed`` with the reason (recorded once, in the mission's failures), or
``slipped`` when the brick fell out of the gripper on the way, for :meth:`BrickHandler.recover`.
That is the one way a failure is told: a task's state and outcome, never an exception or a flag
returned on the side.

Storing checks every drop with the upper camera; a brick seen beside its basket is picked up and
dropped again in one bounded loop (at most ``mission.max_drop_attempts`` drops). A brick not where
it was expected is searched for from a few viewpoints (:func:`legocli.mission.search.search`);
every decision about the gripper reads only its own signals (``rig.gripper``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from legocli.mission.approach import approach_point, within_reach
from legocli.mission.arm import GRIPPER_MAX_OPENING_M
from legocli.mission.drive import MotionInterrupted
from legocli.mission.log import MissionLog
from legocli.mission.look import LookResult, Seen, in_area, with_probabilities
from legocli.mission.pick import grasp_plan_for, pick, store
from legocli.mission.relocalize import LookFrame, Relocalizer
from legocli.mission.results import AreaVisit, BrickReport
from legocli.mission.rig import Rig
from legocli.mission.search import (
    check_landing,
    fresh_look,
    fresh_upper_depth,
    in_an_area,
    known_bricks,
    nearest,
    search,
)
from legocli.mission.task import FAILED, HELD, SEEN, SLIPPED, STORED, BrickTask
from legocli.planning.turn_drive_turn import stop_pose_facing

MOVED_EVENT_M = 0.005
"""A brick seen again this far (m) from where it was is reported as moved (an event only)."""
MAX_CARRY_SLIPS = 2
""":meth:`BrickHandler.collect` gives a brick up when it slips out of the gripper this many times."""


class BrickHandler:
    """Looks at areas and picks, stores and recovers bricks with a rig, recording into a log.

    Args:
        rig: the run's rig.
        log: the mission's log.
    """

    def __init__(self, rig: Rig, log: MissionLog) -> None:
        self.rig = rig
        self.log = log
        self.cfg = rig.cfg
        self.tasks: list[BrickTask] = []
        self.landmarks = Relocalizer(rig, log)  # the baskets' rims correct a biased pose sensor
        self._look_frame: LookFrame | None = None  # the frame of the latest area look, for its reports

    # --- looking -----------------------------------------------------------------------------
    def visit(self, area: int) -> LookResult:
        """Drive to the stop pose of an area (camera over its centre) and :meth:`look_at` it."""
        cx, cy = self.rig.map.areas_xy[area - 1]
        p = self.rig.loop.pose
        target = stop_pose_facing(cx, cy, p.x_m, p.y_m, self.cfg.base.stop_distance_m)
        self.rig.driver.move_to(*target)
        return self.look_at(area, target)

    def look_at(self, area: int, target: tuple[float, float, float]) -> LookResult:
        """At an area's stop pose: correct the heading, re-localize, look, record the stop, and look
        again at the bricks whose class is in doubt."""
        rig, log = self.rig, self.log
        corrections = rig.driver.arrive(*target)
        if corrections:
            log.event("corrected", f"area {area}: heading corrected {corrections} time(s) on arrival", area)
        est = rig.loop.relocalize(self.cfg.base.relocalize_time_s)
        est_pose = (est.x_m, est.y_m, est.yaw_rad)
        log.event("arrived", f"area {area} at ({est.x_m:.3f}, {est.y_m:.3f})", area)
        self._look_frame = self.landmarks.frame(est_pose)
        look = self._look(est_pose)
        self.landmarks.observe(look.upper_depth_m, est_pose, self.cfg.base.relocalize_time_s)
        rig.trace.on_look(rig.loop.mission_time_s, area, look, self.cfg.cameras)
        log.stop(
            AreaVisit(
                area=area,
                arrival_time_s=round(rig.loop.mission_time_s, 6),
                target_pose=target,
                estimated_pose=est_pose,
                true_pose=rig.robot.true_base_pose(),
                detections=len(look.seen),
            )
        )
        log.event("looked", f"area {area}: {len(look.seen)} detection(s)", area)
        return self._second_look(area, target, look)

    def bricks_in_area(self, area: int, look: LookResult) -> list[Seen]:
        """The bricks of a look whose centre lies in an area (``mission.area_margin_m`` beyond its radius)."""
        centre = self.rig.map.areas_xy[area - 1]
        margin = self.cfg.mission.area_margin_m
        return [s for s in look.seen if in_area(s.xy_world_m, centre, self.rig.world.area_radius_m, margin)]

    def report(self, area: int, seen: Seen) -> BrickTask:
        """Record what the robot believes about one brick it saw; returns its task."""
        task = BrickTask(
            BrickReport(
                area=area,
                estimated_class=seen.class_index,
                class_confidence=seen.confidence,
                estimated_xy_m=seen.xy_world_m,
                estimated_yaw_rad=seen.yaw_rad,
                seen_at_s=round(self.rig.loop.mission_time_s, 6),
                estimated_pose=seen.pose,
                grasp_yaw_rad=seen.grasp_yaw_rad,
                grasp_width_m=seen.grasp_width_m,
                top_height_m=seen.top_height_m,
            )
        )
        task.truth_when_seen = [(s.position_m, s.orientation_xyzw) for s in self.rig.scene.brick_states()]  # score only
        self.tasks.append(task)
        self.landmarks.track(task, self._look_frame)
        x, y = seen.xy_world_m
        self.log.event("classified", f"area {area}: class {seen.class_index} ({seen.pose}) at ({x:.4f}, {y:.4f})", area)
        return task

    def _look(self, est_pose: tuple[float, float, float]) -> LookResult:
        # The lower camera only for the CNN: nobody else looks at it. Never for an observer (the
        # trace, a live view): a render and its camera faults' random draws would change the run.
        # A frame without data (a camera outage) is taken again, after re-localizing.
        return fresh_look(self.rig, self.log, est_pose, self.cfg.vision.classifier != "geometry")

    def _second_look(self, area: int, target: tuple[float, float, float], look: LookResult) -> LookResult:
        """Look again from a turned viewpoint at the bricks whose class is in doubt, and combine.

        In doubt: fused confidence below the threshold, or the CNN and geometry disagreeing. The
        base turns by a little (the bricks move off the camera's axis, where look-alike classes
        differ in their side walls), re-localizes, looks, and each doubtful brick's probabilities
        are multiplied by those of the nearest detection of the new look; then it turns back.
        """
        rig, vision = self.rig, self.cfg.vision
        doubtful = [
            i
            for i, s in enumerate(look.seen)
            if s.confidence < vision.second_look_confidence or s.class_index != s.geometry_class
        ]
        if not doubtful:
            return look
        self.log.event("second_look", f"area {area}: {len(doubtful)} brick(s) in doubt, looking again", area)
        rig.driver.turn_to(target[2] + vision.second_look_turn_rad, self.cfg.base.turn_rate_final_radps)
        est = rig.loop.relocalize(self.cfg.base.arrival_check_time_s)
        again = self._look((est.x_m, est.y_m, est.yaw_rad))
        seen = list(look.seen)
        match_m = vision.second_look_match_radius_m
        for i in doubtful:
            s = seen[i]
            near = [t for t in again.seen if math.dist(t.xy_world_m, s.xy_world_m) < match_m and t.probabilities]
            if not near or not s.probabilities:
                continue
            t = min(near, key=lambda t: math.dist(t.xy_world_m, s.xy_world_m))
            p = np.asarray(s.probabilities) * np.asarray(t.probabilities)
            seen[i] = with_probabilities(s, p / p.sum() if p.sum() > 0 else np.asarray(s.probabilities))
        rig.driver.arrive(*target)
        rig.loop.relocalize(self.cfg.base.arrival_check_time_s)
        return replace(look, seen=seen)

    # --- the arm -----------------------------------------------------------------------------
    def collect(self, task: BrickTask) -> None:
        """Pick a reported brick and store it in the basket of its class; a brick that slips out of
        the gripper on the way is recovered, and given up at the :data:`MAX_CARRY_SLIPS`-th slip."""
        self.pick(task)
        slips = 0
        while task.holding:
            self.store(task, approach=True)
            if not task.slipped:
                return
            slips += 1
            if slips >= MAX_CARRY_SLIPS:
                self.rig.arm.set_gripper(GRIPPER_MAX_OPENING_M)
                self.fail(task, "slipped out of the gripper twice while carrying")
                return
            self.recover(task)

    def pick(self, task: BrickTask, match_class: bool = True) -> None:
        """Approach (if out of reach), look again, and pick a brick, with a bounded retry.

        The task ends ``held`` or ``failed``. ``match_class``: the brick seen again must be of its
        reported class (see :meth:`_relook`).
        """
        rig, cfg = self.rig, self.cfg
        rep = task.report
        xy = task.last_seen_xy_m
        if not within_reach(self.rig, xy):
            approach_point(self.rig, xy, cfg.arm.pick_distance_m)
        near_m, fallen_m = cfg.mission.relook_radius_m, cfg.mission.slip_search_m
        if not self._relook(task, match_class) and not self._search_again(task, match_class, near_m):
            self.fail(task, "not seen again where it was before picking, nor found around it")
            return
        area, cls = rep.area, rep.estimated_class
        picked = pick(rig.arm, rig.gripper, rig.estimated_pose(), grasp_plan_for(task.report, task.view, self.cfg.arm))
        attempts, arm_time = 1, picked.duration_s
        while not picked.success and attempts < cfg.arm.max_pick_attempts:
            # Bounded retry: re-localize (the base may have crept), look again (the miss may have
            # pushed the brick), grasp again.
            self.log.event("retry", f"area {area}: {picked.reason}; re-localizing and trying again", area)
            rig.loop.relocalize(cfg.base.arrival_check_time_s)
            # A brick that left the fingers may have fallen farther than a miss pushes one.
            if not self._relook(task, match_class) and not self._search_again(task, match_class, fallen_m):
                self.fail(task, f"not seen again after a failed grasp ({picked.reason}), nor found around it")
                return
            picked = pick(
                rig.arm, rig.gripper, rig.estimated_pose(), grasp_plan_for(task.report, task.view, self.cfg.arm)
            )
            attempts += 1
            arm_time += picked.duration_s
        if not picked.success:
            self.fail(task, f"pick failed after {attempts} attempt(s): {picked.reason}")
            return
        task.arm_time_s, task.outcome, task.state = round(arm_time, 6), "picked", HELD
        self.log.event("picked", f"area {area}: class {cls} picked in {picked.duration_s:.2f} s", area)

    def store(self, task: BrickTask, approach: bool) -> None:
        """Drop the held brick into the basket of its estimated class (driving there if asked), and
        check with the camera that it landed there.

        A brick seen beside its basket is picked up and dropped again, at most
        ``mission.max_drop_attempts`` drops in all. The task ends ``stored``, ``failed``, or
        ``slipped`` when the brick fell out of the gripper on the way.
        """
        rig, cfg = self.rig, self.cfg
        rep = task.report
        basket_xy = rig.map.baskets_xy[rep.estimated_class]

        def to_basket() -> None:
            approach_point(rig, basket_xy, cfg.arm.basket_stop_distance_m)

        re_approached = False
        while True:
            if approach and not self.carrying(task, to_basket):
                return
            if rig.gripper.reading().lost:
                task.state = SLIPPED
                return
            before_m, _ = fresh_upper_depth(rig, self.log)
            est = self.landmarks.observe(before_m, rig.estimated_pose(), cfg.base.arrival_check_time_s)
            stored = store(rig.arm, est, basket_xy, cfg.baskets)
            if not stored.success and not approach and not re_approached:
                # Standing where it picked the brick up again, beside the basket: go to the basket's stop.
                re_approached = approach = True
                continue
            if not stored.success:
                self.fail(task, f"store failed: {stored.reason}")
                return
            task.drops += 1
            check = check_landing(rig, self.log, before_m, basket_xy)
            task.arm_time_s = round((task.arm_time_s or 0.0) + stored.duration_s, 6)
            if check.landed == "in_basket":
                task.outcome, task.state = "stored", STORED
                self.log.event("dropped", f"class {rep.estimated_class} dropped into its basket (seen there)", rep.area)
                return
            task.state = SEEN
            if check.landed == "not_seen":
                # It left the fingers on the way over, or bounced out of the view: search around.
                self._pick_up_missed(task, basket_xy, basket_xy, "dropped; not seen in its basket nor found near it")
                if not task.holding:
                    return
                approach = not within_reach(self.rig, basket_xy)
                continue
            x, y = check.outside_xy_world_m
            self.log.event(
                "missed", f"class {rep.estimated_class} landed beside its basket near ({x:.3f}, {y:.3f})", rep.area
            )
            if task.drops >= cfg.mission.max_drop_attempts:
                self.fail(task, f"landed beside its basket {task.drops} time(s)")
                return
            self._pick_up_missed(task, (x, y), basket_xy, "landed beside its basket; not found there")
            if not task.holding:
                return
            approach = not within_reach(self.rig, basket_xy)

    def recover(self, task: BrickTask) -> None:
        """The brick slipped out on the way: back up, find it where it fell, pick it up again.

        It falls from the carry pose over the base's front and, the base still braking, lands some
        0.3-0.65 m ahead of it; backing up ``mission.slip_backup_m`` puts that strip under the
        upper camera. The task ends ``held`` or ``failed``.
        """
        rig, m = self.rig, self.cfg.mission
        rep = task.report
        rig.arm.set_gripper(GRIPPER_MAX_OPENING_M)
        self.log.event("slipped", f"class {rep.estimated_class} slipped out of the gripper; looking for it", rep.area)
        rig.loop.hold(m.slip_settle_time_s)  # let it come to rest
        x, y, yaw = rig.estimated_pose()
        fell_xy = (x + m.slip_fall_ahead_m * math.cos(yaw), y + m.slip_fall_ahead_m * math.sin(yaw))
        rig.driver.reverse(m.slip_backup_m)
        est = rig.loop.relocalize(self.cfg.base.arrival_check_time_s)
        look = self._look((est.x_m, est.y_m, est.yaw_rad))
        self._pick_up_near(
            task,
            fell_xy,
            look,
            "slipped out of the gripper while carrying; not found where it fell",
            # Of its class, or outside every area: only bricks that got away lie there (a fallen
            # brick may rest in another pose and look like another class).
            accept=lambda s: s.class_index == rep.estimated_class or not in_an_area(rig, s.xy_world_m),
        )

    def carrying(self, task: BrickTask, motion: Callable[[], object]) -> bool:
        """Run a motion of the base with ``task``'s brick in the gripper; False, the task
        ``slipped``, when the brick fell out on the way (the gripper's signal stopped the base)."""
        try:
            motion()
        except MotionInterrupted:
            task.state = SLIPPED
            return False
        return True

    def fail(self, task: BrickTask, reason: str) -> None:
        """Give a brick up: its outcome says why, and the mission records the failure. A brick still
        in the gripper is let go of, or it would be carried on as if it were being delivered."""
        if task.holding:
            self.rig.arm.set_gripper(GRIPPER_MAX_OPENING_M)
        task.outcome, task.state = reason, FAILED
        self.log.fail(reason, task.report.area)

    # --- helpers -------------------------------------------------------------------------------
    def _pick_up_missed(self, task: BrickTask, near_xy: tuple[float, float], basket_xy, not_found: str) -> None:
        """A brick that landed beside its basket: find it near where the drop check saw it, pick it up."""
        half = self.cfg.baskets.outer_half_size_m
        look = self._look(self.rig.estimated_pose())
        # Any class: the drop check saw the brick arrive there, and beside a wall it may look different.
        # Seen from above, the basket's own walls look like a brick: nothing on it counts.
        self._pick_up_near(
            task,
            near_xy,
            look,
            not_found,
            accept=lambda s: max(abs(s.xy_world_m[0] - basket_xy[0]), abs(s.xy_world_m[1] - basket_xy[1])) > half,
            match_class=False,
        )

    def _pick_up_near(self, task, near_xy, look: LookResult, not_found: str, accept, match_class=True) -> None:
        """Pick a lost brick up again: the detection of ``look`` nearest ``near_xy`` within
        ``mission.slip_search_m`` that ``accept`` takes; fails with reason ``not_found`` when none is."""
        radius = self.cfg.mission.slip_search_m
        found = nearest(look, near_xy, radius, accept)
        if found is None:
            found = search(self.rig, self.log, self._look, near_xy, radius, accept, known_bricks(self.tasks, task))
        if found is None:
            self.fail(task, f"{not_found} (searched from {self.cfg.mission.search_looks} more viewpoint(s))")
            return
        task.view = found
        self.pick(task, match_class)

    def _search_again(self, task: BrickTask, match_class: bool, radius_m: float) -> bool:
        """Search around a brick not seen again where it was; the task's view is what was found."""
        cls = task.report.estimated_class
        ok = lambda s: s.class_index == cls or not match_class  # noqa: E731
        task.view = search(
            self.rig, self.log, self._look, task.last_seen_xy_m, radius_m, ok, known_bricks(self.tasks, task)
        )
        if task.view is not None and not within_reach(self.rig, task.view.xy_world_m):
            approach_point(self.rig, task.view.xy_world_m, self.cfg.arm.pick_distance_m)
            return self._relook(task, match_class)
        return task.view is not None

    def _relook(self, task: BrickTask, match_class: bool = True) -> bool:
        """Look again at a brick about to be picked; the grasp is planned from this view.

        The brick may have been pushed since the area was explored, and a fresh look from where the
        base stands now measures it in the same frame the arm will use (a biased pose estimate then
        cancels out). The report (OUTPUT.txt) keeps what exploration found. Whether a brick of its
        class (of any class, without ``match_class``) is seen near where it was.
        """
        rep = task.report
        expected = task.last_seen_xy_m
        look = self._look(self.rig.estimated_pose())
        near = [
            s
            for s in look.seen
            if (s.class_index == rep.estimated_class or not match_class)
            and math.dist(s.xy_world_m, expected) <= self.cfg.mission.relook_radius_m
        ]
        if not near:
            return False
        s = min(near, key=lambda s: math.dist(s.xy_world_m, expected))
        moved = math.dist(s.xy_world_m, expected)
        if moved > MOVED_EVENT_M:
            self.log.event(
                "relooked", f"area {rep.area}: class {rep.estimated_class} moved {1000 * moved:.0f} mm", rep.area
            )
        task.view = s
        return True
