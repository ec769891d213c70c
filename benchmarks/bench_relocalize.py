"""Landmark re-localization under a fault profile: reported brick positions and the base's pose estimate.

Usage: python benchmarks/bench_relocalize.py [--start-seed 2100] [--seeds 10] [--profile default]
       [--set vision.landmark_relocalization=false] [--jobs 1] [--json rows.json]

Runs assignment 3 on each seed and prints, over all seeds: the reported bricks' position error
against the truth (median, 90th percentile, max; how many within 10 mm), the error of the base's
pose estimate at the area stops (position and heading, median and max; the stops recorded when the
robot looked), the bricks in the basket of their true class, the episodes successful, and the mean
mission time. ``--set`` takes config overrides as ``legocli run --set`` does (turn the
re-localization off to compare).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

from legocli.config import fault_profile
from legocli.config.overrides import load_config
from legocli.geometry.angles import wrap_angle
from legocli.mission.episode import Episode
from legocli.mission.outputs import build_summary
from legocli.mission.runner import load_inputs, make_config


def one(args: tuple[int, str, tuple[str, ...]]) -> dict:
    seed, profile, sets = args
    base = make_config(3, faults=fault_profile(profile))
    cfg, _ = load_config(base, sets=sets)
    cfg = cfg.replace(trace=dataclasses.replace(cfg.trace, enabled=False))
    inputs = load_inputs(cfg, seed)
    t0 = time.perf_counter()
    rigs = []
    result = Episode(cfg, inputs.map_spec, inputs.world, seed, on_ready=rigs.append).run()
    wall = time.perf_counter() - t0
    s = build_summary(result, inputs.world, cfg, inputs.map_path, "bench")
    bricks = [b for b in s["bricks"] if b["true_class"] is not None]
    # The injected bias, from the faults' record (scoring only), against the robot's final estimate.
    true_bias = next((_bias(f["detail"]) for f in result.faults if f["kind"] == "pose_bias"), (0.0, 0.0, 0.0))
    est_bias = (0.0, 0.0, 0.0) if rigs[0].pose_bias is None else rigs[0].pose_bias.applied
    first_fix = min((e.time_s for e in result.events if e.kind == "relocalized"), default=math.inf)
    return {
        "bias_error_m": math.dist(true_bias[:2], est_bias[:2]),
        "bias_yaw_error_rad": abs(true_bias[2] - est_bias[2]),
        "stop_errors_after_fix_m": [st["estimate_error_m"] for st in s["stops"] if st["arrival_time_s"] > first_fix],
        "seed": seed,
        "brick_errors_m": [b["localization_error_m"] for b in s["bricks"] if b["localization_error_m"] is not None],
        "stop_errors_m": [st["estimate_error_m"] for st in s["stops"]],
        "stop_yaw_errors_rad": [abs(wrap_angle(st["estimated_pose"][2] - st["true_pose"][2])) for st in s["stops"]],
        "bricks": len(bricks),
        "right": sum(1 for b in bricks if b.get("in_right_basket")),
        "success": bool(s["success"]),
        "mission_time_s": result.mission_time_s,
        "wall_s": wall,
        "relocalized": sum(1 for e in result.events if e.kind == "relocalized"),
    }


def _bias(detail: str) -> tuple[float, float, float]:
    """The bias of the injector's record ``pose sensor bias (+0.0071 m, -0.0070 m, +0.0100 rad)``."""
    return tuple(float(v) for v in re.findall(r"[-+]\d+\.\d+", detail)[:3])


def _q(values: list[float], q: float) -> float:
    if not values:
        return math.nan
    v = sorted(values)
    return v[min(len(v) - 1, round(q * (len(v) - 1)))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--start-seed", type=int, default=2100)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--profile", default="default")
    ap.add_argument("--set", action="append", default=[], dest="sets", metavar="KEY=VALUE")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--json", default=None, help="write the per-seed rows to this file")
    args = ap.parse_args()
    seeds = range(args.start_seed, args.start_seed + args.seeds)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, [(seed, args.profile, tuple(args.sets)) for seed in seeds]))
    errors = [e for r in rows for e in r["brick_errors_m"]]
    stops = [e for r in rows for e in r["stop_errors_m"]]
    yaws = [e for r in rows for e in r["stop_yaw_errors_rad"]]
    settings = " ".join(args.sets) or "defaults"
    wall = time.perf_counter() - t0
    print(f"profile {args.profile}, seeds {seeds.start}-{seeds.stop - 1}, {settings}, wall {wall:.0f} s")
    within = sum(1 for e in errors if e <= 0.010)
    print(
        f"reported brick position error: median {1000 * statistics.median(errors):.1f} mm, "
        f"p90 {1000 * _q(errors, 0.9):.1f} mm, max {1000 * max(errors):.1f} mm; "
        f"{within}/{len(errors)} within 10 mm"
    )
    print(
        f"base pose estimate at area stops: position median {1000 * statistics.median(stops):.1f} mm, "
        f"max {1000 * max(stops):.1f} mm; heading median {1000 * statistics.median(yaws):.1f} mrad, "
        f"max {1000 * max(yaws):.1f} mrad ({len(stops)} stops)"
    )
    after = [e for r in rows for e in r["stop_errors_after_fix_m"]]
    if after:
        print(
            f"  of which after the first landmark fix: position median {1000 * statistics.median(after):.1f} mm, "
            f"max {1000 * max(after):.1f} mm ({len(after)} stops)"
        )
    bias = [r["bias_error_m"] for r in rows]
    bias_yaw = [r["bias_yaw_error_rad"] for r in rows]
    print(
        "bias taken off the readings at the end, against the injected one: "
        f"position median {1000 * statistics.median(bias):.1f} mm, "
        f"max {1000 * max(bias):.1f} mm; heading median {1000 * statistics.median(bias_yaw):.1f} mrad, "
        f"max {1000 * max(bias_yaw):.1f} mrad"
    )
    right, total = sum(r["right"] for r in rows), sum(r["bricks"] for r in rows)
    fixes = sum(r["relocalized"] for r in rows)
    print(
        f"bricks in the basket of their true class: {right}/{total}; episodes successful: "
        f"{sum(r['success'] for r in rows)}/{len(rows)}; mean mission time "
        f"{statistics.mean(r['mission_time_s'] for r in rows):.1f} s; landmark fixes {fixes}"
    )
    for r in rows:
        worst = 1000 * max(r["brick_errors_m"], default=math.nan)
        print(f"  seed {r['seed']}: max brick error {worst:.1f} mm, {r['right']}/{r['bricks']} delivered")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
