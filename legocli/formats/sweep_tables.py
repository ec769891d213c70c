"""A sweep's results for people and programs: sweep.json, sweep.csv, sweep_stats.csv, sweep.md, rich tables.

All of them are rendered from the document built by :func:`legocli.sweep.core.sweep_document`
(``{"sweep": ..., "rows": [...], "aggregate": {...}, "cells": [...]}``): one row per episode, then
the aggregates. ``sweep.csv`` holds the episodes only (a tidy table: one row each, with the cell's
grid values), ``sweep_stats.csv`` the statistics of its numeric columns, per cell and for all.
With a grid, sweep.md also compares the cells (:func:`cell_rows`); the CSV files are rendered in
:mod:`legocli.formats.sweep_csv`.
"""

from __future__ import annotations

from pathlib import Path

from rich.table import Table

from legocli.formats.atomic import write_json_atomic, write_text_atomic
from legocli.formats.sweep_csv import cell_values, grid_keys, sweep_csv, sweep_stats_csv

STAT_COLUMNS = ("n", "mean", "median", "p95", "max", "95 % CI")
SEED_COLUMNS = ("seed", "status", "success", "bricks", "mission time", "loc. error max", "RTF", "error")


def fmt_value(unit: str, value) -> str:
    """A number for a table, in its unit: ``m`` as mm, ``s``, ``%``, ``x`` (a factor), ``ratio``."""
    if value is None:
        return "—"
    if unit == "m":
        return f"{value * 1000:.2f} mm"
    if unit == "s":
        return f"{value:.2f} s"
    if unit == "%":
        return f"{value:.1%}"
    if unit == "x":
        return f"{value:.0f}×"
    if unit == "ratio":  # near 1, where three significant digits would print 1.0019 as "1"
        return f"{value:.3f}"
    return f"{value:.3g}"


def key_unit(key: str) -> str:
    """The table unit of a KPI key (see :func:`fmt_value`), from its suffix."""
    if key.endswith("_m"):
        return "m"
    if key.endswith("_s"):
        return "s"
    if key.endswith("_rate"):
        return "%"
    return ""


def kpi_label(key: str) -> str:
    """``KPI-1-2_localization_error_mean_m`` -> ``KPI-1-2 localization error mean``."""
    name, _, rest = key.partition("_")
    words = rest.split("_")
    if words[-1] in ("m", "s"):
        words = words[:-1]
    return " ".join([name, *words])


def _stats(label: str, stats: dict, unit: str) -> list[str]:
    return [label, str(stats["n"]), *(fmt_value(unit, stats[k]) for k in ("mean", "median", "p95", "max")), ""]


def _proportion(label: str, prop: dict) -> list[str]:
    lo, hi = prop["wilson95"]
    ci = f"[{lo:.1%}, {hi:.1%}]" if prop["n"] else "—"
    return [label, str(prop["n"]), fmt_value("%", prop["rate"]), "", "", "", ci]


def aggregate_rows(doc: dict) -> list[list[str]]:
    """The aggregate table as text cells: a label, then :data:`STAT_COLUMNS`."""
    agg = doc["aggregate"]
    rows = [_proportion("success rate", agg["success"])]
    for key, stats in agg["kpi"].items():
        rows.append(_stats(kpi_label(key), stats, key_unit(key)))
    rows.append(_stats("localization error", agg["localization_error_m"], "m"))
    rows.append(_proportion("classification accuracy", agg["classification"]["accuracy"]))
    route = agg["route"]
    if route is None:
        rows.append(["route length / oracle", "0", "—", "—", "—", "—", "no route choice"])
    else:
        rows.append(_stats("route length / oracle", route["ratio_to_oracle"], "ratio"))
        rows.append(_proportion("route optimal", route["optimal"]))
    timing = agg["timing"]
    rows.append(_stats("real-time factor", timing["real_time_factor"], "x"))
    rows.append(["real-time factor, pooled", "", fmt_value("x", timing["pooled_real_time_factor"]), "", "", "", ""])
    return rows


