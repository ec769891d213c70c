"""What a mission is: the hooks every assignment fills (after dm_control's tasks and ManiSkill's envs).

A mission declares what its rig needs (:class:`~legocli.mission.rig.RigNeeds`: the arm, the
baskets), how its world is sampled, how it runs on the rig and the brick handler, how it is
scored and how its OUTPUT.txt lines read. The episode (:mod:`legocli.mission.episode`) builds the
rig and calls these hooks; nothing outside a mission's module asks which assignment it is.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from legocli.config import Config
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import BrickPlacement, WorldSpec
from legocli.mission.handler import BrickHandler
from legocli.mission.log import MissionLog
from legocli.mission.results import EpisodeResult
from legocli.mission.rig import Rig, RigNeeds
from legocli.mission.scoring import score


class Mission(ABC):
    """One assignment of the course.

    Class attributes:
        number: the assignment's number (``--assignment``).
        needs: what the rig must hold.
        output_format: the OUTPUT.txt line format (``plain`` or ``area``, see
            :mod:`legocli.formats.output`).
    """

    number: ClassVar[int]
    needs: ClassVar[RigNeeds]
    output_format: ClassVar[str]

    def check(self, cfg: Config) -> None:  # noqa: B027 - a hook; most missions have nothing to check
        """Refuse a configuration the mission cannot run, before anything is built (none by default).

        Raises:
            LegoError: saying what is wrong.
        """

    @abstractmethod
    def sample_bricks(self, map_spec: MapSpec, cfg: Config, rng: np.random.Generator) -> list[BrickPlacement]:
        """The bricks of a random world, before physics settles them (draws from ``rng`` only)."""

    @abstractmethod
    def run(self, rig: Rig, handler: BrickHandler, log: MissionLog) -> None:
        """Do the mission on a rig; what the robot believes and does goes into the handler and the log."""

    def score(self, result: EpisodeResult, world: WorldSpec, cfg: Config) -> dict:
        """Per-brick and per-stop scores, the KPIs and ``success`` (see :func:`legocli.mission.scoring.score`);
        with the baskets' delivery scores when the mission has baskets."""
        if self.needs.baskets:
            return score(result, world, world.map_spec().baskets_xy, cfg.baskets)
        return score(result, world)

    def summary_fields(self, result: EpisodeResult, world: WorldSpec, cfg: Config) -> dict:
        """The mission's own fields of summary.json: its route strategy and the oracle's route
        length (graph metres, from ground truth), None for a mission without a route choice."""
        return {"strategy": None, "oracle_route_length_m": None}
