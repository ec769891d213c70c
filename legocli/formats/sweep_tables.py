"""A sweep's results for people and programs: sweep.json, sweep.csv, sweep.md and rich tables.

All of them are rendered from the document built by :func:`legocli.sweep.core.sweep_document`
(``{"sweep": ..., "rows": [...], "aggregate": {...}}``): one row per seed, then the aggregates.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

from rich.table import Table

from legocli.formats.atomic import write_json_atomic, write_text_atomic

STAT_COLUMNS = ("n", "mean", "median", "p95", "max", "95 % CI")
SEED_COLUMNS = ("seed", "status", "success", "bricks", "mission time", "loc. error max", "RTF", "error")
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
CSV_STATS = ("mean", "median", "p95")
"""Aggregate rows appended to sweep.csv below the seeds (the ``seed`` column names the statistic)."""


def _value(unit: str, value) -> str:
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


def _unit(key: str) -> str:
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
    return [label, str(stats["n"]), *(_value(unit, stats[k]) for k in ("mean", "median", "p95", "max")), ""]


def _proportion(label: str, prop: dict) -> list[str]:
    lo, hi = prop["wilson95"]
    ci = f"[{lo:.1%}, {hi:.1%}]" if prop["n"] else "—"
    return [label, str(prop["n"]), _value("%", prop["rate"]), "", "", "", ci]


def aggregate_rows(doc: dict) -> list[list[str]]:
    """The aggregate table as text cells: a label, then :data:`STAT_COLUMNS`."""
    agg = doc["aggregate"]
    rows = [_proportion("success rate", agg["success"])]
    for key, stats in agg["kpi"].items():
        rows.append(_stats(kpi_label(key), stats, _unit(key)))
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
    rows.append(["real-time factor, pooled", "", _value("x", timing["pooled_real_time_factor"]), "", "", "", ""])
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
                _value("%", entry["rate"]),
                f"[{lo:.0%}, {hi:.0%}]" if entry["n"] else "—",
                *(str(x) if x else "·" for x in counts),
                str(missed) if missed else "·",
            ]
        )
    rows.append(["spurious reports", "", "", "", *(str(x) if x else "·" for x in conf["spurious"]), ""])
    return header, rows


def seed_rows(doc: dict) -> list[list[str]]:
    """One text row per seed (:data:`SEED_COLUMNS`)."""
    rows = []
    for r in doc["rows"]:
        ran = r["status"] in ("ok", "incomplete")
        status = r["status"] + (" (resumed)" if r.get("resumed") else "")
        rows.append(
            [
                str(r["seed"]),
                status,
                "yes" if r["success"] else "no",
                f"{r['bricks_correct']}/{r['bricks_in_world']}" if ran else "—",
                _value("s", r.get("mission_time_s")),
                _value("m", r.get("localization_error_max_m")),
                _value("x", r.get("real_time_factor")),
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
    """Rich table with one row per seed."""
    table = Table(title=_title(doc))
    for col in SEED_COLUMNS:
        table.add_column(col, justify="right" if col in ("seed", "mission time", "loc. error max", "RTF") else "left")
    for row in seed_rows(doc):
        style = "red" if row[1].startswith(("failed", "timeout")) else None
        table.add_row(*row, style=style)
    return table


def aggregate_table(doc: dict) -> Table:
    """Rich table of the aggregates (success with its Wilson interval, KPIs, errors, route, speed)."""
    return _rich("aggregates", ("metric", *STAT_COLUMNS), aggregate_rows(doc))


def classes_table(doc: dict) -> Table:
    """Rich table of per-class accuracy and the confusion matrix (rows: true, columns: estimated)."""
    header, rows = class_rows(doc)
    return _rich("per-class accuracy and confusion matrix (columns: estimated class)", header, rows)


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
        "## Seeds\n\n" + _md_table(SEED_COLUMNS, seed_rows(doc)),
        "## Aggregates\n\n" + _md_table(("metric", *STAT_COLUMNS), aggregate_rows(doc)),
        "## Per-class accuracy and confusion matrix\n\nRows: true class; columns: estimated class.\n\n"
        + _md_table(header, rows),
    ]
    if failed:
        parts.append(
            "## Failed seeds\n\n" + "\n".join(f"- seed {r['seed']}: {r['error']}  \n  `{r['command']}`" for r in failed)
        )
    return "\n\n".join(parts) + "\n"


def csv_columns(kpi_keys) -> list[str]:
    """The columns of sweep.csv: the fixed ones with the KPI keys after the per-seed figures."""
    return [*CSV_FIELDS[:9], *sorted(kpi_keys), *CSV_FIELDS[9:]]


def sweep_csv(doc: dict) -> str:
    """The text of sweep.csv: one row per seed, then the mean, median and p95 of each numeric column.

    The statistics come from ``doc["column_stats"]`` (see :func:`legocli.sweep.aggregate.column_stats`).
    """
    fields = csv_columns(doc["aggregate"]["kpi"])
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=fields, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for r in doc["rows"]:
        writer.writerow({**{k: r.get(k) for k in fields}, **r.get("kpi", {})})
    for stat in CSV_STATS:
        row = {"seed": stat, "status": "aggregate"}
        row.update({col: stats[stat] for col, stats in doc["column_stats"].items()})
        writer.writerow(row)
    return out.getvalue()


def write_sweep_files(out_dir: Path, doc: dict) -> list[Path]:
    """Write sweep.json, sweep.csv and sweep.md into ``out_dir`` (atomically); returns their paths."""
    paths = [out_dir / "sweep.json", out_dir / "sweep.csv", out_dir / "sweep.md"]
    write_json_atomic(paths[0], doc)
    write_text_atomic(paths[1], sweep_csv(doc))
    write_text_atomic(paths[2], sweep_markdown(doc))
    return paths
