"""Assignment 2 (report §2.0.2): as assignment 1, and pick each brick and drop it into the basket of its class.

The world is assignment 1's. Success: every brick in the basket of its true class at the end.
OUTPUT.txt: the original's plain lines.
"""

from __future__ import annotations

import numpy as np

from legocli.config import Config
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import BrickPlacement
from legocli.mission.handler import BrickHandler
from legocli.mission.log import MissionLog
from legocli.mission.missions.assignment1 import report_one
from legocli.mission.missions.base import Mission
from legocli.mission.rig import Rig, RigNeeds
from legocli.mission.sampling import sample_assignment1


class Assignment2(Mission):
    """Find, classify, pick and store one brick per area."""

    number = 2
    needs = RigNeeds(arm=True, baskets=True)
    output_format = "plain"

    def sample_bricks(self, map_spec: MapSpec, cfg: Config, rng: np.random.Generator) -> list[BrickPlacement]:
        """One standing brick per area, as in assignment 1."""
        return sample_assignment1(map_spec, cfg, rng)

    def run(self, rig: Rig, handler: BrickHandler, log: MissionLog) -> None:
        """Visit the areas in order; report, pick and store the one brick of each."""
        for area in range(1, len(rig.map.areas_xy) + 1):
            for task in report_one(handler, log, area, handler.visit(area)):
                handler.collect(task)


MISSION = Assignment2()
