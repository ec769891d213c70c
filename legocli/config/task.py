"""The task's sections of the configuration: perception, baskets, world, mission, trace.

Documented and checked like the robot's sections (see :mod:`legocli.config.robot`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

from legocli.config.check import Bounds, Count, FieldError, NonNegative, Positive, PositiveInt, check_section

STRATEGY_NAMES = ("greedy", "plan")
"""Built-in route strategies; ``mission.strategy`` may also name a plug-in, ``PATH.py:NAME`` or ``module:NAME``."""


@dataclass(frozen=True)
class VisionConfig:
    """Perception thresholds (report ch. 5: bricks bright on a black floor).

    Attributes:
        gray_threshold: [gray level] pixels brighter than this (0-255) may be bricks.
        min_blob_area_px: [px²] smallest blob that counts as a brick.
        min_height_above_ground_m: pixels lower than this above the floor are floor.
        classifier: [choice] geometry (depth only), cnn (the learned classifier) or fused (both).
        cnn_weights: [path] weights file of the CNN; empty for the ones shipped in the package.
        second_look_confidence: [fraction] below this fused confidence, or on disagreement, look again.
        second_look_turn_rad: how far the base turns for the second look.
        second_look_match_radius_m: a detection of the second look this close to a doubtful brick is that brick.
        drop_check_min_rise_m: how much closer a pixel must come to count as a dropped brick.
        drop_check_min_px: [px] how many such pixels make a dropped brick.
    """

    gray_threshold: Annotated[int, Bounds(ge=0, le=255)] = 50
    min_blob_area_px: Count = 20
    min_height_above_ground_m: NonNegative = 0.004
    classifier: Literal["geometry", "cnn", "fused"] = "fused"
    cnn_weights: str | None = None
    # Below this fused confidence (or when geometry and CNN disagree) take a second look from
    # another viewpoint before deciding.
    second_look_confidence: Annotated[float, Bounds(ge=0, le=1)] = 0.9
    second_look_turn_rad: float = 0.15
    second_look_match_radius_m: Positive = 0.03
    drop_check_min_rise_m: Positive = 0.004
    drop_check_min_px: PositiveInt = 30

    def __post_init__(self) -> None:
        check_section(self, "vision")


@dataclass(frozen=True)
class BasketConfig:
    """Baskets: open boxes at the map's basket positions.

    Attributes:
        inner_size_m: side of the basket's inner square.
        wall_height_m: height of its walls.
        wall_thickness_m: thickness of its walls.
    """

    inner_size_m: Positive = 0.30
    wall_height_m: Positive = 0.10
    wall_thickness_m: Positive = 0.01

    def __post_init__(self) -> None:
        check_section(self, "baskets")

    @property
    def outer_half_size_m(self) -> float:
        """Half the side of the basket's outer square (walls included), metres."""
        return self.inner_size_m / 2.0 + self.wall_thickness_m

    @property
    def outer_radius_m(self) -> float:
        """Radius of the circle around the basket's outer square (its corners), metres."""
        return self.outer_half_size_m * math.sqrt(2.0)


@dataclass(frozen=True)
class WorldConfig:
    """World generation.

    Attributes:
        area_radius_m: radius of an area; bricks lie fully inside it.
        drop_height_m: height above the floor from which bricks are dropped to settle.
        settle_time_s: simulated time the dropped bricks settle before the run.
    """

    area_radius_m: Positive = 0.15
    drop_height_m: NonNegative = 0.003
    settle_time_s: Positive = 1.0

    def __post_init__(self) -> None:
        check_section(self, "world")


