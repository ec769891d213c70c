"""``sweep.png``: the main KPIs of a grid sweep against its first grid key, drawn with OpenCV.

One panel per metric: the success rate (error bars: its 95 % Wilson interval), each KPI's mean
(error bars: its 95 % Student t interval over the cell's seeds, cut at 0: every KPI is >= 0) and,
when the assignment routes, route length over the oracle's. The first grid key is the x axis
(numbers on a linear scale, other values evenly spaced); each combination of the other keys'
values is one line of its own colour.
Drawn from ``sweep.json``'s content alone (:func:`legocli.sweep.core.sweep_document`).
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from legocli.formats.atomic import write_bytes_atomic
from legocli.formats.sweep_tables import grid_keys, key_unit, kpi_label

PANEL_PX = (560, 330)
"""Width and height of one panel."""
MARGIN_PX = (70, 40, 20, 50)
"""Left, top, right, bottom margins of a panel's plot area."""
HEADER_PX = 60
FONT = cv2.FONT_HERSHEY_SIMPLEX
TEXT = (40, 40, 40)
AXIS = (120, 120, 120)
GRID = (232, 232, 232)
COLOURS = ((180, 110, 30), (40, 130, 230), (60, 160, 60), (40, 40, 200), (170, 80, 150), (120, 120, 20))
"""Line colours (BGR), one per combination of the other grid keys."""


def _metrics(doc: dict) -> list[tuple[str, str, list]]:
    """``(label, unit, [(mean, low, high) per cell])`` of every panel; None where a cell has no value."""

    def stats_point(stats):
        if stats is None or stats.get("mean") is None:
            return None
        lo, hi = stats["ci95"] if stats.get("ci95") is not None else (stats["mean"], stats["mean"])
        return stats["mean"], lo, hi

    cells = [c["aggregate"] for c in doc["cells"]]
    success = []
    for agg in cells:
        s = agg["success"]
        success.append(None if s["rate"] is None else (s["rate"], *s["wilson95"]))
    out = [("success rate", "%", success)]
    for key in doc["aggregate"]["kpi"]:
        out.append((kpi_label(key), key_unit(key), [stats_point(agg["kpi"].get(key)) for agg in cells]))
    if doc["aggregate"]["route"] is not None:
        route = [stats_point(agg["route"]["ratio_to_oracle"]) if agg["route"] else None for agg in cells]
        out.append(("route length / oracle", "ratio", route))
    return out


def _scaled(unit: str, value: float) -> float:
    return value * 1000.0 if unit == "m" else value * 100.0 if unit == "%" else value


def _unit_label(unit: str) -> str:
    return {"m": "mm", "%": "%", "s": "s", "ratio": ""}.get(unit, unit)


def _x_positions(values: list) -> tuple[list[float], list[tuple[float, str]]]:
    """Each cell's x in [0, 1] and the ticks ``(x, label)`` of the axis."""
    distinct = list(dict.fromkeys(values))
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in distinct)
    if numeric and len(distinct) > 1:
        lo, hi = min(distinct), max(distinct)
        where = {v: (v - lo) / (hi - lo) for v in distinct}
    else:
        where = {v: (k + 0.5) / len(distinct) if len(distinct) > 1 else 0.5 for k, v in enumerate(distinct)}
    return [where[v] for v in values], [(where[v], f"{v:g}" if numeric else str(v)) for v in distinct]


def _axis(low: float, high: float) -> tuple[float, float, list[float]]:
    """A y range holding [low, high] that starts and ends on round ticks (steps of 1, 2 or 5 x 10^k)."""
    if not (math.isfinite(low) and math.isfinite(high)):
        low, high = 0.0, 1.0
    if high - low < 1e-12:
        pad = abs(high) * 0.1 or 1.0
        low, high = low - pad, high + pad
    raw = (high - low) / 4.0
    magnitude = 10.0 ** math.floor(math.log10(raw))
    step = next(m * magnitude for m in (1.0, 2.0, 5.0, 10.0) if m * magnitude >= raw)
    first, last = math.floor(low / step), math.ceil(high / step)
    return first * step, last * step, [k * step for k in range(first, last + 1)]


