"""The ``legocli sweep`` command: many seeds of one assignment, one table.

Only click is imported at module level; the sweep machinery, rich and the simulator are imported
when the command runs, so ``legocli --help`` stays fast.

Exit codes: 0 when every seed ran (incomplete missions are results, not errors), 1 when a seed
failed or timed out, 2 for bad input, 130 when interrupted with Ctrl-C (what finished is kept).
"""

from __future__ import annotations

import dataclasses
import importlib
import sys
from pathlib import Path

import click

from legocli.cli_config import config_options
from legocli.cli_support import EXIT_DONE, EXIT_INCOMPLETE, EXIT_INTERRUPTED

EXIT_SEED_FAILED = EXIT_INCOMPLETE
"""Exit code when a seed raised or timed out."""
DEFAULT_TIMEOUT_S = 600.0
DEFAULT_EPISODE = "legocli.sweep.episode:run_seed"
MAX_SEED = 2**32 - 1
"""Largest seed (as ``legocli run --seed`` takes it)."""
MAX_JOBS = 256
MAX_TIMEOUT_S = 7 * 24 * 3600.0


def default_out_dir(assignment: int, start_seed: int, seeds: int) -> Path:
    """``outputs/sweep-a<N>-s<S>-k<K>/`` under the current working directory."""
    return Path("outputs") / f"sweep-a{assignment}-s{start_seed}-k{seeds}"


class _FaultProfile(click.ParamType):
    """A name of ``config.FAULT_PROFILES``, looked up when the flag is given (the module imports only click)."""

    name = "PROFILE"

    def convert(self, value, param, ctx):
        from legocli.config import FAULT_PROFILES

        if value not in FAULT_PROFILES:
            self.fail(f"{value!r} is not one of {', '.join(map(repr, FAULT_PROFILES))}.", param, ctx)
        return value


def _config(assignment: int, strategy: str | None, faults: str = "none"):
    from legocli.config import fault_profile
    from legocli.errors import LegoError
    from legocli.mission.runner import make_config

    cfg = make_config(assignment, faults=fault_profile(faults))
    if strategy is None:
        return cfg
    if "strategy" not in {f.name for f in dataclasses.fields(cfg.mission)}:
        raise LegoError("--strategy: this version of legocli has no mission strategies to choose from")
    return cfg.replace(mission=dataclasses.replace(cfg.mission, strategy=strategy))


def _episode_fn(spec: str):
    from legocli.errors import LegoError

    module, _, name = spec.partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as err:
        raise LegoError(f"--episode {spec}: {err}") from err


def _canonical_command(spec, executor: str, address: str | None) -> str:
    """The ``legocli sweep`` command that redoes this sweep, spelled out whatever the user typed.

    The values of ``--config`` files are spelled out as ``--set``, so the command needs no file.
    """
    import shlex

    from legocli.config.overrides import set_text
    from legocli.sweep.spec import grid_text

    parts = ["legocli", "sweep", "--assignment", str(spec.assignment), "--seeds", str(len(spec.seeds))]
    parts += ["--start-seed", str(spec.seeds[0])]
    if spec.map_path is not None:
        parts += ["--map", spec.map_path]
    if spec.strategy is not None:
        parts += ["--strategy", spec.strategy]
    faults = spec.config.get("faults", {}).get("profile", "none")
    if faults != "none":
        parts += ["--faults", faults]
    for key, value in spec.overrides.items():
        parts += ["--set", set_text(key, value)]
    for key, values in spec.grid:
        parts += ["--grid", grid_text(key, values)]
    parts += ["--executor", executor] + (["--address", address] if address else [])
    parts += ["--episode-timeout", f"{spec.timeout_s:g}", "--out", str(spec.out_dir)]
    return shlex.join(parts)


