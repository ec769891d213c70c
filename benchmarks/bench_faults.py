"""Assignment 3 under a fault profile: bricks delivered, and a recorded reason for every one that was not.

Usage: python benchmarks/bench_faults.py [--start-seed 0] [--seeds 30] [--profile default] [--jobs 2]

Prints the share of bricks in the basket of their true class (target >= 97 % under `default`); the
bricks not delivered, each with its own reason (the outcome of its report; a brick never reported
is "never seen", with its area's failure when one was recorded), counted per brick; the error of
the reported brick positions against the truth (the scoring's ``localization_error_m``, max and
median); the faults injected per kind; and a determinism check: the first seed run twice must give
identical results.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import statistics
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

from legocli.config import fault_profile
from legocli.mission.episode import Episode
from legocli.mission.outputs import WALL_CLOCK_FIELDS, build_summary
from legocli.mission.runner import load_inputs, make_config

DELIVERED_OUTCOMES = ("reported", "stored", "picked")
"""Outcomes that are no reason for a brick not to be in its basket (a reason is a failure's text)."""


def one(args: tuple[int, str]) -> dict:
    seed, profile = args
    cfg = make_config(3, faults=fault_profile(profile))
    cfg = cfg.replace(trace=dataclasses.replace(cfg.trace, enabled=False))
    inputs = load_inputs(cfg, seed)
    result = Episode(cfg, inputs.map_spec, inputs.world, seed).run()
    return build_summary(result, inputs.world, cfg, inputs.map_path, "bench")


def reason_of(brick: dict, area_failures: dict[int, str]) -> str | None:
    """Why a brick of the world is not in its right basket, as recorded; None when nothing says."""
    outcome = brick.get("outcome")
    if outcome not in (None, *DELIVERED_OUTCOMES):
        return outcome
    if brick.get("estimated_class") is None:
        area = area_failures.get(brick.get("area"))
        return f"never seen ({area})" if area else None
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--start-seed", type=int, default=0)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--profile", default="default")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    seeds = range(args.start_seed, args.start_seed + args.seeds)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        summaries = list(pool.map(one, [(seed, args.profile) for seed in seeds]))
        again = pool.submit(one, (seeds[0], args.profile)).result()
    total = right = 0
    kinds: Counter = Counter()
    reasons: Counter = Counter()
    reason_seeds: dict[str, list[int]] = {}
    unexplained: list[str] = []
    errors_m: list[float] = []
    for seed, s in zip(seeds, summaries, strict=True):
        kinds.update(f["kind"] for f in s["faults"]["injected"])
        area_failures = {}
        for f in s["failures"]:
            m = re.match(r"area (\d+): (.*)", f)
            if m:
                area_failures.setdefault(int(m.group(1)), m.group(2))
        for b in s["bricks"]:
            if b.get("localization_error_m") is not None:
                errors_m.append(b["localization_error_m"])
            if b["true_class"] is None:
                continue
            total += 1
            if b.get("in_right_basket"):
                right += 1
                continue
            reason = reason_of(b, area_failures)
            if reason is None:
                unexplained.append(f"seed {seed}: class {b['true_class']} ({b.get('outcome')})")
            else:
                key = re.sub(r"\d+ time\(s\)", "N time(s)", reason)
                reasons[key] += 1
                reason_seeds.setdefault(key, []).append(seed)
    wall_s = time.perf_counter() - t0
    print(f"profile {args.profile}, seeds {seeds.start}-{seeds.stop - 1} of assignment 3, wall {wall_s:.0f} s")
    print(f"bricks in the basket of their true class: {right}/{total} = {right / max(1, total):.1%} (target >= 97 %)")
    print(f"bricks not delivered: {total - right}, each with its own reason: {total - right - len(unexplained)}")
    for reason, n in reasons.most_common():
        print(f"  {n} x {reason} (seeds {', '.join(map(str, reason_seeds[reason]))})")
    for u in unexplained:
        print(f"  no reason: {u}")
    if errors_m:
        print(
            f"reported brick positions vs truth: median {1000 * statistics.median(errors_m):.1f} mm, "
            f"max {1000 * max(errors_m):.1f} mm, {sum(e > 0.010 for e in errors_m)} of {len(errors_m)} beyond 10 mm"
        )
    successes = sum(bool(s["success"]) for s in summaries)
    print(f"successful episodes: {successes}/{len(summaries)}")
    print("faults injected:", dict(sorted(kinds.items())))
    drop = (*WALL_CLOCK_FIELDS, "command")
    same = {k: v for k, v in summaries[0].items() if k not in drop} == {k: v for k, v in again.items() if k not in drop}
    print(f"same seed and profile twice give identical results: {same}")


if __name__ == "__main__":
    main()
