"""The click options that legocli's commands share: assignment, seed, map, world, faults, classifier.

Plain click objects (the commands in :mod:`legocli.cli` and beside their packages use them); only
click and the config's fault profile names are imported, so ``legocli --help`` stays fast.
"""

from __future__ import annotations

from pathlib import Path

import click

from legocli.config import FAULT_PROFILES

ASSIGNMENT_HELP = (
    "Which assignment of the course to run: 1 find, localize and classify one brick per area; "
    "2 also pick each brick and drop it into the basket of its class; 3 route on the map graph, "
    "0-3 bricks per area in any pose, explore areas on the way to the baskets."
)
ASSIGNMENT = click.option(
    "--assignment",
    "-a",
    type=click.IntRange(min=1),  # which numbers have a mission: the config says (mission.assignment)
    default=3,
    show_default=True,
    help=ASSIGNMENT_HELP,
)
SEED = click.option(
    "--seed",
    "-s",
    type=click.IntRange(0, 2**32 - 1),
    default=0,
    show_default=True,
    help="Seed of the random world and of every noise source of the run.",
)
FAULTS = click.option(
    "--faults",
    type=click.Choice(list(FAULT_PROFILES)),
    default="none",
    show_default=True,
    help="Fault profile: wheel slip, pose-sensor bias and noise, camera noise, blur and lighting, and at random "
    "times grasps that slip, bricks nudged anywhere, early releases near a basket and camera outages (profiles "
    "are described in legocli/config/faults.py). Faults are seeded and recorded in the outputs.",
)
CLASSIFIER = click.option(
    "--classifier",
    type=click.Choice(["geometry", "cnn", "fused"]),
    default=None,
    show_default=True,
    help="Brick classifier: geometry measured in the depth image, the CNN trained on the simulator's "
    "camera crops, or both fused (with a second look from another viewpoint when they disagree). "
    "Default: the config's (vision.classifier).",
)
WEIGHTS = click.option(
    "--weights",
    "cnn_weights",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="CNN weights file (default: the weights shipped with legocli; see `legocli train-classifier`).",
)
MAP = click.option(
    "--map",
    "map_path",
    type=click.Path(path_type=Path),
    default=None,
    help="map.txt with start, 4 areas, 11 baskets and the route graph (report §2.0.3): a file, or the name "
    "of a shipped map (`legocli list maps`). Default: the assignment's shipped map, assignment<N>.",
)
RUN_ASSIGNMENT = click.option(
    "--assignment",
    "-a",
    type=click.IntRange(min=1),  # which numbers have a mission: the config says (mission.assignment)
    default=None,
    help=ASSIGNMENT_HELP + " Default: the world's with --world, else 3.",
)
"""``legocli run``'s --assignment: a world file says its own."""
WORLD = click.option(
    "--world",
    "world_path",
    type=click.Path(path_type=Path),
    default=None,
    help="Run on this world instead of generating one from --seed: a world file (see `legocli world`) or the "
    "name of a shipped one (`legocli list worlds`, e.g. original-assignment3).",
)
