"""What an episode produced: the robot's beliefs, the visits, events; plain data for formats/."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Event:
    """A mission event at a simulated time (arrived, looked, detected, classified, failed, ...)."""

    time_s: float
    kind: str
    message: str
    area: int | None = None


@dataclass(frozen=True)
class BrickReport:
    """One brick as the robot believes it to be (never from ground truth)."""

    area: int
    estimated_class: int
    class_confidence: float
    estimated_xy_m: tuple[float, float]
    estimated_yaw_rad: float
    seen_at_s: float
    arm_time_s: float | None = None
    outcome: str = "reported"
    estimated_pose: str = "standing"
    grasp_yaw_rad: float | None = None
    grasp_width_m: float | None = None
    top_height_m: float | None = None


@dataclass(frozen=True)
class AreaVisit:
    """One stop at an area: where the robot meant to stop, believed it stopped, and really stopped."""

    area: int
    arrival_time_s: float
    target_pose: tuple[float, float, float]
    estimated_pose: tuple[float, float, float]
    true_pose: tuple[float, float, float]
    detections: int


@dataclass
class EpisodeResult:
    """Everything one episode produced, before scoring."""

    assignment: int
    seed: int
    reports: list[BrickReport] = field(default_factory=list)
    visits: list[AreaVisit] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    mission_time_s: float = 0.0
    mission_steps: int = 0
    wall_time_s: float = 0.0
    setup_wall_time_s: float = 0.0
    final_bricks: list[dict] = field(default_factory=list)
    route_length_m: float | None = None
    faults: list[dict] = field(default_factory=list)
    truth_when_seen: list[list[tuple] | None] = field(default_factory=list)
    """Per report, the bricks' true poses when it was made (scoring only; see ``BrickTask``)."""

    @property
    def completed(self) -> bool:
        """True when the mission did all its work (no recorded failure)."""
        return not self.failures
