"""Sweep throughput (episodes per minute) with 1 and 2 jobs, and peak memory per worker.

Usage: python benchmarks/bench_sweep.py [--assignment 1] [--seeds 6] [--jobs 1 2] [--executor local]

Runs the same seeds once per job count through the real episode (``legocli sweep`` without the
command line), each into a fresh temporary folder, and prints per job count: sweep wall time,
episodes per minute, median episode wall time in its worker, and the peak resident memory of each
worker process (``getrusage`` in the worker; target ≤ 1 GiB). The first episode of each worker
includes its start-up and imports, as in a real sweep.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from legocli.mission.runner import default_map, make_config
from legocli.sweep.core import SweepSpec, run_sweep
from legocli.sweep.episode import run_seed
from legocli.sweep.executors import make_executor


def bench(assignment: int, seeds: int, jobs: int, executor: str) -> dict:
    """One sweep of ``seeds`` seeds with ``jobs`` workers; returns its figures."""
    with tempfile.TemporaryDirectory(prefix="legocli-bench-sweep-") as tmp:
        spec = SweepSpec(
            assignment=assignment,
            seeds=tuple(range(seeds)),
            config=make_config(assignment).to_dict(),
            out_dir=Path(tmp),
            map_label=str(default_map(assignment)),
            timeout_s=600.0,
        )
        result = run_sweep(spec, make_executor(executor, jobs), run_seed)
    ran = [r for r in result.rows if "worker" in r]
    peaks: dict[int, float] = {}
    for r in ran:
        pid = r["worker"]["pid"]
        peaks[pid] = max(peaks.get(pid, 0.0), r["peak_rss_mib"])
    return {
        "jobs": jobs,
        "failed": sum(r["status"] in ("failed", "timeout") for r in result.rows),
        "wall_s": result.wall_s,
        "episodes_per_min": 60.0 * len(result.rows) / result.wall_s,
        "episode_wall_median_s": statistics.median(r["worker"]["wall_s"] for r in ran) if ran else float("nan"),
        "peak_rss_mib": sorted(peaks.values()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--assignment", type=int, default=1)
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--executor", default="local", choices=["local", "dask", "ray"])
    args = ap.parse_args()
    print(f"assignment {args.assignment}, {args.seeds} seeds, executor {args.executor}")
    for jobs in args.jobs:
        r = bench(args.assignment, args.seeds, jobs, args.executor)
        peaks = ", ".join(f"{p:.0f}" for p in r["peak_rss_mib"])
        print(
            f"jobs {r['jobs']}: wall {r['wall_s']:.1f} s, {r['episodes_per_min']:.1f} episodes/min, "
            f"episode median {r['episode_wall_median_s']:.2f} s, failed {r['failed']}, "
            f"peak RSS per worker [{peaks}] MiB",
            flush=True,
        )


if __name__ == "__main__":
    main()
