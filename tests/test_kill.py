"""A run killed mid-episode leaves no partial outputs; the next run of the folder cleans up after it."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

OUTPUTS = ("OUTPUT.txt", "summary.json", "world.json", "trace.mcap")
PARTIAL = ".trace.mcap.partial"


def _start(out: Path, assignment: int = 1) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "legocli", "run", "--assignment", str(assignment), "--quiet", "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def _kill_while_simulating(out: Path, delay_s: float) -> bool:
    """Start a run, SIGKILL it ``delay_s`` after its trace is opened (the episode is running); True if killed.

    The run is assignment 3's (its episode lasts seconds): assignment 1's episode now ends within
    half a second of its start, so a kill that late would find the outputs written and the process
    still exiting.
    """
    proc = _start(out, assignment=3)
    try:
        deadline = time.monotonic() + 60.0
        while not (out / PARTIAL).exists():
            assert proc.poll() is None, "the run ended before it started simulating"
            assert time.monotonic() < deadline
            time.sleep(0.005)
        time.sleep(delay_s)
        killed = proc.poll() is None
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    return killed


def test_killed_run_leaves_no_partial_outputs(tmp_path):
    killed = 0
    for k, delay_s in enumerate((0.0, 0.25, 0.5)):
        out = tmp_path / f"run{k}"
        if not _kill_while_simulating(out, delay_s):
            continue
        killed += 1
        present = [name for name in OUTPUTS if (out / name).exists()]
        assert present == [], f"killed {delay_s} s into the episode, yet {present} exist"
        # Only temporary files may remain (the trace being written, atomic writes in flight).
        assert all(p.name.startswith(".") for p in out.iterdir())
    assert killed >= 2, "the runs finished before they could be killed; kill sooner"


def test_next_run_of_a_killed_folder_cleans_up_and_completes(tmp_path):
    out = tmp_path / "run"
    assert _kill_while_simulating(out, 0.1)
    assert (out / PARTIAL).exists()
    proc = _start(out)
    assert proc.wait(timeout=300) in (0, 1)
    assert not (out / PARTIAL).exists()
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUTS)
    assert json.loads((out / "summary.json").read_text())["assignment"] == 1
