"""CPU cost of the camera renders and of perception in the default run's looks (issue 17).

Usage: ``python benchmarks/bench_perception.py [--repeats 5] [--seed 0] [--assignment 3]``
(pin it to one core, e.g. ``taskset -c 1``, and compare two trees by running it with each on
``PYTHONPATH`` one after the other: it only calls names that both have).

Runs one ``legocli run`` (defaults: assignment 3, seed 0, trace on) in this process, with the
mission's camera renders and perception calls wrapped:

* every render (``sim.scene.render``, which ``Scene.render_camera`` calls) is repeated
  ``--repeats`` times where the mission calls it (the scene is the mission's at that moment;
  rendering changes nothing in it);
* every perception call (``perceive`` and ``locate`` of the looks, the drop check, the landmark
  relocalization) has its inputs kept, and is timed ``--repeats`` times after the run.

Prints, per kind, the number of calls and the sum over calls of each call's median CPU time
(``time.process_time``): the CPU the run spends on it. The run's own outputs go to a temporary
folder.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections import defaultdict
from functools import partial

import legocli.mission.look as look
import legocli.mission.relocalize as relocalize
import legocli.mission.search as search
import legocli.sim.scene as scene

RENDERS: dict[str, list[float]] = defaultdict(list)
"""Camera name -> median CPU seconds of each of its renders."""
CALLS: dict[str, list[tuple]] = defaultdict(list)
"""Perception function name -> the (function, args, kwargs) of each call."""
WRAPPED_RENDER = (scene, "render")
"""Where the mission's renders are looked up (module, name)."""
WRAPPED_CALLS = (
    (look, "perceive"),
    (look, "locate"),
    (search, "check_drop"),
    (relocalize, "relocalize_from_boxes"),
)
"""Where the mission looks up the perception calls that are kept and timed (module, name)."""


def _median_cpu_s(fn, repeats: int) -> tuple[float, object]:
    """Median CPU seconds of ``repeats`` calls of ``fn``, and its last result."""
    times, result = [], None
    for _ in range(repeats):
        t0 = time.process_time()
        result = fn()
        times.append(time.process_time() - t0)
    return statistics.median(times), result


def _wrap_render(render, repeats: int):
    def timed_render(client, T_world_camera, camera, *args, **kwargs):
        t, result = _median_cpu_s(lambda: render(client, T_world_camera, camera, *args, **kwargs), repeats)
        RENDERS[camera.name].append(t)
        return result

    return timed_render


def _wrap_call(name: str, fn):
    def kept(*args, **kwargs):
        CALLS[name].append((fn, args, kwargs))
        return fn(*args, **kwargs)

    return kept


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--assignment", type=int, default=3)
    args = parser.parse_args()

    module, name = WRAPPED_RENDER
    setattr(module, name, _wrap_render(getattr(module, name), args.repeats))
    for module, name in WRAPPED_CALLS:
        setattr(module, name, _wrap_call(name, getattr(module, name)))

    from legocli.cli import cli

    with tempfile.TemporaryDirectory() as out:
        argv = ["run", "--out", out, "--force", "--quiet", "--seed", str(args.seed)]
        argv += ["--assignment", str(args.assignment)]
        try:
            cli(argv, standalone_mode=False)
        except SystemExit:
            pass

    total = 0.0
    print(f"seed {args.seed}, assignment {args.assignment}: median of {args.repeats} per call, CPU seconds")
    for name, times in sorted(RENDERS.items()):
        total += sum(times)
        each_ms = statistics.median(times) * 1e3
        print(f"  render {name:<24} {len(times):4d} calls  {sum(times):7.3f} s  ({each_ms:.1f} ms each)")
    perception = 0.0
    for name, calls in CALLS.items():
        times = [_median_cpu_s(partial(fn, *a, **kw), args.repeats)[0] for fn, a, kw in calls]
        perception += sum(times)
        print(f"  {name:<31} {len(calls):4d} calls  {sum(times):7.3f} s")
    print(f"  renders total {total:.3f} s, perception total {perception:.3f} s")


if __name__ == "__main__":
    main()
