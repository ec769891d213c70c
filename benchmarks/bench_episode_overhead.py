"""One assignment 1 episode: real-time factor, and the ratio to bare PyBullet stepping.

Usage: python benchmarks/bench_episode_overhead.py [--seed 0] [--repeats 3]

Runs the episode, then in the same process builds the same scene (same world, robot at the start,
arm held by its motors) and calls only ``stepSimulation`` for the same number of physics steps.
Prints medians over the repeats: episode wall time, bare stepping wall time, their ratio, and the
real-time factor (simulated mission time / episode wall time). Both run on one core.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from legocli.config import MAPS_DIR, Config
from legocli.formats.mapfile import load_map
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.mission.episode import Episode
from legocli.mission.runner import make_config
from legocli.mission.worldgen import generate_world
from legocli.sim.scene import Scene


def bare_stepping(cfg: Config, world, map_spec, steps: int) -> float:
    """Wall time of ``steps`` bare physics steps of the episode's scene."""
    with Scene(cfg, world.bricks) as scene:
        robot = scene.add_robot(*map_spec.start_xy, cfg.base.start_yaw_rad)
        robot.reset_arm(CARRY_Q_RAD, 0.085)
        scene.step(round(0.5 / cfg.sim.physics_dt_s))
        t = time.perf_counter()
        scene.step(steps)
        return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    cfg = make_config(1)
    path = MAPS_DIR / "assignment1.txt"
    map_spec = load_map(path)
    world = generate_world(1, args.seed, map_spec, path.read_text(), cfg)
    walls, bares, rtfs = [], [], []
    for _ in range(args.repeats):
        result = Episode(cfg, map_spec, world, args.seed).run()
        bare = bare_stepping(cfg, world, map_spec, result.mission_steps)
        walls.append(result.wall_time_s)
        bares.append(bare)
        rtfs.append(result.mission_time_s / result.wall_time_s)
    ratio = [w / b for w, b in zip(walls, bares, strict=True)]
    print(f"mission: {result.mission_time_s:.1f} s simulated, {result.mission_steps} physics steps")
    print(f"episode wall time   median {statistics.median(walls):.3f} s")
    print(f"bare stepping wall  median {statistics.median(bares):.3f} s")
    print(f"ratio episode/bare  median {statistics.median(ratio):.2f}  (target <= 1.3)")
    print(f"real-time factor    median {statistics.median(rtfs):.0f}  (target >= 100)")


if __name__ == "__main__":
    main()
