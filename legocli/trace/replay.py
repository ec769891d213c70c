"""What ``legocli replay`` prints: the run's timeline of events and its KPI table, from the trace alone."""

from __future__ import annotations

from typing import Any

from rich.table import Table

from legocli.trace.reader import Trace

_LEVEL_STYLE = {"WARNING": "yellow", "ERROR": "red", "FATAL": "bold red", "DEBUG": "dim"}


def header(trace: Trace) -> str:
    """One line naming the run: assignment, seed, legocli version, simulated duration, command."""
    m = trace.metadata
    return (
        f"[bold]{trace.path}[/]: assignment {m['assignment']}, seed {m['seed']}, "
        f"legocli {m['legocli_version']}, {trace.duration_s:.2f} s simulated — [dim]{m['command']}[/]"
    )


def timeline_table(trace: Trace) -> Table:
    """Every ``/events`` entry with its simulated time."""
    table = Table(title="timeline (simulated time)")
    table.add_column("time", justify="right")
    table.add_column("event", style="bold")
    table.add_column("message")
    for e in trace.events:
        style = _LEVEL_STYLE.get(e.level)
        table.add_row(f"{e.time_s:.3f} s", e.kind, e.message, style=style)
    return table


def format_kpi(name: str, value: Any) -> str:
    """A KPI value for people, by the unit its name ends with (``_s``, ``_m``, ``_rate``)."""
    if value is None:
        return "—"
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    if name.endswith("_m"):
        return f"{value * 1000:.2f} mm"
    if name.endswith("_s"):
        return f"{value:.2f} s"
    if name.endswith("_rate"):
        return f"{value:.1%}"
    return f"{value:g}"


def kpi_table(trace: Trace) -> Table:
    """The ``/kpi`` record as a table; says so when the run ended before writing it."""
    table = Table(title="KPIs")
    table.add_column("KPI", style="bold")
    table.add_column("value", justify="right")
    record = trace.kpi
    if record is None:
        table.add_row("[red]no /kpi message[/]", "the run stopped before its end")
        return table
    for name, value in record["kpi"].items():
        label, _, rest = name.partition("_")
        table.add_row(f"{label} [dim]{rest}[/]" if rest else label, format_kpi(name, value))
    table.add_section()
    summary = record.get("summary", {})
    if "bricks_reported" in summary and "bricks_in_world" in summary:
        table.add_row("bricks reported / in world", f"{summary['bricks_reported']} / {summary['bricks_in_world']}")
    table.add_row("mission time (simulated)", format_kpi("mission_time_s", record["mission_time_s"]))
    table.add_row("status", "[green]done[/]" if record["completed"] else "[red]incomplete[/]")
    for failure in record["failures"]:
        table.add_row("[red]failure[/]", failure)
    return table


def topics_table(trace: Trace) -> Table:
    """Message count of every topic."""
    table = Table(title="topics")
    table.add_column("topic")
    table.add_column("messages", justify="right")
    for topic, count in sorted(trace.topics.items()):
        table.add_row(topic, str(count))
    return table
