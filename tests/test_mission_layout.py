"""The mission layer's shape: nothing outside missions/ asks which assignment a run is.

Cycles and module sizes are held for every module by test_layers.py and test_module_size.py.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "legocli"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}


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
