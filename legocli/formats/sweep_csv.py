"""A sweep's tables for programs: sweep.csv (one row per episode) and sweep_stats.csv (statistics).

Both are tidy: every row of sweep.csv is one episode, with its cell and the cell's grid values
when the sweep has a grid (so ``pandas.read_csv`` gets one type per column); the statistics of the
numeric columns (per cell, and for all episodes with an empty cell) are rows of sweep_stats.csv.
"""

from __future__ import annotations

import csv
import io

CSV_FIELDS = (
    "seed",
    "status",
    "success",
    "completed",
    "bricks_in_world",
    "bricks_reported",
    "bricks_correct",
    "mission_time_s",
    "localization_error_max_m",
    "wall_time_s",
    "real_time_factor",
    "peak_rss_mib",
    "error",
    "command",
)
CSV_STATS = ("n", "mean", "ci95_low", "ci95_high", "median", "p95", "min", "max")
"""The statistics of sweep_stats.csv, one row each (its ``statistic`` column)."""


def grid_keys(doc: dict) -> list[str]:
    """The keys of the sweep's grid, in the order given ([] without a grid)."""
    return list(doc["sweep"].get("grid") or {})


def cell_values(doc: dict, index: int) -> list:
    """The grid values of cell ``index``, in :func:`grid_keys` order."""
    overrides = doc["cells"][index]["overrides"] if doc.get("cells") else {}
    return [overrides.get(k) for k in grid_keys(doc)]


def csv_columns(kpi_keys) -> list[str]:
    """The columns of an episode in sweep.csv: the fixed ones with the KPI keys after the per-seed figures."""
    return [*CSV_FIELDS[:9], *sorted(kpi_keys), *CSV_FIELDS[9:]]


def _cell_columns(doc: dict) -> list[str]:
    return ["cell", *grid_keys(doc)] if grid_keys(doc) else []


def sweep_csv(doc: dict) -> str:
    """The text of sweep.csv: one row per episode (with a grid, its cell and the cell's values first)."""
    cells = _cell_columns(doc)
    fields = cells + csv_columns(doc["aggregate"]["kpi"])
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=fields, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for r in doc["rows"]:
        values = dict(zip(cells, [r.get("cell", 0), *cell_values(doc, r.get("cell", 0))], strict=True)) if cells else {}
        writer.writerow({**{k: r.get(k) for k in fields}, **r.get("kpi", {}), **values})
    return out.getvalue()


def _stat(stats: dict, name: str):
    if name.startswith("ci95_"):
        return None if stats["ci95"] is None else stats["ci95"][0 if name == "ci95_low" else 1]
    return stats[name]


def sweep_stats_csv(doc: dict) -> str:
    """The text of sweep_stats.csv: per cell (with a grid) and for all episodes (cell empty), one row
    per statistic (:data:`CSV_STATS`) of each numeric column of sweep.csv.

    The statistics come from ``column_stats`` (see :func:`legocli.sweep.aggregate.column_stats`).
    """
    cells = _cell_columns(doc)
    numeric = [c for c in csv_columns(doc["aggregate"]["kpi"]) if c in doc["column_stats"]]
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=[*cells, "statistic", *numeric], lineterminator="\n")
    writer.writeheader()
    groups = (
        [
            (dict(zip(cells, [c["index"], *cell_values(doc, c["index"])], strict=True)), c["column_stats"])
            for c in doc["cells"]
        ]
        if cells
        else []
    )
    for values, stats in [*groups, ({}, doc["column_stats"])]:
        for name in CSV_STATS:
            row = {col: _stat(s, name) for col, s in stats.items() if col in numeric}
            writer.writerow({**values, "statistic": name, **row})
    return out.getvalue()
