"""A reported brick as a task: what the robot believes about it, and what has become of it.

A task moves ``seen -> held -> stored``; it ends ``failed`` with the reason as its outcome, or is
``slipped`` (the brick fell out of the gripper on the way) until it is recovered. The handler
(:mod:`legocli.mission.handler`) moves it along.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from legocli.mission.look import Seen
from legocli.mission.results import BrickReport

SEEN, HELD, SLIPPED, STORED, FAILED = "seen", "held", "slipped", "stored", "failed"
"""The states of a :class:`BrickTask`."""


@dataclass
class BrickTask:
    """One reported brick and what has become of it.

    Attributes:
        report: what the robot believes about the brick from exploring (OUTPUT.txt reads it).
        view: the latest sighting, which the next grasp is planned from; None until one is taken.
        drops: drops so far (the first included).
        arm_time_s: arm time of the latest pick plus the stores after it, s; None before a pick.
        outcome: ``reported``, ``picked``, ``stored``, or why the brick was given up.
        state: ``seen``, ``held``, ``slipped``, ``stored`` or ``failed``.
        truth_when_seen: the bricks' true poses (position m, orientation xyzw of each brick's URDF
            frame, in world order) when the report was made: recorded for scoring (a brick nudged
            later is scored against where it was when seen), never read by the mission.
    """

    report: BrickReport
    view: Seen | None = None
    drops: int = 0
    arm_time_s: float | None = None
    outcome: str = "reported"
    state: str = SEEN
    truth_when_seen: list[tuple] | None = None

    @property
    def holding(self) -> bool:
        """The brick is in the gripper."""
        return self.state == HELD

    @property
    def slipped(self) -> bool:
        """The brick fell out of the gripper on the way (see :meth:`BrickHandler.recover`)."""
        return self.state == SLIPPED

    @property
    def failed(self) -> bool:
        """The brick was given up (``outcome`` says why)."""
        return self.state == FAILED

    @property
    def last_seen_xy_m(self) -> tuple[float, float]:
        """Where the brick was last seen (world x, y, metres)."""
        return self.view.xy_world_m if self.view is not None else self.report.estimated_xy_m

    def final_report(self) -> BrickReport:
        """The report with the task's arm time and outcome."""
        return replace(self.report, arm_time_s=self.arm_time_s, outcome=self.outcome)
