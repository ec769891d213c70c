"""Ruff lint and format run inside the tests, so CI enforces them."""

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _ruff() -> list[str]:
    # The ruff of this interpreter's environment first, so a bare `pytest` from any venv works.
    if importlib.util.find_spec("ruff") is not None:
        return [sys.executable, "-m", "ruff"]
    exe = shutil.which("ruff")
    if exe is None:
        pytest.fail("ruff is not installed (pip install -e '.[test]')")
    return [exe]


def test_ruff_check():
    res = subprocess.run(
        [*_ruff(), "check", "legocli", "tests", "benchmarks"], cwd=ROOT, capture_output=True, text=True
    )
    assert res.returncode == 0, res.stdout + res.stderr


def test_ruff_format():
    res = subprocess.run(
        [*_ruff(), "format", "--check", "legocli", "tests", "benchmarks"], cwd=ROOT, capture_output=True, text=True
    )
    assert res.returncode == 0, res.stdout + res.stderr


def test_python_version():
    assert sys.version_info[:2] >= (3, 11)
