"""The mission layer's shape: small modules, no import cycle through it, nothing else asking which assignment."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "legocli"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _imports(name: str) -> set[str]:
    """Every legocli module ``name`` imports, at module level or inside functions."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(
                    package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else [])
                )
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
        else:
            continue
        out |= {t for t in targets if t in MODULES and t != name}
    return out


def _cycles() -> list[set[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    graph = {m: _imports(m) for m in MODULES}
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(component)

    for m in sorted(graph):
        if m not in index:
            visit(m)
    return out


def test_no_import_cycle_goes_through_the_mission_or_planning_layers():
    for component in _cycles():
        assert not any(m.startswith(("legocli.mission", "legocli.planning")) for m in component), component


@pytest.mark.parametrize("name", sorted(m for m in MODULES if m.startswith("legocli.mission")))
def test_mission_modules_are_at_most_400_lines(name):
    assert len(MODULES[name].read_text().splitlines()) <= 400


def _is_assignment(node: ast.AST) -> bool:
    name = node.id if isinstance(node, ast.Name) else node.attr if isinstance(node, ast.Attribute) else ""
    return name == "assignment"


def _is_literal(node: ast.AST) -> bool:
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return all(_is_literal(e) for e in node.elts)
    return isinstance(node, ast.Constant) and isinstance(node.value, int)


def test_only_the_missions_ask_which_assignment_a_run_is():
    """A comparison of the assignment with a number (``assignment == 3``, ``assignment in (1, 2)``,
    ``result.assignment >= 2``) belongs in a mission's own module; everywhere else asks the mission."""
    offenders = []
    for name, path in MODULES.items():
        if name.startswith("legocli.mission.missions"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Compare):
                sides = [node.left, *node.comparators]
                if any(_is_assignment(x) for x in sides) and any(_is_literal(x) for x in sides):
                    offenders.append(f"{path.relative_to(PACKAGE)}:{node.lineno}")
    assert offenders == []


def test_a_world_of_an_assignment_with_no_mission_is_one_line_exit_2(tmp_path):
    import json

    from click.testing import CliRunner

    from legocli.cli import cli
    from legocli.config import MAPS_DIR
    from legocli.formats.world import WorldSpec, save_world

    text = (MAPS_DIR / "assignment3.txt").read_text()
    world = tmp_path / "w.json"
    save_world(world, WorldSpec(3, 0, "maps/assignment3.txt", text, 0.15, True, ()))
    data = json.loads(world.read_text())
    data["assignment"] = 7
    world.write_text(json.dumps(data))
    result = CliRunner().invoke(cli, ["run", "-a", "3", "--world", str(world), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [
        f"legocli: error: {world}: world is for assignment 7, which has no mission (1, 2, 3)"
    ]
