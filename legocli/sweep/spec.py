"""What a sweep runs: the cells of its parameter grid times its seeds.

A sweep without ``--grid`` has one cell, the sweep's config, whose episodes go to ``seed-<n>/``.
With ``--grid KEY=V1,V2 [--grid KEY2=...]`` every combination of the values is a cell (the first
key varies slowest), each with its own config, and every cell runs the same seeds, so cells are
compared on the same worlds; cell ``k``'s episodes go to ``cell-<k>/seed-<n>/``. A cell's values
are checked by the config layer when the cells are made, so a bad one fails before anything runs.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from legocli.config import config_from_dict
from legocli.config.overrides import Override, apply, set_text
from legocli.errors import ConfigError
from legocli.sweep.job import SeedJob, run_command


class Task(NamedTuple):
    """One episode of a sweep: a cell (its index) and a seed."""

    cell: int
    seed: int


@dataclass(frozen=True)
class SweepCell:
    """One setting of the grid.

    Attributes:
        index: its number, 0 ... (cells - 1).
        overrides: the grid's ``{key: value}`` of this cell ({} without a grid).
        config: ``Config.to_dict()`` of its episodes.
        folder: its folder in the sweep's folder (``cell-<index>``; "" without a grid).
    """

    index: int
    overrides: dict[str, Any]
    config: dict
    folder: str = ""

    def record(self) -> dict | None:
        """What an episode of the cell records as its ``cell`` (None without a grid)."""
        return {"index": self.index, "overrides": dict(self.overrides)} if self.folder else None


def grid_text(key: str, values: Sequence[Any]) -> str:
    """``KEY=V1,V2`` as ``--grid`` reads it back."""
    return f"{key}=" + ",".join(set_text(key, v).partition("=")[2] for v in values)


def make_cells(config: dict, grid: Sequence[tuple[str, Sequence[Any]]]) -> tuple[SweepCell, ...]:
    """The cells of a grid over ``config`` (``Config.to_dict()``): the cartesian product of the values.

    Raises:
        ConfigError: a key given twice, or a cell whose config the config layer refuses.
    """
    if not grid:
        return (SweepCell(0, {}, config),)
    keys = [key for key, _ in grid]
    if len(set(keys)) != len(keys):
        twice = next(k for k in keys if keys.count(k) > 1)
        raise ConfigError(f"--grid {twice}: given twice; list all its values in one --grid")
    base = config_from_dict(config)
    cells = []
    for index, combo in enumerate(itertools.product(*(values for _, values in grid))):
        overrides = dict(zip(keys, combo, strict=True))
        sources = [Override(k, v, f"--grid {grid_text(k, vs)}") for (k, vs), v in zip(grid, combo, strict=True)]
        cells.append(SweepCell(index, overrides, apply(base, sources).to_dict(), f"cell-{index}"))
    return tuple(cells)


@dataclass(frozen=True)
class SweepSpec:
    """What to sweep.

    Attributes:
        assignment: the assignment number.
        seeds: the seeds every cell runs, in order.
        config: ``Config.to_dict()`` of the sweep before its grid (flags, --config, --set).
        out_dir: the sweep's folder.
        map_label: the map as the summaries name it (``summary["map"]``).
        map_path: ``--map`` as the workers get it (a shipped map's name or the file's absolute path), None
            for the assignment's default map.
        strategy: the ``--strategy`` given, for the reproducing command (None: default).
        timeout_s: wall-time limit of one episode, seconds; None for no limit.
        resume: read back matching finished episodes instead of running them.
        overrides: ``{key: value}`` the --config files and --set gave (every cell has them).
        grid: the grid, ``((key, values), ...)`` in the order given; () for none.
        cells: the cells (:func:`make_cells`); () for the one cell of ``config``.
    """

    assignment: int
    seeds: tuple[int, ...]
    config: dict
    out_dir: Path
    map_label: str
    map_path: str | None = None
    strategy: str | None = None
    timeout_s: float | None = 600.0
    resume: bool = False
    overrides: dict[str, Any] = field(default_factory=dict)
    grid: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    cells: tuple[SweepCell, ...] = ()

    def all_cells(self) -> tuple[SweepCell, ...]:
        """The cells, the implicit one included."""
        return self.cells or (SweepCell(0, {}, self.config),)

    def tasks(self) -> list[Task]:
        """Every episode, seed by seed (each seed in every cell before the next seed)."""
        return [Task(c.index, s) for s in self.seeds for c in self.all_cells()]

    def cell(self, index: int) -> SweepCell:
        """The cell of an index."""
        return self.all_cells()[index]

    def folder(self, task: Task) -> Path:
        """The folder of one episode's outputs: ``[cell-<k>/]seed-<n>``."""
        cell = self.cell(task.cell)
        return (self.out_dir / cell.folder if cell.folder else self.out_dir) / f"seed-{task.seed}"

    def relative_folder(self, task: Task) -> str:
        """:meth:`folder` relative to the sweep's folder."""
        return self.folder(task).relative_to(self.out_dir).as_posix()

    def episode_overrides(self, task: Task) -> dict[str, Any]:
        """What an episode of ``task`` records as its ``overrides``: the sweep's, then its cell's."""
        return {**self.overrides, **self.cell(task.cell).overrides}

    def command(self, task: Task) -> str:
        """The ``legocli run`` command that reproduces one episode."""
        faults = self.config.get("faults", {}).get("profile", "none")
        sets = [set_text(k, v) for k, v in self.episode_overrides(task).items()]
        return run_command(
            self.assignment,
            task.seed,
            self.folder(task),
            self.map_path,
            self.strategy,
            None if faults == "none" else faults,
            sets,
        )

    def job(self, task: Task, ship_files: bool) -> SeedJob:
        """The job of one episode; with ``ship_files`` the worker sends its files back."""
        cell = self.cell(task.cell)
        return SeedJob(
            seed=task.seed,
            assignment=self.assignment,
            config=cell.config,
            map_path=self.map_path,
            map_label=self.map_label,
            out_dir=None if ship_files else str(self.folder(task)),
            command=self.command(task),
            overrides=self.episode_overrides(task),
            cell=cell.record(),
        )


def seeds_range(start_seed: int, count: int) -> Sequence[int]:
    """Seeds ``start_seed`` ... ``start_seed + count - 1``."""
    return tuple(range(start_seed, start_seed + count))
