"""The map.txt file of the report (section 2.0.3): start, areas, baskets and the route graph.

Layout, one item per line, tokens separated by spaces or tabs::

    x y            start position, metres (node 0)
    x y            x 4: the areas 1-4 (nodes 1-4)
    x y            x 11: the baskets; the basket of class c is the (c+1)-th (node 5 + c)
    M              number of edges
    from to        x M: an undirected edge between two node indexes

The parser is strict so that a bad file is refused before any simulation, with the line number and
what was expected there. It accepts CRLF line ends, spaces or tabs around tokens and trailing blank
lines; anything else unusual (blank lines in the middle, NaN, a repeated edge, a node that cannot be
reached from the start, a coordinate beyond :data:`COORDINATE_LIMIT_M`, ...) is a
:class:`~legocli.errors.MapFormatError`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from legocli.catalog import NUM_CLASSES, brick
from legocli.errors import MapFormatError
from legocli.formats.textfile import decode_utf8 as _decode_utf8
from legocli.formats.textfile import read_text
from legocli.planning.graph import Graph, distance_weight, reachable

NUM_AREAS = 4
"""Areas in every map."""
NUM_BASKETS = NUM_CLASSES
"""One basket per brick class."""
NUM_NODES = 1 + NUM_AREAS + NUM_BASKETS
"""Start, areas, baskets."""
START_NODE = 0
"""Node index of the start position."""
COORDINATE_LIMIT_M = 1000.0
"""Largest |x| or |y| of a map point, metres: a map spans at most 2 km a side, so distances and
edge weights stay exact integers far from any overflow (and a run across it ends within the
mission's time budget, see ``mission.max_mission_time_s``)."""

# ASCII digits only: float() would also take "1_0", "nan" or Arabic-Indic digits.
_NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_INT_RE = re.compile(r"[+-]?[0-9]+")
_NON_FINITE = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "+infinity", "-infinity"}


def area_node(area: int) -> int:
    """Node index of area ``area`` (1-4)."""
    if not 1 <= area <= NUM_AREAS:
        raise ValueError(f"area must be 1-{NUM_AREAS}, got {area}")
    return area


def basket_node(brick_class: int) -> int:
    """Node index of the basket of class ``brick_class`` (0-10)."""
    if not 0 <= brick_class < NUM_BASKETS:
        raise ValueError(f"brick class must be 0-{NUM_BASKETS - 1}, got {brick_class}")
    return 1 + NUM_AREAS + brick_class


def node_name(node: int) -> str:
    """Human-readable name of a node index, e.g. ``start``, ``area 2``, ``basket of class 3 (...)``."""
    if node == START_NODE:
        return "start"
    if 1 <= node <= NUM_AREAS:
        return f"area {node}"
    if 1 + NUM_AREAS <= node < NUM_NODES:
        c = node - 1 - NUM_AREAS
        return f"basket of class {c} ({brick(c).name})"
    raise ValueError(f"node index must be 0-{NUM_NODES - 1}, got {node}")


@dataclass(frozen=True)
class MapSpec:
    """A parsed map.txt.

    Attributes:
        path: the file it came from (for messages).
        start_xy: start position (x, y), metres, world frame.
        areas_xy: centres (x, y) of areas 1-4, metres.
        baskets_xy: positions (x, y) of the baskets of classes 0-10, metres.
        edges: undirected edges ``(i, j)`` between node indexes, in file order.
    """

    path: str
    start_xy: tuple[float, float]
    areas_xy: tuple[tuple[float, float], ...]
    baskets_xy: tuple[tuple[float, float], ...]
    edges: tuple[tuple[int, int], ...]

    @property
    def nodes_xy(self) -> tuple[tuple[float, float], ...]:
        """Positions of all nodes by index: start, areas 1-4, baskets of classes 0-10, metres."""
        return (self.start_xy, *self.areas_xy, *self.baskets_xy)

    def node_name(self, node: int) -> str:
        """Human-readable name of a node index (see :func:`node_name`)."""
        return node_name(node)

    @property
    def edge_weights(self) -> tuple[int, ...]:
        """Integer weight round(100 * distance) of each edge, aligned with :attr:`edges`."""
        nodes = self.nodes_xy
        return tuple(distance_weight(nodes[i], nodes[j]) for i, j in self.edges)

    def graph(self) -> Graph:
        """The weighted route graph."""
        return Graph(NUM_NODES, [(i, j, w) for (i, j), w in zip(self.edges, self.edge_weights, strict=True)])


