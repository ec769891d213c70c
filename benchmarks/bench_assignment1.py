"""Assignment 1 over many seeds: localization and classification figures (issue: 20 seeds).

Usage: python benchmarks/bench_assignment1.py [--seeds 20] [--start-seed 0]

Prints per-seed rows and the aggregate: localization error median / p95 / max, classification
accuracy, classes represented, mission time and real-time factor.
"""

from __future__ import annotations

import argparse
import statistics
import time

from legocli.config import MAPS_DIR
from legocli.formats.mapfile import load_map
from legocli.mission.episode import Episode
from legocli.mission.runner import make_config
from legocli.mission.scoring import score
from legocli.mission.worldgen import generate_world


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--start-seed", type=int, default=0)
    args = ap.parse_args()
    cfg = make_config(1)
    path = MAPS_DIR / "assignment1.txt"
    map_spec = load_map(path)
    text = path.read_text()
    errors, correct, total, classes, rtfs, times, done = [], 0, 0, set(), [], [], 0
    t0 = time.perf_counter()
    for seed in range(args.start_seed, args.start_seed + args.seeds):
        world = generate_world(1, seed, map_spec, text, cfg)
        result = Episode(cfg, map_spec, world, seed).run()
        s = score(result, world)
        errs = [b["localization_error_m"] for b in s["bricks"] if b["localization_error_m"] is not None]
        ok = sum(1 for b in s["bricks"] if b["correct_class"])
        errors += errs
        correct += ok
        total += len(world.bricks)
        classes |= {b.brick_class for b in world.bricks}
        rtfs.append(result.mission_time_s / result.wall_time_s)
        times.append(result.mission_time_s)
        done += result.completed
        print(
            f"seed {seed:3d}: classes {[b.brick_class for b in world.bricks]} correct {ok}/{len(world.bricks)} "
            f"max err {max(errs) * 1000 if errs else float('nan'):.2f} mm  mission {result.mission_time_s:.1f} s  "
            f"RTF {rtfs[-1]:.0f}",
            flush=True,
        )
    errors.sort()
    p95 = errors[min(len(errors) - 1, int(0.95 * len(errors)))]
    print()
    print(f"episodes: {args.seeds} (completed {done}), bricks: {total}, wall {time.perf_counter() - t0:.1f} s")
    print(
        f"localization error: median {statistics.median(errors) * 1000:.2f} mm, p95 {p95 * 1000:.2f} mm, "
        f"max {errors[-1] * 1000:.2f} mm (bricks within 10 mm: {sum(e <= 0.010 for e in errors)}/{total})"
    )
    print(f"classification: {correct}/{total} correct = {correct / total:.1%}; classes represented: {len(classes)}/11")
    print(
        f"mission time median {statistics.median(times):.1f} s; real-time factor median {statistics.median(rtfs):.0f}"
    )


if __name__ == "__main__":
    main()
