"""Physics rate study: stop, grasp and localization errors, and CPU time, at each physics rate.

Usage: python benchmarks/bench_physics_rate.py [--rates 120 60] [--assignment 2] [--seeds 5] [--start-seed 100]
       [--iterations N] [--strides 1 2] [--turn-strides 2 4]
       [--steady-periods 1 2]

For each rate, runs the same seeds' episodes (trace off) with ``sim.physics_dt_s = 1 / rate``; the
control loop stays at 60 Hz (or at the physics rate when that is lower, since control runs on
whole physics steps). Prints, per rate:

* stop errors: distance and heading between where the base stopped and where it was sent (true
  poses), median and max over every stop;
* the pose estimate's error at the stops (what localization inherits), median and max;
* localization errors of the bricks (estimate vs truth), median and max;
* grasp errors: at each attach, the brick centre's horizontal offset from the tool centre point
  and its height offset, in the tool frame (ground truth, read by this benchmark only), median and
  max; and the number of grasps, picks that failed, bricks in the right basket;
* CPU time of the episodes, the clock's steps and the physics steps taken (``pybullet.stepSimulation``
  calls, the settling of the world and the robot included: fewer than the clock's with
  ``sim.steady_stride`` 2, which ``--strides`` sets, and ``sim.turn_stride`` 4, which
  ``--turn-strides`` sets; ``--steady-periods`` sets ``sim.steady_periods``, the control periods
  one steady control step spans).

All rates share the seeds, so the columns compare the same worlds.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import time

import numpy as np
import pybullet as pb

from legocli.errors import ConfigError
from legocli.mission.episode import Episode
from legocli.mission.outputs import build_summary
from legocli.mission.runner import load_inputs, make_config
from legocli.sim.gripper import FrictionGrasp
from legocli.sim.scene import Scene

_grasp_offsets: list[tuple[float, float]] = []
_original_attach = FrictionGrasp._attach


def _recording_attach(self: FrictionGrasp, body: int, opening_m: float) -> None:
    """FrictionGrasp._attach, also noting where the brick sits relative to the TCP (benchmark only)."""
    _original_attach(self, body, opening_m)
    if self.held is not None:
        T_world_tcp = self.robot.T_world_link("tcp_link")
        position, _ = pb.getBasePositionAndOrientation(self.held, physicsClientId=self.client)
        aabb_lo, aabb_hi = pb.getAABB(self.held, -1, physicsClientId=self.client)
        centre = 0.5 * (np.asarray(aabb_lo) + np.asarray(aabb_hi))
        local = T_world_tcp[:3, :3].T @ (centre - T_world_tcp[:3, 3])
        _grasp_offsets.append((float(math.hypot(local[0], local[1])), float(local[2])))


FrictionGrasp._attach = _recording_attach
_physics_steps = [0]
_original_step = Scene.step


def _counting_step(self: Scene, n: int = 1, stride: int = 1) -> None:
    """Scene.step, also counting the physics steps it took (at the stride the scene chose)."""
    _original_step(self, n, stride)
    _physics_steps[0] += n // self._stride


Scene.step = _counting_step


def _stats(values, scale: float = 1.0, unit: str = "") -> str:
    if not values:
        return "-"
    v = [scale * x for x in values]
    return f"median {statistics.median(v):.2f}{unit}, max {max(v):.2f}{unit}"


def run_rate(
    assignment: int,
    rate_hz: float,
    seeds: range,
    iterations: int | None = None,
    stride: int | None = None,
    turn_stride: int | None = None,
    steady_periods: int | None = None,
) -> dict:
    """Episodes of the seeds at one physics rate (and steady stride); the figures of the module docstring."""
    cfg = make_config(assignment)
    control_dt = max(1.0 / 60.0, 1.0 / rate_hz)
    sim = dataclasses.replace(cfg.sim, physics_dt_s=1.0 / rate_hz, control_dt_s=control_dt)
    if iterations is not None:
        sim = dataclasses.replace(sim, solver_iterations=iterations)
    if stride is not None:
        sim = dataclasses.replace(sim, steady_stride=stride)
    if turn_stride is not None:
        sim = dataclasses.replace(sim, turn_stride=turn_stride)
    if steady_periods is not None:
        sim = dataclasses.replace(sim, steady_periods=steady_periods)
    cfg = cfg.replace(
        sim=sim,
        trace=dataclasses.replace(cfg.trace, enabled=False),
    )
    _grasp_offsets.clear()
    _physics_steps[0] = 0
    stops_xy, stops_yaw, estimates, loc, right, bricks, failed, steps = [], [], [], [], 0, 0, 0, 0
    cpu0 = time.process_time()
    for seed in seeds:
        inputs = load_inputs(cfg, seed)
        result = Episode(cfg, inputs.map_spec, inputs.world, seed).run()
        s = build_summary(result, inputs.world, cfg, inputs.map_path, "bench")
        steps += s["mission_steps"]
        for stop in s["stops"]:
            stops_xy.append(stop["position_error_m"])
            stops_yaw.append(abs(stop["heading_error_rad"]))
            estimates.append(stop["estimate_error_m"])
        loc += [b["localization_error_m"] for b in s["bricks"] if b["localization_error_m"] is not None]
        right += s["kpi"].get("bricks_in_right_basket") or 0
        bricks += len(inputs.world.bricks)
        failed += sum(1 for b in s["bricks"] if b.get("outcome") not in (None, "stored", "reported"))
    return {
        "cpu_s": time.process_time() - cpu0,
        "steps": steps,
        "physics_steps": _physics_steps[0],
        "stop_xy": stops_xy,
        "stop_yaw": stops_yaw,
        "estimate": estimates,
        "loc": loc,
        "grasp_xy": [g[0] for g in _grasp_offsets],
        "grasp_z": [abs(g[1]) for g in _grasp_offsets],
        "right": right,
        "bricks": bricks,
        "failed": failed,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rates", type=float, nargs="+", default=[120.0, 60.0])
    ap.add_argument("--assignment", type=int, default=2, choices=(1, 2, 3))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--start-seed", type=int, default=100)
    ap.add_argument("--iterations", type=int, default=None, help="solver iterations (default: the config's)")
    ap.add_argument("--strides", type=int, nargs="+", default=[None], help="sim.steady_stride (default: the config's)")
    ap.add_argument(
        "--turn-strides", type=int, nargs="+", default=[None], help="sim.turn_stride (default: the config's)"
    )
    ap.add_argument(
        "--steady-periods", type=int, nargs="+", default=[None], help="sim.steady_periods (default: the config's)"
    )
    args = ap.parse_args()
    seeds = range(args.start_seed, args.start_seed + args.seeds)
    print(f"assignment {args.assignment}, seeds {seeds.start}-{seeds.stop - 1}")
    runs = [
        (rate, stride, turn, periods)
        for rate in args.rates
        for stride in args.strides
        for turn in args.turn_strides
        for periods in args.steady_periods
    ]
    for rate, stride, turn, periods in runs:
        at = "" if stride is None else f", steady stride {stride}"
        at += "" if turn is None else f", turn stride {turn}"
        at += "" if periods is None else f", steady periods {periods}"
        try:
            r = run_rate(args.assignment, rate, seeds, args.iterations, stride, turn, periods)
        except ConfigError as exc:
            print(f"== physics {rate:g} Hz{at}: skipped, {exc}", flush=True)
            continue
        print(
            f"== physics {rate:g} Hz{at}: {r['steps']} steps of the clock, {r['physics_steps']} physics steps, "
            f"CPU {r['cpu_s']:.1f} s",
            flush=True,
        )
        print(f"   stop position error     {_stats(r['stop_xy'], 1000, ' mm')}")
        print(f"   stop heading error      {_stats(r['stop_yaw'], 1000, ' mrad')}")
        print(f"   pose estimate at stops  {_stats(r['estimate'], 1000, ' mm')}")
        print(f"   localization error      {_stats(r['loc'], 1000, ' mm')}")
        if args.assignment >= 2:
            print(f"   grasp offset, horizontal {_stats(r['grasp_xy'], 1000, ' mm')} ({len(r['grasp_xy'])} grasps)")
            print(f"   grasp offset, vertical   {_stats(r['grasp_z'], 1000, ' mm')}")
            print(f"   bricks in the right basket {r['right']}/{r['bricks']}, not stored {r['failed']}", flush=True)


if __name__ == "__main__":
    main()
