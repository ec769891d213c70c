"""The wall-clock figures of summary.json: the mission loop's and the whole command's."""

import subprocess
import sys
import time

from legocli.formats.tables import kpi_table
from legocli.mission.outputs import WALL_CLOCK_FIELDS, add_total_wall_time, process_started_s
from legocli.trace.recorder import WALL_CLOCK_FIELDS as TRACE_WALL_CLOCK_FIELDS


def test_process_start_is_before_now_and_after_the_interpreter_started():
    started = process_started_s()
    now = time.perf_counter()
    assert started <= now
    # This test process started at most as long ago as the whole pytest session ran (generously).
    assert now - started < 3600


def test_a_fresh_process_measures_its_own_start_up():
    code = (
        "import time; t=time.perf_counter(); from legocli.mission.outputs import process_started_s as p; print(t-p())"
    )
    age = float(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout)
    # The interpreter's start-up counts (tens of ms), with /proc's 10 ms resolution.
    assert -0.011 <= age < 5.0


def test_total_wall_time_and_its_real_time_factor():
    summary = {"mission_time_s": 50.0}
    add_total_wall_time(summary, time.perf_counter() - 2.0)
    assert 2.0 <= summary["total_wall_time_s"] < 3.0
    assert summary["total_real_time_factor"] == 50.0 / summary["total_wall_time_s"]


def test_total_figures_are_wall_clock_fields_everywhere():
    for field in ("total_wall_time_s", "total_real_time_factor"):
        assert field in WALL_CLOCK_FIELDS
    assert TRACE_WALL_CLOCK_FIELDS == WALL_CLOCK_FIELDS


def test_the_table_says_which_real_time_factor_is_which():
    from rich.console import Console

    summary = {
        "assignment": 1,
        "seed": 0,
        "kpi": {
            "KPI-1-1_mission_time_s": 40.0,
            "KPI-1-2_localization_error_mean_m": 0.001,
            "KPI-1-2_localization_error_max_m": 0.002,
            "KPI-1-3_classification_error_rate": 0.0,
        },
        "bricks_reported": 4,
        "bricks_in_world": 4,
        "wall_time_s": 1.0,
        "real_time_factor": 40.0,
        "total_wall_time_s": 4.0,
        "total_real_time_factor": 10.0,
        "completed": True,
    }
    console = Console(width=200, record=True)
    console.print(kpi_table(summary))
    text = console.export_text()
    assert "real-time factor, mission loop" in text and "40×" in text
    assert "real-time factor, whole command" in text and "10×" in text
