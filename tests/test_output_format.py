"""Tests of legocli.formats.output: the original's exact OUTPUT.txt strings, parsing, round trips."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocli.errors import InputFileError
from legocli.formats.output import OutputRecord, format_line, format_output, parse_output, write_output


def test_plain_format_exact_string():
    assert format_line((1, 9, -3.006161, 3.007852), "plain") == "LEGO class: 9, name: X2_Y2_Z2, x:-3.00616, y:3.00785"
    assert format_line((4, 0, 1.0, 2.5), "plain") == "LEGO class: 0, name: X1_Y1_Z2, x:1.00000, y:2.50000"


def test_area_format_exact_string():
    line = format_line((1, 0, 1.9461, 1.8859), "area")
    assert line == "AREA: 1 - LEGO class: 0, name: X1_Y1_Z2, x: 1.946, y: 1.886"
    assert format_line((3, 10, -0.054, -2.114), "area") == (
        "AREA: 3 - LEGO class: 10, name: X2_Y2_Z2_FILLET, x: -0.054, y: -2.114"
    )


def test_format_output_lines_and_negative_zero():
    text = format_output([(1, 9, -3.0657, 2.8435), (2, 0, -0.0000001, 2.8627)], "plain")
    assert text == (
        "LEGO class: 9, name: X2_Y2_Z2, x:-3.06570, y:2.84350\nLEGO class: 0, name: X1_Y1_Z2, x:0.00000, y:2.86270\n"
    )
    assert format_output([], "area") == ""


def test_numpy_values_accepted():
    assert format_line((np.int64(2), np.int64(7), np.float64(3.12), np.float32(4.0)), "area") == (
        "AREA: 2 - LEGO class: 7, name: X1_Y4_Z1, x: 3.120, y: 4.000"
    )


@pytest.mark.parametrize(
    ("record", "line_format"),
    [
        ((1, 0, 0.0, 0.0), "areas"),
        ((1, 0, 0.0, 0.0), 3),
        ((1, 11, 0.0, 0.0), "plain"),
        ((1, -1, 0.0, 0.0), "area"),
        ((1, True, 0.0, 0.0), "area"),
        ((0, 0, 0.0, 0.0), "area"),
        ((5, 0, 0.0, 0.0), "area"),
        ((None, 0, 0.0, 0.0), "area"),
        ((1, 0, float("nan"), 0.0), "plain"),
        ((1, 0, 0.0, float("inf")), "area"),
    ],
)
def test_bad_records_refused(record, line_format):
    with pytest.raises(ValueError):
        format_line(record, line_format)


def test_parse_original_lines():
    records = parse_output("LEGO class: 9, name: X2_Y2_Z2, x:-3.00616, y:3.00785\n", "OUTPUT.txt")
    assert records == [OutputRecord(None, 9, -3.00616, 3.00785)]
    records = parse_output("AREA: 1 - LEGO class: 0, name: X1_Y1_Z2, x: 1.946, y: 1.886\r\n\r\n")
    assert records == [OutputRecord(1, 0, 1.946, 1.886)]
    assert parse_output("") == []


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        ("LEGO class: 9, name: X2_Y2_Z2, x:1, y:2\nrubbish\n", 2, "expected 'LEGO class: C"),
        ("LEGO class: 12, name: X2_Y2_Z2, x:1, y:2\n", 1, "expected a class 0-10"),
        ("LEGO class: 9, name: X1_Y1_Z2, x:1, y:2\n", 1, "expected name X2_Y2_Z2 for class 9"),
        ("AREA: 5 - LEGO class: 0, name: X1_Y1_Z2, x: 1, y: 2\n", 1, "expected an area 1-4"),
        ("LEGO class: 0, name: X1_Y1_Z2, x:1, y:2\n\nLEGO class: 0, name: X1_Y1_Z2, x:1, y:2\n", 2, "blank"),
        (
            "LEGO class: 0, name: X1_Y1_Z2, x:1, y:2\nAREA: 1 - LEGO class: 0, name: X1_Y1_Z2, x: 1, y: 2\n",
            2,
            "same line format as line 1",
        ),
        ("LEGO class: 0, name: X1_Y1_Z2, x:nan, y:2\n", 1, "expected 'LEGO class"),
    ],
)
def test_parse_errors(text, line, fragment):
    with pytest.raises(InputFileError) as info:
        parse_output(text, "OUTPUT.txt")
    assert info.value.line == line
    assert fragment in info.value.message


_COORD = st.floats(min_value=-100, max_value=100, allow_nan=False)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(
    st.lists(st.tuples(st.integers(1, 4), st.integers(0, 10), _COORD, _COORD), max_size=12),
    st.sampled_from(["plain", "area"]),
)
def test_round_trip(records, line_format):
    parsed = parse_output(format_output(records, line_format))
    decimals = 3 if line_format == "area" else 5
    assert len(parsed) == len(records)
    for (area, brick_class, x_m, y_m), back in zip(records, parsed, strict=True):
        assert back.area == (area if line_format == "area" else None)
        assert back.brick_class == brick_class
        assert abs(back.x_m - x_m) <= 0.5 * 10**-decimals + 1e-12
        assert abs(back.y_m - y_m) <= 0.5 * 10**-decimals + 1e-12
    # Formatting what was parsed gives the same text again.
    if line_format == "area":
        assert format_output(parsed, "area") == format_output(records, "area")
    else:
        assert format_output([(1, *r[1:]) for r in parsed], "plain") == format_output(records, "plain")


def test_write_output(tmp_path):
    path = tmp_path / "OUTPUT.txt"
    write_output(path, [(2, 5, 1.0, -1.0)], "area")
    assert path.read_text() == "AREA: 2 - LEGO class: 5, name: X1_Y3_Z2, x: 1.000, y: -1.000\n"
