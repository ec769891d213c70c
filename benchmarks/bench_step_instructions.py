"""Instructions per physics step, counted by valgrind's callgrind: a yardstick the machine's load does not move.

Usage: python benchmarks/bench_step_instructions.py [--steps 1500] [--variants robot bricks static baskets stored]

On a shared machine a physics step's wall or CPU time moves by 10-40 % from one minute to the next
(the reference's bare step has cost 60 µs and 109 µs on the same day), which hides any change
smaller than that. The instructions ``pybullet.stepSimulation`` executes do not move: this script
runs each scene variant under callgrind, collecting inside ``stepSimulation`` only, twice (without
and with ``--steps`` measured steps) and prints the difference per measured step.

The scene: assignment 3's shipped map (ground and baskets) and the robot at its start, driving a
gentle curve, its arm in the carry pose. Variants:

* ``robot``: no bricks;
* ``bricks``: the default world's bricks (seed 0), settled and asleep, as the sleeper leaves them;
* ``static``: the same bricks made static (mass 0): the floor of what taking sleeping bricks out of
  the physics could save;
* ``baskets``: the same bricks dropped into the baskets of their classes (side by side where two
  share one), settled and asleep, as at the end of a run before :mod:`legocli.sim.freezer`;
* ``stored``: the same, each then handed to the scene's ``BasketFreezer`` as the sleeper does
  when it falls asleep (made static when inside its basket).

Needs valgrind (Debian's package ``valgrind``); each variant takes about a minute.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

VARIANTS = ("robot", "bricks", "static", "baskets", "stored")
SETTLE_STEPS = 360
"""Physics steps the bricks settle for (awake) before they are put to sleep; not measured apart."""
LEAD_STEPS = 60
"""Steps of driving before the measured ones (the wheels up to speed)."""


def scene_steps(variant: str, steps: int) -> None:
    """Build the variant's scene and take its steps (run under callgrind by :func:`instructions`)."""
    import pybullet as pb

    from legocli.config import MAPS_DIR
    from legocli.formats.mapfile import load_map
    from legocli.kinematics.names import CARRY_Q_RAD
    from legocli.mission.runner import make_config
    from legocli.mission.worldgen import generate_world
    from legocli.sim.scene import Scene

    cfg = make_config(3)
    path = MAPS_DIR / "assignment3.txt"
    map_spec = load_map(path)
    bricks = [] if variant == "robot" else generate_world(3, 0, map_spec, path.read_text(), cfg).bricks
    if variant in ("baskets", "stored"):
        bricks = _in_baskets(bricks, map_spec.baskets_xy)
    with Scene(cfg, bricks) as scene:
        scene.add_baskets(map_spec.baskets_xy)
        robot = scene.add_robot(*map_spec.start_xy, cfg.base.start_yaw_rad)
        robot.reset_arm(CARRY_Q_RAD, cfg.arm.start_gripper_opening_m)
        c = scene.client
        for _ in range(SETTLE_STEPS):
            pb.stepSimulation(physicsClientId=c)
        for body in scene.brick_bodies:
            pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_SLEEP, physicsClientId=c)
            if variant == "static":
                pb.changeDynamics(body, -1, mass=0.0, physicsClientId=c)
            if variant == "stored":
                scene.sleeper.freezer.settled(body, pb.getBasePositionAndOrientation(body, physicsClientId=c))
        robot.set_wheel_speeds(4.0, 3.5)  # rad/s: ~0.23 m/s on a wide curve
        for _ in range(LEAD_STEPS + steps):
            pb.stepSimulation(physicsClientId=c)


def _in_baskets(bricks, baskets_xy) -> list:
    """The bricks moved to just above the middle of their classes' baskets, 6 cm apart where two share one."""
    import dataclasses

    out, count = [], {}
    for b in bricks:
        x, y = baskets_xy[b.brick_class]
        k = count[b.brick_class] = count.get(b.brick_class, -1) + 1
        out.append(dataclasses.replace(b, position_m=(x + 0.06 * k, y, 0.04)))
    return out


def instructions(variant: str, steps: int) -> int:
    """Instructions executed inside ``stepSimulation`` by one run of the variant's scene."""
    with tempfile.TemporaryDirectory(prefix="bench-instr-") as tmp:
        out = Path(tmp) / "callgrind.out"
        cmd = [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out}",
            "--toggle-collect=pybullet_stepSimulation",
            sys.executable,
            __file__,
            "--child",
            variant,
            str(steps),
        ]
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        found = re.search(r"Collected : (\d+)", done.stderr)
        if done.returncode != 0 or found is None:
            raise SystemExit(f"bench_step_instructions: callgrind failed on {variant}:\n{done.stderr[-2000:]}")
        return int(found.group(1))


def main() -> None:
    if len(sys.argv) == 4 and sys.argv[1] == "--child":
        scene_steps(sys.argv[2], int(sys.argv[3]))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1500, help="measured physics steps per variant")
    ap.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        print("bench_step_instructions: valgrind not found (Debian: apt-get install valgrind)", file=sys.stderr)
        sys.exit(2)
    base = None
    print(f"instructions per physics step inside stepSimulation, {args.steps} steps after {LEAD_STEPS} of driving")
    for variant in args.variants:
        per_step = (instructions(variant, args.steps) - instructions(variant, 0)) / args.steps
        base = per_step if base is None else base
        print(f"  {variant:7s} {per_step / 1e3:8.1f} k   ({per_step / base:.3f} x {args.variants[0]})")


if __name__ == "__main__":
    main()