@dataclass(frozen=True)
class MissionConfig:
    """Mission-level settings.

    Attributes:
        assignment: [number] the course's assignment, 1-3 (set with --assignment).
        strategy: [name] assignment 3's route strategy: greedy, plan, PATH.py:NAME or module:NAME.
        max_mission_time_s: simulated time after which the mission stops, wherever it is (about 2.4
            times the longest episode measured, assignment 3 seed 0's 496 s); see mission/clock.py.
        max_wall_time_s: wall-clock time after which the mission stops (the default of sweep's
            --episode-timeout); within the budget it changes nothing that is simulated.
        relook_radius_m: a brick seen again within this distance of where it was is the same brick.
        slip_backup_m: how far the base backs up to look for a brick that slipped from the gripper.
        slip_search_m: radius around where a slipped brick should have fallen to look for it.
        max_drop_attempts: [drops] drops of one brick at most; a missed one is picked up again.
        start_settle_time_s: standing time before the mission clock starts (the robot comes to rest on its wheels).
        area_margin_m: a detected centre counts as inside an area up to this far beyond its radius.
        obstacle_target_radius_m: approaching a point, a basket or area this close to it is the target, not an
            obstacle to keep clear of.
        obstacle_area_margin_m: an area as an obstacle of the base: its radius plus this margin.
        slip_fall_ahead_m: a brick slipped out on the way is looked for this far ahead of the base.
        slip_settle_time_s: standing time after a slip, for the fallen brick to come to rest.
        search_looks: [looks] viewpoints at most from which a brick that got away is searched for.
        search_turn_rad: searching, the base also looks this far to either side of the point.
        camera_wait_s: how long a camera that delivers no image is waited for before a look.
    """

    assignment: Literal[1, 2, 3] = 3
    strategy: str = "greedy"
    max_mission_time_s: Positive = 1200.0
    max_wall_time_s: Positive = 600.0
    relook_radius_m: Positive = 0.06
    slip_backup_m: NonNegative = 0.3
    # Radius around where a slipped brick should have fallen to look for it (it rolls and bounces).
    slip_search_m: Positive = 1.0
    max_drop_attempts: PositiveInt = 3
    start_settle_time_s: NonNegative = 0.5
    # A brick's half-length: its centre may lie beyond the area's circle while the brick is in it.
    area_margin_m: NonNegative = 0.07
    obstacle_target_radius_m: NonNegative = 0.3
    obstacle_area_margin_m: NonNegative = 0.05
    # It falls from the carry pose over the base's front, the base still braking.
    slip_fall_ahead_m: float = 0.5
    slip_settle_time_s: NonNegative = 1.0
    search_looks: Count = 5
    search_turn_rad: NonNegative = 0.6
    # Outages last 0.5-1.5 s (default profile), 1-3 s (harsh): wait past the longest.
    camera_wait_s: NonNegative = 5.0

    def __post_init__(self) -> None:
        check_section(self, "mission")
        check_strategy(self.strategy)


def check_strategy(value: str) -> None:
    """Refuse a ``mission.strategy`` that is not a built-in name or a plug-in's ``TARGET:NAME`` form.

    Only the form is checked (``PATH.py:NAME``, or ``package.module:NAME`` of dotted identifiers,
    ``NAME`` an identifier); loading the plug-in is the mission's business.
    """
    target, sep, name = value.rpartition(":")
    module = target.endswith(".py") or all(part.isidentifier() for part in target.split("."))
    if value in STRATEGY_NAMES or (sep and target.strip() and module and name.isidentifier()):
        return
    raise FieldError("mission.strategy", value, "greedy, plan, PATH.py:NAME or package.module:NAME")


@dataclass(frozen=True)
class TraceConfig:
    """The run's MCAP trace (``trace.mcap``, see :mod:`legocli.trace`).

    Attributes:
        tf_rate_hz: rate of the recorded poses (/tf, /joint_states), simulated time.
        image_format: [choice] encoding of the recorded camera images: png or jpeg.
        enabled: write a trace at all.
    """

    tf_rate_hz: Positive = 30.0
    image_format: Literal["png", "jpeg"] = "png"
    enabled: bool = True

    def __post_init__(self) -> None:
        check_section(self, "trace")