class _Progress:
    """The live progress bar on stderr: done, failed, running, elapsed and ETA."""

    def __init__(self, quiet: bool, label: str) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.progress = Progress(
            TextColumn(f"[bold]{label}[/]"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("[red]{task.fields[failed]} failed[/] · {task.fields[running]} running{task.fields[note]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=Console(stderr=True, quiet=quiet),
        )
        self.task = self.progress.add_task(label, total=None, failed=0, running=0, note="")

    def __enter__(self) -> _Progress:
        self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        self.progress.stop()

    def __call__(self, counts) -> None:
        note = f" · {counts.resumed} resumed" if counts.resumed else ""
        self.progress.update(
            self.task,
            total=counts.total,
            completed=counts.done,
            failed=counts.failed,
            running=counts.running,
            note=note,
        )


@click.command("sweep")
@click.option(
    "--assignment",
    "-a",
    type=click.IntRange(min=1),  # which numbers have a mission: the config says (mission.assignment)
    default=3,
    show_default=True,
    help="Assignment to run (as `legocli run`).",
)
@click.option(
    "--seeds", "-k", "count", type=click.IntRange(1, 1_000_000), default=10, show_default=True, help="Number of seeds."
)
@click.option("--start-seed", "-s", type=click.IntRange(0, MAX_SEED), default=0, show_default=True, help="First seed.")
@click.option(
    "--map",
    "map_path",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="map.txt for every episode: a file, or the name of a shipped map (`legocli list maps`). "
    "Default: the assignment's shipped map, assignment<N>.",
)
@click.option(
    "--strategy",
    metavar="greedy|plan|FILE.py:NAME|MODULE:NAME",
    default=None,
    help="Route strategy of every episode (as `legocli run --strategy`); a user's file is loaded by every "
    "worker, so with dask or ray on other machines it must be at the same path there.",
)
@click.option(
    "--faults",
    type=_FaultProfile(),
    default="none",
    show_default=True,
    help="Fault profile of every episode (see `legocli run --help`).",
)
@config_options
@click.option(
    "--grid",
    "grids",
    multiple=True,
    metavar="KEY=V1,V2,...",
    help="Run every seed with each value of a config key, e.g. base.lyapunov_kp=5,10 or mission.strategy=greedy,plan "
    "(repeatable: the cartesian product of the values; applied after --config and --set). Each setting is a cell, "
    "compared on the same seeds in sweep.md and sweep.png.",
)
@click.option(
    "--jobs", "-j", type=click.IntRange(1, MAX_JOBS), default=None, help="Episodes at once. Default: all cores."
)
@click.option(
    "--executor",
    type=click.Choice(["local", "dask", "ray"]),
    default="local",
    show_default=True,
    help="Local process pool, or a dask / ray cluster (extras legocli[dask], legocli[ray]).",
)
@click.option(
    "--address",
    default=None,
    help="Join this running dask scheduler or ray cluster instead of starting a local one.",
)
@click.option(
    "--episode-timeout",
    "timeout_s",
    type=click.FloatRange(min=0, max=MAX_TIMEOUT_S, min_open=True),
    default=DEFAULT_TIMEOUT_S,
    show_default=True,
    help="Wall-time limit of one episode, seconds; then its worker is killed and the seed is failed.",
)
@click.option(
    "--resume", is_flag=True, help="Skip episodes (cell, seed) whose summary.json in the folder matches this sweep."
)
@click.option(
    "--force", is_flag=True, help="Overwrite a sweep folder that holds a different sweep (assignment, map or config)."
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="Sweep folder (seed-<n>/ per episode, cell-<k>/seed-<n>/ with --grid). "
    "Default: outputs/sweep-a<N>-s<S>-k<K>/.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the aggregates as JSON instead of the tables.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar and no tables (files are still written).")
@click.option("--episode", "episode", default=DEFAULT_EPISODE, hidden=True, help="module:function run per seed.")
def sweep_command(**options) -> None:
    """Run many seeds of an assignment in parallel and aggregate the course's KPIs.

    Seeds S ... S+K-1 each run in a worker process of their own (one PyBullet client each) and
    write the same files as `legocli run` into seed-<n>/. At the end sweep.json, sweep.csv (one
    row per episode), sweep_stats.csv and sweep.md hold the results and the aggregates: success
    rate with its 95 % Wilson interval, each KPI as mean / median / p95, localization error,
    per-class accuracy and the confusion matrix, route length against the oracle, real-time
    factor. With --grid, every setting of the grid (a cell) runs the same seeds into
    cell-<k>/seed-<n>/, sweep.md compares the cells and sweep.png plots the KPIs against the grid.
    An episode that raises or exceeds --episode-timeout is recorded with its error and the
    `legocli run` command that reproduces it. Ctrl-C stops the sweep and keeps what finished;
    --resume goes on from there.
    """
    from legocli.cli_support import run_reporting_errors

    sys.exit(run_reporting_errors(_sweep, "the sweep's files", **options))


def _sweep(
    *,
    assignment: int,
    count: int,
    start_seed: int,
    map_path: Path | None,
    strategy: str | None,
    faults: str,
    config_files: tuple[Path, ...],
    sets: tuple[str, ...],
    grids: tuple[str, ...],
    jobs: int | None,
    executor: str,
    address: str | None,
    timeout_s: float,
    resume: bool,
    force: bool,
    out_dir: Path | None,
    as_json: bool,
    quiet: bool,
    episode: str,
) -> int:
    from rich.console import Console

    from legocli.config.overrides import load_config, parse_grid
    from legocli.errors import LegoError
    from legocli.formats.atomic import dumps_json
    from legocli.formats.mapfile import load_map
    from legocli.formats.sweep_tables import (
        aggregate_table,
        cells_table,
        classes_table,
        seeds_table,
        write_sweep_files,
    )
    from legocli.mission.outdir import RunIdentity, check_previous_sweep, check_writable_folder
    from legocli.mission.runner import default_map
    from legocli.mission.strategies import load_strategy, with_loaded_strategy
    from legocli.resources import find_map, shipped_map_name
    from legocli.sweep.core import SweepSpec, run_sweep, seeds_range, sweep_document
    from legocli.sweep.executors import make_executor
    from legocli.sweep.spec import make_cells

    if start_seed + count - 1 > MAX_SEED:
        raise LegoError(f"--start-seed {start_seed} --seeds {count}: the last seed would exceed {MAX_SEED}")
    import math

    if not math.isfinite(timeout_s):
        raise LegoError(f"--episode-timeout: expected a finite number of seconds, got {timeout_s}")
    cfg, overrides = load_config(_config(assignment, strategy, faults), config_files, sets)
    # The strategy is loaded here once (a bad one is one line, exit 2); every worker loads it again.
    cfg = with_loaded_strategy(cfg, overrides)
    grid = tuple(parse_grid(text) for text in grids)
    cells = make_cells(cfg.to_dict(), grid) if grid else ()  # every cell's config is checked here
    for cell in cells:
        load_strategy(cell.config["mission"]["strategy"], "--grid mission.strategy")
    map_file = find_map(map_path) if map_path is not None else default_map(assignment)
    load_map(map_file)  # a bad map fails here, once, not in every worker
    out_dir = out_dir or default_out_dir(assignment, start_seed, count)
    check_writable_folder(out_dir)
    # What the workers are given and the outputs record: a shipped map's name or the file's absolute
    # path, the same file in every worker whatever its working directory.
    map_label = shipped_map_name(map_file) or str(map_file.resolve())
    map_abs = map_label if map_path is not None else None
    grid_record = {key: list(values) for key, values in grid}
    check_previous_sweep(out_dir, RunIdentity(assignment, None, map_label, cfg.to_dict()), force, grid=grid_record)
    fn = _episode_fn(episode)
    pool = make_executor(executor, jobs, address)
    spec = SweepSpec(
        assignment=assignment,
        seeds=tuple(seeds_range(start_seed, count)),
        config=cfg.to_dict(),
        out_dir=out_dir,
        map_label=map_label,
        map_path=map_abs,
        strategy=cfg.mission.strategy if strategy is not None else None,
        timeout_s=timeout_s,
        resume=resume,
        overrides=overrides,
        grid=grid,
        cells=cells,
    )
    with _Progress(quiet or as_json, f"sweep a{assignment}") as progress:
        result = run_sweep(spec, pool, fn, progress)
    doc = sweep_document(spec, result, pool.describe(), _canonical_command(spec, executor, address))
    write_sweep_files(spec.out_dir, doc)
    if grid:
        from legocli.sweep.plot import write_sweep_plot

        write_sweep_plot(spec.out_dir / "sweep.png", doc)
    # Piped or redirected, rich would wrap at 80 columns; the confusion matrix needs more.
    out = Console(quiet=quiet, width=None if sys.stdout.isatty() else 160)
    if as_json:
        click.echo(dumps_json(doc["aggregate"]), nl=False)
    else:
        out.print(seeds_table(doc))
        out.print(aggregate_table(doc))
        out.print(classes_table(doc))
        if grid:
            out.print(cells_table(doc))
        files = "sweep.json, sweep.csv, sweep_stats.csv, sweep.md" + (", sweep.png" if grid else "")
        out.print(f"outputs in [bold]{spec.out_dir}[/] ({files})")
    if result.interrupted:
        click.echo(f"legocli: interrupted; {len(result.not_run)} episodes not run (use --resume)", err=True)
        return EXIT_INTERRUPTED
    failed = sum(r["status"] in ("failed", "timeout") for r in result.rows)
    return EXIT_SEED_FAILED if failed else EXIT_DONE
