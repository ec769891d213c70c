"""OUTPUT.txt: one line per brick the robot classified and localized, in the original's formats.

``plain`` (assignments 1 and 2: 5 decimals, no space after ``x:``/``y:``, as the original wrote them)::

    LEGO class: 9, name: X2_Y2_Z2, x:-3.00616, y:3.00785

``area`` (assignment 3: the area first, 3 decimals, a space after the colon)::

    AREA: 1 - LEGO class: 0, name: X1_Y1_Z2, x: 1.946, y: 1.886

Coordinates are the estimated brick position in the world frame, metres. Which format a run
writes is its mission's choice (``Mission.output_format``).
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

from legocli.catalog import NUM_CLASSES, brick
from legocli.errors import InputFileError
from legocli.formats.atomic import write_text_atomic
from legocli.formats.mapfile import NUM_AREAS


class OutputRecord(NamedTuple):
    """One OUTPUT.txt line.

    Attributes:
        area: area 1-4 where the brick was found; None when parsed from an assignment 1/2 line,
            which does not name the area.
        brick_class: class index 0-10.
        x_m: estimated x, world frame, metres.
        y_m: estimated y, world frame, metres.
    """

    area: int | None
    brick_class: int
    x_m: float
    y_m: float


LINE_FORMATS = ("plain", "area")
"""The two line formats of the original."""

_NUM = r"[+-]?[0-9]+(?:\.[0-9]+)?"
_PLAIN_RE = re.compile(rf"LEGO class: ([0-9]+), name: (\S+), x: ?({_NUM}), y: ?({_NUM})")
_AREA_RE = re.compile(rf"AREA: ([0-9]+) - LEGO class: ([0-9]+), name: (\S+), x: ?({_NUM}), y: ?({_NUM})")


def _is_int(value: object) -> bool:
    # numpy integers (e.g. an argmax) count; booleans do not.
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _fixed(value_m: float, decimals: int) -> str:
    text = f"{value_m:.{decimals}f}"
    # A tiny negative value would print as "-0.000"; the sign carries no information.
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def format_line(record: Iterable, line_format: str) -> str:
    """One OUTPUT.txt line (without line end) for ``(area, brick_class, x_m, y_m)``.

    Args:
        record: ``(area, brick_class, x_m, y_m)``; the area is written by the ``area`` format only.
        line_format: one of :data:`LINE_FORMATS`.

    Raises:
        ValueError: for an unknown format, a class outside 0-10, an area outside 1-4 (``area``
            format) or a coordinate that is not finite.
    """
    area, brick_class, x_m, y_m = record
    if line_format not in LINE_FORMATS:
        raise ValueError(f"line format must be one of {', '.join(LINE_FORMATS)}, got {line_format!r}")
    if not (_is_int(brick_class) and 0 <= brick_class < NUM_CLASSES):
        raise ValueError(f"brick class must be 0-{NUM_CLASSES - 1}, got {brick_class!r}")
    brick_class = int(brick_class)
    if not (math.isfinite(x_m) and math.isfinite(y_m)):
        raise ValueError(f"coordinates must be finite, got x={x_m!r}, y={y_m!r}")
    name = brick(brick_class).name
    if line_format == "plain":
        return f"LEGO class: {brick_class}, name: {name}, x:{_fixed(x_m, 5)}, y:{_fixed(y_m, 5)}"
    if not (_is_int(area) and 1 <= area <= NUM_AREAS):
        raise ValueError(f"area must be 1-{NUM_AREAS} in the area format, got {area!r}")
    x_text, y_text = _fixed(x_m, 3), _fixed(y_m, 3)
    return f"AREA: {int(area)} - LEGO class: {brick_class}, name: {name}, x: {x_text}, y: {y_text}"


def format_output(records: Iterable, line_format: str) -> str:
    """The OUTPUT.txt text: one line per ``(area, brick_class, x_m, y_m)`` record, each ending in LF.

    Raises:
        ValueError: see :func:`format_line`.
    """
    return "".join(format_line(r, line_format) + "\n" for r in records)


def write_output(path: str | Path, records: Iterable, line_format: str) -> None:
    """Write :func:`format_output` to ``path`` atomically."""
    write_text_atomic(path, format_output(records, line_format))


def _parse_line(line: str, number: int, path: str) -> tuple[bool, OutputRecord]:
    area_match = _AREA_RE.fullmatch(line)
    plain_match = None if area_match else _PLAIN_RE.fullmatch(line)
    if area_match:
        area_text, class_text, name, x_text, y_text = area_match.groups()
        area: int | None = int(area_text)
        if not 1 <= area <= NUM_AREAS:
            raise InputFileError(path, number, f"expected an area 1-{NUM_AREAS}, got {area}")
    elif plain_match:
        class_text, name, x_text, y_text = plain_match.groups()
        area = None
    else:
        raise InputFileError(
            path,
            number,
            f"expected 'LEGO class: C, name: NAME, x:X, y:Y' or "
            f"'AREA: A - LEGO class: C, name: NAME, x: X, y: Y', got {line!r}",
        )
    brick_class = int(class_text)
    if not 0 <= brick_class < NUM_CLASSES:
        raise InputFileError(path, number, f"expected a class 0-{NUM_CLASSES - 1}, got {brick_class}")
    expected_name = brick(brick_class).name
    if name != expected_name:
        raise InputFileError(path, number, f"expected name {expected_name} for class {brick_class}, got {name}")
    return area_match is not None, OutputRecord(area, brick_class, float(x_text), float(y_text))


def parse_output(text: str, path: str | Path = "<OUTPUT.txt>") -> list[OutputRecord]:
    """Parse OUTPUT.txt text (either format, but one format per file).

    CRLF line ends and trailing blank lines are accepted; an empty text has no records.

    Raises:
        InputFileError: at the first line that is not an OUTPUT.txt line, names a class that does
            not match its name, or mixes the two formats.
    """
    path = str(path)
    lines = text.replace("\r\n", "\n").split("\n")
    while lines and not lines[-1].strip():
        lines.pop()
    records: list[OutputRecord] = []
    first_has_area: bool | None = None
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line:
            raise InputFileError(path, number, "blank line; blank lines are allowed only at the end")
        has_area, record = _parse_line(line, number, path)
        if first_has_area is None:
            first_has_area = has_area
        elif has_area != first_has_area:
            raise InputFileError(path, number, "expected the same line format as line 1 (with or without AREA)")
        records.append(record)
    return records
