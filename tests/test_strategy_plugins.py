"""Strategies that plug in: specs, loading, the decision contract, the example file, bad input."""

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from legocli.cli import cli
from legocli.config import MAPS_DIR
from legocli.errors import PlanningError, StrategyError
from legocli.formats.mapfile import load_map
from legocli.mission.sampling import sample_assignment3
from legocli.mission.strategies import load_strategy, resolve_spec
from legocli.planning.dry_run import dry_run
from legocli.planning.graph import path_weight
from legocli.planning.strategy import (
    Decision,
    NodeRoles,
    StrategyState,
    check_decision,
    greedy_decision,
    make_decision,
    plan_decision,
)

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "examples" / "explore_first.py"
SHIPPED = load_map(MAPS_DIR / "assignment3.txt")
GRAPH = SHIPPED.graph()
ROLES = NodeRoles.report_layout()
BAD = """
from legocli.planning.strategy import Decision, make_decision


def unknown_node(graph, state, roles):
    return Decision("explore", 99, (state.node, 99), (), None, None, 0)


def pick_unexplored(graph, state, roles):
    return Decision("pick", roles.area_node(1), (state.node, roles.area_node(1)), (), 1, 0, 0)


def explore_area_1_forever(graph, state, roles):
    return make_decision(graph, roles, state, "explore", roles.area_node(1))


def raises(graph, state, roles):
    raise ZeroDivisionError("oops")


NOT_CALLABLE = 3
"""


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def _one_line(result) -> str:
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, result.output
    assert "Traceback" not in result.output
    return lines[0]


# --- loading ------------------------------------------------------------------------------------
def test_built_ins_and_a_module_spec_load():
    assert load_strategy("greedy") is greedy_decision
    assert load_strategy("plan") is plan_decision
    assert load_strategy("legocli.planning.strategy:plan_decision") is plan_decision


def test_a_file_spec_is_made_absolute_and_loads(tmp_path, monkeypatch):
    _write(tmp_path, "mine.py", BAD)
    monkeypatch.chdir(tmp_path)
    spec = resolve_spec("mine.py:raises")
    assert spec == f"{tmp_path.resolve() / 'mine.py'}:raises"
    assert callable(load_strategy(spec))
    assert load_strategy(spec) is load_strategy(spec)  # loaded once per process


@pytest.mark.parametrize(
    ("spec", "fragment"),
    [
        ("greedyy", "expected greedy, plan, FILE.py:NAME or package.module:NAME"),
        ("{dir}/nope.py:f", "no such file"),
        ("{dir}/bad.py:missing", "has no 'missing'"),
        ("{dir}/bad.py:NOT_CALLABLE", "is a int, not a callable strategy"),
        ("{dir}/broken.py:f", "cannot load"),
        ("no_such_package.mod:f", "no module named 'no_such_package'"),
        ("{dir}/bad.py:", "expected greedy, plan"),
    ],
)
def test_bad_specs_are_one_clear_error(tmp_path, spec, fragment):
    _write(tmp_path, "bad.py", BAD)
    _write(tmp_path, "broken.py", "def f(:\n")
    with pytest.raises(StrategyError) as info:
        load_strategy(spec.format(dir=tmp_path))
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("command", "flag", "named"),
    [
        ("run", "--strategy", "--strategy"),
        ("sweep", "--strategy", "--strategy"),
        ("run", "--set", "mission.strategy"),
        ("sweep", "--grid", "--grid mission.strategy"),
    ],
)
def test_a_bad_strategy_is_exit_2_and_one_line(tmp_path, command, flag, named):
    out = tmp_path / "out"
    spec = f"{tmp_path}/nope.py:f"
    value = (
        spec
        if flag == "--strategy"
        else f"mission.strategy={spec}"
        if flag == "--set"
        else f"mission.strategy=greedy,{spec}"
    )
    result = CliRunner().invoke(cli, [command, flag, value, "--out", str(out)])
    assert result.exit_code == 2, result.output
    line = _one_line(result)
    assert f"{named} {spec}: no such file" in line
    assert not out.exists()


# --- the contract -------------------------------------------------------------------------------
def test_make_decision_fills_path_explore_and_cost():
    start = StrategyState(node=0)
    d = make_decision(GRAPH, ROLES, start, "explore", ROLES.area_node(3))
    assert d.path[0] == 0 and d.path[-1] == ROLES.area_node(3)
    assert d.explore[-1] == 3 and d.area == 3 and d.brick_class is None
    assert d.path_cost == path_weight(GRAPH, d.path) > 0
    done = make_decision(GRAPH, ROLES, start, "done", 0)
    assert (done.path, done.explore, done.path_cost) == ((0,), (), 0)


