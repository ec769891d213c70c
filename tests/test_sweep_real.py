"""Real assignment 1 episodes in a sweep: the files of `legocli run`, the same results on every executor."""

import dataclasses
import importlib.util

import pytest
from sweep_helpers import fake_spec

from legocli.mission.outputs import WALL_CLOCK_FIELDS
from legocli.mission.runner import make_config
from legocli.sweep.aggregate import deterministic_part
from legocli.sweep.core import run_sweep, sweep_document
from legocli.sweep.episode import run_seed
from legocli.sweep.executors import LocalExecutor, make_executor
from legocli.sweep.fakes import failing_episode

pytestmark = pytest.mark.slow
SEEDS = (0, 1)
MACHINE_FIELDS = ("command", *WALL_CLOCK_FIELDS)


def _spec(out_dir, resume=False):
    spec = fake_spec(out_dir, seeds=SEEDS, timeout_s=300.0, config=make_config(1), resume=resume)
    return dataclasses.replace(spec, map_label="assignment1")  # how a run records the shipped map


def _run(out_dir, executor):
    spec = _spec(out_dir)
    result = run_sweep(spec, executor, run_seed)
    assert [r["status"] for r in result.rows] == ["ok", "ok"], [r["error"] for r in result.rows]
    doc = sweep_document(spec, result, executor.describe(), "test")
    summaries = {s: {k: v for k, v in result.summaries[(0, s)].items() if k not in MACHINE_FIELDS} for s in SEEDS}
    return deterministic_part(doc["aggregate"]), summaries


@pytest.fixture(scope="module")
def local_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    aggregate, summaries = _run(out, LocalExecutor(2))
    for seed in SEEDS:
        assert sorted(p.name for p in (out / f"seed-{seed}").iterdir()) == [
            "OUTPUT.txt",
            "summary.json",
            "trace.mcap",
            "world.json",
        ]
    return out, aggregate, summaries


def test_resume_of_real_episodes_runs_nothing(local_results):
    out, aggregate, _ = local_results
    assert aggregate["kpi"]["KPI-1-1_mission_time_s"]["n"] == len(SEEDS)
    again = run_sweep(_spec(out, resume=True), LocalExecutor(2), failing_episode)
    assert all(r.get("resumed") for r in again.rows) and len(again.rows) == len(SEEDS)


@pytest.mark.parametrize("name", ["dask", "ray"])
def test_cluster_executors_give_the_local_results(local_results, tmp_path, name):
    module = {"dask": "distributed", "ray": "ray"}[name]
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"the {name} extra is not installed: pip install 'legocli[{name}]'")
    aggregate, summaries = _run(tmp_path, make_executor(name, 2))
    assert aggregate == local_results[1]
    assert summaries == local_results[2]
