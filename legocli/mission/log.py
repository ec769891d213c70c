"""The mission's record as it happens: events at their simulated time, failures, stops."""

from __future__ import annotations

from legocli.mission.clock import ControlLoop
from legocli.mission.results import AreaVisit, EpisodeResult, Event


class MissionLog:
    """Writes events, failures and stops into the episode's result, and hands events to the trace.

    Args:
        result: the episode's result being filled.
        loop: the control loop, whose mission time stamps every event.
        trace: the recorder (or :class:`legocli.mission.rig.NoTrace`).
    """

    def __init__(self, result: EpisodeResult, loop: ControlLoop, trace) -> None:
        self.result = result
        self.loop = loop
        self.trace = trace

    def event(self, kind: str, message: str, area: int | None = None) -> None:
        """Record a mission event at the current simulated time."""
        event = Event(round(self.loop.mission_time_s, 6), kind, message, area)
        self.result.events.append(event)
        self.trace.on_event(event)

    def fail(self, reason: str, area: int | None = None) -> None:
        """Record a failure of the mission: ``area N: reason`` (``reason`` alone without an area) in
        the failures, and a ``failed`` event saying the same."""
        text = f"area {area}: {reason}" if area is not None else reason
        self.result.failures.append(text)
        self.event("failed", text, area)

    def stop(self, visit: AreaVisit) -> None:
        """Record a stop at an area."""
        self.result.visits.append(visit)
