"""Property tests of the map parser: whatever the input, a MapSpec or a MapFormatError, never a traceback."""

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from time_limit import within

from legocli.errors import MapFormatError
from legocli.formats.mapfile import COORDINATE_LIMIT_M, NUM_NODES, MapSpec, decode_utf8, format_map, parse_map
from legocli.mission.runner import default_map

FUZZ = settings(
    max_examples=600, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)
VALID_LINES = default_map(3).read_text(encoding="utf-8").splitlines()

TOKENS = st.one_of(
    st.sampled_from(["0", "-1", "15", "16", "1e309", "nan", "inf", "-0.0", ".5", "1_0", "١", "0x1", "", " ", "\t"]),
    st.sampled_from(["1e308", "-1e308", "1000", "-1000", "1000.0000001", "1001", "1e3", "1e-320", "-999.99999999"]),
    st.integers(-100, 100).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=6),
)


def _parse(text: str) -> MapSpec | None:
    """parse_map, with a MapFormatError (the only allowed failure) as None; checks the error's fields.

    A map that parses has its coordinates in range and its graph's weights computed; every case ends
    within 5 s.
    """
    try:
        with within(5.0):
            spec = parse_map(text, "fuzz.txt")
            spec.graph()
    except MapFormatError as err:
        assert err.path == "fuzz.txt"
        assert err.line is None or 1 <= err.line <= text.count("\n") + 2
        assert str(err).startswith("fuzz.txt")
        return None
    assert len(spec.nodes_xy) == NUM_NODES
    assert all(math.isfinite(v) and abs(v) <= COORDINATE_LIMIT_M for xy in spec.nodes_xy for v in xy)
    return spec


@FUZZ
@given(st.text(max_size=400))
def test_any_text(text):
    _parse(text)


@FUZZ
@given(st.lists(st.lists(TOKENS, max_size=4).map(" ".join), max_size=40).map("\n".join))
def test_lines_of_number_like_tokens(text):
    _parse(text)


@st.composite
def mutated_map(draw):
    """The shipped map with a few random edits: lines dropped, repeated, swapped, or a token replaced."""
    lines = list(VALID_LINES)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["drop", "repeat", "swap", "token", "blank", "crlf", "cr", "append"]))
        k = draw(st.integers(0, len(lines) - 1)) if lines else 0
        if not lines:
            lines.append(draw(TOKENS))
        elif op == "drop":
            del lines[k]
        elif op == "repeat":
            lines.insert(k, lines[k])
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[k], lines[j] = lines[j], lines[k]
        elif op == "token":
            tokens = lines[k].split() or [""]
            tokens[draw(st.integers(0, len(tokens) - 1))] = draw(TOKENS)
            lines[k] = " ".join(tokens)
        elif op == "blank":
            lines.insert(k, draw(st.sampled_from(["", " ", "\t"])))
        elif op == "crlf":
            lines[k] += "\r"
        elif op == "cr":
            lines[k] = lines[k].replace(" ", "\r", 1)
        else:
            lines.append(draw(TOKENS))
    return "\n".join(lines) + draw(st.sampled_from(["", "\n", "\n\n", "\r\n"]))


@FUZZ
@given(mutated_map())
def test_mutated_shipped_map(text):
    _parse(text)


@FUZZ
@given(st.binary(max_size=300))
def test_any_bytes(data):
    try:
        text = decode_utf8(data, "fuzz.txt")
    except MapFormatError:
        return
    _parse(text)


COORD = st.floats(-50, 50, allow_nan=False)


@st.composite
def valid_map(draw):
    nodes = draw(st.lists(st.tuples(COORD, COORD), min_size=NUM_NODES, max_size=NUM_NODES))
    # A spanning tree from the start keeps every node reachable; extra edges on top.
    order = draw(st.permutations(range(1, NUM_NODES)))
    edges, seen = [], [0]
    for node in order:
        edges.append((draw(st.sampled_from(seen)), node))
        seen.append(node)
    extra = draw(st.lists(st.tuples(st.integers(0, NUM_NODES - 1), st.integers(0, NUM_NODES - 1)), max_size=10))
    keys = {frozenset(e) for e in edges}
    for i, j in extra:
        if i != j and frozenset((i, j)) not in keys:
            keys.add(frozenset((i, j)))
            edges.append((i, j))
    return MapSpec("fuzz.txt", nodes[0], tuple(nodes[1:5]), tuple(nodes[5:]), tuple(edges))


@FUZZ
@given(valid_map())
def test_valid_maps_round_trip(spec):
    assert parse_map(format_map(spec), "fuzz.txt") == spec


EXTREME = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([1e308, -1e308, 1000.0, -1000.0, 1000.0000001, 5e-324, 1e16, 999.9999999999999]),
    COORD,
)


@settings(FUZZ, max_examples=200)
@given(valid_map(), st.lists(st.tuples(st.integers(0, NUM_NODES - 1), st.integers(0, 1), EXTREME), max_size=4))
def test_extreme_coordinates_refused_with_their_line(spec, edits):
    """Any finite coordinate: in range, the map parses and its weights are exact integers; out of
    range, a MapFormatError on the line of the first coordinate out of range."""
    nodes = [list(xy) for xy in spec.nodes_xy]
    for node, axis, value in edits:
        nodes[node][axis] = value
    spec = MapSpec(spec.path, tuple(nodes[0]), tuple(map(tuple, nodes[1:5])), tuple(map(tuple, nodes[5:])), spec.edges)
    text = format_map(spec)
    bad = [k for k, xy in enumerate(spec.nodes_xy) if any(abs(v) > COORDINATE_LIMIT_M for v in xy)]
    if not bad:
        parsed = _parse(text)
        assert parsed == spec
        assert all(isinstance(w, int) and 0 <= w <= 300_000 for w in parsed.edge_weights)
        return
    with pytest.raises(MapFormatError) as info:
        parse_map(text, "fuzz.txt")
    assert info.value.line == bad[0] + 1
    assert "expected coordinates within 1000 m of the origin" in info.value.message