def _point_label(index: int) -> str:
    """What the index-th coordinate line (0-based) holds."""
    if index == 0:
        return "the start"
    if index <= NUM_AREAS:
        return f"area {index}"
    c = index - 1 - NUM_AREAS
    return f"the basket of class {c} (basket {c + 1} of {NUM_BASKETS})"


def _lines(text: str, path: str) -> list[str]:
    """The lines of ``text`` without line ends, trailing blank lines removed."""
    if text.startswith("\ufeff"):
        text = text[1:]  # a UTF-8 byte order mark written by some Windows editors
    lines = text.replace("\r\n", "\n").split("\n")
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise MapFormatError(path, None, "the file is empty; expected the start position 'x y' on line 1")
    for number, line in enumerate(lines, start=1):
        if "\r" in line:
            raise MapFormatError(path, number, "stray carriage return; expected LF or CRLF line ends")
        if not line.strip():
            raise MapFormatError(path, number, "blank line; blank lines are allowed only at the end")
    return lines


def _parse_point(line: str | None, number: int, label: str, path: str) -> tuple[float, float]:
    expected = f"expected two numbers 'x y' for {label}"
    if line is None:
        raise MapFormatError(path, number, f"{expected}, got the end of the file")
    tokens = line.split()
    if len(tokens) != 2:
        hint = ""
        if len(tokens) == 1 and _INT_RE.fullmatch(tokens[0]):
            hint = f" (a map has {NUM_AREAS} area lines and {NUM_BASKETS} basket lines before the edge count)"
        raise MapFormatError(path, number, f"{expected}, got {line.strip()!r}{hint}")
    values = []
    for token in tokens:
        if token.lower() in _NON_FINITE:
            raise MapFormatError(path, number, f"expected two finite numbers 'x y' for {label}, got {token!r}")
        if not _NUMBER_RE.fullmatch(token):
            raise MapFormatError(path, number, f"{expected}, got {token!r}")
        value = float(token)
        if not math.isfinite(value):
            raise MapFormatError(
                path, number, f"expected two finite numbers 'x y' for {label}, got {token!r} (overflows)"
            )
        if abs(value) > COORDINATE_LIMIT_M:
            raise MapFormatError(
                path,
                number,
                f"expected coordinates within {COORDINATE_LIMIT_M:g} m of the origin (|x|, |y| <= "
                f"{COORDINATE_LIMIT_M:g}) for {label}, got {token!r}",
            )
        values.append(value)
    return (values[0], values[1])


def _parse_edge(line: str, number: int, k: int, count: int, path: str) -> tuple[int, int]:
    expected = f"expected two node indexes 'from to' (integers 0-{NUM_NODES - 1}) for edge {k} of {count}"
    tokens = line.split()
    if len(tokens) != 2:
        raise MapFormatError(path, number, f"{expected}, got {line.strip()!r}")
    nodes = []
    for token in tokens:
        if not _INT_RE.fullmatch(token):
            raise MapFormatError(path, number, f"{expected}, got {token!r}, not an integer")
        node = int(token)
        if not 0 <= node < NUM_NODES:
            raise MapFormatError(path, number, f"{expected}, got {node}, out of range")
        nodes.append(node)
    i, j = nodes
    if i == j:
        raise MapFormatError(path, number, f"{expected}, got {i} {j}, a self-loop on {node_name(i)}")
    return (i, j)


