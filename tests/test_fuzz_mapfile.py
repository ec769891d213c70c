"""Property tests of the map parser: whatever the input, a MapSpec or a MapFormatError, never a traceback."""

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocli.errors import MapFormatError
from legocli.formats.mapfile import NUM_NODES, MapSpec, decode_utf8, format_map, parse_map
from legocli.mission.runner import default_map

FUZZ = settings(
    max_examples=600, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)
VALID_LINES = default_map(3).read_text(encoding="utf-8").splitlines()

TOKENS = st.one_of(
    st.sampled_from(["0", "-1", "15", "16", "1e309", "nan", "inf", "-0.0", ".5", "1_0", "١", "0x1", "", " ", "\t"]),
    st.integers(-100, 100).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=6),
)


def _parse(text: str) -> MapSpec | None:
    """parse_map, with a MapFormatError (the only allowed failure) as None; checks the error's fields."""
    try:
        spec = parse_map(text, "fuzz.txt")
    except MapFormatError as err:
        assert err.path == "fuzz.txt"
        assert err.line is None or 1 <= err.line <= text.count("\n") + 2
        assert str(err).startswith("fuzz.txt")
        return None
    assert len(spec.nodes_xy) == NUM_NODES
    assert all(math.isfinite(v) for xy in spec.nodes_xy for v in xy)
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