def class_rows(doc: dict) -> tuple[list[str], list[list[str]]]:
    """Per-class accuracy and the confusion matrix: header and text rows (one per true class)."""
    classification = doc["aggregate"]["classification"]
    conf = classification["confusion"]
    n_classes = len(conf["matrix"])
    header = ["true class", "n", "accuracy", "95 % CI", *(str(c) for c in range(n_classes)), "missed"]
    rows = []
    for entry, counts, missed in zip(classification["per_class"], conf["matrix"], conf["not_reported"], strict=True):
        lo, hi = entry["wilson95"]
        rows.append(
            [
                f"{entry['class']} {entry['name']}",
                str(entry["n"]),
                fmt_value("%", entry["rate"]),
                f"[{lo:.0%}, {hi:.0%}]" if entry["n"] else "—",
                *(str(x) if x else "·" for x in counts),
                str(missed) if missed else "·",
            ]
        )
    rows.append(["spurious reports", "", "", "", *(str(x) if x else "·" for x in conf["spurious"]), ""])
    return header, rows


def seed_header(doc: dict) -> list[str]:
    """The columns of :func:`seed_rows`: the cell and its grid values first, with a grid."""
    return (["cell", *grid_keys(doc)] if grid_keys(doc) else []) + list(SEED_COLUMNS)


def seed_rows(doc: dict) -> list[list[str]]:
    """One text row per episode (:func:`seed_header`)."""
    rows = []
    for r in doc["rows"]:
        ran = r["status"] in ("ok", "incomplete")
        status = r["status"] + (" (resumed)" if r.get("resumed") else "")
        cell = [str(r.get("cell", 0)), *map(str, cell_values(doc, r.get("cell", 0)))] if grid_keys(doc) else []
        rows.append(
            [
                *cell,
                str(r["seed"]),
                status,
                "yes" if r["success"] else "no",
                f"{r['bricks_correct']}/{r['bricks_in_world']}" if ran else "—",
                fmt_value("s", r.get("mission_time_s")),
                fmt_value("m", r.get("localization_error_max_m")),
                fmt_value("x", r.get("real_time_factor")),
                r["error"] or "",
            ]
        )
    return rows


def _title(doc: dict) -> str:
    s = doc["sweep"]
    seeds = s["seeds"]
    span = f"seeds {seeds[0]}–{seeds[-1]}" if seeds else "no seeds"
    return f"legocli sweep — assignment {s['assignment']}, {span} ({len(seeds)})"


def _rich(title: str, header, rows, numeric_from: int = 1) -> Table:
    table = Table(title=title)
    for i, col in enumerate(header):
        table.add_column(col, justify="right" if i >= numeric_from else "left")
    for row in rows:
        table.add_row(*row)
    return table


def seeds_table(doc: dict) -> Table:
    """Rich table with one row per episode."""
    table = Table(title=_title(doc))
    header = seed_header(doc)
    for col in header:
        table.add_column(col, justify="right" if col in ("seed", "mission time", "loc. error max", "RTF") else "left")
    status = header.index("status")
    for row in seed_rows(doc):
        style = "red" if row[status].startswith(("failed", "timeout")) else None
        table.add_row(*row, style=style)
    return table


def aggregate_table(doc: dict) -> Table:
    """Rich table of the aggregates (success with its Wilson interval, KPIs, errors, route, speed)."""
    return _rich("aggregates", ("metric", *STAT_COLUMNS), aggregate_rows(doc))


def classes_table(doc: dict) -> Table:
    """Rich table of per-class accuracy and the confusion matrix (rows: true, columns: estimated)."""
    header, rows = class_rows(doc)
    return _rich("per-class accuracy and confusion matrix (columns: estimated class)", header, rows)


def _with_interval(unit: str, stats: dict) -> str:
    """``mean ± half-width`` of its 95 % interval (the mean alone when there is none)."""
    text = fmt_value(unit, stats["mean"])
    if stats.get("ci95") is None:
        return text
    half = (stats["ci95"][1] - stats["ci95"][0]) / 2.0
    return f"{text} ± {fmt_value(unit, half)}"


def cell_header(doc: dict) -> list[str]:
    """The columns of :func:`cell_rows`."""
    kpis = [kpi_label(k) for k in doc["aggregate"]["kpi"]]
    route = ["route / oracle"] if doc["aggregate"]["route"] is not None else []
    return ["cell", *grid_keys(doc), "episodes", "success rate", "95 % CI", *kpis, "loc. error p95", *route]


