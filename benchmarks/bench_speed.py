"""Speed of the default run against bare physics of the same simulated time (issue 17).

Usage: python benchmarks/bench_speed.py [--repeats 3] [--a1-repeats 3] [--sweep] [--sweep-seeds 50] [--core N]

Prints, measured in one invocation with the run and the reference pinned to one core:

1. the whole-process wall time of ``legocli run`` (its defaults: assignment 3, seed 0, trace on),
   from the command's start to its exit, and the CPU time it and its children (the trace writer)
   used; medians over ``--repeats``;
2. the reference: bare ``stepSimulation`` at 120 Hz of ``benchmarks/data/robot_reference.urdf`` (a
   copy of the robot as it was when this benchmark was written, so later changes to the robot do
   not move the yardstick) parked on a plane, for the run's simulated mission time
   (``mission_time_s`` of its summary.json). The reference builds its scene with pybullet alone,
   with the physics settings of that day written here, so no change in legocli moves it either;
3. their ratio (target <= 1.0) and the whole-process real-time factor (target >= 100);
4. assignment 1's episode / bare-stepping ratio, from ``bench_episode_overhead.py`` (target <= 1.3);
5. with ``--sweep`` only (it is long): ``legocli sweep --assignment 3 --seeds 50`` wall time on two
   cores (target <= 90 s); ``--sweep-seeds`` runs fewer seeds, to check that it works.

legocli's sources are byte-compiled first, as an installed package's are (pip compiles them at
install), so that no run pays for compiling them.

Beside 1, the run's own ``summary.json`` figures are printed: ``total_real_time_factor`` (from the
process's start to the outputs written: 1 without the interpreter's exit) and the mission loop's
``real_time_factor``.

The run and the reference alternate, so both see the same load on a shared machine; the ratios are
taken per pair and their median printed. CPU-time ratios are printed beside the wall-time ones: on
a loaded machine they are the steadier figure.
"""

from __future__ import annotations

import argparse
import compileall
import json
import math
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pybullet as pb

from legocli.sim.quiet import native_output_silenced

HERE = Path(__file__).resolve().parent
REFERENCE_URDF = HERE / "data" / "robot_reference.urdf"

# The physics of the reference, as legocli set it up on the day the reference was copied.
REFERENCE_DT_S = 1.0 / 120.0
REFERENCE_SOLVER_ITERATIONS = 10
REFERENCE_CARRY_Q_RAD = (-math.pi / 2, -2.2, 1.8, math.pi / 2 + 0.4, math.pi / 2, 0.0)
REFERENCE_FINGER_OPENING_M = 0.085
REFERENCE_WHEEL_TORQUE_NM = 40.0
REFERENCE_FINGER_FORCE_N = 20.0
REFERENCE_SETTLE_S = 0.5


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_once(out_dir: Path) -> tuple[float, float, dict]:
    """One ``legocli run`` as a fresh process: (wall s, CPU s of it and its children, summary)."""
    cpu0 = _children_cpu_s()
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "legocli", "run", "--out", str(out_dir), "--force", "--quiet"],
        check=True,
        cwd=out_dir.parent,
    )
    wall = time.perf_counter() - t0
    cpu = _children_cpu_s() - cpu0
    summary = json.loads((out_dir / "summary.json").read_text(encoding="utf-8"))
    return wall, cpu, summary


def _joints(body: int, client: int) -> dict[str, int]:
    return {
        pb.getJointInfo(body, j, physicsClientId=client)[1].decode(): j
        for j in range(pb.getNumJoints(body, physicsClientId=client))
    }