def _panel(label: str, unit: str, points: list, xs: list[float], ticks, series: list[int], x_name: str) -> np.ndarray:
    w, h = PANEL_PX
    left, top, right, bottom = MARGIN_PX
    img = np.full((h, w, 3), 255, np.uint8)
    # Every metric is >= 0 (a rate also <= 1), whatever a t interval of a few seeds says.
    top_m = 1.0 if unit == "%" else math.inf
    points = [None if p is None else tuple(min(top_m, max(0.0, v)) for v in p) for p in points]
    values = [_scaled(unit, v) for p in points if p is not None for v in p]
    if unit == "%":
        y0, y1, ticks_y = 0.0, 100.0, [0.0, 25.0, 50.0, 75.0, 100.0]
    else:
        y0, y1, ticks_y = _axis(min(values, default=0.0), max(values, default=1.0))
    plot_w, plot_h = w - left - right, h - top - bottom

    def px(x: float, y: float) -> tuple[int, int]:
        return int(round(left + (0.08 + 0.84 * x) * plot_w)), int(round(top + (1.0 - (y - y0) / (y1 - y0)) * plot_h))

    for y in ticks_y:
        _, v = px(0, y)
        cv2.line(img, (left, v), (w - right, v), GRID, 1)
        cv2.putText(img, f"{y:.6g}", (4, v + 4), FONT, 0.4, TEXT, 1, cv2.LINE_AA)
    cv2.rectangle(img, (left, top), (w - right, h - bottom), AXIS, 1)
    for x, text in ticks:
        u, _ = px(x, y0)
        cv2.line(img, (u, h - bottom), (u, h - bottom + 5), AXIS, 1)
        size = cv2.getTextSize(text, FONT, 0.4, 1)[0][0]
        cv2.putText(img, text, (u - size // 2, h - bottom + 18), FONT, 0.4, TEXT, 1, cv2.LINE_AA)
    cv2.putText(img, x_name, (left, h - 8), FONT, 0.42, TEXT, 1, cv2.LINE_AA)
    unit_text = _unit_label(unit)
    title = f"{label} [{unit_text}]" if unit_text else label
    cv2.putText(img, title, (left, top - 14), FONT, 0.5, TEXT, 1, cv2.LINE_AA)
    n_series = max(series) + 1
    for s in range(n_series):
        dodge = (s - (n_series - 1) / 2) * 0.02
        members = sorted((xs[i] + dodge, points[i]) for i in range(len(points)) if series[i] == s and points[i])
        colour = COLOURS[s % len(COLOURS)]
        line = [px(x, _scaled(unit, p[0])) for x, p in members]
        if len(line) > 1:
            cv2.polylines(img, [np.array(line, np.int32)], False, colour, 2, cv2.LINE_AA)
        for (x, p), centre in zip(members, line, strict=True):
            (u, lo), (_, hi) = px(x, _scaled(unit, p[1])), px(x, _scaled(unit, p[2]))
            cv2.line(img, (u, lo), (u, hi), colour, 1, cv2.LINE_AA)
            cv2.line(img, (u - 5, lo), (u + 5, lo), colour, 1, cv2.LINE_AA)
            cv2.line(img, (u - 5, hi), (u + 5, hi), colour, 1, cv2.LINE_AA)
            cv2.circle(img, centre, 4, colour, -1, cv2.LINE_AA)
    return img


def sweep_plot(doc: dict) -> np.ndarray:
    """The figure (BGR image) of a grid sweep's document.

    Raises:
        ValueError: for a sweep without a grid.
    """
    keys = grid_keys(doc)
    if not keys:
        raise ValueError("sweep.png needs a grid (--grid)")
    overrides = [c["overrides"] for c in doc["cells"]]
    xs, ticks = _x_positions([o[keys[0]] for o in overrides])
    others = [tuple(o[k] for k in keys[1:]) for o in overrides]
    groups = list(dict.fromkeys(others))
    series = [groups.index(g) for g in others]
    panels = [_panel(label, unit, pts, xs, ticks, series, keys[0]) for label, unit, pts in _metrics(doc)]
    cols = 2 if len(panels) <= 4 else 3
    rows = math.ceil(len(panels) / cols)
    w, h = PANEL_PX
    img = np.full((HEADER_PX + rows * h, cols * w, 3), 255, np.uint8)
    for k, panel in enumerate(panels):
        r, c = divmod(k, cols)
        img[HEADER_PX + r * h : HEADER_PX + (r + 1) * h, c * w : (c + 1) * w] = panel
    s = doc["sweep"]
    title = f"legocli sweep: assignment {s['assignment']}, {len(s['seeds'])} seeds per cell, 95 % intervals"
    cv2.putText(img, title, (12, 24), FONT, 0.6, TEXT, 1, cv2.LINE_AA)
    u = 12
    for k, g in enumerate(groups if keys[1:] else []):
        text = ", ".join(f"{key}={v}" for key, v in zip(keys[1:], g, strict=True))
        cv2.line(img, (u, 44), (u + 24, 44), COLOURS[k % len(COLOURS)], 3, cv2.LINE_AA)
        cv2.putText(img, text, (u + 30, 49), FONT, 0.45, TEXT, 1, cv2.LINE_AA)
        u += 40 + cv2.getTextSize(text, FONT, 0.45, 1)[0][0]
    return img


def write_sweep_plot(path: str | Path, doc: dict) -> None:
    """Write :func:`sweep_plot` as a PNG, atomically.

    Raises:
        OSError: when the file cannot be written.
    """
    ok, encoded = cv2.imencode(".png", sweep_plot(doc), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    if not ok:
        raise OSError(f"cannot encode {path} as PNG")
    write_bytes_atomic(path, encoded.tobytes())
