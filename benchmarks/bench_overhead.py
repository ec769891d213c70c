"""What the default run costs beyond its physics, and what its trace costs: CPU time on one core (issue 17).

Usage: python benchmarks/bench_overhead.py [--repeats 3] [--core N] [--baseline DIR]

Runs ``legocli run`` (its defaults: assignment 3, seed 0, trace on) as a fresh process pinned to one
core, with the trace and without it (``--set trace.enabled=false``), and prints medians of:

* the CPU time of the whole process and its children (the trace writer, when it has a core of its
  own; on one core the trace is written in the run's process, see ``legocli.trace.process``);
* the part of it spent in ``pybullet.stepSimulation`` (the physics), timed inside the run;
* the rest: start-up, perception, the control loop's own Python and the trace;
* the trace's cost: CPU with the trace minus CPU without it.

With ``--baseline DIR`` (another checkout of legocli, e.g. ``git worktree add /tmp/base main``), the
same runs of that checkout alternate with this one's, so that both see the same load, and the
ratios of their medians are printed: before/after in one invocation. Every checkout's sources are
byte-compiled first, as an installed package's are.

Ratios measured in one invocation are the figures to quote: on a shared machine the absolute CPU
times move with the neighbours' load (caches, frequency), by 10 % from one run to the next here. The
same figures per second of physics CPU (the same work in every run: the outputs are bit-identical)
are printed too; they move less.
"""

from __future__ import annotations

import argparse
import compileall
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
THIS_CHECKOUT = HERE.parent

# Run inside the measured process: time pybullet.stepSimulation, then run the command as the CLI does.
_DRIVER = """
import json, sys, time
import pybullet
step = pybullet.stepSimulation
spent = [0.0, 0]
def timed(*args, **kwargs):
    t = time.process_time()
    try:
        return step(*args, **kwargs)
    finally:
        spent[0] += time.process_time() - t
        spent[1] += 1
pybullet.stepSimulation = timed
from legocli.cli import cli
try:
    cli(sys.argv[2:], standalone_mode=False)
except SystemExit:
    pass
with open(sys.argv[1], "w") as f:
    json.dump({"physics_cpu_s": spent[0], "physics_steps": spent[1]}, f)
"""


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_once(checkout: Path, traced: bool, tmp: Path) -> dict[str, float]:
    """One ``legocli run`` of ``checkout`` as a fresh process: CPU s in all, in physics, and the mission time."""
    out_dir, stats = tmp / "run", tmp / "stats.json"
    args = ["run", "--out", str(out_dir), "--force", "--quiet"]
    if not traced:
        args += ["--set", "trace.enabled=false"]
    env = dict(os.environ, PYTHONPATH=str(checkout))
    cpu0 = _children_cpu_s()
    subprocess.run([sys.executable, "-c", _DRIVER, str(stats), *args], check=True, cwd=tmp, env=env)
    cpu = _children_cpu_s() - cpu0
    inside = json.loads(stats.read_text(encoding="utf-8"))
    summary = json.loads((out_dir / "summary.json").read_text(encoding="utf-8"))
    return {"cpu_s": cpu, "physics_s": inside["physics_cpu_s"], "mission_s": float(summary["mission_time_s"])}


def report(name: str, on: list[dict], off: list[dict]) -> dict[str, float]:
    """Print the medians of one checkout's runs; returns them."""
    med = statistics.median
    figures = {
        "cpu": med(r["cpu_s"] for r in on),
        "physics": med(r["physics_s"] for r in on),
        "rest": med(r["cpu_s"] - r["physics_s"] for r in on),
        "cpu_off": med(r["cpu_s"] for r in off),
        "trace": med(a["cpu_s"] - b["cpu_s"] for a, b in zip(on, off, strict=True)),
        # The same physics measures how fast the machine ran each time: per physics second, the
        # figures move far less with the neighbours' load than the seconds themselves.
        "rest_per_physics": med((r["cpu_s"] - r["physics_s"]) / r["physics_s"] for r in on),
        "rest_per_physics_off": med((r["cpu_s"] - r["physics_s"]) / r["physics_s"] for r in off),
    }
    print(
        f"{name}: CPU {figures['cpu']:6.2f} s with the trace, {figures['cpu_off']:6.2f} s without; "
        f"physics {figures['physics']:5.2f} s, the rest {figures['rest']:5.2f} s; the trace {figures['trace']:5.2f} s"
    )
    print(
        f"{' ' * len(name)}  the rest per physics second: {figures['rest_per_physics']:.3f} with the trace, "
        f"{figures['rest_per_physics_off']:.3f} without (the trace: "
        f"{figures['rest_per_physics'] - figures['rest_per_physics_off']:.3f})"
    )
    return figures


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs of each kind to take the median of")
    ap.add_argument("--core", type=int, default=None, help="the core to pin to (default: the lowest allowed)")
    ap.add_argument("--baseline", type=Path, default=None, help="another legocli checkout to compare with")
    args = ap.parse_args()
    core = min(os.sched_getaffinity(0)) if args.core is None else args.core
    os.sched_setaffinity(0, {core})
    checkouts = {"this": THIS_CHECKOUT}
    if args.baseline is not None:
        if not (args.baseline / "legocli" / "__init__.py").is_file():
            sys.exit(f"bench_overhead.py: {args.baseline} is not a legocli checkout (no legocli/__init__.py)")
        checkouts = {"baseline": args.baseline.resolve(), **checkouts}
    for checkout in checkouts.values():
        compileall.compile_dir(str(checkout / "legocli"), quiet=1)
    load = os.getloadavg()
    print(f"pinned to core {core}; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    runs: dict[str, dict[bool, list]] = {name: {True: [], False: []} for name in checkouts}
    with tempfile.TemporaryDirectory(prefix="bench-overhead-") as tmp:
        for _ in range(args.repeats):
            for name, checkout in checkouts.items():
                for traced in (True, False):
                    runs[name][traced].append(run_once(checkout, traced, Path(tmp)))
    mission_s = runs["this"][True][0]["mission_s"]
    print(f"legocli run (assignment 3, seed 0): {mission_s:.1f} s simulated; medians of {args.repeats}, CPU time")
    figures = {name: report(name, r[True], r[False]) for name, r in runs.items()}
    if "baseline" in figures:
        base, this = figures["baseline"], figures["this"]
        print(
            f"this / baseline: CPU {this['cpu'] / base['cpu']:.3f}, the rest beyond physics "
            f"{this['rest'] / base['rest']:.3f}, the trace {this['trace'] / base['trace']:.3f}"
        )
        trace = [f["rest_per_physics"] - f["rest_per_physics_off"] for f in (this, base)]
        print(
            f"  per physics second: the rest {this['rest_per_physics'] / base['rest_per_physics']:.3f} with the "
            f"trace, {this['rest_per_physics_off'] / base['rest_per_physics_off']:.3f} without; "
            f"the trace {trace[0] / trace[1]:.3f}"
        )


if __name__ == "__main__":
    main()
