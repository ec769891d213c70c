"""The architecture's import rules: pure layers import nothing heavier than numpy."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "legocli"
HEAVY = {"pybullet", "pinocchio", "pin", "cv2", "torch", "mcap", "rich", "click", "scipy"}
PURE_LAYERS = ("geometry", "planning", "control")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


@pytest.mark.parametrize("layer", PURE_LAYERS)
def test_pure_layers_import_only_numpy_and_pure_legocli(layer):
    allowed_legocli = {f"legocli.{x}" for x in PURE_LAYERS} | {
        "legocli.errors",
        "legocli.catalog",
        "legocli.config",
    }
    for path in (PACKAGE / layer).rglob("*.py"):
        for name in _imports(path):
            top = name.split(".")[0]
            assert top not in HEAVY, f"{path} imports {name}"
            if top == "legocli":
                assert any(name == a or name.startswith(a + ".") for a in allowed_legocli), f"{path} imports {name}"


def test_only_sim_imports_pybullet():
    for path in PACKAGE.rglob("*.py"):
        if "pybullet" in {n.split(".")[0] for n in _imports(path)}:
            assert path.parent.name == "sim", f"{path} imports pybullet outside sim/"


def test_cli_imports_no_heavy_library_at_module_level():
    tree = ast.parse((PACKAGE / "cli.py").read_text())
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            mod = node.module if isinstance(node, ast.ImportFrom) else node.names[0].name
            assert mod.split(".")[0] not in HEAVY - {"click"}, mod