def reference_stepping(duration_s: float) -> tuple[float, float, int]:
    """Bare stepping of the reference robot parked on a plane: (wall s, CPU s, steps)."""
    c = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=REFERENCE_DT_S,
            numSolverIterations=REFERENCE_SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
            enableConeFriction=0,
            solverResidualThreshold=1e-4,
            physicsClientId=c,
        )
        ground = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c), physicsClientId=c)
        pb.changeDynamics(ground, -1, lateralFriction=1.0, physicsClientId=c)
        with native_output_silenced():
            robot = pb.loadURDF(
                str(REFERENCE_URDF),
                basePosition=[0, 0, 0],
                flags=pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_MERGE_FIXED_LINKS,
                physicsClientId=c,
            )
        pb.changeDynamics(robot, -1, activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c)
        joints = _joints(robot, c)
        arm = [joints[n] for n in ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint")]
        arm += [joints[n] for n in ("wrist_1_joint", "wrist_2_joint", "wrist_3_joint")]
        fingers = [joints["left_finger_joint"], joints["right_finger_joint"]]
        wheels = [joints["left_wheel_joint"], joints["right_wheel_joint"]]
        for j, q in zip(arm, REFERENCE_CARRY_Q_RAD, strict=True):
            pb.resetJointState(robot, j, q, physicsClientId=c)
        for j in fingers:
            pb.resetJointState(robot, j, REFERENCE_FINGER_OPENING_M / 2, physicsClientId=c)
        efforts = [pb.getJointInfo(robot, j, physicsClientId=c)[10] for j in arm]
        pb.setJointMotorControlArray(
            robot,
            arm + fingers,
            pb.POSITION_CONTROL,
            targetPositions=list(REFERENCE_CARRY_Q_RAD) + [REFERENCE_FINGER_OPENING_M / 2] * 2,
            targetVelocities=[0.0] * 8,
            forces=efforts + [REFERENCE_FINGER_FORCE_N] * 2,
            positionGains=[0.5] * 8,
            velocityGains=[1.0] * 8,
            physicsClientId=c,
        )
        # Parked: wheels held at their angles, anchored friction (as legocli's brake did).
        for j in wheels:
            pb.changeDynamics(robot, j, frictionAnchor=1, physicsClientId=c)
        pb.setJointMotorControlArray(
            robot,
            wheels,
            pb.POSITION_CONTROL,
            targetPositions=[0.0, 0.0],
            forces=[REFERENCE_WHEEL_TORQUE_NM] * 2,
            physicsClientId=c,
        )
        for _ in range(round(REFERENCE_SETTLE_S / REFERENCE_DT_S)):
            pb.stepSimulation(physicsClientId=c)
        steps = round(duration_s / REFERENCE_DT_S)
        cpu0, t0 = time.process_time(), time.perf_counter()
        for _ in range(steps):
            pb.stepSimulation(physicsClientId=c)
        return time.perf_counter() - t0, time.process_time() - cpu0, steps
    finally:
        pb.disconnect(c)


def assignment1_ratio(repeats: int) -> str:
    """The episode / bare-stepping line of bench_episode_overhead.py (run as its own process)."""
    out = subprocess.run(
        [sys.executable, str(HERE / "bench_episode_overhead.py"), "--repeats", str(repeats)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    lines = [line for line in out.splitlines() if re.match(r"(ratio|real-time|mission)", line)]
    return "\n".join("    " + line for line in lines)


def sweep_wall_s(cores: set[int], seeds: int = 50) -> float:
    """Wall time of the assignment 3 sweep of ``seeds`` seeds on the given cores, two jobs."""
    os.sched_setaffinity(0, cores)
    with tempfile.TemporaryDirectory(prefix="bench-speed-sweep-") as tmp:
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "legocli", "sweep", "--assignment", "3", "--seeds", str(seeds), "--jobs", "2"]
            + ["--out", str(Path(tmp) / "sweep"), "--quiet"],
            check=True,
            cwd=tmp,
        )
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs (and references) to take the median of")
    ap.add_argument("--a1-repeats", type=int, default=3, help="repeats of bench_episode_overhead.py (0: skip)")
    ap.add_argument("--sweep", action="store_true", help="also time the 50-seed assignment 3 sweep (long)")
    ap.add_argument("--sweep-seeds", type=int, default=50, help="seeds of that sweep (50: the figure of issue 17)")
    ap.add_argument("--core", type=int, default=None, help="the core to pin to (default: the lowest allowed)")
    args = ap.parse_args()
    cores = os.sched_getaffinity(0)
    core = min(cores) if args.core is None else args.core
    os.sched_setaffinity(0, {core})
    # As pip does when it installs a package: an editable checkout run with PYTHONDONTWRITEBYTECODE
    # (set on this machine) would otherwise compile every module again in every run (~0.2-0.3 s).
    compileall.compile_dir(str(HERE.parent / "legocli"), quiet=1)
    load = os.getloadavg()
    print(f"pinned to core {core}; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    walls, cpus, ref_walls, ref_cpus, mission_rtfs, total_rtfs = [], [], [], [], [], []
    with tempfile.TemporaryDirectory(prefix="bench-speed-") as tmp:
        out_dir = Path(tmp) / "run"
        for _ in range(args.repeats):
            wall, cpu, summary = run_once(out_dir)
            mission_s = float(summary["mission_time_s"])
            ref_wall, ref_cpu, steps = reference_stepping(mission_s)
            walls.append(wall)
            cpus.append(cpu)
            ref_walls.append(ref_wall)
            ref_cpus.append(ref_cpu)
            mission_rtfs.append(float(summary["real_time_factor"]))
            total_rtfs.append(float(summary.get("total_real_time_factor", math.nan)))
    med = statistics.median
    ratio = [w / r for w, r in zip(walls, ref_walls, strict=True)]
    ratio_cpu = [w / r for w, r in zip(cpus, ref_cpus, strict=True)]
    print(f"run: assignment 3, seed 0, trace on; {mission_s:.1f} s simulated; medians of {args.repeats}")
    print(f"1. legocli run, whole process    wall {med(walls):7.2f} s   CPU {med(cpus):7.2f} s")
    print(f"2. reference, {steps} bare steps  wall {med(ref_walls):7.2f} s   CPU {med(ref_cpus):7.2f} s")
    print(f"   ({1e6 * med(ref_cpus) / steps:.0f} us CPU per reference step)")
    print(f"3. run / reference               wall {med(ratio):7.2f}     CPU {med(ratio_cpu):7.2f}    (target <= 1.0)")
    print(
        f"   real-time factor, whole process  wall {mission_s / med(walls):5.1f}     CPU {mission_s / med(cpus):5.1f}"
        f"    (target >= 100)"
    )
    print(
        f"   summary.json: total_real_time_factor {med(total_rtfs):.1f} (process start to outputs written), "
        f"real_time_factor {med(mission_rtfs):.1f} (mission loop only)"
    )
    if args.a1_repeats > 0:
        print("4. assignment 1, bench_episode_overhead.py (target ratio episode/bare <= 1.3):")
        print(assignment1_ratio(args.a1_repeats))
    if args.sweep:
        two = set(sorted(cores)[:2])
        n = args.sweep_seeds
        target = "(target <= 90 s)" if n == 50 else "(the target, <= 90 s, is for 50 seeds)"
        print(f"5. legocli sweep --assignment 3 --seeds {n}, 2 jobs: wall {sweep_wall_s(two, n):.1f} s  {target}")


if __name__ == "__main__":
    main()
