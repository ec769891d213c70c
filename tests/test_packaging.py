"""The wheel: it lists every package, holds every file a run loads, and runs installed from any folder.

The slow tests build the wheel from a copy of this checkout, install it with ``--no-deps`` into a
fresh virtual environment that sees this environment's packages through a ``.pth`` file (fast, and
no download), and run ``legocli run`` in an empty folder.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from legocli import resources
from legocli.catalog import BRICKS

CHECKOUT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((CHECKOUT / "pyproject.toml").read_text(encoding="utf-8"))
SETUPTOOLS = PYPROJECT["tool"]["setuptools"]
NOT_SHIPPED = ("__pycache__", ".pytest_cache", ".ruff_cache", ".hypothesis")


def _folders_with_files(root: Path, package: str) -> set[str]:
    """Dotted names of ``root`` and its subfolders that hold a file (each is a package in setuptools' eyes)."""
    out = set()
    for folder in [root, *sorted(p for p in root.rglob("*") if p.is_dir())]:
        rel = folder.relative_to(root).parts
        if any(part in NOT_SHIPPED for part in rel) or not any(p.is_file() for p in folder.iterdir()):
            continue
        out.add(".".join((package, *rel)))
    return out


def test_pyproject_lists_every_package_and_maps_the_data_folders():
    expected = _folders_with_files(CHECKOUT / "legocli", "legocli")
    mapped = SETUPTOOLS["package-dir"]
    assert mapped == {"legocli.urdf": "urdf", "legocli.maps": "maps", "legocli.worlds": "worlds"}
    for package, folder in mapped.items():
        expected |= _folders_with_files(CHECKOUT / folder, package)
    listed = set(SETUPTOOLS["packages"])
    assert not expected - listed, f"add these to [tool.setuptools] packages in pyproject.toml: {expected - listed}"
    assert not listed - expected, f"listed in pyproject.toml but not in the tree: {listed - expected}"


def test_metadata_tells_the_truth():
    project = PYPROJECT["project"]
    assert project["requires-python"] == ">=3.11"
    deps = {re.split(r"[<>=!~ \[]", d, maxsplit=1)[0]: d for d in project["dependencies"]}
    assert deps["pin"] == "pin>=4.0"  # Pinocchio 4: collision geometry is coal's (kinematics/model.py)
    assert "coal" in deps and deps["mcap"].endswith(",<2")
    ruff = [d for d in project["optional-dependencies"]["test"] if d.startswith("ruff")]
    assert len(ruff) == 1 and re.fullmatch(r"ruff==\d+\.\d+\.\d+", ruff[0])


def _loaded_files() -> list[Path]:
    """Every file a run may open: models and the meshes they name, maps, worlds, weights."""
    urdfs = [resources.ROBOT_URDF] + [resources.BRICK_URDF_DIR / f"{b.name}.urdf" for b in BRICKS]
    meshes = [
        urdf.parent / name
        for urdf in urdfs
        for name in re.findall(r'filename="([^"]+)"', urdf.read_text(encoding="utf-8"))
    ]
    shipped = [*resources.shipped_maps().values(), *resources.shipped_worlds().values()]
    return [*urdfs, *sorted(set(meshes)), *shipped, resources.CNN_WEIGHTS]


def _in_wheel(path: Path) -> str:
    """Where a checkout file lies in the wheel."""
    for package, folder in SETUPTOOLS["package-dir"].items():
        root = CHECKOUT / folder
        if path.is_relative_to(root):
            return "/".join((*package.split("."), *path.relative_to(root).parts))
    return path.relative_to(CHECKOUT).as_posix()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built by ``pip wheel --no-deps`` from a copy of the checkout (no build files left in it)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    ignore = shutil.ignore_patterns(".git", ".venv", "outputs", "build", "dist", "*.egg-info", *NOT_SHIPPED)
    shutil.copytree(CHECKOUT, src, ignore=ignore)
    pip = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--quiet", "-w", str(tmp)]
    subprocess.run([*pip, str(src)], check=True, capture_output=True)
    (built,) = tmp.glob("legocli-*.whl")
    return built


@pytest.mark.slow
def test_wheel_holds_every_file_the_code_loads(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        for path in _loaded_files():
            assert _in_wheel(path) in names, f"{path} is not in the wheel"
            assert z.read(_in_wheel(path)) == path.read_bytes(), path
        for module in (CHECKOUT / "legocli").rglob("*.py"):
            assert _in_wheel(module) in names, f"{module} is not in the wheel"
        metadata = z.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "Requires-Python: >=3.11\n" in metadata
    for a in (1, 2, 3):
        assert f"legocli/worlds/original-assignment{a}.json" in names
    assert not any(n.startswith(("urdf/", "maps/", "worlds/")) for n in names), "data outside the package"


def _site_packages(venv: Path) -> Path:
    (found,) = venv.glob("lib/python*/site-packages") or venv.glob("Lib/site-packages")
    return found


@pytest.mark.slow
def test_installed_wheel_runs_from_an_empty_folder(wheel, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    # The dependencies are this environment's: its site folders (and those its .pth files added, such
    # as Pinocchio's), but not this checkout nor its editable install.
    deps = [p for p in sys.path if re.search(r"[/\\](site|dist)-packages([/\\]|$)", p) and Path(p).is_dir()]
    (_site_packages(venv) / "_legocli_test_deps.pth").write_text("\n".join(deps) + "\n", encoding="utf-8")
    python = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    install = [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-index"]
    subprocess.run([*install, "--quiet", str(wheel)], check=True, capture_output=True)
    folder = tmp_path / "empty"
    folder.mkdir()
    # As a user's shell runs it: no PYTHON* variables (PYTHONUNBUFFERED would hide C-level prints).
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") and k != "VIRTUAL_ENV"}
    where = subprocess.run(
        [str(python), "-c", "import legocli.resources as r; print(r.__file__); print(r.ROBOT_URDF)"],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert all(Path(p).is_relative_to(_site_packages(venv)) for p in where), where
    legocli = python.parent / ("legocli.exe" if os.name == "nt" else "legocli")
    run = [str(legocli), "run", "--assignment", "1", "--seed", "1000", "--quiet"]
    result = subprocess.run(run, cwd=folder, env=env, capture_output=True, text=True, timeout=300)
    assert (result.returncode, result.stdout, result.stderr) == (0, "", "")
    out = folder / "outputs" / "1-1000"
    assert len((out / "OUTPUT.txt").read_text().splitlines()) == 4
    assert json.loads((out / "summary.json").read_text())["map"] == "assignment1"
    assert sorted(p.name for p in folder.iterdir()) == ["outputs"]
