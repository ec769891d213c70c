"""The recorder in a process of its own, as ``rosbag record`` is: the episode captures, a child writes.

Turning 30 Hz samples into JSON, MCAP records and zstd chunks costs about a tenth of an episode's
CPU time, all of it Python, and PyBullet holds the interpreter lock while it steps, so a thread
would not run beside it. A child process does. The episode's side (:class:`RecorderProcess`) keeps
the :class:`~legocli.trace.recorder.Recorder` interface: it reads the simulator when a sample is
due (the child has no simulator) and sends raw readings and mission moments, pickled in batches
through a pipe, which the episode writes itself: widened to 1 MB where the system allows, it holds
many batches, and the child drains it far faster than they come (a batch of 64 calls every ~0.1 s of
the episode, handled in a few milliseconds), so a write waits only while a look's images go through.
(A sender thread used to write instead; handing it the interpreter lock and taking it back cost the
episode about as much as sampling the state did.)
The child runs the same :class:`Recorder` on them, so the file is the same, byte for byte, as one
written in the episode's process (``tests/test_trace_process.py``).

A run that is killed leaves the child to find its pipe closed: it closes the partial file, which
the runner never renames to ``trace.mcap``. An error in the child is reported when the episode
finishes the trace. Where no child may be started (a daemonic process) or none is wanted (the
workers of a sweep, where every core already runs an episode, see :func:`write_in_process`; a
process allowed a single core, where the child could only take turns with the episode and would add
its interpreter's start, about 0.25 s of CPU, and the pickling both ways), :func:`open_recorder`
returns an in-process :class:`Recorder` instead.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import traceback
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from legocli.config import ROBOT_URDF, Config
from legocli.trace.channels import CAMERAS
from legocli.trace.recorder import Recorder
from legocli.trace.sampling import SampleClock

BATCH = 64
"""Calls pickled and sent together."""
_CONTEXT = "spawn"  # a fresh interpreter: forking a process that holds PyBullet and torch is not safe
PIPE_BYTES = 1 << 20
"""Capacity asked for the pipe to the child (Linux's default limit for a process; 64 kB otherwise)."""


def _widen(conn) -> None:
    """Ask for a :data:`PIPE_BYTES` pipe buffer behind ``conn`` where the system has the call."""
    try:
        import fcntl  # POSIX only

        fcntl.fcntl(conn.fileno(), fcntl.F_SETPIPE_SZ, PIPE_BYTES)
    except (ImportError, AttributeError, OSError):
        pass  # the default buffer: writes wait a little more often


_in_process = False


def write_in_process() -> None:
    """From now on, :func:`open_recorder` in this process gives the in-process recorder.

    For sweep workers: when every core runs an episode, a writer process per episode only competes
    with them (and costs an interpreter start each).
    """
    global _in_process
    _in_process = True


def usable_cores() -> int:
    """How many cores this process may run on (its CPU affinity; the machine's count where the
    system does not say)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        return os.cpu_count() or 1


def can_start_child() -> bool:
    """Whether this process may start a trace writer process: not when daemonic (it may not have
    children), nor after :func:`write_in_process`."""
    return not (_in_process or multiprocessing.current_process().daemon)


def child_pays() -> bool:
    """Whether a writer process would run beside the episode: a second core is there to run it."""
    return usable_cores() >= 2


class _ChildCapture:
    """What the child's Recorder needs of the episode's ``StateCapture``: names and offsets."""

    def __init__(self, joint_names: tuple[str, ...], base_offset) -> None:
        self.joint_names = joint_names
        self.base_offset = base_offset


def _serve(conn, results, path: str, cfg: Config, params: dict, joint_names, base_offset) -> None:
    """The child: build the Recorder, then run the calls it is sent until ``close``."""
    rec = None
    try:
        capture = None if base_offset is None else _ChildCapture(joint_names, base_offset)
        rec = Recorder(path, cfg, capture=capture, **params)
        while True:
            try:
                calls = pickle.loads(conn.recv_bytes())
            except EOFError:  # the episode's process is gone: leave the partial file as it is
                rec.close()
                results.send(("gone", ""))
                return
            for name, args in calls:
                if name == "close":
                    rec.close()
                    results.send(("ok", ""))
                    return
                getattr(rec, name)(*args)
    except BaseException:  # reported to the episode, which raises it
        if rec is not None:
            rec.writer.close()
        results.send(("error", traceback.format_exc()))


class RecorderProcess:
    """The episode's side of a recorder running in a child process (same interface as :class:`Recorder`).

    Args:
        path: the trace file the child creates.
        cfg: the run's configuration.
        capture: the episode's ``StateCapture`` (its ``read``, ``joint_names``, ``base_offset``);
            None when samples come only through :meth:`on_state`.
        urdf_path: the robot's URDF.
        **params: ``seed``, ``command``, ``map_spec``, ``map_path``, ``map_text``, ``world``, as
            for :class:`Recorder`.
    """

    def __init__(self, path: str | Path, cfg: Config, *, capture=None, urdf_path: str | Path = ROBOT_URDF, **params):
        self.cfg = cfg
        self._clock = SampleClock(cfg.trace.tf_rate_hz)
        self._read = None if capture is None else capture.read
        self._calls: list[tuple[str, tuple]] = []
        self._closed = False
        # The file exists from now on, as with an in-process recorder (the child takes a moment to start).
        Path(path).open("wb").close()
        ctx = multiprocessing.get_context(_CONTEXT)
        receive, self._conn = ctx.Pipe(duplex=False)
        _widen(self._conn)
        self._child_gone = False
        self._results, send_results = ctx.Pipe(duplex=False)
        args = (receive, send_results, str(path), cfg, dict(params, urdf_path=urdf_path))
        args += ((), None) if capture is None else (capture.joint_names, capture.base_offset)
        self._process = ctx.Process(target=_serve, args=args, name="legocli-trace", daemon=True)
        self._process.start()
        receive.close()
        send_results.close()

    def _call(self, name: str, *args: Any) -> None:
        if self._closed:
            raise ValueError("the trace is closed")
        self._calls.append((name, args))
        if len(self._calls) >= BATCH:
            self._flush()

    def _flush(self) -> None:
        if self._calls:
            calls, self._calls = self._calls, []
            if self._child_gone:
                return
            data = pickle.dumps(calls, protocol=pickle.HIGHEST_PROTOCOL)
            try:
                self._conn.send_bytes(data)
            except OSError:  # the child died; its error is collected at close
                self._child_gone = True

    # --- the Recorder interface ------------------------------------------------------------------
    def due(self, time_s: float) -> bool:
        """Whether a state sample is due at ``time_s`` (see :meth:`Recorder.due`)."""
        return self._clock.due(time_s)

    def on_control_step(self, loop) -> None:
        """``ControlLoop.on_step`` hook: read the simulator when a sample is due and send the reading."""
        time_s = loop.mission_time_s
        if not self._clock.take(time_s):
            return
        if self._read is None:
            raise RuntimeError("RecorderProcess.on_control_step needs capture=StateCapture(scene)")
        p = loop.pose
        self._call("on_raw", time_s, self._read(loop.scene), (p.x_m, p.y_m, p.yaw_rad))

    def on_state(self, time_s: float, state, est_pose) -> None:
        """See :meth:`Recorder.on_state`."""
        self._clock.taken(time_s)
        self._call("on_state", time_s, state, tuple(est_pose))

    def on_event(self, event) -> None:
        """See :meth:`Recorder.on_event`."""
        self._call("on_event", SimpleNamespace(time_s=event.time_s, kind=event.kind, message=event.message))

    def on_look(self, time_s: float, area: int, look, cameras) -> None:
        """See :meth:`Recorder.on_look`; only what the trace records of the look is sent."""
        seen = [
            SimpleNamespace(
                xy_world_m=s.xy_world_m, yaw_rad=s.yaw_rad, class_index=s.class_index, confidence=s.confidence
            )
            for s in look.seen
        ]
        images = {f"{name}_rgb": getattr(look, f"{name}_rgb") for name in CAMERAS}
        self._call("on_look", time_s, area, SimpleNamespace(seen=seen, **images), cameras)

    def on_plan(self, time_s: float, waypoints_xy) -> None:
        """See :meth:`Recorder.on_plan`."""
        self._call("on_plan", time_s, [tuple(map(float, p)) for p in waypoints_xy])

    def finish(self, summary, final_bricks=None, wall_clock_fields=None) -> None:
        """See :meth:`Recorder.finish`; waits for the child to have closed the file.

        Raises:
            RuntimeError: when the child failed (its traceback is in the message).
        """
        args = (dict(summary), None if final_bricks is None else list(final_bricks))
        self._call("finish", *(args if wall_clock_fields is None else (*args, tuple(wall_clock_fields))))
        self.close()

    def close(self) -> None:
        """Close the trace and wait for the child (idempotent).

        Raises:
            RuntimeError: when the child failed.
        """
        if self._closed:
            return
        self._calls.append(("close", ()))
        self._flush()
        self._closed = True
        status, detail = self._results.recv() if self._results.poll(600) else ("error", "no answer in 600 s")
        self._process.join(timeout=60)
        self._conn.close()
        self._results.close()
        if status != "ok":
            raise RuntimeError(f"the trace writer failed:\n{detail}")

    def __enter__(self) -> RecorderProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_recorder(path: str | Path, cfg: Config, *, capture, tap=None, **params):
    """A :class:`RecorderProcess` when a child may be started and has a core of its own (see
    :func:`can_start_child`, :func:`child_pays`), else an in-process :class:`Recorder`.

    With a ``tap`` (the live server's ``publish``), the recorder runs in this process and writes
    every sample as it is taken: the tap must see the messages here, and when they happen.
    """
    if tap is not None:
        return Recorder(path, cfg, capture=capture, tap=tap, batch=1, **params)
    if can_start_child() and child_pays():
        return RecorderProcess(path, cfg, capture=capture, **params)
    return Recorder(path, cfg, capture=capture, **params)
