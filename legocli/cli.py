"""Command-line interface: parse flags, build the config, call the mission, print.

Heavy libraries (pybullet, pinocchio, OpenCV, torch) are imported inside the commands, so
``legocli --help`` answers at once. Every :class:`~legocli.errors.LegoError` becomes one line on
stderr and exit code 2; a mission that ran but did not succeed (``success`` false in summary.json:
a brick not found, misclassified, out of the 10 mm, or not delivered) exits with 1.
"""

from __future__ import annotations

import sys
from contextlib import nullcontext
from pathlib import Path

import click

from legocli import __version__
from legocli.cli_config import config_options, strategy_option
from legocli.cli_options import ASSIGNMENT, CLASSIFIER, FAULTS, MAP, RUN_ASSIGNMENT, SEED, WEIGHTS, WORLD
from legocli.cli_support import EXIT_DONE, EXIT_INCOMPLETE, error_line, fail
from legocli.errors import LegoError

DEFAULT_ASSIGNMENT = 3
"""The assignment of `legocli run` without --assignment nor --world."""


class _Group(click.Group):
    """The command group; a usage error (bad flag, value out of range) is one line, like every other error."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        try:
            code = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click.ClickException as err:
            if type(err).__name__ == "NoArgsIsHelpError":  # `legocli` alone: the help, as click prints it
                err.show()
                sys.exit(err.exit_code)
            where = f"{err.ctx.command_path}: " if getattr(err, "ctx", None) is not None else ""
            message = " ".join(err.format_message().split())
            click.echo(error_line(f"{where}{message} (see --help)"), err=True)
            sys.exit(err.exit_code)
        except click.Abort:
            click.echo("legocli: aborted", err=True)
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="legocli")
def cli() -> None:
    """legocli: a headless batch simulator of a mobile manipulator that tidies up LEGO bricks.

    A MiR100-like base with a UR5 arm and two depth cameras drives through a known map, visits four
    areas, finds, localizes and classifies the bricks in them (PyBullet physics, Pinocchio
    kinematics, OpenCV perception). Start with `legocli run`.
    """


@cli.command()
@RUN_ASSIGNMENT
@SEED
@MAP
@WORLD
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="Output folder. Default: outputs/<assignment>-<seed>/ in the current folder "
    "(outputs/<world>-<seed>/ with --world).",
)
@strategy_option()
@FAULTS
@CLASSIFIER
@WEIGHTS
@config_options
@click.option(
    "--force",
    is_flag=True,
    help="Overwrite an output folder that holds a different run (another seed, assignment, map or config).",
)
@click.option(
    "--live",
    is_flag=True,
    help="Serve the run over the Foxglove WebSocket protocol on 127.0.0.1 while it runs (Foxglove: Open "
    "connection, ws://127.0.0.1:PORT), with the trace's topics. Needs the foxglove-sdk package "
    "(pip install 'legocli[live]').",
)
@click.option(
    "--port",
    type=click.IntRange(1, 65535),
    default=None,
    help="TCP port of --live  [default: 8765]",
)
@click.option(
    "--gui",
    is_flag=True,
    help="Show the run in PyBullet's window, its camera following the robot; "
    "the space bar pauses and resumes. Needs a display.",
)
@click.option(
    "--speed",
    type=click.FloatRange(0.0, 1000.0),
    default=None,
    help="Pace of a --live or --gui run: simulated seconds per second of wall-clock time; 0 runs as fast "
    "as it can  [default: 1]",
)
@click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
def run(
    assignment: int | None,
    seed: int,
    map_path: Path | None,
    world_path: Path | None,
    out_dir: Path | None,
    strategy: str,
    faults: str,
    classifier: str,
    cnn_weights: Path | None,
    config_files: tuple[Path, ...],
    sets: tuple[str, ...],
    force: bool,
    live: bool,
    port: int | None,
    gui: bool,
    speed: float | None,
    quiet: bool,
) -> None:
    """Run one episode of the mission and write its outputs.

    Writes OUTPUT.txt (one line per brick, the course's format), world.json (the world as
    simulated, ground truth) and summary.json (times, per-brick errors, stop-pose errors, KPIs) to
    the output folder, then prints the KPI table. Exit code 0 when the mission succeeded
    (summary.json's success: every brick found and classified, within 10 mm in assignment 1, in
    its right basket in 2 and 3), 1 when it ran but did not succeed, 2 for bad input.

    --live and --gui watch the run as it happens (paced by --speed); the outputs are the same as
    without them.
    """
    from rich.console import Console

    from legocli.config import fault_profile
    from legocli.config.overrides import load_config
    from legocli.errors import OutputError
    from legocli.mission.outdir import check_writable_folder
    from legocli.mission.outputs import command_line, process_started_s
    from legocli.mission.runner import load_inputs, make_config, prepare_out_dir, run_episode
    from legocli.mission.strategies import with_loaded_strategy
    from legocli.mission.watch import open_watch

    watch = None
    try:
        if world_path is not None:
            world_path, world_assignment = _shipped_or_file_world(world_path)
            assignment = assignment or world_assignment
        assignment = assignment or DEFAULT_ASSIGNMENT
        base = make_config(
            assignment, strategy, fault_profile(faults), classifier, str(cnn_weights) if cnn_weights else None
        )
        cfg, overrides = load_config(base, config_files, sets)
        cfg = with_loaded_strategy(cfg, overrides)
        run_name = f"{cfg.mission.assignment}-{seed}" if world_path is None else f"{world_path.stem}-{seed}"
        out = out_dir or (Path("outputs") / run_name)
        check_writable_folder(out)  # before the world is generated: a bad folder fails at once
        console = Console(stderr=True, quiet=quiet)
        watch = open_watch(live, port, gui, speed)  # a busy port or no display fails at once too
        if watch is not None and watch.live is not None:
            console.print(f"live: {watch.live.url} (Foxglove: Open connection → Foxglove WebSocket)")
        inputs = load_inputs(cfg, seed, map_path, world_path)
        prepare_out_dir(cfg, inputs, out, force)
        # Quiet, no spinner: its refresh thread would wake 12 times a second to draw nothing.
        spinner = console.status(f"assignment {assignment}, seed {seed}: simulating…") if not quiet else nullcontext()
        with spinner:
            try:
                watching = {} if watch is None else {"watch": watch}  # a plain run calls it as it always has
                summary = run_episode(
                    cfg, inputs, out, command_line(), overrides, started_s=process_started_s(), **watching
                )
            except OSError as err:
                raise OutputError(f"--out {out}: cannot write the outputs ({err.strerror or err})") from None
    except LegoError as err:
        fail(err)
    finally:
        if watch is not None:
            watch.close()
    if not quiet:
        from legocli.formats.tables import bricks_table, kpi_table

        out_console = Console()
        out_console.print(bricks_table(summary))
        out_console.print(kpi_table(summary))
        out_console.print(f"outputs in [bold]{out}[/]")
    from legocli.sweep.aggregate import episode_success  # summary.json's success, as a sweep counts it

    sys.exit(EXIT_DONE if episode_success(summary) else EXIT_INCOMPLETE)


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
@config_options
def world(
    assignment: int,
    seed: int,
    map_path: Path | None,
    out_file: Path,
    config_files: tuple[Path, ...],
    sets: tuple[str, ...],
) -> None:
    """Generate the randomised world of a seed, settle it with physics, and write it to a file.

    `legocli run --seed S` builds exactly this world when no --world is given.
    """
    from legocli.config.overrides import load_config
    from legocli.errors import OutputError
    from legocli.formats.world import save_world
    from legocli.mission.outdir import check_writable_folder
    from legocli.mission.runner import load_inputs, make_config

    try:
        cfg, _ = load_config(make_config(assignment), config_files, sets)
        if out_file.name in ("", ".", ".."):
            raise OutputError(f"--output {str(out_file)!r}: expected the name of a file to write")
        check_writable_folder(out_file.parent, f"--output {out_file}: its folder")
        spec = load_inputs(cfg, seed, map_path, None).world
        try:
            out_file.parent.mkdir(parents=True, exist_ok=True)
            save_world(out_file, spec)
        except OSError as err:
            raise OutputError(f"--output {out_file}: cannot write the file ({err.strerror or err})") from None
    except LegoError as err:
        fail(err)
    click.echo(f"wrote {out_file} ({len(spec.bricks)} bricks)")


@cli.group("config")
def config_group() -> None:
    """The configuration: every key, its value, unit and meaning, as TOML.

    A command's config starts from its flags (--assignment, --strategy, --faults, --classifier,
    --weights), then every --config FILE.toml in order, then every --set KEY=VALUE in order; a later
    value of a key wins. What `config show` prints, --config reads back unchanged.
    """


@config_group.command("show")
@ASSIGNMENT
@strategy_option("As run.")
@FAULTS
@CLASSIFIER
@WEIGHTS
@config_options
@click.option("--defaults", is_flag=True, help="Show the built-in defaults (no flags, files or --set).")
@click.option("--explain", is_flag=True, help="Add each key's unit, meaning and allowed values as a comment.")
def config_show(
    assignment: int,
    strategy: str,
    faults: str,
    classifier: str | None,
    cnn_weights: Path | None,
    config_files: tuple[Path, ...],
    sets: tuple[str, ...],
    defaults: bool,
    explain: bool,
) -> None:
    """Print the effective config of these flags, --config files and --set values as TOML.

    `legocli config show --set base.lyapunov_kp=5 > my.toml`, then `legocli run --config my.toml`.
    """
    from legocli.config import Config, fault_profile
    from legocli.config.overrides import load_config
    from legocli.config.toml import dump_toml
    from legocli.mission.runner import make_config

    try:
        if defaults and (config_files or sets):
            raise LegoError("config show --defaults: leave out --config and --set (they change the defaults)")
        if defaults:
            cfg = Config()
        else:
            weights = str(cnn_weights) if cnn_weights else None
            base = make_config(assignment, strategy, fault_profile(faults), classifier, weights)
            cfg, _ = load_config(base, config_files, sets)
    except LegoError as err:
        fail(err)
    what = "built-in defaults" if defaults else "effective config"
    header = f"legocli {__version__}: {what}; `legocli config show --explain` says what each key is"
    click.echo(dump_toml(cfg, explain, header=header), nl=False)


@cli.command()
@click.option(
    "--output",
    "-o",
    "out_file",
    type=click.Path(path_type=Path, dir_okay=False),
    required=True,
    help="Layout file to write (JSON), e.g. legocli-layout.json.",
)
def layout(out_file: Path) -> None:
    """Write a Foxglove layout for legocli's traces and live runs.

    A 3D panel following the robot with the map and bricks, both camera images, the event log, and
    plots of the base's pose error and the arm's joints. In Foxglove: Layouts -> Import from file,
    then open a trace.mcap, or Open connection -> ws://127.0.0.1:8765 for `legocli run --live`.
    """
    from legocli.errors import OutputError
    from legocli.formats.atomic import write_json_atomic
    from legocli.mission.outdir import check_writable_folder
    from legocli.trace.layout import layout as foxglove_layout

    try:
        if out_file.name in ("", ".", ".."):
            raise OutputError(f"--output {str(out_file)!r}: expected the name of a file to write")
        check_writable_folder(out_file.parent, f"--output {out_file}: its folder")
        try:
            out_file.parent.mkdir(parents=True, exist_ok=True)
            write_json_atomic(out_file, foxglove_layout())
        except OSError as err:
            raise OutputError(f"--output {out_file}: cannot write the file ({err.strerror or err})") from None
    except LegoError as err:
        fail(err)
    click.echo(f"wrote {out_file} (Foxglove: Layouts -> Import from file)")


def _shipped_or_file_world(value: Path) -> tuple[Path, int]:
    """The world file of ``--world`` (a path or a shipped world's name) and its assignment.

    Raises:
        WorldFormatError: not a file nor a shipped name, or not a valid world file.
    """
    from legocli.formats.world import load_world
    from legocli.resources import find_world

    path = find_world(value)
    return path, load_world(path).assignment


@cli.command("list")
@click.argument("what", type=click.Choice(["maps", "worlds"]))
def list_command(what: str) -> None:
    """List the maps or worlds shipped with legocli, by the name --map and --world take.

    Each line: the name, then for a map its file (copy it to make your own), for a world its
    assignment, brick count and what it is.
    """
    from legocli.resources import shipped_maps, shipped_worlds

    if what == "maps":
        for name, path in shipped_maps().items():
            click.echo(f"{name:24} {path}")
        return
    from legocli.formats.world import load_world

    for name, path in shipped_worlds().items():
        world = load_world(path)
        about = f"assignment {world.assignment}, {len(world.bricks)} bricks"
        note = f": {world.note.split('. ', 1)[0].rstrip('.')}" if world.note else ""  # its first sentence
        click.echo(f"{name:24} {about}{note}")


def main() -> None:
    """Console-script entry point."""
    cli(prog_name="legocli")


from legocli.sweep.command import sweep_command  # noqa: E402 - imports only click; the sweep loads lazily

cli.add_command(sweep_command, "sweep")

from legocli.trace.command import replay_command  # noqa: E402 - imports only click; the trace loads lazily

cli.add_command(replay_command, "replay")

from legocli.learning.command import evaluate_classifier_command, train_classifier_command  # noqa: E402 - click only

cli.add_command(train_classifier_command, "train-classifier")
cli.add_command(evaluate_classifier_command, "evaluate-classifier")
