"""The ray executor on a local instance the test starts (2 CPUs): same aggregates as the local pool."""

import functools
import importlib.util
import os

import pytest
from sweep_helpers import fake_spec, grid_spec

from legocli.sweep.aggregate import deterministic_part
from legocli.sweep.core import run_sweep, sweep_document
from legocli.sweep.executors import LocalExecutor, make_executor
from legocli.sweep.fakes import fake_episode

# find_spec, not importorskip: ray must first be imported by the executor, which sets its
# loopback-only switch beforehand.
pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None,
    reason="the ray extra is not installed: pip install 'legocli[ray]'",
)


def _aggregate(spec, executor, fn=fake_episode):
    result = run_sweep(spec, executor, fn)
    return result, sweep_document(spec, result, executor.describe(), "test")["aggregate"]


def test_ray_gives_the_local_aggregates(tmp_path):
    _, local = _aggregate(fake_spec(tmp_path / "local"), LocalExecutor(2))
    result, ray_agg = _aggregate(fake_spec(tmp_path / "ray"), make_executor("ray", 2))
    assert deterministic_part(ray_agg) == deterministic_part(local)
    assert os.getpid() not in {r["worker"]["pid"] for r in result.rows}
    assert (tmp_path / "ray" / "seed-2" / "summary.json").exists()


def test_ray_reports_crash_and_hang_and_keeps_the_rest(tmp_path):
    # Generous: under load a dying worker can take seconds to be reported, and must not look hung.
    spec = fake_spec(tmp_path, seeds=range(4), timeout_s=8.0)
    fn = functools.partial(fake_episode, hang_seeds=(1,), die_seeds=(2,))
    result, agg = _aggregate(spec, make_executor("ray", 2), fn)
    status = {r["seed"]: r["status"] for r in result.rows}
    assert status[1] == "timeout" and status[2] == "failed"
    assert {status[0], status[3]} <= {"ok", "incomplete"}
    assert agg["episodes"]["ran"] == 4


def test_ray_runs_a_grid_as_the_local_pool_does(tmp_path):
    local_spec, ray_spec = grid_spec(tmp_path / "local", seeds=(0, 1)), grid_spec(tmp_path / "ray", seeds=(0, 1))
    local = run_sweep(local_spec, LocalExecutor(2), fake_episode)
    remote = run_sweep(ray_spec, make_executor("ray", 2), fake_episode)
    cells = [sweep_document(s, r, {}, "test")["cells"] for s, r in ((local_spec, local), (ray_spec, remote))]
    local_cells, remote_cells = ([deterministic_part(c["aggregate"]) for c in doc] for doc in cells)
    assert local_cells == remote_cells and len(local_cells) == 2
    assert (tmp_path / "ray" / "cell-1" / "seed-1" / "summary.json").exists()
