"""One episode of the mission: build the scene, run the assignment's strategy, collect results."""

from __future__ import annotations

import time

from legocli.config import Config
from legocli.control.estimator import PoseEstimate
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import WorldSpec
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.mission.clock import ControlLoop
from legocli.mission.drive import BaseDriver
from legocli.mission.look import Eyes, LookResult, in_area
from legocli.mission.results import AreaVisit, BrickReport, EpisodeResult, Event
from legocli.mission.seeds import EPISODE_STREAM, child_rng
from legocli.planning.turn_drive_turn import stop_pose_facing
from legocli.sim.scene import Scene
from legocli.sim.sensors import PoseSensor


class Episode:
    """A run of one assignment on one world.

    Args:
        cfg: configuration.
        map_spec: the map.
        world: the settled world (bricks with their true poses).
        seed: the run's seed; the episode's noise comes from its episode stream.
    """

    def __init__(self, cfg: Config, map_spec: MapSpec, world: WorldSpec, seed: int) -> None:
        self.cfg = cfg
        self.map = map_spec
        self.world = world
        self.seed = seed
        self.rng = child_rng(seed, EPISODE_STREAM)
        self.result = EpisodeResult(assignment=cfg.mission.assignment, seed=seed)
        self.looks: list[tuple[int, float, LookResult]] = []

    def event(self, kind: str, message: str, area: int | None = None) -> None:
        """Record a mission event at the current simulated time."""
        self.result.events.append(Event(round(self.loop.mission_time_s, 6), kind, message, area))

    def run(self) -> EpisodeResult:
        """Build the scene, run the mission, and return the (unscored) result."""
        t_setup = time.perf_counter()
        cfg = self.cfg
        with Scene(cfg, self.world.bricks) as scene:
            sx, sy = self.map.start_xy
            robot = scene.add_robot(sx, sy, cfg.base.start_yaw_rad)
            robot.reset_arm(CARRY_Q_RAD, 0.085)
            # Let the robot come to rest on its wheels before the clock starts.
            scene.step(round(0.5 / cfg.sim.physics_dt_s))
            sensor = PoseSensor(robot, self.rng, cfg.base.pose_noise_xy_m, cfg.base.pose_noise_yaw_rad)
            self.loop = ControlLoop(cfg, scene, sensor, PoseEstimate(sx, sy, cfg.base.start_yaw_rad))
            self.driver = BaseDriver(self.loop, cfg.base)
            self.eyes = Eyes(cfg)
            self.scene = scene
            t_start = time.perf_counter()
            self.result.setup_wall_time_s = t_start - t_setup
            self.event("start", f"assignment {cfg.mission.assignment}, seed {self.seed}")
            self._assignment1()
            self.result.wall_time_s = time.perf_counter() - t_start
            self.result.mission_time_s = self.loop.mission_time_s
            self.result.mission_steps = scene.steps - self.loop.mission_start_step
            self.event("end", "mission finished" if self.result.completed else "mission incomplete")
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
        corrections = self.driver.arrive(*target)
        if corrections:
            self.event("corrected", f"area {area}: heading corrected {corrections} time(s) on arrival", area)
        est = self.loop.relocalize(self.cfg.base.relocalize_time_s)
        est_pose = (est.x_m, est.y_m, est.yaw_rad)
        self.event("arrived", f"area {area} at ({est.x_m:.3f}, {est.y_m:.3f})", area)
        look = self.eyes.look(self.scene, est_pose)
        self.looks.append((area, self.loop.mission_time_s, look))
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
        return look

    def _assignment1(self) -> None:
        """Visit the areas in order; report the one brick of each (report §2.0.1)."""
        radius = self.world.area_radius_m
        for area in range(1, len(self.map.areas_xy) + 1):
            look = self._visit(area)
            centre = self.map.areas_xy[area - 1]
            inside = [s for s in look.seen if in_area(s.xy_world_m, centre, radius)]
            if not inside:
                self.result.failures.append(f"area {area}: no brick detected")
                self.event("failed", f"area {area}: no brick detected", area)
                continue
            # One brick per area in assignment 1: the detection nearest the centre is it.
            best = min(inside, key=lambda s: (s.xy_world_m[0] - centre[0]) ** 2 + (s.xy_world_m[1] - centre[1]) ** 2)
            self.result.reports.append(
                BrickReport(
                    area=area,
                    estimated_class=best.class_index,
                    class_confidence=best.confidence,
                    estimated_xy_m=best.xy_world_m,
                    estimated_yaw_rad=best.yaw_rad,
                    seen_at_s=round(self.loop.mission_time_s, 6),
                )
            )
            x, y = best.xy_world_m
            self.event("classified", f"area {area}: class {best.class_index} at ({x:.4f}, {y:.4f})", area)
