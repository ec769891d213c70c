"""The sweep loop on the local process pool, with the fake episode: failures, timeouts, resume, Ctrl-C."""

import functools
import json

import pytest
from sweep_helpers import fake_spec

from legocli.config import Config, MissionConfig
from legocli.sweep.core import run_sweep, sweep_document
from legocli.sweep.executors import LocalExecutor, make_executor
from legocli.sweep.fakes import failing_episode, fake_episode, fake_summary
from legocli.sweep.job import SeedJob, execute_job
from legocli.sweep.spec import Task


def test_results_match_the_episode_function(tmp_path):
    spec = fake_spec(tmp_path, seeds=(0, 1, 2))
    result = run_sweep(spec, LocalExecutor(2), fake_episode)
    assert [r["seed"] for r in result.rows] == [0, 1, 2]
    for seed in spec.seeds:
        expected = fake_summary(spec.job(Task(0, seed), ship_files=False))
        assert result.summaries[Task(0, seed)] == expected
        assert json.loads((tmp_path / f"seed-{seed}" / "summary.json").read_text()) == expected
        assert (tmp_path / f"seed-{seed}" / "OUTPUT.txt").exists()
    row = result.rows[1]
    assert row["command"] == f"legocli run --assignment 1 --seed 1 --out {tmp_path / 'seed-1'}"
    assert row["peak_rss_mib"] > 10 and row["worker"]["pid"] > 0


def test_crash_hang_and_raise_are_reported_and_the_rest_kept(tmp_path):
    spec = fake_spec(tmp_path, seeds=range(6), timeout_s=5.0)
    fn = functools.partial(fake_episode, raise_seeds=(1,), hang_seeds=(2,), die_seeds=(4,))
    result = run_sweep(spec, LocalExecutor(2), fn)
    status = {r["seed"]: r["status"] for r in result.rows}
    assert status[1] == "failed" and status[2] == "timeout" and status[4] == "failed"
    assert {status[s] for s in (0, 3, 5)} <= {"ok", "incomplete"}
    rows = {r["seed"]: r for r in result.rows}
    assert "RuntimeError: fake episode failure for seed 1" in rows[1]["error"]
    assert "timeout of 5 s" in rows[2]["error"]
    assert "worker died" in rows[4]["error"]
    for seed in (1, 2, 4):
        assert rows[seed]["command"].startswith(f"legocli run --assignment 1 --seed {seed} ")
        text = (tmp_path / f"seed-{seed}" / "error.txt").read_text()
        assert rows[seed]["command"] in text
    assert "Traceback" in (tmp_path / "seed-1" / "error.txt").read_text()
    for seed in (0, 3, 5):
        assert result.summaries[Task(0, seed)] == fake_summary(spec.job(Task(0, seed), False))
    agg = sweep_document(spec, result, {}, "test")["aggregate"]
    assert agg["episodes"]["failed"] == 2 and agg["episodes"]["timeout"] == 1
    assert agg["success"]["n"] == 6


def test_resume_reruns_nothing_that_finished(tmp_path):
    first = run_sweep(fake_spec(tmp_path, seeds=(0, 1, 2)), LocalExecutor(2), fake_episode)
    # Any seed run again would raise: every row must come back from its folder.
    again = run_sweep(fake_spec(tmp_path, seeds=(0, 1, 2), resume=True), LocalExecutor(2), failing_episode)
    assert all(r.get("resumed") for r in again.rows)
    assert again.summaries == first.summaries
    assert not (tmp_path / "seed-0" / "error.txt").exists()


def test_resume_reruns_failed_and_mismatched_seeds(tmp_path):
    run_sweep(
        fake_spec(tmp_path, seeds=(0, 1, 2)),
        LocalExecutor(2),
        functools.partial(fake_episode, raise_seeds=(1,)),
    )
    assert (tmp_path / "seed-1" / "error.txt").exists()
    again = run_sweep(fake_spec(tmp_path, seeds=(0, 1, 2), resume=True), LocalExecutor(2), fake_episode)
    resumed = {r["seed"]: bool(r.get("resumed")) for r in again.rows}
    assert resumed == {0: True, 1: False, 2: True}
    assert not (tmp_path / "seed-1" / "error.txt").exists()
    other = Config().replace(mission=MissionConfig(assignment=1, max_mission_time_s=10.0))
    changed = run_sweep(fake_spec(tmp_path, seeds=(0,), resume=True, config=other), LocalExecutor(1), fake_episode)
    assert not changed.rows[0].get("resumed")


def test_ctrl_c_stops_and_keeps_what_finished(tmp_path):
    spec = fake_spec(tmp_path, seeds=range(5))
    fn = functools.partial(fake_episode, hang_seeds=(1, 2, 3, 4))

    pressed = []

    def interrupt_after_first(counts):
        if counts.done >= 1 and not pressed:
            pressed.append(counts)
            raise KeyboardInterrupt

    result = run_sweep(spec, LocalExecutor(2), fn, interrupt_after_first)
    assert result.interrupted
    assert [r["seed"] for r in result.rows] == [0]
    assert [t.seed for t in result.not_run] == [1, 2, 3, 4]
    assert (tmp_path / "seed-0" / "summary.json").exists()


def test_shipped_files_land_in_the_seed_folder(tmp_path):
    executor = LocalExecutor(1)
    executor.ships_files = True  # as for a remote cluster: the worker writes into a temporary folder
    result = run_sweep(fake_spec(tmp_path, seeds=(7,)), executor, fake_episode)
    assert result.rows[0]["status"] in ("ok", "incomplete")
    assert json.loads((tmp_path / "seed-7" / "summary.json").read_text())["seed"] == 7


def test_execute_job_turns_exceptions_into_values(tmp_path):
    job = SeedJob(3, 1, {}, None, "m", str(tmp_path), "legocli run --seed 3")
    outcome = execute_job(failing_episode, job)
    assert outcome.summary is None and outcome.error.startswith("RuntimeError:")
    assert "failing_episode" in outcome.traceback


def test_make_executor_rejects_bad_choices():
    from legocli.errors import LegoError

    with pytest.raises(LegoError):
        make_executor("local", 1, "tcp://127.0.0.1:8786")
    with pytest.raises(LegoError):
        make_executor("slurm")
    with pytest.raises(LegoError):
        LocalExecutor(1, start_method="fork")
