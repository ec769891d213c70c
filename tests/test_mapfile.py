"""Tests of legocli.formats.mapfile: the shipped maps, the malformed-map corpus, property tests."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocli.config import MAPS_DIR
from legocli.errors import MapFormatError
from legocli.formats.mapfile import (
    NUM_NODES,
    MapSpec,
    basket_node,
    decode_utf8,
    format_map,
    load_map,
    node_name,
    parse_map,
)

BAD_MAPS = Path(__file__).parent / "data" / "bad_maps"
A3 = MAPS_DIR / "assignment3.txt"
A3_TEXT = A3.read_text()

# file kind -> (line of the error, text the message must contain)
EXPECTED_ERRORS: dict[str, tuple[int | None, str]] = {
    "empty": (None, "the file is empty; expected the start position 'x y'"),
    "too_few_lines": (11, "expected two numbers 'x y' for the basket of class 5"),
    "missing_edge_count": (17, "expected the number of edges M"),
    "too_few_tokens": (3, "expected two numbers 'x y' for area 2, got '3.0'"),
    "too_many_tokens": (3, "expected two numbers 'x y' for area 2, got '3.0 4.0 5.0'"),
    "not_a_number": (3, "expected two numbers 'x y' for area 2, got 'abc'"),
    "nan": (7, "expected two finite numbers 'x y' for the basket of class 1"),
    "inf": (2, "expected two finite numbers 'x y' for area 1, got '-inf'"),
    "overflow": (2, "expected two finite numbers 'x y' for area 1, got '1e999'"),
    "edge_count_not_integer": (17, "expected the number of edges M (a non-negative integer), got '42.0'"),
    "edge_count_negative": (17, "expected the number of edges M (a non-negative integer), got '-1'"),
    "edge_count_too_large": (60, "expected edge 43 of 43 'from to' (edge count on line 17)"),
    "edge_count_too_small": (59, "expected the end of the file after 41 edges (edge count on line 17)"),
    "edge_wrong_token_count": (20, "expected two node indexes 'from to'"),
    "node_index_out_of_range": (20, "got 16, out of range"),
    "node_index_negative": (20, "got -1, out of range"),
    "node_index_not_integer": (20, "got '4.0', not an integer"),
    "self_loop": (20, "a self-loop on area 4"),
    "duplicate_edge": (20, "expected a new edge, got 0 1, the same edge as line 18"),
    "duplicate_edge_reversed": (20, "expected a new edge, got 1 0, the same edge as line 18"),
    "unreachable_area": (17, "not reachable: area 2 (node 2)"),
    "unreachable_basket": (17, "not reachable: basket of class 7 (X1_Y4_Z1) (node 12)"),
    "blank_line_middle": (10, "blank line"),
    "cr_line_ends": (1, "expected LF or CRLF line ends"),
    "non_utf8": (4, "expected UTF-8 text, got byte 0xff"),
}


def test_corpus_and_table_agree():
    assert sorted(p.stem for p in BAD_MAPS.glob("*.txt")) == sorted(EXPECTED_ERRORS)


@pytest.mark.parametrize("kind", sorted(EXPECTED_ERRORS))
def test_bad_map_is_refused_with_line_and_message(kind):
    line, fragment = EXPECTED_ERRORS[kind]
    path = BAD_MAPS / f"{kind}.txt"
    with pytest.raises(MapFormatError) as info:
        load_map(path)
    assert info.value.line == line
    assert fragment in info.value.message
    assert info.value.path == str(path)
    where = f"{path}:{line}" if line is not None else str(path)
    assert str(info.value).startswith(where + ": ")


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.txt"
    with pytest.raises(MapFormatError) as info:
        load_map(missing)
    assert info.value.line is None
    assert "file not found" in info.value.message


@pytest.mark.parametrize("number", [1, 2, 3])
def test_shipped_maps_parse(number):
    spec = load_map(MAPS_DIR / f"assignment{number}.txt")
    assert spec.start_xy == (0.0, 0.0)
    assert len(spec.areas_xy) == 4
    assert len(spec.baskets_xy) == 11
    assert len(spec.nodes_xy) == NUM_NODES


@pytest.mark.parametrize("number", [1, 2])
def test_assignment_1_2_layout(number):
    spec = load_map(MAPS_DIR / f"assignment{number}.txt")
    assert spec.areas_xy == ((-3.0, 2.9), (-1.0, 2.9), (1.0, 2.9), (3.0, 2.9))
    assert spec.baskets_xy == tuple((float(c - 5), -2.0) for c in range(11))
    for node in range(1, NUM_NODES):
        assert (0, node) in spec.edges


def test_assignment3_map_is_the_original():
    spec = load_map(A3)
    assert spec.areas_xy == ((2.0, 2.0), (3.0, 4.0), (0.0, -2.0), (-2.0, 1.0))
    assert spec.baskets_xy[0] == (-4.0, 0.0)
    assert spec.baskets_xy[10] == (1.0, 5.0)
    assert len(spec.edges) == 42
    assert spec.edges[0] == (0, 1)
    assert spec.edges[-1] == (14, 15)


def test_assignment3_weights():
    spec = load_map(A3)
    weights = dict(zip(spec.edges, spec.edge_weights, strict=True))
    assert weights[(0, 1)] == 283  # |(2, 2)| = 2.828 m
    assert weights[(0, 3)] == 200
    assert weights[(1, 2)] == 224  # |(1, 2)| = 2.236 m
    assert weights[(1, 3)] == 447  # |(2, 4)| = 4.472 m
    assert weights[(13, 14)] == 224
    graph = spec.graph()
    assert graph.weight(1, 0) == 283
    for (i, j), w in weights.items():
        xi, yi = spec.nodes_xy[i]
        xj, yj = spec.nodes_xy[j]
        assert abs(w - 100 * math.hypot(xj - xi, yj - yi)) <= 0.5


def test_node_names():
    spec = load_map(A3)
    assert spec.node_name(0) == "start"
    assert node_name(2) == "area 2"
    assert node_name(basket_node(3)) == "basket of class 3 (X1_Y2_Z2_CHAMFER)"
    with pytest.raises(ValueError):
        node_name(16)


def test_crlf_tabs_spaces_and_trailing_blank_lines_accepted():
    reference = parse_map(A3_TEXT, "a3")
    lines = A3_TEXT.splitlines()
    lines[1] = "  2.0\t\t2.0  "
    lines[20] = "\t0 7 "
    messy = "\r\n".join(lines) + "\r\n\r\n   \n\t\n"
    spec = parse_map(messy, "a3")
    assert spec == reference


def test_byte_order_mark_accepted(tmp_path):
    path = tmp_path / "bom.txt"
    path.write_bytes(b"\xef\xbb\xbf" + A3_TEXT.encode())
    assert load_map(path).edges == parse_map(A3_TEXT).edges


def test_no_final_newline_accepted():
    assert parse_map(A3_TEXT.rstrip("\n")).edges == parse_map(A3_TEXT).edges


def test_whitespace_only_file_is_empty():
    with pytest.raises(MapFormatError) as info:
        parse_map(" \n\t\n", "blank")
    assert info.value.line is None


def test_numbers_in_other_notations():
    lines = A3_TEXT.splitlines()
    lines[1] = "+2 2e0"
    lines[2] = ".3E1 4."
    spec = parse_map("\n".join(lines))
    assert spec.areas_xy[:2] == ((2.0, 2.0), (3.0, 4.0))


@pytest.mark.parametrize("token", ["1_0", "0x10", "٣", "1,5", "--1", "1e", "."])
def test_odd_numbers_refused(token):
    lines = A3_TEXT.splitlines()
    lines[1] = f"{token} 2.0"
    with pytest.raises(MapFormatError) as info:
        parse_map("\n".join(lines))
    assert info.value.line == 2


def test_format_map_round_trip():
    spec = load_map(A3)
    again = parse_map(format_map(spec), spec.path)
    assert again == spec
    odd = MapSpec("odd", (0.1, -1e-7), spec.areas_xy, spec.baskets_xy, spec.edges)
    assert parse_map(format_map(odd), "odd") == odd


def test_decode_utf8_line_of_bad_byte():
    with pytest.raises(MapFormatError) as info:
        decode_utf8(b"0 0\n1 1\n\xc3(", "x")
    assert info.value.line == 3


_FAST = settings(
    max_examples=2000,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)


@_FAST
@given(st.text(alphabet=st.sampled_from("0123456789 .-+eEnaif\t\r\n\x00x_"), max_size=400) | st.text())
def test_random_text_only_raises_map_format_error(text):
    try:
        parse_map(text, "random")
    except MapFormatError as exc:
        assert exc.line is None or exc.line >= 1


_TOKENS = st.sampled_from(["", " ", "\t", "0", "1", "-1", "16", "15", "4.0", "nan", "inf", "1e999", "x", "0 1"])


@st.composite
def _mutated_map(draw):
    lines = A3_TEXT.splitlines()
    for _ in range(draw(st.integers(1, 4))):
        k = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["delete", "duplicate", "replace", "append", "swap", "insert"]))
        if action == "delete" and len(lines) > 1:
            del lines[k]
        elif action == "duplicate":
            lines.insert(k, lines[k])
        elif action == "replace":
            lines[k] = draw(_TOKENS) + " " + draw(_TOKENS)
        elif action == "append":
            lines[k] = lines[k] + draw(_TOKENS)
        elif action == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[k], lines[j] = lines[j], lines[k]
        else:
            lines.insert(k, draw(st.text(max_size=8)))
    return "\n".join(lines) + draw(st.sampled_from(["", "\n", "\r\n", "\n\n"]))


@_FAST
@given(_mutated_map())
def test_mutated_map_only_raises_map_format_error(text):
    try:
        spec = parse_map(text, "mutated")
    except MapFormatError as exc:
        assert exc.line is None or 1 <= exc.line <= text.count("\n") + 2
        return
    # Whatever parses is a well-formed map: it survives a round trip.
    assert parse_map(format_map(spec), "mutated") == spec


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(st.binary(max_size=64))
def test_random_bytes_only_raise_map_format_error(data):
    try:
        parse_map(decode_utf8(data, "bytes"), "bytes")
    except MapFormatError:
        pass
