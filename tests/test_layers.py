"""The architecture's import rules, read from the source with ``ast`` (nothing is imported).

Every ``import`` counts, at module level or inside a function (a lazy import is a dependency all the
same). The rules: no import cycle between any two modules of legocli; imports between packages
follow the table :data:`MAY_IMPORT` (the README's "Layout" says it in prose); the pure layers
import nothing heavier than numpy; only ``sim/`` imports pybullet; ``cli.py`` imports no heavy
library at module level.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "legocli"
HEAVY = {"pybullet", "pinocchio", "pin", "cv2", "torch", "mcap", "rich", "click", "scipy"}
PURE_LAYERS = ("geometry", "planning", "control")

CLI = "cli"
"""The CLI shell: ``cli.py``, ``__main__.py`` and every package's ``command.py`` (the click command
that lives beside the package it drives, e.g. ``sweep/command.py``)."""
VERSION = "version"
"""``legocli/__init__.py``: the package's ``__version__``."""

MAY_IMPORT: dict[str, set[str]] = {
    # the shell, and the tools above the mission
    CLI: {"cli_support", "cli_config", "cli_options", "learning", "sweep", "mission", "sim", "trace", "perception"}
    | {"formats", "config", "resources", "catalog", "errors", VERSION},
    "learning": {"mission", "sim", "perception", "formats", "geometry", "config", "catalog", "errors"},
    "sweep": {"mission", "trace", "formats", "config", "catalog", "errors"},
    # the mission, over the subsystems
    "mission": {"sim", "planning", "control", "kinematics", "perception", "formats", "trace", "geometry"}
    | {"config", "resources", "catalog", "errors", VERSION},
    # the subsystems: sim reads the trace's kinematic-state type; trace never imports sim or mission
    "sim": {"kinematics", "trace", "formats", "geometry", "config", "catalog", "errors"},
    "trace": {"formats", "geometry", "config", "catalog", "errors", VERSION},
    "perception": {"assets", "geometry", "config", "resources", "catalog", "errors"},
    "kinematics": {"geometry", "config", "errors"},
    # formats checks world files against the bricks' collision hulls (assets), as the physics sees them
    "formats": {"assets", "planning", "geometry", "config", "catalog", "errors"},
    "planning": {"geometry", "config", "catalog", "errors"},
    "control": {"geometry", "errors"},
    # pure numpy below them
    "assets": {"catalog", "config"},
    "geometry": {"errors"},
    # the base every layer may stand on
    "cli_support": {"errors"},
    "cli_config": set(),
    "cli_options": {"config"},
    "config": {"control", "resources", "errors"},
    "resources": {"errors"},
    "catalog": set(),
    "errors": set(),
    VERSION: set(),
}
"""Who may import whom, between legocli's packages and top-level modules ("units"). A unit's own
modules import each other freely (cycles aside). ``config`` derives its physics steps per control
step from ``control.timing``, so ``control`` (and ``geometry`` below it) must not import config."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports_in(source: str, module: str, is_package: bool, known: set[str] | dict) -> list[str]:
    """Every module name an ``import`` in ``source`` names, lazy ones included, made absolute.

    Args:
        source: Python source of the module ``module``.
        is_package: whether it is a package's ``__init__.py`` (relative imports start there).
        known: the modules that exist, to tell ``from pkg import sub`` (a module) from a name of pkg.
    """
    package = module if is_package else module.rpartition(".")[0]
    names = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(anchor + ([node.module] if node.module else []))
            names += [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
    return names


def _imported_names(path: Path) -> list[str]:
    return _imports_in(path.read_text(), _module_name(path), path.name == "__init__.py", _modules())


@cache
def _graph() -> dict[str, set[str]]:
    """legocli module -> the legocli modules it imports (the longest known prefix of each name)."""
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        targets = set()
        for imported in _imported_names(path):
            while imported and imported not in modules:
                imported = imported.rpartition(".")[0]
            if imported and imported != name:
                targets.add(imported)
        graph[name] = targets
    return graph


def _unit(module: str) -> str:
    parts = module.split(".")[1:]
    if not parts:
        return VERSION
    if parts[0] in ("cli", "__main__") or parts[-1] == "command":
        return CLI
    return parts[0]


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycle_between_modules_lazy_imports_included():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_imports_between_packages_follow_the_table():
    wrong = sorted(
        f"{a} -> {b} ({_unit(a)} may not import {_unit(b)})"
        for a, targets in _graph().items()
        for b in targets
        if _unit(a) != _unit(b) and _unit(b) not in MAY_IMPORT[_unit(a)]
    )
    assert not wrong, "\n".join(wrong)


def test_the_table_names_every_unit_and_has_no_cycle():
    units = {_unit(m) for m in _modules()}
    assert units == set(MAY_IMPORT), f"units without a row: {units - set(MAY_IMPORT)}"
    assert all(targets <= set(MAY_IMPORT) for targets in MAY_IMPORT.values())
    assert not _cycles(MAY_IMPORT)


def test_the_reader_sees_lazy_relative_and_submodule_imports():
    source = (
        "import numpy\n"
        "from . import sibling\n"
        "from .. import errors\n"
        "from legocli.sim import camera_noise, Scene\n"
        "def f():\n"
        "    from legocli.mission.runner import run_episode\n"
    )
    known = {"legocli.sim.sibling", "legocli.sim.camera_noise", "legocli.sim"}
    names = _imports_in(source, "legocli.sim.faults", False, known)
    assert names == [
        "numpy",
        "legocli.sim.sibling",
        "legocli",
        "legocli.sim.camera_noise",
        "legocli.sim",
        "legocli.mission.runner",
    ]


def test_the_cycle_finder_finds_every_cycle_and_nothing_else():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a", "e"}, "e": {"d"}, "f": {"a"}}
    assert sorted(_cycles(graph)) == [["a", "b", "c"], ["d", "e"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def _top_level_names(path: Path) -> set[str]:
    return {n.split(".")[0] for n in _imported_names(path)}


@pytest.mark.parametrize("layer", PURE_LAYERS)
def test_pure_layers_import_nothing_heavier_than_numpy(layer):
    for path in (PACKAGE / layer).rglob("*.py"):
        heavy = _top_level_names(path) & HEAVY
        assert not heavy, f"{path} imports {heavy}"


def test_only_sim_imports_pybullet():
    for path in PACKAGE.rglob("*.py"):
        if "pybullet" in _top_level_names(path):
            assert path.parent.name == "sim", f"{path} imports pybullet outside sim/"


def test_cli_imports_no_heavy_library_at_module_level():
    tree = ast.parse((PACKAGE / "cli.py").read_text())
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            mod = node.module if isinstance(node, ast.ImportFrom) else node.names[0].name
            assert mod.split(".")[0] not in HEAVY - {"click"}, mod
