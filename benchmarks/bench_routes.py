"""Route length of the strategies against the oracle, on the graph alone, over many worlds per map.

Usage: python benchmarks/bench_routes.py [--seeds 1000] [--maps maps/assignment3.txt ...]

Each seed's world is drawn by the assignment 3 sampler (0-3 bricks per area, uniform classes; no
physics, which only settles the bricks where they are), and each strategy is run on the map graph
with perfect perception and grasping (:mod:`legocli.planning.dry_run`). Over the 30 seeds of
``bench_assignment3.py`` this gives the same route lengths as the simulated episodes when every
brick is delivered; here it runs in seconds, so the averages can be taken over many more worlds.

Printed per map: the mean of route / oracle for ``greedy`` and ``plan`` (with its standard error),
the ratio of their total lengths to the oracle's, and the least any strategy can achieve that has
to look at every area to know it is empty (:func:`legocli.planning.strategy.explore_all_bound_cost`,
the best route knowing the bricks but visiting every area): what no online strategy can beat.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from legocli.config import Config
from legocli.formats.mapfile import load_map
from legocli.mission.sampling import sample_assignment3
from legocli.mission.seeds import WORLD_STREAM, child_rng
from legocli.planning.dry_run import dry_run
from legocli.planning.strategy import explore_all_bound_cost, oracle_route_cost

MAPS = ("maps/assignment3.txt", "maps/custom_ring.txt", "maps/custom_corridor.txt", "maps/custom_cluster.txt")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=1000, help="worlds per map (seeds 0..N-1)")
    ap.add_argument("--maps", nargs="+", default=list(MAPS))
    args = ap.parse_args()
    radius = Config().world.area_radius_m
    print(f"{'map':28s} {'greedy':>14s} {'plan':>14s} {'bound':>14s} {'plan total':>11s} {'30 seeds':>9s}")
    for path in args.maps:
        spec = load_map(path)
        graph = spec.graph()
        ratios: dict[str, list[float]] = {"greedy": [], "plan": [], "bound": []}
        totals = {"plan": 0, "oracle": 0}
        for seed in range(args.seeds):
            bricks: dict[int, list[int]] = {}
            for b in sample_assignment3(spec, radius, child_rng(seed, WORLD_STREAM)):
                bricks.setdefault(b.area, []).append(b.brick_class)
            oracle = oracle_route_cost(graph, bricks)
            if oracle == 0:
                continue  # an empty world: nothing to compare
            for name in ("greedy", "plan"):
                ratios[name].append(dry_run(name, graph, bricks).route_cost / oracle)
            ratios["bound"].append(explore_all_bound_cost(graph, bricks) / oracle)
            totals["plan"] += round(ratios["plan"][-1] * oracle)
            totals["oracle"] += oracle
        cells = [f"{statistics.mean(v):.3f}±{statistics.stdev(v) / len(v) ** 0.5:.3f}" for v in ratios.values()]
        first30 = statistics.mean(ratios["plan"][:30])
        print(
            f"{Path(path).name:28s} {cells[0]:>14s} {cells[1]:>14s} {cells[2]:>14s} "
            f"{totals['plan'] / totals['oracle']:>11.3f} {first30:>9.3f}"
        )
    print("mean of route / oracle over the worlds (± standard error); 'plan total': sum of plan routes / sum of")
    print("oracle routes; '30 seeds': plan's mean over the first 30 worlds (bench_assignment3's seeds); target <= 1.15")


if __name__ == "__main__":
    main()
