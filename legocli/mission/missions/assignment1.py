"""Assignment 1 (report §2.0.1): visit the areas in order; find, localize and classify the one brick of each.

The world: one standing brick per area, random class, yaw and position inside the area. Success:
every brick classified and localized within 10 mm. OUTPUT.txt: the original's plain lines.
"""

from __future__ import annotations

import numpy as np

from legocli.config import Config
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import BrickPlacement
from legocli.mission.handler import BrickHandler, BrickTask
from legocli.mission.log import MissionLog
from legocli.mission.look import LookResult
from legocli.mission.missions.base import Mission
from legocli.mission.rig import Rig, RigNeeds
from legocli.mission.sampling import sample_assignment1


def report_one(handler: BrickHandler, log: MissionLog, area: int, look: LookResult) -> list[BrickTask]:
    """Report the one brick of an area: the detection inside it nearest its centre.

    Returns:
        Its task, or no task (a failure recorded) when nothing was detected inside the area.
    """
    centre = handler.rig.map.areas_xy[area - 1]
    inside = handler.bricks_in_area(area, look)
    if not inside:
        log.fail("no brick detected", area)
        return []
    best = min(inside, key=lambda s: (s.xy_world_m[0] - centre[0]) ** 2 + (s.xy_world_m[1] - centre[1]) ** 2)
    return [handler.report(area, best)]


class Assignment1(Mission):
    """Find, localize and classify one brick per area."""

    number = 1
    needs = RigNeeds(arm=False, baskets=False)
    output_format = "plain"

    def sample_bricks(self, map_spec: MapSpec, cfg: Config, rng: np.random.Generator) -> list[BrickPlacement]:
        """One standing brick per area (:func:`legocli.mission.sampling.sample_assignment1`)."""
        return sample_assignment1(map_spec, cfg, rng)

    def run(self, rig: Rig, handler: BrickHandler, log: MissionLog) -> None:
        """Visit the areas in order and report the one brick of each."""
        for area in range(1, len(rig.map.areas_xy) + 1):
            report_one(handler, log, area, handler.visit(area))


MISSION = Assignment1()
