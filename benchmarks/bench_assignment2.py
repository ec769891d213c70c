"""Assignment 2 over many seeds: bricks in the basket of their true class, and KPI-2-1.

Usage: python benchmarks/bench_assignment2.py [--seeds 20] [--start-seed 0]
"""

from __future__ import annotations

import argparse
import statistics
import time

from legocli.mission.episode import Episode
from legocli.mission.outputs import build_summary
from legocli.mission.runner import load_inputs, make_config


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--start-seed", type=int, default=0)
    args = ap.parse_args()
    cfg = make_config(2)
    right, total, arm_times, mission_times, rtfs, failures = 0, 0, [], [], [], []
    t0 = time.perf_counter()
    for seed in range(args.start_seed, args.start_seed + args.seeds):
        inputs = load_inputs(cfg, seed)
        result = Episode(cfg, inputs.map_spec, inputs.world, seed).run()
        s = build_summary(result, inputs.world, cfg, inputs.map_path, "bench")
        ok = s["kpi"]["bricks_in_right_basket"]
        right += ok
        total += len(inputs.world.bricks)
        arm_times += [b["arm_time_s"] for b in s["bricks"] if b.get("arm_time_s") is not None]
        mission_times.append(result.mission_time_s)
        rtfs.append(s["real_time_factor"])
        failures += [f"seed {seed}: {f}" for f in result.failures]
        print(
            f"seed {seed:3d}: in right basket {ok}/{len(inputs.world.bricks)}  mission {result.mission_time_s:.1f} s  "
            f"KPI-2-1 {s['kpi']['KPI-2-1_arm_time_median_s']}  RTF {rtfs[-1]:.0f}",
            flush=True,
        )
    print()
    print(f"episodes {args.seeds}, wall {time.perf_counter() - t0:.1f} s")
    print(f"bricks in the basket of their true class: {right}/{total}")
    print(f"KPI-2-1 arm time per brick: median {statistics.median(arm_times):.2f} s, max {max(arm_times):.2f} s")
    print(f"mission time median {statistics.median(mission_times):.1f} s")
    print(f"real-time factor median {statistics.median(rtfs):.0f}")
    for f in failures:
        print("failure:", f)


if __name__ == "__main__":
    main()
