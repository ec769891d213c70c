"""Handling bricks: look at an area, pick a brick, store it, recover it when it got away.

Every brick the robot reports becomes a :class:`BrickTask`, which owns what happens to it: its
latest sighting (the next grasp is planned from it), its drops, its arm time and its outcome.
:class:`BrickHandler`'s operations move a task along ``seen -> held -> stored``; when one cannot,
the task ends ``failed`` with the reason (recorded once, in the mission's failures), or
``slipped`` when the brick fell out of the gripper on the way, for :meth:`BrickHandler.recover`.
That is the one way a failure is told: a task's state and outcome, never an exception or a flag
returned on the side.

Storing checks every drop with the upper camera; a brick seen beside its basket is picked up and
dropped again in one bounded loop (at most ``mission.max_drop_attempts`` drops).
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
from legocli.mission.pick import GraspPlan, pick, plan_grasp, plan_measured_grasp, store
from legocli.mission.relocalize import LookFrame, Relocalizer
from legocli.mission.results import AreaVisit, BrickReport
from legocli.mission.rig import Rig
from legocli.mission.task import FAILED, HELD, SEEN, SLIPPED, STORED, BrickTask
from legocli.perception.dropcheck import check_drop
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
        self.tasks.append(task)
        self.landmarks.track(task, self._look_frame)
        x, y = seen.xy_world_m
        self.log.event("classified", f"area {area}: class {seen.class_index} ({seen.pose}) at ({x:.4f}, {y:.4f})", area)
        return task

    def _look(self, est_pose: tuple[float, float, float]) -> LookResult:
        # The lower camera only for the CNN: nobody else looks at it. Never for an observer (the
        # trace, a live view): a render and its camera faults' random draws would change the run.
        lower = self.cfg.vision.classifier != "geometry"
        return self.rig.eyes.look(self.rig.scene, est_pose, self.rig.faults.perturb_image, lower)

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
                self.rig.grasp.release()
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
        rig.faults.nudge_brick_near(xy)
        if not self._relook(task, match_class):
            self.fail(task, "not seen again where it was before picking")
            return
        area, cls = rep.area, rep.estimated_class
        picked = pick(rig.arm, rig.grasp, rig.estimated_pose(), self._grasp_plan(task))
        attempts, arm_time = 1, picked.duration_s
        while not picked.success and attempts < cfg.arm.max_pick_attempts:
            # Bounded retry: re-localize (the base may have crept), look again (the miss may have
            # pushed the brick), grasp again.
            self.log.event("retry", f"area {area}: {picked.reason}; re-localizing and trying again", area)
            rig.loop.relocalize(cfg.base.arrival_check_time_s)
            if not self._relook(task, match_class):
                self.fail(task, f"not seen again after a failed grasp ({picked.reason})")
                return
            picked = pick(rig.arm, rig.grasp, rig.estimated_pose(), self._grasp_plan(task))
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

        while True:
            if approach and not self.carrying(task, to_basket):
                return
            if rig.grasp.slipped():
                task.state = SLIPPED
                return
            est = rig.estimated_pose()
            before_m, _ = rig.eyes.upper_depth(rig.scene, est, rig.faults.perturb_image)
            est = self.landmarks.observe(before_m, est, cfg.base.arrival_check_time_s)
            release_xy = rig.faults.release_point(basket_xy, est[:2])
            stored = store(rig.arm, rig.grasp, est, basket_xy, cfg.baskets, release_xy)
            if not stored.success:
                self.fail(task, f"store failed: {stored.reason}")
                return
            task.drops += 1
            after_m, T_world_upper_est = rig.eyes.upper_depth(rig.scene, rig.estimated_pose(), rig.faults.perturb_image)
            v = cfg.vision
            check = check_drop(
                before_m,
                after_m,
                rig.eyes.upper_model,
                T_world_upper_est,
                basket_xy,
                cfg.baskets.inner_size_m,
                v.drop_check_min_rise_m,
                v.drop_check_min_px,
            )
            task.arm_time_s = round((task.arm_time_s or 0.0) + stored.duration_s, 6)
            if check.landed == "in_basket":
                task.outcome, task.state = "stored", STORED
                self.log.event("dropped", f"class {rep.estimated_class} dropped into its basket (seen there)", rep.area)
                return
            task.state = SEEN
            if check.landed == "not_seen":
                self.fail(task, "dropped, but not seen in its basket or beside it")
                return
            x, y = check.outside_xy_world_m
            self.log.event(
                "missed", f"class {rep.estimated_class} landed beside its basket near ({x:.3f}, {y:.3f})", rep.area
            )
            if task.drops >= cfg.mission.max_drop_attempts:
                self.fail(task, f"landed beside its basket {task.drops} time(s)")
                return
            self._pick_up_missed(task, (x, y), basket_xy)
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
        rig.grasp.release()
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
            accept=lambda s: s.class_index == rep.estimated_class,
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
        """Give a brick up: its outcome says why, and the mission records the failure."""
        task.outcome, task.state = reason, FAILED
        self.log.fail(reason, task.report.area)

    # --- helpers -------------------------------------------------------------------------------
    def _pick_up_missed(self, task: BrickTask, near_xy: tuple[float, float], basket_xy) -> None:
        """A brick that landed beside its basket: find it near where the drop check saw it, pick it up."""
        half = self.cfg.baskets.outer_half_size_m
        look = self._look(self.rig.estimated_pose())
        # Any class: the drop check saw the brick arrive there, and beside a wall it may look different.
        # Seen from above, the basket's own walls look like a brick: nothing on it counts.
        self._pick_up_near(
            task,
            near_xy,
            look,
            "landed beside its basket; not found there",
            accept=lambda s: max(abs(s.xy_world_m[0] - basket_xy[0]), abs(s.xy_world_m[1] - basket_xy[1])) > half,
            match_class=False,
        )

    def _pick_up_near(self, task, near_xy, look: LookResult, not_found: str, accept, match_class=True) -> None:
        """Pick a lost brick up again: the detection of ``look`` nearest ``near_xy`` within
        ``mission.slip_search_m`` that ``accept`` takes; fails with reason ``not_found`` when none is."""
        radius = self.cfg.mission.slip_search_m
        found = [s for s in look.seen if math.dist(s.xy_world_m, near_xy) < radius and accept(s)]
        if not found:
            self.fail(task, not_found)
            return
        task.view = min(found, key=lambda s: math.dist(s.xy_world_m, near_xy))
        self.pick(task, match_class)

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

    def _grasp_plan(self, task: BrickTask) -> GraspPlan:
        """The grasp of a brick from its latest view: perception's measured grasp, or the
        catalogue's for its class and pose."""
        rep, v = task.report, task.view
        if v is not None:
            xy, yaw, pose = v.xy_world_m, v.yaw_rad, v.pose
            measured = (v.grasp_width_m, v.grasp_yaw_rad, v.top_height_m)
        else:
            xy, yaw, pose = rep.estimated_xy_m, rep.estimated_yaw_rad, rep.estimated_pose
            measured = (rep.grasp_width_m, rep.grasp_yaw_rad, rep.top_height_m)
        if all(m is not None and math.isfinite(m) for m in measured):
            width, closing_yaw, top = measured
            return plan_measured_grasp(xy, closing_yaw, width, top, self.cfg.arm)
        return plan_grasp(xy, yaw, rep.estimated_class, pose, self.cfg.arm)