def parse_map(text: str, path: str | Path = "<map>") -> MapSpec:
    """Parse the content of a map.txt.

    Args:
        text: the file's content.
        path: where it came from, for messages.

    Returns:
        The map.

    Raises:
        MapFormatError: with the 1-based line number (or None when the problem is the file as a
            whole) and what was expected.
    """
    path = str(path)
    lines = _lines(text, path)
    num_points = 1 + NUM_AREAS + NUM_BASKETS
    points = []
    for index in range(num_points):
        line = lines[index] if index < len(lines) else None
        points.append(_parse_point(line, index + 1, _point_label(index), path))

    count_number = num_points + 1
    count_expected = "expected the number of edges M (a non-negative integer)"
    if len(lines) < count_number:
        raise MapFormatError(path, count_number, f"{count_expected}, got the end of the file")
    count_line = lines[count_number - 1].strip()
    if not _INT_RE.fullmatch(count_line) or int(count_line) < 0:
        raise MapFormatError(path, count_number, f"{count_expected}, got {count_line!r}")
    count = int(count_line)

    edge_lines = lines[count_number:]
    if len(edge_lines) < count:
        raise MapFormatError(
            path,
            count_number + len(edge_lines) + 1,
            f"expected edge {len(edge_lines) + 1} of {count} 'from to' (edge count on line {count_number}), "
            "got the end of the file",
        )
    if len(edge_lines) > count:
        extra = count_number + count + 1
        raise MapFormatError(
            path,
            extra,
            f"expected the end of the file after {count} edges (edge count on line {count_number}), "
            f"got {lines[extra - 1].strip()!r}",
        )

    edges: list[tuple[int, int]] = []
    first_line: dict[frozenset[int], int] = {}
    for k, line in enumerate(edge_lines, start=1):
        number = count_number + k
        i, j = _parse_edge(line, number, k, count, path)
        key = frozenset((i, j))
        if key in first_line:
            raise MapFormatError(
                path,
                number,
                f"expected a new edge, got {i} {j}, the same edge as line {first_line[key]}",
            )
        first_line[key] = number
        edges.append((i, j))

    spec = MapSpec(
        path=path,
        start_xy=points[0],
        areas_xy=tuple(points[1 : 1 + NUM_AREAS]),
        baskets_xy=tuple(points[1 + NUM_AREAS :]),
        edges=tuple(edges),
    )
    connected = reachable(spec.graph(), START_NODE)
    unreachable = [n for n in range(NUM_NODES) if n not in connected]
    if unreachable:
        names = ", ".join(f"{node_name(n)} (node {n})" for n in unreachable)
        raise MapFormatError(
            path,
            count_number,
            f"expected every node reachable from the start; not reachable: {names}",
        )
    return spec


def load_map(path: str | Path) -> MapSpec:
    """Read and parse a map.txt file (UTF-8).

    Raises:
        MapFormatError: for a missing or unreadable file (line None), bytes that are not UTF-8
            (the line of the first bad byte) or any format error of :func:`parse_map`.
    """
    return parse_map(read_text(path, MapFormatError, "a map.txt file"), str(path))


def decode_utf8(data: bytes, path: str) -> str:
    """Decode a map file's bytes as UTF-8.

    Raises:
        MapFormatError: at the line of the first byte that is not UTF-8.
    """
    return _decode_utf8(data, path, MapFormatError)


def format_map(spec: MapSpec) -> str:
    """The map.txt text of ``spec``; :func:`parse_map` of it gives ``spec`` back (floats as repr)."""
    lines = [f"{float(x)!r} {float(y)!r}" for x, y in spec.nodes_xy]
    lines.append(str(len(spec.edges)))
    lines.extend(f"{i} {j}" for i, j in spec.edges)
    return "\n".join(lines) + "\n"
