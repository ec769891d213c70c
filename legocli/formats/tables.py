"""Tables for people: the course's KPI table of one run, built with rich."""

from __future__ import annotations

from rich.table import Table


def _mm(value_m: float | None) -> str:
    return "—" if value_m is None else f"{value_m * 1000:.2f} mm"


def kpi_table(summary: dict) -> Table:
    """The KPI table of one run from its ``summary.json`` content."""
    kpi = summary["kpi"]
    table = Table(title=f"legocli — assignment {summary['assignment']}, seed {summary['seed']}")
    table.add_column("KPI", style="bold")
    table.add_column("meaning")
    table.add_column("value", justify="right")
    table.add_row("KPI-1-1", "total mission time (simulated)", f"{kpi['KPI-1-1_mission_time_s']:.2f} s")
    table.add_row(
        "KPI-1-2",
        "localization error, mean / max",
        f"{_mm(kpi['KPI-1-2_localization_error_mean_m'])} / {_mm(kpi['KPI-1-2_localization_error_max_m'])}",
    )
    table.add_row("KPI-1-3", "classification error rate", f"{kpi['KPI-1-3_classification_error_rate']:.1%}")
    if "KPI-2-1_arm_time_median_s" in kpi:
        arm = kpi["KPI-2-1_arm_time_median_s"]
        table.add_row("KPI-2-1", "arm time per brick (pick + store), median", "—" if arm is None else f"{arm:.2f} s")
        table.add_row(
            "", "bricks in the basket of their class", f"{kpi['bricks_in_right_basket']} / {summary['bricks_in_world']}"
        )
    if "KPI-3-1_mission_time_s" in kpi:
        table.add_row("KPI-3-1", "assignment 3 mission time", f"{kpi['KPI-3-1_mission_time_s']:.2f} s")
        route, oracle = summary.get("route_length_m"), summary.get("oracle_route_length_m")
        if route is not None and oracle:
            table.add_row(
                "",
                f"route ({summary.get('strategy')}) / oracle",
                f"{route:.2f} m / {oracle:.2f} m ({route / oracle:.2f}×)",
            )
    table.add_section()
    table.add_row("", "bricks reported / in world", f"{summary['bricks_reported']} / {summary['bricks_in_world']}")
    table.add_row(
        "",
        "wall time / real-time factor, mission loop",
        f"{summary['wall_time_s']:.2f} s / {summary['real_time_factor']:.0f}×",
    )
    if "total_wall_time_s" in summary:  # summaries written before it existed lack it
        table.add_row(
            "",
            "wall time / real-time factor, whole command",
            f"{summary['total_wall_time_s']:.2f} s / {summary['total_real_time_factor']:.0f}×",
        )
    table.add_row("", "status", "[green]done[/]" if summary["completed"] else "[red]incomplete[/]")
    return table


def bricks_table(summary: dict) -> Table:
    """Per-brick table: true vs estimated class and position error."""
    table = Table(title="bricks")
    baskets = any("delivered_basket" in b for b in summary["bricks"])
    cols = ["area", "true class", "estimated class", "error", "ok"] + (["basket", "arm time"] if baskets else [])
    for col in cols:
        table.add_column(col, justify="right" if col in ("error", "arm time") else "left")
    for b in summary["bricks"]:
        row = [
            str(b["area"]),
            b.get("true_name", "—"),
            b.get("estimated_name", "—"),
            _mm(b["localization_error_m"]),
            "[green]✓[/]" if b["correct_class"] else "[red]✗[/]",
        ]
        if baskets:
            delivered = b.get("delivered_basket")
            good = delivered is not None and delivered == b.get("true_class")
            row.append(("[green]" if good else "[red]") + ("—" if delivered is None else str(delivered)) + "[/]")
            arm = b.get("arm_time_s")
            row.append("—" if arm is None else f"{arm:.2f} s")
        table.add_row(*row)
    return table
