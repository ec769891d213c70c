"""One episode: build the rig its mission needs, run the mission on it, collect the (unscored) result."""

from __future__ import annotations

import time
from collections.abc import Callable

from legocli.config import Config
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import WorldSpec
from legocli.mission.clock import MissionTimeout
from legocli.mission.handler import BrickHandler
from legocli.mission.log import MissionLog
from legocli.mission.missions import get_mission
from legocli.mission.results import EpisodeResult
from legocli.mission.rig import RecorderFactory, Rig, build_rig


def _nothing(rig: Rig) -> None:
    """The default ``on_ready``."""


class Episode:
    """A run of one mission on one world.

    Args:
        cfg: configuration (``cfg.mission.assignment`` picks the mission).
        map_spec: the map.
        world: the settled world (bricks with their true poses).
        seed: the run's seed; the episode's noise comes from its episode stream.
        recorder_factory: ``scene -> observer`` (the trace, a live view), attached once the scene
            exists; None for none.
        gui: simulate in PyBullet's window (see :mod:`legocli.sim.gui`).
        on_ready: called with the rig once it is built, before the mission's clock starts (to
            attach a probe, or keep the rig for a look afterwards; it must not steer the robot).
    """

    def __init__(
        self,
        cfg: Config,
        map_spec: MapSpec,
        world: WorldSpec,
        seed: int,
        recorder_factory: RecorderFactory | None = None,
        gui: bool = False,
        on_ready: Callable[[Rig], None] = _nothing,
    ) -> None:
        self.cfg = cfg
        self.map = map_spec
        self.world = world
        self.seed = seed
        self.recorder_factory = recorder_factory
        self.gui = gui
        self.on_ready = on_ready
        self.mission = get_mission(cfg.mission.assignment)

    def run(self) -> EpisodeResult:
        """Build the rig, run the mission, and return the (unscored) result."""
        cfg, mission = self.cfg, self.mission
        mission.check(cfg)
        t_setup = time.perf_counter()
        result = EpisodeResult(assignment=cfg.mission.assignment, seed=self.seed)
        rig_parts = build_rig(cfg, self.map, self.world, self.seed, mission.needs, self.recorder_factory, self.gui)
        with rig_parts as rig:
            log = MissionLog(result, rig.loop, rig.trace)
            handler = BrickHandler(rig, log)
            self.on_ready(rig)
            t_start = time.perf_counter()
            result.setup_wall_time_s = t_start - t_setup
            log.event("start", f"assignment {cfg.mission.assignment}, seed {self.seed}")
            try:
                mission.run(rig, handler, log)
            except MissionTimeout as out_of_time:
                # Wherever the mission was, it stops here; the outputs say what it did until then.
                log.fail(str(out_of_time))
            result.wall_time_s = time.perf_counter() - t_start
            result.mission_time_s = rig.loop.mission_time_s
            result.mission_steps = rig.scene.steps - rig.loop.mission_start_step
            result.reports = [task.final_report() for task in handler.tasks]
            result.truth_when_seen = [task.truth_when_seen for task in handler.tasks]
            log.event("end", "mission finished" if result.completed else "mission incomplete")
            result.faults = rig.faults.summary()
            result.final_bricks = [
                {
                    "class": s.brick_class,
                    "position": list(s.position_m),
                    "orientation_xyzw": list(s.orientation_xyzw),
                }
                for s in rig.scene.brick_states()
            ]
        return result
