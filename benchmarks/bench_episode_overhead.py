"""One assignment 1 episode: real-time factor, and the ratio to bare PyBullet stepping.

Usage: python benchmarks/bench_episode_overhead.py [--seed 0] [--repeats 3]

Runs the episode (trace off: its cost is measured by bench_trace.py), then in the same process
builds the same scene (same world, robot at the start, arm held by its motors) twice more:

* bare: only ``stepSimulation`` for the same number of physics steps, the robot parked;
* replayed: the same steps with the episode's recorded wheel commands re-applied at the control
  rate, so the physics does the same driving (contacts rolling) without estimation, planning,
  perception or cameras.

Prints medians over the repeats: the three wall times, the ratios episode/bare and
episode/replayed, and the real-time factor (simulated mission time / episode wall time). Pinned
to one core.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

from legocli.config import MAPS_DIR, Config
from legocli.control.diffdrive import wheel_speeds
from legocli.formats.mapfile import load_map
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.mission.episode import Episode
from legocli.mission.runner import make_config
from legocli.mission.worldgen import generate_world
from legocli.sim.scene import Scene


def bare_stepping(cfg: Config, world, map_spec, steps: int, commands=None) -> float:
    """Wall time of ``steps`` physics steps of the episode's scene, optionally re-applying wheel commands."""
    with Scene(cfg, world.bricks) as scene:
        robot = scene.add_robot(*map_spec.start_xy, cfg.base.start_yaw_rad)
        robot.reset_arm(CARRY_Q_RAD, cfg.arm.start_gripper_opening_m)
        scene.step(round(cfg.mission.start_settle_time_s / cfg.sim.physics_dt_s))
        b = cfg.base
        t = time.perf_counter()
        if commands is None:
            scene.step(steps)
        else:
            for braked, (v, w), steps in commands:
                if braked:
                    robot.brake()
                else:
                    robot.set_wheel_speeds(*wheel_speeds(v, w, b.wheel_radius_m, b.wheel_separation_m))
                scene.step(steps)
        return time.perf_counter() - t


class CommandLog:
    """Keeps the wheel command of every control step of an episode (attached when its rig is ready)."""

    def __call__(self, rig) -> None:
        self.commands = []
        last = [rig.loop.scene.steps]

        def record(loop) -> None:
            # A steady control step may span several control periods: keep how many physics steps it took.
            steps, last[0] = loop.scene.steps - last[0], loop.scene.steps
            self.commands.append((loop._braked, loop.twist, steps))

        rig.loop.on_step.append(record)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    cfg = make_config(1)
    cfg = cfg.replace(trace=dataclasses.replace(cfg.trace, enabled=False))
    path = MAPS_DIR / "assignment1.txt"
    map_spec = load_map(path)
    world = generate_world(1, args.seed, map_spec, path.read_text(), cfg)
    walls, bares, replays, rtfs = [], [], [], []
    for _ in range(args.repeats):
        log = CommandLog()
        result = Episode(cfg, map_spec, world, args.seed, on_ready=log).run()
        walls.append(result.wall_time_s)
        bares.append(bare_stepping(cfg, world, map_spec, result.mission_steps))
        replays.append(bare_stepping(cfg, world, map_spec, result.mission_steps, log.commands))
        rtfs.append(result.mission_time_s / result.wall_time_s)
    ratio = [w / b for w, b in zip(walls, bares, strict=True)]
    ratio_replay = [w / b for w, b in zip(walls, replays, strict=True)]
    print(f"mission: {result.mission_time_s:.1f} s simulated, {result.mission_steps} physics steps")
    print(f"episode wall time          median {statistics.median(walls):.3f} s")
    print(f"bare stepping (parked)     median {statistics.median(bares):.3f} s")
    print(f"replayed wheel commands    median {statistics.median(replays):.3f} s")
    print(f"ratio episode/bare         median {statistics.median(ratio):.2f}  (target <= 1.3)")
    print(f"ratio episode/replayed     median {statistics.median(ratio_replay):.2f}")
    print(f"real-time factor           median {statistics.median(rtfs):.0f}  (target >= 100)")


if __name__ == "__main__":
    main()
