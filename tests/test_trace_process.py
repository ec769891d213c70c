"""The recorder in a child process writes the very bytes the in-process recorder writes."""

import os
import types

import numpy as np
import pytest
from trace_synth import world_and_map, write_synthetic_trace

from legocli.config import Config
from legocli.trace.process import (
    RecorderProcess,
    can_start_child,
    child_pays,
    open_recorder,
    usable_cores,
    write_in_process,
)
from legocli.trace.recorder import Recorder
from legocli.trace.state import KinematicState


def test_a_synthetic_run_gives_identical_files(tmp_path):
    a, b = tmp_path / "in_process.mcap", tmp_path / "child.mcap"
    assert write_synthetic_trace(a) == write_synthetic_trace(b, recorder=RecorderProcess)
    assert a.read_bytes() == b.read_bytes()


class _FakeCapture:
    """Raw readings as ``StateCapture.read`` returns them, made up."""

    joint_names = ("left_wheel_joint", "right_wheel_joint")
    base_offset = ((0.0, 0.0, -0.1), (0.0, 0.0, 0.0, 1.0))

    def __init__(self) -> None:
        self.k = 0

    def read(self, scene):
        self.k += 1
        moved = [(0, ((1.0 + 0.01 * self.k, 2.0, 0.0), (0.0, 0.0, 0.0, 1.0)))] if self.k % 3 == 0 else []
        return (
            (0.1 * self.k, 0.0, 0.2),
            (0.0, 0.0, np.sin(0.01 * self.k), np.cos(0.01 * self.k)),
            (0.1 * self.k, 0.2),
            moved,
        )


def _raw_run(path, make):
    spec, text, world = world_and_map()
    cfg = Config()
    params = dict(seed=0, command="x", map_spec=spec, map_path="m.txt", map_text=text, world=world)
    rec = make(path, cfg, capture=_FakeCapture(), **params)
    loop = types.SimpleNamespace(scene=None, pose=types.SimpleNamespace(x_m=0.0, y_m=0.0, yaw_rad=0.0))
    for k in range(400):
        loop.mission_time_s = k / 60
        rec.on_control_step(loop)
    rec.on_event(types.SimpleNamespace(time_s=400 / 60, kind="end", message="done"))
    rec.close()


def test_raw_captures_give_identical_files(tmp_path):
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    _raw_run(a, Recorder)
    _raw_run(b, RecorderProcess)
    assert a.read_bytes() == b.read_bytes() and len(a.read_bytes()) > 10_000


def test_an_error_in_the_child_is_raised_when_the_trace_is_closed(tmp_path):
    spec, text, world = world_and_map()
    rec = RecorderProcess(
        tmp_path / "t.mcap", Config(), seed=0, command="x", map_spec=spec, map_path="m", map_text=text, world=world
    )
    bad = KinematicState(np.full(3, np.nan), np.array([0, 0, 0, 1.0]), ("a",), np.zeros(1))  # NaN: not writable
    rec.on_state(0.0, bad, (0.0, 0.0, 0.0))
    with pytest.raises(RuntimeError, match="trace writer failed"):
        rec.close()


def test_open_recorder_picks_the_child_unless_told_to_write_in_process(tmp_path, monkeypatch):
    spec, text, world = world_and_map()
    params = dict(seed=0, command="x", map_spec=spec, map_path="m", map_text=text, world=world)
    monkeypatch.setattr("legocli.trace.process._in_process", False)  # whatever ran before in this process
    monkeypatch.setattr("legocli.trace.process.usable_cores", lambda: 2)  # whatever this test runs on
    assert can_start_child()
    rec = open_recorder(tmp_path / "a.mcap", Config(), capture=_FakeCapture(), **params)
    assert isinstance(rec, RecorderProcess)
    rec.close()
    write_in_process()  # as a sweep worker does
    assert not can_start_child()
    rec = open_recorder(tmp_path / "b.mcap", Config(), capture=_FakeCapture(), **params)
    assert isinstance(rec, Recorder)
    rec.close()


def test_on_a_single_core_the_recorder_runs_in_process(tmp_path, monkeypatch):
    spec, text, world = world_and_map()
    params = dict(seed=0, command="x", map_spec=spec, map_path="m", map_text=text, world=world)
    monkeypatch.setattr("legocli.trace.process._in_process", False)
    monkeypatch.setattr("legocli.trace.process.usable_cores", lambda: 1)
    assert can_start_child() and not child_pays()
    rec = open_recorder(tmp_path / "a.mcap", Config(), capture=_FakeCapture(), **params)
    assert isinstance(rec, Recorder)
    rec.close()


def test_usable_cores_is_the_affinity():
    assert 1 <= usable_cores() <= (os.cpu_count() or 1)
