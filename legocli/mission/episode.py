"""One episode of the mission: build the scene, run the assignment's strategy, collect results."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from legocli.config import Config
from legocli.control.estimator import PoseEstimate
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import WorldSpec
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.mission.arm import GRIPPER_MAX_OPENING_M, ArmDriver
from legocli.mission.assignment3 import Assignment3
from legocli.mission.clock import ControlLoop, MissionTimeout
from legocli.mission.drive import BaseDriver, MotionInterrupted
from legocli.mission.look import Eyes, LookResult, Seen, in_area, with_probabilities
from legocli.mission.pick import pick, plan_grasp, plan_measured_grasp, store
from legocli.mission.results import AreaVisit, BrickReport, EpisodeResult, Event
from legocli.mission.seeds import EPISODE_STREAM, FAULT_STREAM, child_rng
from legocli.perception.dropcheck import check_drop
from legocli.planning.stops import clear_stop_pose
from legocli.planning.turn_drive_turn import stop_pose_facing
from legocli.sim.faults import FaultInjector
from legocli.sim.grasp import Grasp
from legocli.sim.scene import Scene
from legocli.sim.sensors import PoseSensor


class Episode:
    """A run of one assignment on one world.

    Args:
        cfg: configuration.
        map_spec: the map.
        world: the settled world (bricks with their true poses).
        seed: the run's seed; the episode's noise comes from its episode stream.
        recorder_factory: ``scene -> observer`` (the trace, a live view), attached once the scene exists.
        gui: simulate in PyBullet's window (see :mod:`legocli.sim.gui`).
    """

    def __init__(
        self, cfg: Config, map_spec: MapSpec, world: WorldSpec, seed: int, recorder_factory=None, gui: bool = False
    ) -> None:
        self.cfg = cfg
        self.gui = gui
        self.recorder_factory = recorder_factory
        self.recorder = None
        self._pick_views: dict[int, Seen] = {}
        self._drops: dict[int, int] = {}  # report index -> drops so far
        self.map = map_spec
        self.world = world
        self.seed = seed
        self.rng = child_rng(seed, EPISODE_STREAM)
        self.result = EpisodeResult(assignment=cfg.mission.assignment, seed=seed)

    def event(self, kind: str, message: str, area: int | None = None) -> None:
        """Record a mission event at the current simulated time."""
        event = Event(round(self.loop.mission_time_s, 6), kind, message, area)
        self.result.events.append(event)
        if self.recorder is not None:
            self.recorder.on_event(event)

    def run(self) -> EpisodeResult:
        """Build the scene, run the mission, and return the (unscored) result."""
        t_setup = time.perf_counter()
        cfg = self.cfg
        with Scene(cfg, self.world.bricks, gui=self.gui) as scene:
            if cfg.mission.assignment >= 2:
                scene.add_baskets(self.map.baskets_xy)
            sx, sy = self.map.start_xy
            robot = scene.add_robot(sx, sy, cfg.base.start_yaw_rad)
            robot.reset_arm(CARRY_Q_RAD, cfg.arm.start_gripper_opening_m)
            # Let the robot come to rest on its wheels before the clock starts.
            scene.step(round(cfg.mission.start_settle_time_s / cfg.sim.physics_dt_s))
            sensor = PoseSensor(robot, self.rng, cfg.base.pose_noise_xy_m, cfg.base.pose_noise_yaw_rad)
            self.faults = None
            if cfg.faults.enabled:
                self.faults = FaultInjector(scene, robot, cfg.faults, child_rng(self.seed, FAULT_STREAM))
                sensor = self.faults.wrap_pose_sensor(sensor)
            self.loop = ControlLoop(cfg, scene, sensor, PoseEstimate(sx, sy, cfg.base.start_yaw_rad))
            if self.faults is not None:
                self.loop.on_step.append(lambda loop: self.faults.on_control_step(loop.mission_time_s))
            self.driver = BaseDriver(self.loop, cfg.base)
            self.eyes = Eyes(cfg)
            if cfg.mission.assignment >= 2:
                self.arm = ArmDriver(self.loop, cfg.arm, self.rng)
                self.grasp = Grasp(robot, list(scene.brick_bodies))
                if self.faults is not None:
                    self.faults.grasp = self.grasp
                    # The gripper's object-lost signal stops the base at once.
                    self.driver.should_stop = self.grasp.slipped
            self.scene = scene
            if self.recorder_factory is not None:
                # The trace samples the state from the loop's hooks; it never steers the robot.
                self.recorder = self.recorder_factory(scene)
                self.loop.on_step.append(self.recorder.on_control_step)
                self.recorder.on_control_step(self.loop)
            t_start = time.perf_counter()
            self.result.setup_wall_time_s = t_start - t_setup
            self.event("start", f"assignment {cfg.mission.assignment}, seed {self.seed}")
            try:
                if cfg.mission.assignment == 1:
                    self._assignment1()
                elif cfg.mission.assignment == 2:
                    self._assignment2()
                else:
                    self.assignment3 = Assignment3(self, cfg.mission.strategy)
                    self.assignment3.run()
            except MissionTimeout as out_of_time:
                # Wherever the mission was, it stops here; the outputs say what it did until then.
                self.result.failures.append(str(out_of_time))
                self.event("failed", str(out_of_time))
            if cfg.mission.assignment == 3:
                self.result.route_length_m = self.assignment3.route_cost / 100.0
            self.result.wall_time_s = time.perf_counter() - t_start
            self.result.mission_time_s = self.loop.mission_time_s
            self.result.mission_steps = scene.steps - self.loop.mission_start_step
            self.event("end", "mission finished" if self.result.completed else "mission incomplete")
            if self.faults is not None:
                self.result.faults = self.faults.summary()
            self.result.final_bricks = [
                {
                    "class": s.brick_class,
                    "position": list(s.position_m),
                    "orientation_xyzw": list(s.orientation_xyzw),
                }
                for s in scene.brick_states()
            ]
        return self.result

    # --- strategies --------------------------------------------------------------------------
    def _visit(self, area: int) -> LookResult:
        """Drive to the stop pose of an area (camera over its centre), settle, and look."""
        cx, cy = self.map.areas_xy[area - 1]
        p = self.loop.pose
        target = stop_pose_facing(cx, cy, p.x_m, p.y_m, self.cfg.base.stop_distance_m)
        self.driver.move_to(*target)
        return self._look_at(area, target)

    def _look(self, est_pose: tuple[float, float, float]) -> LookResult:
        perturb = self.faults.perturb_image if self.faults is not None else None
        lower = self.recorder is not None or self.cfg.vision.classifier != "geometry"
        return self.eyes.look(self.scene, est_pose, perturb, lower)

    def _look_at(self, area: int, target: tuple[float, float, float]) -> LookResult:
        """At an area's stop pose: correct the heading, re-localize, look, record the visit."""
        corrections = self.driver.arrive(*target)
        if corrections:
            self.event("corrected", f"area {area}: heading corrected {corrections} time(s) on arrival", area)
        est = self.loop.relocalize(self.cfg.base.relocalize_time_s)
        est_pose = (est.x_m, est.y_m, est.yaw_rad)
        self.event("arrived", f"area {area} at ({est.x_m:.3f}, {est.y_m:.3f})", area)
        look = self._look(est_pose)
        if self.recorder is not None:
            self.recorder.on_look(self.loop.mission_time_s, area, look, self.cfg.cameras)
        self.result.visits.append(
            AreaVisit(
                area=area,
                arrival_time_s=round(self.loop.mission_time_s, 6),
                target_pose=target,
                estimated_pose=est_pose,
                true_pose=self.scene.robot.true_base_pose(),
                detections=len(look.seen),
            )
        )
        self.event("looked", f"area {area}: {len(look.seen)} detection(s)", area)
        return self._second_look(area, target, look)

    def _second_look(self, area: int, target: tuple[float, float, float], look: LookResult) -> LookResult:
        """Look again from a turned viewpoint at the bricks whose class is in doubt, and combine.

        In doubt: fused confidence below the threshold, or the CNN and geometry disagreeing. The
        base turns by a little (the bricks move off the camera's axis, where look-alike classes
        differ in their side walls), re-localizes, looks, and each doubtful brick's probabilities
        are multiplied by those of the nearest detection of the new look; then it turns back.
        """
        vision = self.cfg.vision
        doubtful = [
            i
            for i, s in enumerate(look.seen)
            if s.confidence < vision.second_look_confidence or s.class_index != s.geometry_class
        ]
        if not doubtful:
            return look
        self.event("second_look", f"area {area}: {len(doubtful)} brick(s) in doubt, looking again", area)
        self.driver.turn_to(target[2] + vision.second_look_turn_rad, self.cfg.base.turn_rate_final_radps)
        est = self.loop.relocalize(self.cfg.base.arrival_check_time_s)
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
        self.driver.arrive(*target)
        self.loop.relocalize(self.cfg.base.arrival_check_time_s)
        return replace(look, seen=seen)

    def _report_one(self, area: int, look: LookResult) -> int | None:
        """Report the one brick of an area (assignments 1-2); returns the report's index or None."""
        centre = self.map.areas_xy[area - 1]
        margin = self.cfg.mission.area_margin_m
        inside = [s for s in look.seen if in_area(s.xy_world_m, centre, self.world.area_radius_m, margin)]
        if not inside:
            self.result.failures.append(f"area {area}: no brick detected")
            self.event("failed", f"area {area}: no brick detected", area)
            return None
        # One brick per area: the detection nearest the centre is it.
        best = min(inside, key=lambda s: (s.xy_world_m[0] - centre[0]) ** 2 + (s.xy_world_m[1] - centre[1]) ** 2)
        return self.add_report(area, best)

    def add_report(self, area: int, seen: Seen) -> int:
        """Record what the robot believes about one brick it saw; returns the report's index."""
        self.result.reports.append(
            BrickReport(
                area=area,
                estimated_class=seen.class_index,
                class_confidence=seen.confidence,
                estimated_xy_m=seen.xy_world_m,
                estimated_yaw_rad=seen.yaw_rad,
                seen_at_s=round(self.loop.mission_time_s, 6),
                estimated_pose=seen.pose,
                grasp_yaw_rad=seen.grasp_yaw_rad,
                grasp_width_m=seen.grasp_width_m,
                top_height_m=seen.top_height_m,
            )
        )
        x, y = seen.xy_world_m
        self.event("classified", f"area {area}: class {seen.class_index} ({seen.pose}) at ({x:.4f}, {y:.4f})", area)
        return len(self.result.reports) - 1

    def _assignment1(self) -> None:
        """Visit the areas in order; report the one brick of each (report §2.0.1)."""
        for area in range(1, len(self.map.areas_xy) + 1):
            self._report_one(area, self._visit(area))

    def _assignment2(self) -> None:
        """Visit the areas in order; report, pick and store the one brick of each (report §2.0.2)."""
        for area in range(1, len(self.map.areas_xy) + 1):
            index = self._report_one(area, self._visit(area))
            if index is not None:
                self._collect(index)

    # --- pick and place ------------------------------------------------------------------------
    def _est(self) -> tuple[float, float, float]:
        p = self.loop.pose
        return (p.x_m, p.y_m, p.yaw_rad)

    def _obstacles(self, exclude_xy: tuple[float, float]) -> list[tuple[float, float, float]]:
        """Circles the base must not turn into: the baskets (and areas) other than the target."""
        basket_r = self.cfg.baskets.outer_radius_m
        m = self.cfg.mission
        target_r = m.obstacle_target_radius_m
        out = [(x, y, basket_r) for x, y in self.map.baskets_xy if math.dist((x, y), exclude_xy) > target_r]
        area_r = self.world.area_radius_m + m.obstacle_area_margin_m
        out += [(x, y, area_r) for x, y in self.map.areas_xy if math.dist((x, y), exclude_xy) > target_r]
        return out

    def _approach(self, xy_world_m: tuple[float, float], distance_m: float) -> None:
        """Stand so a point is ``distance_m`` straight ahead, re-localized on arrival."""
        p = self.loop.pose
        target = clear_stop_pose(
            xy_world_m, (p.x_m, p.y_m), distance_m, self._obstacles(xy_world_m), self.cfg.base.turning_radius_m
        )
        self.driver.move_to(*target)
        self.driver.arrive(*target)
        self.loop.relocalize(self.cfg.base.arrival_check_time_s)

    def _within_reach(self, xy_world_m: tuple[float, float]) -> bool:
        x, y, yaw = self._est()
        dx, dy = xy_world_m[0] - x, xy_world_m[1] - y
        ahead = dx * math.cos(yaw) + dy * math.sin(yaw)
        side = -dx * math.sin(yaw) + dy * math.cos(yaw)
        arm = self.cfg.arm
        return arm.reach_min_m <= ahead <= arm.reach_max_m and abs(side) <= arm.reach_lateral_m

    def _collect(self, index: int) -> None:
        """Pick the reported brick and drop it into the basket of its estimated class."""
        if not self._pick_report(index):
            return
        try:
            self._store_report(index, approach=True)
        except MotionInterrupted:
            if self.recover_slip(index):
                self._collect_stored(index)

    def _collect_stored(self, index: int) -> None:
        try:
            self._store_report(index, approach=True)
        except MotionInterrupted:
            self.grasp.release()
            self._fail(index, self.result.reports[index].area, "slipped out of the gripper twice while carrying")

    def recover_slip(self, index: int) -> bool:
        """The brick slipped out on the way: back up, find it where it fell, pick it up again (once).

        It falls from the carry pose over the base's front and, the base still braking, lands some
        0.3-0.65 m ahead of it; backing up 0.3 m puts that strip under the upper camera. Returns
        True when the brick is held again.
        """
        rep = self.result.reports[index]
        self.grasp.release()
        self.arm.set_gripper(GRIPPER_MAX_OPENING_M)
        self.event("slipped", f"class {rep.estimated_class} slipped out of the gripper; looking for it", rep.area)
        self.loop.hold(self.cfg.mission.slip_settle_time_s)  # let it come to rest
        x, y, yaw = self._est()
        ahead = self.cfg.mission.slip_fall_ahead_m
        fell_xy = (x + ahead * math.cos(yaw), y + ahead * math.sin(yaw))
        self.driver.reverse(self.cfg.mission.slip_backup_m)
        est = self.loop.relocalize(self.cfg.base.arrival_check_time_s)
        look = self._look((est.x_m, est.y_m, est.yaw_rad))
        return self._pick_up_near(
            index,
            fell_xy,
            look,
            "slipped out of the gripper while carrying; not found where it fell",
            accept=lambda s: s.class_index == rep.estimated_class,
        )

    def _pick_up_near(self, index: int, near_xy, look: LookResult, not_found: str, accept, match_class=True) -> bool:
        """Pick a lost brick up again: the detection of ``look`` nearest ``near_xy`` within
        ``mission.slip_search_m`` that ``accept`` takes; fails with reason ``not_found`` when none is."""
        found = [
            s for s in look.seen if math.dist(s.xy_world_m, near_xy) < self.cfg.mission.slip_search_m and accept(s)
        ]
        if not found:
            self._fail(index, self.result.reports[index].area, not_found)
            return False
        self._pick_views[index] = min(found, key=lambda s: math.dist(s.xy_world_m, near_xy))
        return self._pick_report(index, match_class)

    def _relook(self, index: int, match_class: bool = True) -> bool:
        """Look again at a brick about to be picked; the grasp is planned from this view.

        The brick may have been pushed since the area was explored, and a fresh look from where the
        base stands now measures it in the same frame the arm will use (a biased pose estimate then
        cancels out). The report (OUTPUT.txt) keeps what exploration found. Returns False when no
        brick of its class (of any class, without ``match_class``) is seen near where it was.
        """
        rep = self.result.reports[index]
        last = self._pick_views.get(index)
        expected = last.xy_world_m if last is not None else rep.estimated_xy_m
        look = self._look(self._est())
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
        if moved > 0.005:
            self.event(
                "relooked", f"area {rep.area}: class {rep.estimated_class} moved {1000 * moved:.0f} mm", rep.area
            )
        self._pick_views[index] = s
        return True

    def _grasp_plan(self, index: int):
        """The grasp of a reported brick from its latest view: perception's measured grasp, or the
        catalogue's for its class and pose."""
        rep = self.result.reports[index]
        v = self._pick_views.get(index)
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

    def _pick_report(self, index: int, match_class: bool = True) -> bool:
        """Approach (if out of reach), look again, and pick a reported brick, with a bounded retry.

        ``match_class``: the brick seen again must be of its reported class (see :meth:`_relook`)."""
        rep = self.result.reports[index]
        view = self._pick_views.get(index)
        xy = view.xy_world_m if view is not None else rep.estimated_xy_m  # the latest sighting
        if not self._within_reach(xy):
            self._approach(xy, self.cfg.arm.pick_distance_m)
        if self.faults is not None:
            self.faults.nudge_brick_near(xy)
        if not self._relook(index, match_class):
            self._fail(index, rep.area, "not seen again where it was before picking")
            return False
        rep = self.result.reports[index]
        area, cls = rep.area, rep.estimated_class
        picked = pick(self.arm, self.grasp, self._est(), self._grasp_plan(index))
        attempts, arm_time = 1, picked.duration_s
        while not picked.success and attempts < self.cfg.arm.max_pick_attempts:
            # Bounded retry: re-localize (the base may have crept), look again (the miss may have
            # pushed the brick), grasp again.
            self.event("retry", f"area {area}: {picked.reason}; re-localizing and trying again", area)
            self.loop.relocalize(self.cfg.base.arrival_check_time_s)
            if not self._relook(index, match_class):
                self._fail(index, area, f"not seen again after a failed grasp ({picked.reason})")
                return False
            picked = pick(self.arm, self.grasp, self._est(), self._grasp_plan(index))
            attempts += 1
            arm_time += picked.duration_s
        rep = self.result.reports[index]
        if not picked.success:
            self._fail(index, area, f"pick failed after {attempts} attempt(s): {picked.reason}")
            return False
        self.result.reports[index] = replace(rep, arm_time_s=round(arm_time, 6), outcome="picked")
        self.event("picked", f"area {area}: class {cls} picked in {picked.duration_s:.2f} s", area)
        return True

    def _store_report(self, index: int, approach: bool) -> bool:
        """Drop the held brick into the basket of its estimated class (driving there if asked), and
        check with the camera that it landed there; a brick seen beside the basket is picked up
        and dropped again, at most ``mission.max_drop_attempts`` drops in all."""
        rep = self.result.reports[index]
        basket_xy = self.map.baskets_xy[rep.estimated_class]
        if approach:
            self._approach(basket_xy, self.cfg.arm.basket_stop_distance_m)
        if self.grasp.slipped():
            raise MotionInterrupted()
        est = self._est()
        perturb = self.faults.perturb_image if self.faults is not None else None
        before_m, _ = self.eyes.upper_depth(self.scene, est, perturb)
        release_xy = self.faults.release_point(basket_xy, est[:2]) if self.faults is not None else basket_xy
        stored = store(self.arm, self.grasp, est, basket_xy, self.cfg.baskets, release_xy)
        if not stored.success:
            self._fail(index, rep.area, f"store failed: {stored.reason}")
            return False
        self._drops[index] = self._drops.get(index, 0) + 1
        after_m, T_world_upper_est = self.eyes.upper_depth(self.scene, self._est(), perturb)
        v = self.cfg.vision
        check = check_drop(
            before_m,
            after_m,
            self.eyes.upper_model,
            T_world_upper_est,
            basket_xy,
            self.cfg.baskets.inner_size_m,
            v.drop_check_min_rise_m,
            v.drop_check_min_px,
        )
        rep = self.result.reports[index]
        arm_time = round((rep.arm_time_s or 0.0) + stored.duration_s, 6)
        if check.landed == "in_basket":
            self.result.reports[index] = replace(rep, arm_time_s=arm_time, outcome="stored")
            self.event("dropped", f"class {rep.estimated_class} dropped into its basket (seen there)", rep.area)
            return True
        self.result.reports[index] = replace(rep, arm_time_s=arm_time)
        if check.landed == "not_seen":
            self._fail(index, rep.area, "dropped, but not seen in its basket or beside it")
            return False
        x, y = check.outside_xy_world_m
        self.event("missed", f"class {rep.estimated_class} landed beside its basket near ({x:.3f}, {y:.3f})", rep.area)
        if self._drops[index] >= self.cfg.mission.max_drop_attempts:
            self._fail(index, rep.area, f"landed beside its basket {self._drops[index]} time(s)")
            return False
        return self._pick_up_missed(index, (x, y))

    def _pick_up_missed(self, index: int, near_xy: tuple[float, float]) -> bool:
        """A brick that landed beside its basket: find it near where the drop check saw it, pick it
        up and drop it again (bounded by :meth:`_store_report`'s count of drops)."""
        rep = self.result.reports[index]
        basket_xy = self.map.baskets_xy[rep.estimated_class]
        half = self.cfg.baskets.outer_half_size_m
        look = self._look(self._est())
        # Any class: the drop check saw the brick arrive there, and beside a wall it may look different.
        # Seen from above, the basket's own walls look like a brick: nothing on it counts.
        picked = self._pick_up_near(
            index,
            near_xy,
            look,
            "landed beside its basket; not found there",
            accept=lambda s: max(abs(s.xy_world_m[0] - basket_xy[0]), abs(s.xy_world_m[1] - basket_xy[1])) > half,
            match_class=False,
        )
        if not picked:
            return False
        return self._store_report(index, approach=not self._within_reach(basket_xy))

    def _fail(self, index: int, area: int, reason: str) -> None:
        self.result.reports[index] = replace(self.result.reports[index], outcome=reason)
        self.result.failures.append(f"area {area}: {reason}")
        self.event("failed", f"area {area}: {reason}", area)
