"""Physics steps per second of 12 bricks resting on a plane, with brick sleeping enabled and disabled.

Usage: ``python benchmarks/bench_bricks_resting.py [--steps N]``. The bricks (each class once, plus
one more) are dropped on a 4 x 3 grid, settle for 3 s of simulated time, then ``--steps`` steps
are timed. Prints one line per setting and their ratio.
"""

from __future__ import annotations

import argparse
import time

import pybullet as p

from legocli.catalog import BRICKS
from legocli.config import BRICK_URDF_DIR

PHYSICS_DT_S = 1.0 / 240.0
SETTLE_S = 3.0
GRID_PITCH_M = 0.15


def steps_per_second(sleeping: bool, steps: int) -> float:
    """Wall-clock physics steps per second of the resting scene."""
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        p.setTimeStep(PHYSICS_DT_S, physicsClientId=client)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
        p.createMultiBody(0, plane, physicsClientId=client)
        state = p.ACTIVATION_STATE_ENABLE_SLEEPING if sleeping else p.ACTIVATION_STATE_DISABLE_SLEEPING
        for k in range(12):
            b = BRICKS[k % len(BRICKS)]
            position = [(k % 4) * GRID_PITCH_M, (k // 4) * GRID_PITCH_M, 0.003]
            body = p.loadURDF(
                str(BRICK_URDF_DIR / f"{b.name}.urdf"),
                position,
                flags=p.URDF_USE_INERTIA_FROM_FILE,
                physicsClientId=client,
            )
            p.changeDynamics(body, -1, activationState=state, physicsClientId=client)
        for _ in range(int(SETTLE_S / PHYSICS_DT_S)):
            p.stepSimulation(physicsClientId=client)
        start = time.perf_counter()
        for _ in range(steps):
            p.stepSimulation(physicsClientId=client)
        return steps / (time.perf_counter() - start)
    finally:
        p.disconnect(client)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    awake = steps_per_second(False, args.steps)
    asleep = steps_per_second(True, args.steps)
    realtime = 1.0 / PHYSICS_DT_S
    print(f"sleeping disabled: {awake:10.0f} steps/s ({awake / realtime:6.0f}x real time)")
    print(f"sleeping enabled:  {asleep:10.0f} steps/s ({asleep / realtime:6.0f}x real time)")
    print(f"ratio: {asleep / awake:.1f}")


if __name__ == "__main__":
    main()
