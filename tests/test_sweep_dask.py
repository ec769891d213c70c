"""The dask executor on a local cluster the test starts (2 workers): same aggregates as the local pool."""

import functools
import os

import pytest

pytest.importorskip("distributed", reason="the dask extra is not installed: pip install 'legocli[dask]'")

from sweep_helpers import fake_spec, grid_spec  # noqa: E402

from legocli.sweep.aggregate import deterministic_part  # noqa: E402
from legocli.sweep.core import run_sweep, sweep_document  # noqa: E402
from legocli.sweep.executors import LocalExecutor, make_executor  # noqa: E402
from legocli.sweep.fakes import fake_episode  # noqa: E402


def _aggregate(spec, executor, fn=fake_episode):
    result = run_sweep(spec, executor, fn)
    return result, sweep_document(spec, result, executor.describe(), "test")["aggregate"]


def test_dask_gives_the_local_aggregates(tmp_path):
    _, local = _aggregate(fake_spec(tmp_path / "local"), LocalExecutor(2))
    result, dask = _aggregate(fake_spec(tmp_path / "dask"), make_executor("dask", 2))
    assert deterministic_part(dask) == deterministic_part(local)
    assert os.getpid() not in {r["worker"]["pid"] for r in result.rows}
    assert (tmp_path / "dask" / "seed-2" / "summary.json").exists()


def test_dask_reports_crash_and_hang_and_keeps_the_rest(tmp_path):
    # Generous: under load a dying worker can take seconds to be reported, and must not look hung.
    spec = fake_spec(tmp_path, seeds=range(4), timeout_s=8.0)
    fn = functools.partial(fake_episode, hang_seeds=(1,), die_seeds=(2,))
    result, agg = _aggregate(spec, make_executor("dask", 2), fn)
    status = {r["seed"]: r["status"] for r in result.rows}
    assert status[1] == "timeout" and status[2] == "failed"
    assert {status[0], status[3]} <= {"ok", "incomplete"}
    assert agg["episodes"]["ran"] == 4


def test_dask_runs_a_grid_as_the_local_pool_does(tmp_path):
    local_spec, dask_spec = grid_spec(tmp_path / "local", seeds=(0, 1)), grid_spec(tmp_path / "dask", seeds=(0, 1))
    local = run_sweep(local_spec, LocalExecutor(2), fake_episode)
    remote = run_sweep(dask_spec, make_executor("dask", 2), fake_episode)
    cells = [sweep_document(s, r, {}, "test")["cells"] for s, r in ((local_spec, local), (dask_spec, remote))]
    local_cells, remote_cells = ([deterministic_part(c["aggregate"]) for c in doc] for doc in cells)
    assert local_cells == remote_cells and len(local_cells) == 2
    assert (tmp_path / "dask" / "cell-1" / "seed-1" / "summary.json").exists()
