"""Tests of legocli.planning.graph: Dijkstra known answers, errors, the assignment 3 map."""

from __future__ import annotations

import itertools

import pytest

from legocli.config import MAPS_DIR
from legocli.errors import PlanningError
from legocli.formats.mapfile import basket_node, load_map
from legocli.planning.graph import Graph, dijkstra, distance_weight, path_weight, reachable, shortest_path


@pytest.fixture
def diamond() -> Graph:
    #    1
    #  1/ \5
    #  0   3 -2- 4      5 (isolated)
    #  4\ /1
    #    2
    return Graph(6, [(0, 1, 1), (0, 2, 4), (1, 3, 5), (2, 3, 1), (3, 4, 2)])


def test_distance_weight_rounds_half_up():
    assert distance_weight((0, 0), (3, 4)) == 500
    assert distance_weight((0, 0), (2, 2)) == 283
    assert distance_weight((0, 0), (0.005, 0)) == 1  # 0.5 rounds up, not to even
    assert distance_weight((1, 1), (1, 1)) == 0


def test_dijkstra_known_answer(diamond):
    dist, prev = dijkstra(diamond, 0)
    assert dist == {0: 0, 1: 1, 2: 4, 3: 5, 4: 7}
    assert prev == {1: 0, 2: 0, 3: 2, 4: 3}
    assert 5 not in dist


def test_dijkstra_tie_keeps_first_found():
    # Two paths of cost 2 to node 3; node 1 is settled before node 2, so its path wins.
    g = Graph(4, [(0, 1, 1), (0, 2, 1), (1, 3, 1), (2, 3, 1)])
    assert shortest_path(g, 0, 3) == [0, 1, 3]
    assert shortest_path(g, 3, 0) == [3, 1, 0]


def test_shortest_path(diamond):
    assert shortest_path(diamond, 0, 4) == [0, 2, 3, 4]
    assert shortest_path(diamond, 4, 0) == [4, 3, 2, 0]
    assert shortest_path(diamond, 1, 1) == [1]
    assert path_weight(diamond, [0, 2, 3, 4]) == 7
    assert path_weight(diamond, [1]) == 0


def test_unreachable_raises(diamond):
    with pytest.raises(PlanningError, match="cannot be reached"):
        shortest_path(diamond, 0, 5)
    assert reachable(diamond, 0) == frozenset({0, 1, 2, 3, 4})
    assert reachable(diamond, 5) == frozenset({5})


def test_unknown_nodes_and_edges(diamond):
    with pytest.raises(PlanningError):
        dijkstra(diamond, 6)
    with pytest.raises(PlanningError):
        shortest_path(diamond, 0, -1)
    with pytest.raises(PlanningError, match="no edge"):
        diamond.weight(0, 4)
    with pytest.raises(PlanningError):
        path_weight(diamond, [0, 4])


def test_graph_accessors(diamond):
    assert diamond.num_nodes == 6
    assert diamond.neighbours(3) == ((1, 5), (2, 1), (4, 2))
    assert diamond.weight(3, 1) == diamond.weight(1, 3) == 5
    assert diamond.has_edge(4, 3) and not diamond.has_edge(0, 3) and not diamond.has_edge(9, 0)
    assert diamond.edges[0] == (0, 1, 1)


@pytest.mark.parametrize(
    "edges",
    [[(0, 0, 1)], [(0, 3, 1)], [(0, 1, -1)], [(0, 1, 1.5)], [(0, 1, 1), (1, 0, 2)]],
)
def test_bad_graphs_refused(edges):
    with pytest.raises(ValueError):
        Graph(3, edges)


def test_from_positions():
    g = Graph.from_positions([(0, 0), (3, 4), (3, 0)], [(0, 1), (1, 2)])
    assert g.weight(0, 1) == 500
    assert g.weight(1, 2) == 400
    with pytest.raises(ValueError):
        Graph.from_positions([(0, 0)], [(0, 1)])


def _brute_force_cost(graph: Graph, a: int, b: int) -> int | None:
    # Every simple path, for checking Dijkstra on a small graph.
    best = None
    others = [n for n in range(graph.num_nodes) if n not in (a, b)]
    for k in range(len(others) + 1):
        for middle in itertools.permutations(others, k):
            path = [a, *middle, b]
            if all(graph.has_edge(i, j) for i, j in zip(path, path[1:], strict=False)):
                cost = path_weight(graph, path)
                best = cost if best is None else min(best, cost)
    return best


def test_assignment3_known_answers():
    spec = load_map(MAPS_DIR / "assignment3.txt")
    g = spec.graph()
    dist, _ = dijkstra(g, 0)
    assert set(dist) == set(range(16))
    # start -> area 2 (3, 4): via area 1 (2, 2) = 283 + 224 beats 0-11 (4, 1) + 11-2 = 412 + 316.
    assert shortest_path(g, 0, 2) == [0, 1, 2]
    assert dist[2] == 507
    # start -> basket of class 3 (-1, -4): 0-7 (-2, -1) then 7-8, or 0-3 (0, -2) then 3-8.
    assert dist[basket_node(3)] == min(224 + 316, 200 + 224)
    assert shortest_path(g, 0, basket_node(3)) == [0, 3, 8]
    assert shortest_path(g, 2, 0) == [2, 1, 0]


def test_assignment3_matches_brute_force_on_a_subgraph():
    spec = load_map(MAPS_DIR / "assignment3.txt")
    keep = list(range(8))  # start, areas and the baskets of classes 0-2: few enough to enumerate paths
    edges = [(i, j) for i, j in spec.edges if i in keep and j in keep]
    g = Graph.from_positions([spec.nodes_xy[n] for n in keep], edges)
    for a in keep:
        dist, _ = dijkstra(g, a)
        for b in keep:
            expected = 0 if a == b else _brute_force_cost(g, a, b)
            assert dist.get(b) == expected
            if expected is not None:
                assert path_weight(g, shortest_path(g, a, b)) == expected
