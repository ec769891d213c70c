"""Cost and size of the MCAP trace: one episode run with and without recording, same process.

Usage: python benchmarks/bench_trace.py [--assignment 3] [--seed 0] [--repeats 3]

Prints the trace size, the median wall time (episode plus writing its outputs) of both variants,
and the overhead: the median over repeats of (with trace / without), of wall and of CPU time
(target: trace <= 10 MB, overhead <= 10 %). The trace is written by a child process
(:mod:`legocli.trace.process`) on another core when there is one (in the episode's process when it
may use a single core); the child's CPU time is printed too.
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import statistics
import tempfile
import time
from pathlib import Path

from legocli.mission.runner import load_inputs, make_config, run_episode


def _children_cpu_s() -> float:
    """CPU seconds of this process's finished children (the trace writer runs in one)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--assignment", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    cfg = make_config(args.assignment)
    inputs = load_inputs(cfg, args.seed)
    walls: dict[bool, list[float]] = {True: [], False: []}
    cpus: dict[bool, list[float]] = {True: [], False: []}
    child_cpus: list[float] = []
    size_mb = 0.0
    for _ in range(args.repeats):
        for traced in (True, False):
            run_cfg = cfg.replace(trace=dataclasses.replace(cfg.trace, enabled=traced))
            with tempfile.TemporaryDirectory() as tmp:
                t, c, k = time.perf_counter(), time.process_time(), _children_cpu_s()
                summary = run_episode(run_cfg, inputs, Path(tmp), "bench")
                walls[traced].append(time.perf_counter() - t)
                cpus[traced].append(time.process_time() - c)
                if traced:
                    child_cpus.append(_children_cpu_s() - k)
                if traced:
                    size_mb = (Path(tmp) / "trace.mcap").stat().st_size / 1e6
    on, off = statistics.median(walls[True]), statistics.median(walls[False])
    # Each repeat runs both variants back to back: the ratio of a pair is less exposed to a busy
    # neighbour on a shared machine than the ratio of two medians.
    wall_ratio = statistics.median(a / b for a, b in zip(walls[True], walls[False], strict=True))
    cpu_ratio = statistics.median(a / b for a, b in zip(cpus[True], cpus[False], strict=True))
    print(f"assignment {args.assignment}, seed {args.seed}: mission {summary['mission_time_s']:.1f} s simulated")
    print(f"trace size {size_mb:.2f} MB (target <= 10 MB)")
    print(f"wall with trace {on:.3f} s, without {off:.3f} s (medians of {args.repeats})")
    total_ratio = statistics.median((a + k) / b for a, k, b in zip(cpus[True], child_cpus, cpus[False], strict=True))
    print(f"trace overhead {100 * (wall_ratio - 1):.1f} % of wall time (target <= 10 %)")
    print(f"  CPU: {100 * (cpu_ratio - 1):.1f} % in the episode's process, {100 * (total_ratio - 1):.1f} % with the")
    print(f"  trace writer's process ({statistics.median(child_cpus):.2f} s; it runs beside the episode)")
    print("  (medians of the per-repeat ratios)")


if __name__ == "__main__":
    main()
