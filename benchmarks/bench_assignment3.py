"""Assignment 3 over many seeds on several maps: baskets, localization, classification, routes.

Usage: python benchmarks/bench_assignment3.py [--seeds 30] [--start-seed 0] [--maps maps/assignment3.txt ...]
       [--strategies greedy plan] [--jobs 2]

For every map and strategy: bricks in the basket of their true class, localization error max and
median, classification accuracy per resting pose, bricks moved but not delivered (from ground
truth: any brick whose final pose differs from its initial one by more than 5 mm and that was not
picked), and route / oracle length: the mean of the per-seed ratios with its standard error, and
the ratio of the total lengths.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

from legocli.mission.episode import Episode
from legocli.mission.outputs import build_summary
from legocli.mission.runner import default_map, load_inputs, make_config
from legocli.mission.scoring import delivered_basket


def one(args: tuple[str, str, int]) -> dict:
    map_path, strategy, seed = args
    cfg = make_config(3, strategy)
    cfg = cfg.replace(trace=dataclasses.replace(cfg.trace, enabled=False))
    inputs = load_inputs(cfg, seed, map_path)
    result = Episode(cfg, inputs.map_spec, inputs.world, seed).run()
    s = build_summary(result, inputs.world, cfg, inputs.map_path, "bench")
    # A brick that is not in a basket at the end must not have moved (nothing but the gripper may
    # move a brick, and only the one it delivers).
    moved = 0
    for b, final in zip(inputs.world.bricks, result.final_bricks, strict=True):
        in_basket = delivered_basket(final, b.brick_class, inputs.map_spec.baskets_xy, cfg.baskets)
        if in_basket is None and math.dist(b.position_m, final["position"]) > 0.005:
            moved += 1
    return {"summary": s, "poses": [b.pose for b in inputs.world.bricks], "moved_unhandled": moved}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--start-seed", type=int, default=0)
    ap.add_argument("--maps", nargs="+", default=[str(default_map(3))])
    ap.add_argument("--strategies", nargs="+", default=["greedy", "plan"])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    seeds = range(args.start_seed, args.start_seed + args.seeds)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        for map_path in args.maps:
            for strategy in args.strategies:
                rows = list(pool.map(one, [(map_path, strategy, seed) for seed in seeds]))
                bricks = [b for r in rows for b in r["summary"]["bricks"] if b["true_class"] is not None]
                right = sum(1 for b in bricks if b.get("in_right_basket"))
                errs = [b["localization_error_m"] for b in bricks if b["localization_error_m"] is not None]
                by_pose: dict[str, list[bool]] = {}
                for b in bricks:
                    by_pose.setdefault(b.get("true_pose", "?"), []).append(b["correct_class"])
                routes = [
                    (r["summary"]["route_length_m"], r["summary"]["oracle_route_length_m"])
                    for r in rows
                    if r["summary"]["oracle_route_length_m"] and r["summary"]["route_length_m"] is not None
                ]
                ratios = [route / oracle for route, oracle in routes]
                print(f"== {map_path} / {strategy}: {args.seeds} seeds, {len(bricks)} bricks")
                print(
                    f"   in the basket of their true class: {right}/{len(bricks)} = {right / max(1, len(bricks)):.1%}"
                )
                if errs:
                    print(
                        f"   localization error: median {1000 * statistics.median(errs):.2f} mm, "
                        f"max {1000 * max(errs):.2f} mm"
                    )
                acc = sum(sum(v) for v in by_pose.values()) / max(1, len(bricks))
                poses = ", ".join(f"{p} {sum(v)}/{len(v)}" for p, v in sorted(by_pose.items()))
                print(f"   classification: {acc:.1%} ({poses})")
                print(f"   bricks moved but not delivered: {sum(r['moved_unhandled'] for r in rows)}")
                if len(ratios) > 1:
                    # The standard error says how far a mean over this many worlds may be from the
                    # average (benchmarks/bench_routes.py takes it over 1000 worlds, graph only).
                    spread = statistics.stdev(ratios) / len(ratios) ** 0.5
                    total = sum(r for r, _ in routes) / sum(o for _, o in routes)
                    print(f"   route / oracle: mean {statistics.mean(ratios):.3f} ± {spread:.3f}, total {total:.3f}")
                print(
                    f"   mission time median {statistics.median(r['summary']['mission_time_s'] for r in rows):.0f} s, "
                    f"real-time factor median {statistics.median(r['summary']['real_time_factor'] for r in rows):.0f}",
                    flush=True,
                )
    print(f"wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
