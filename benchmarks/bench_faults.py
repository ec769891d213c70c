"""Assignment 3 under a fault profile: bricks delivered, and a recorded reason for every one that was not.

Usage: python benchmarks/bench_faults.py [--seeds 30] [--profile default] [--jobs 2]

Prints the share of bricks in the basket of their true class (target >= 95 % under `default`),
the bricks not delivered and whether each has a reason recorded (a failure of its report, or of
its area when it was never seen), the faults injected per kind, and a determinism check: the first
seed run twice must give identical results.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

from legocli.config import fault_profile
from legocli.mission.episode import Episode
from legocli.mission.outputs import WALL_CLOCK_FIELDS, build_summary
from legocli.mission.runner import load_inputs, make_config


def one(args: tuple[int, str]) -> dict:
    seed, profile = args
    cfg = make_config(3, faults=fault_profile(profile))
    cfg = cfg.replace(trace=dataclasses.replace(cfg.trace, enabled=False))
    inputs = load_inputs(cfg, seed)
    result = Episode(cfg, inputs.map_spec, inputs.world, seed).run()
    return build_summary(result, inputs.world, cfg, inputs.map_path, "bench")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--profile", default="default")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        summaries = list(pool.map(one, [(seed, args.profile) for seed in range(args.seeds)]))
        again = pool.submit(one, (0, args.profile)).result()
    total = right = undelivered = explained = 0
    kinds: Counter = Counter()
    for s in summaries:
        kinds.update(f["kind"] for f in s["faults"]["injected"])
        failed_areas = {int(f.split(":")[0].split()[1]) for f in s["failures"] if f.startswith("area ")}
        for b in s["bricks"]:
            if b["true_class"] is None:
                continue
            total += 1
            if b.get("in_right_basket"):
                right += 1
                continue
            undelivered += 1
            reason = b.get("outcome") not in (None, "reported", "stored", "picked") or b["area"] in failed_areas
            explained += bool(reason)
    print(f"profile {args.profile}, {args.seeds} seeds of assignment 3, wall {time.perf_counter() - t0:.0f} s")
    print(f"bricks in the basket of their true class: {right}/{total} = {right / max(1, total):.1%} (target >= 95 %)")
    print(f"bricks not delivered: {undelivered}, with a recorded reason: {explained}")
    print("faults injected:", dict(sorted(kinds.items())))
    drop = (*WALL_CLOCK_FIELDS, "command")
    same = {k: v for k, v in summaries[0].items() if k not in drop} == {k: v for k, v in again.items() if k not in drop}
    print(f"same seed and profile twice give identical results: {same}")


if __name__ == "__main__":
    main()