@pytest.mark.parametrize(
    ("state", "args", "fragment"),
    [
        (StrategyState(node=0), ("explore", 99), "not a node"),
        (StrategyState(node=0), ("pick", 1, 3), "has not been explored"),
        (StrategyState(node=0, visited=frozenset({1})), ("explore", 1), "explored already"),
        (StrategyState(node=0, visited=frozenset({1}), remaining={1: (2,)}), ("pick", 1, 5), "no brick of class 5"),
        (StrategyState(node=0), ("deliver", 5, 0), "no brick is carried"),
        (StrategyState(node=0, carried_class=2), ("deliver", 5, 2), "goes to its basket"),
        (StrategyState(node=0, carried_class=2), ("pick", 1, 2), "has not been explored"),
        (StrategyState(node=0), ("done", 3), "current node"),
        (StrategyState(node=0), ("explore", 5), "not an area"),
        (StrategyState(node=0), ("wander", 1), "unknown action"),
    ],
)
def test_invalid_decisions_are_planning_errors(state, args, fragment):
    with pytest.raises(PlanningError) as info:
        make_decision(GRAPH, ROLES, state, *args)
    assert fragment in str(info.value)


def test_check_decision_refuses_a_hand_made_decision_that_does_not_add_up():
    start = StrategyState(node=0)
    good = make_decision(GRAPH, ROLES, start, "explore", ROLES.area_node(2))
    check_decision(GRAPH, ROLES, start, good)
    bad = [
        "explore",
        Decision("explore", good.target, good.path, good.explore, good.area, None, good.path_cost + 1),
        Decision("explore", good.target, good.path, (), good.area, None, good.path_cost),
        Decision("explore", good.target, (0, good.target), good.explore, good.area, None, good.path_cost),
        Decision("explore", good.target, good.path[1:], good.explore, good.area, None, good.path_cost),
    ]
    for decision in bad:
        with pytest.raises(PlanningError):
            check_decision(GRAPH, ROLES, start, decision)


def _worlds(count):
    for seed in range(count):
        bricks = sample_assignment3(SHIPPED, 0.15, np.random.default_rng(seed))
        by_area = {}
        for b in bricks:
            by_area.setdefault(b.area, []).append(b.brick_class)
        yield by_area


def test_the_example_strategy_delivers_every_brick_of_200_worlds():
    strategy = load_strategy(f"{EXAMPLE}:explore_first")
    for by_area in _worlds(200):
        run = dry_run(strategy, GRAPH, by_area, ROLES)
        assert sorted(run.delivered) == sorted((a, c) for a, cs in by_area.items() for c in cs)
        assert sorted(run.explored) == [1, 2, 3, 4]
        # It explores everything before the first pick.
        kinds = [d.action for d in run.decisions]
        if "pick" in kinds and "explore" in kinds:
            assert max(i for i, k in enumerate(kinds) if k == "explore") < kinds.index("pick")


def test_the_built_in_strategies_pass_the_mission_checks_on_40_worlds():
    for by_area in _worlds(40):
        for name in ("greedy", "plan"):
            dry_run(name, GRAPH, by_area, ROLES)  # every decision goes through check_decision


# --- end to end (slow) --------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "fragment"),
    [("unknown_node", "not a node of the graph"), ("explore_area_1_forever", "explored already")],
)
def test_an_invalid_decision_ends_the_run_with_exit_1(tmp_path, name, fragment):
    from legocli.trace.reader import read_trace

    strategies = _write(tmp_path, "bad.py", BAD)
    out = tmp_path / "out"
    args = ["run", "-a", "3", "-s", "30", "--strategy", f"{strategies}:{name}", "--out", str(out), "--quiet"]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 1, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["strategy"] == f"{strategies.resolve()}:{name}"
    [failure] = summary["failures"]
    assert failure.startswith("planning: ") and fragment in failure
    assert read_trace(out / "trace.mcap").metadata["strategy"] == summary["strategy"]


@pytest.mark.slow
def test_the_example_strategy_runs_in_the_workers_of_a_sweep(tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)  # the README's relative spec
    out = tmp_path / "sweep"
    spec = "examples/explore_first.py:explore_first"
    args = ["sweep", "-a", "3", "--start-seed", "28", "--seeds", "1", "--jobs", "1", "--strategy", spec]
    result = CliRunner().invoke(cli, [*args, "--out", str(out), "--quiet"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "seed-28" / "summary.json").read_text())
    assert summary["strategy"] == f"{EXAMPLE}:explore_first"
    assert summary["completed"] and summary["success"], summary["failures"]
    assert sorted(s["area"] for s in summary["stops"]) == [1, 2, 3, 4]