def cell_rows(doc: dict) -> list[list[str]]:
    """One text row per cell of the grid: its values, success rate with its Wilson interval, each
    KPI's mean ± the half-width of its 95 % t interval, the localization error's p95, route / oracle."""
    rows = []
    for cell in doc["cells"]:
        agg = cell["aggregate"]
        success = agg["success"]
        lo, hi = success["wilson95"]
        route = [] if doc["aggregate"]["route"] is None else ["—"]
        if agg["route"] is not None:
            route = [_with_interval("ratio", agg["route"]["ratio_to_oracle"])]
        kpis = [_with_interval(key_unit(k), agg["kpi"].get(k) or {"mean": None}) for k in doc["aggregate"]["kpi"]]
        rows.append(
            [
                str(cell["index"]),
                *map(str, cell_values(doc, cell["index"])),
                str(agg["episodes"]["ran"]),
                fmt_value("%", success["rate"]),
                f"[{lo:.1%}, {hi:.1%}]" if success["n"] else "—",
                *kpis,
                fmt_value("m", agg["localization_error_m"]["p95"]),
                *route,
            ]
        )
    return rows


def cells_table(doc: dict) -> Table:
    """Rich table comparing the cells of the grid (see :func:`cell_rows`)."""
    return _rich("cells of the grid (KPIs: mean ± 95 % interval)", cell_header(doc), cell_rows(doc))


def cells_markdown(doc: dict) -> str:
    """The ``## Cells`` section of sweep.md: the comparison table and where the plot is."""
    seeds = doc["sweep"]["seeds"]
    return (
        f"## Cells\n\nEvery cell ran the same {len(seeds)} seeds. Success: rate and 95 % Wilson interval; "
        "KPIs: mean ± half-width of the 95 % Student t interval. Plot: sweep.png.\n\n"
        + _md_table(cell_header(doc), cell_rows(doc))
    )


def _md_table(header, rows) -> str:
    def line(cells) -> str:
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"

    return "\n".join([line(header), line(["---"] * len(header)), *(line(r) for r in rows)])


def sweep_markdown(doc: dict) -> str:
    """The text of sweep.md."""
    s = doc["sweep"]
    header, rows = class_rows(doc)
    episodes = doc["aggregate"]["episodes"]
    notes = [
        f"# {_title(doc)}",
        "",
        f"Command: `{s['command']}`  ",
        f"Executor: {s['executor'].get('name', '?')} ({s['executor'].get('slots', '?')} slots); "
        f"wall time {s['wall_s']:.1f} s; episodes: {episodes['ran']} ran, {episodes['ok']} ok, "
        f"{episodes['incomplete']} incomplete, {episodes['failed']} failed, {episodes['timeout']} timed out, "
        f"{s['resumed']} resumed.",
    ]
    if s["interrupted"]:
        notes.append(f"Interrupted: seeds not run: {', '.join(map(str, s['not_run']))}.")
    failed = [r for r in doc["rows"] if r["status"] in ("failed", "timeout")]
    parts = [
        "\n".join(notes),
        "## Episodes\n\n" + _md_table(seed_header(doc), seed_rows(doc)),
        "## Aggregates\n\n" + _md_table(("metric", *STAT_COLUMNS), aggregate_rows(doc)),
        "## Per-class accuracy and confusion matrix\n\nRows: true class; columns: estimated class.\n\n"
        + _md_table(header, rows),
    ]
    if grid_keys(doc):
        parts.insert(1, cells_markdown(doc))
    if failed:
        parts.append(
            "## Failed episodes\n\n" + "\n".join(f"- {r['folder']}: {r['error']}  \n  `{r['command']}`" for r in failed)
        )
    return "\n\n".join(parts) + "\n"


def write_sweep_files(out_dir: Path, doc: dict) -> list[Path]:
    """Write sweep.json, sweep.csv, sweep_stats.csv and sweep.md into ``out_dir`` (atomically); returns their paths."""
    paths = [out_dir / name for name in ("sweep.json", "sweep.csv", "sweep_stats.csv", "sweep.md")]
    write_json_atomic(paths[0], doc)
    write_text_atomic(paths[1], sweep_csv(doc))
    write_text_atomic(paths[2], sweep_stats_csv(doc))
    write_text_atomic(paths[3], sweep_markdown(doc))
    return paths
