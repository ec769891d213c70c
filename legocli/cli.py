"""Command-line interface: parse flags, build the config, call the mission, print.

Heavy libraries (pybullet, pinocchio, OpenCV, torch) are imported inside the commands, so
``legocli --help`` answers at once. Every :class:`~legocli.errors.LegoError` becomes one line on
stderr and exit code 2; a mission that ran but did not finish its work exits with 1.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from legocli import __version__
from legocli.errors import LegoError

EXIT_DONE = 0
EXIT_INCOMPLETE = 1
EXIT_BAD_INPUT = 2


def _fail(err: LegoError) -> None:
    click.echo(f"legocli: error: {err}", err=True)
    sys.exit(EXIT_BAD_INPUT)


ASSIGNMENT = click.option(
    "--assignment",
    "-a",
    type=click.IntRange(1, 3),
    default=3,
    show_default=True,
    help="Which assignment of the course to run: 1 find, localize and classify one brick per area; "
    "2 also pick each brick and drop it into the basket of its class; 3 route on the map graph, "
    "0-3 bricks per area in any pose, explore areas on the way to the baskets.",
)
SEED = click.option(
    "--seed",
    "-s",
    type=click.IntRange(0, 2**32 - 1),
    default=0,
    show_default=True,
    help="Seed of the random world and of every noise source of the run.",
)
MAP = click.option(
    "--map",
    "map_path",
    type=click.Path(path_type=Path),
    default=None,
    help="map.txt with start, 4 areas, 11 baskets and the route graph (report §2.0.3). "
    "Default: maps/assignment<N>.txt.",
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="legocli")
def cli() -> None:
    """legocli: a headless batch simulator of a mobile manipulator that tidies up LEGO bricks.

    A MiR100-like base with a UR5 arm and two depth cameras drives through a known map, visits four
    areas, finds, localizes and classifies the bricks in them (PyBullet physics, Pinocchio
    kinematics, OpenCV perception). Start with `legocli run`.
    """


@cli.command()
@ASSIGNMENT
@SEED
@MAP
@click.option(
    "--world",
    "world_path",
    type=click.Path(path_type=Path),
    default=None,
    help="Run on this world file instead of generating one from --seed (see `legocli world`).",
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="Output folder. Default: outputs/<assignment>-<seed>/.",
)
@click.option(
    "--strategy",
    type=click.Choice(["greedy", "plan"]),
    default="greedy",
    show_default=True,
    help="Assignment 3 route strategy: greedy is the report's Algorithm 1; plan searches the best order "
    "of pick-ups and deliveries once the areas are known.",
)
@click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
def run(
    assignment: int,
    seed: int,
    map_path: Path | None,
    world_path: Path | None,
    out_dir: Path | None,
    strategy: str,
    quiet: bool,
) -> None:
    """Run one episode of the mission and write its outputs.

    Writes OUTPUT.txt (one line per brick, the course's format), world.json (the world as
    simulated, ground truth) and summary.json (times, per-brick errors, stop-pose errors, KPIs) to
    the output folder, then prints the KPI table. Exit code 0 when every area was visited and
    every brick reported, 1 when the mission ran but did not finish its work, 2 for bad input.
    """
    from rich.console import Console

    from legocli.config import REPO_ROOT
    from legocli.mission.outputs import command_line
    from legocli.mission.runner import load_inputs, make_config, run_episode

    try:
        cfg = make_config(assignment, strategy)
        inputs = load_inputs(cfg, seed, map_path, world_path)
        out = out_dir or (REPO_ROOT / "outputs" / f"{assignment}-{seed}")
        console = Console(stderr=True, quiet=quiet)
        with console.status(f"assignment {assignment}, seed {seed}: simulating…"):
            summary = run_episode(cfg, inputs, out, command_line())
    except LegoError as err:
        _fail(err)
    if not quiet:
        from legocli.formats.tables import bricks_table, kpi_table

        out_console = Console()
        out_console.print(bricks_table(summary))
        out_console.print(kpi_table(summary))
        out_console.print(f"outputs in [bold]{out}[/]")
    sys.exit(EXIT_DONE if summary["completed"] else EXIT_INCOMPLETE)


@cli.command()
@ASSIGNMENT
@SEED
@MAP
@click.option(
    "--output",
    "-o",
    "out_file",
    type=click.Path(path_type=Path, dir_okay=False),
    required=True,
    help="World file to write (JSON).",
)
def world(assignment: int, seed: int, map_path: Path | None, out_file: Path) -> None:
    """Generate the randomised world of a seed, settle it with physics, and write it to a file.

    `legocli run --seed S` builds exactly this world when no --world is given.
    """
    from legocli.formats.world import save_world
    from legocli.mission.runner import load_inputs, make_config

    try:
        spec = load_inputs(make_config(assignment), seed, map_path, None).world
        save_world(out_file, spec)
    except LegoError as err:
        _fail(err)
    click.echo(f"wrote {out_file} ({len(spec.bricks)} bricks)")


def main() -> None:
    """Console-script entry point."""
    cli(prog_name="legocli")


from legocli.sweep.command import sweep_command  # noqa: E402 - imports only click; the sweep loads lazily

cli.add_command(sweep_command, "sweep")

from legocli.trace.command import replay_command  # noqa: E402 - imports only click; the trace loads lazily

cli.add_command(replay_command, "replay")
