"""Watching a run while it runs: the live Foxglove server, PyBullet's window, pacing to real time.

All of it observes: the loop's ``on_step`` hooks and the episode's recorder calls hand these
observers what happened, and nothing the run computes, draws at random or renders depends on them.
Pacing only waits (wall-clock time), so a watched run gives the same outputs as a plain one.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from legocli.errors import ConfigError

DEFAULT_SPEED = 1.0
"""Simulated seconds per wall-clock second of a watched run."""
MAX_LAG_S = 0.25
"""A run that falls further behind its pace than this (a slow step, a pause) is not hurried to catch up."""


@dataclass(frozen=True)
class WatchOptions:
    """How a run is watched.

    Attributes:
        live_port: TCP port of the live Foxglove WebSocket server on 127.0.0.1; None for none.
        gui: show PyBullet's window.
        speed: simulated seconds per wall-clock second; 0 runs as fast as it can.
    """

    live_port: int | None = None
    gui: bool = False
    speed: float = DEFAULT_SPEED

    def __post_init__(self) -> None:
        if not self.speed >= 0:
            raise ValueError(f"speed must be 0 or more, got {self.speed!r}")

    @property
    def active(self) -> bool:
        """Whether anything watches the run."""
        return self.live_port is not None or self.gui


class Pacer:
    """Holds the loop back so that simulated time runs ``speed`` times as fast as the wall clock.

    Args:
        speed: simulated seconds per wall-clock second (> 0).
        clock: wall-clock seconds (a parameter for tests).
        sleep: waits, s.
    """

    def __init__(
        self,
        speed: float,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if not speed > 0:
            raise ValueError(f"pacing needs a positive speed, got {speed!r}")
        self.speed = speed
        self._clock = clock
        self._sleep = sleep
        self._origin: float | None = None  # wall time at which simulated time 0 is (or would have been) due

    def on_control_step(self, loop) -> None:
        """Control loop hook: wait until the wall clock reaches the step's simulated time / speed."""
        due = loop.mission_time_s / self.speed
        now = self._clock()
        if self._origin is None:
            self._origin = now - due
        wait = self._origin + due - now
        if wait > 0:
            self._sleep(wait)
        elif wait < -MAX_LAG_S:
            self._origin -= wait  # behind by more than a moment: the pace restarts from here

    def shift(self, seconds: float) -> None:
        """The run was held for ``seconds`` of wall time (a pause): keep its pace from where it resumes."""
        if self._origin is not None:
            self._origin += seconds


class Observers:
    """Several observers behind the one the episode attaches (the recorder's interface).

    Each call goes to the members that define it, in order (the trace first).
    """

    def __init__(self, members: Sequence) -> None:
        self.members = list(members)

    def _each(self, name: str, *args) -> None:
        for m in self.members:
            method = getattr(m, name, None)
            if method is not None:
                method(*args)

    def on_control_step(self, loop) -> None:
        """Forwarded to every member that samples the loop."""
        self._each("on_control_step", loop)

    def on_event(self, event) -> None:
        """Forwarded to every member that takes events."""
        self._each("on_event", event)

    def on_look(self, time_s: float, area: int, look, cameras) -> None:
        """Forwarded to every member that takes looks."""
        self._each("on_look", time_s, area, look, cameras)

    def on_plan(self, time_s: float, waypoints_xy) -> None:
        """Forwarded to every member that takes plans."""
        self._each("on_plan", time_s, waypoints_xy)


class Watch:
    """The watchers of one run: started before it (so a busy port or a missing display fails at
    once, before any simulation), attached to its scene, closed after it.

    Args:
        options: what to watch with.

    Raises:
        LegoError: foxglove-sdk missing, the port taken, or no display for ``gui`` (one line each).
    """

    def __init__(self, options: WatchOptions) -> None:
        self.options = options
        self.live = None
        if options.gui:
            from legocli.sim.gui import check_display

            check_display()
        if options.live_port is not None:
            from legocli.trace.live import LiveServer

            self.live = LiveServer(options.live_port)

    @property
    def tap(self):
        """What the trace writer hands every message to (the live server's ``publish``), or None."""
        return None if self.live is None else self.live.publish

    def factory(self, trace_factory: Callable | None, map_spec=None, area_radius_m: float = 0.0) -> Callable:
        """The episode's ``recorder_factory``: the trace's (None when the trace is off), then the watchers.

        ``map_spec`` and ``area_radius_m``: the run's map, outlined in the window.

        Raises:
            ConfigError: a live view of a run whose trace is turned off (the live server sends the trace).
        """
        if trace_factory is None and self.live is not None:
            raise ConfigError("--live serves the trace's messages, and trace.enabled is false")

        def factory(scene):
            members = [] if trace_factory is None else [trace_factory(scene)]
            return Observers(members + self.observers(scene, map_spec, area_radius_m))

        return factory

    def observers(self, scene, map_spec=None, area_radius_m: float = 0.0) -> list:
        """The observers to attach to a run on ``scene`` besides the trace: the window's view, pacing."""
        members: list = []
        pacer = Pacer(self.options.speed) if self.options.active and self.options.speed > 0 else None
        if self.options.gui:
            from legocli.sim.gui import GuiView, draw_map

            if map_spec is not None:
                baskets = map_spec.baskets_xy if getattr(scene, "baskets", None) else []
                draw_map(scene.client, map_spec.areas_xy, area_radius_m, baskets)

            members.append(GuiView(scene.client, scene.robot.body, on_resume=pacer.shift if pacer else None))
        if pacer is not None:
            members.append(pacer)
        return members

    def close(self) -> None:
        """Stop the live server (idempotent)."""
        if self.live is not None:
            self.live.close()

    def __enter__(self) -> Watch:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_watch(live: bool, port: int | None, gui: bool, speed: float | None) -> Watch | None:
    """The :class:`Watch` that ``legocli run``'s flags ask for, started; None when nothing watches.

    Raises:
        LegoError: ``--port`` without ``--live``, ``--speed`` without ``--live`` or ``--gui``, or as
            :class:`Watch`.
    """
    from legocli.errors import LegoError
    from legocli.trace.live import DEFAULT_PORT

    if port is not None and not live:
        raise LegoError("--port is the port of --live: use it with --live")
    if speed is not None and not (live or gui):
        raise LegoError("--speed paces a watched run: use it with --live or --gui")
    if not (live or gui):
        return None
    options = WatchOptions(
        live_port=(DEFAULT_PORT if port is None else port) if live else None,
        gui=gui,
        speed=DEFAULT_SPEED if speed is None else speed,
    )
    return Watch(options)
