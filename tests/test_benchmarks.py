"""The benchmarks that wrap the mission's functions by name still find them (a renamed or moved
function would otherwise be found missing only when the benchmark is run)."""

import importlib.util
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_bench_perception_wraps_functions_that_exist():
    bench = _load("bench_perception")
    for module, name in (bench.WRAPPED_RENDER, *bench.WRAPPED_CALLS):
        assert callable(getattr(module, name, None)), f"{module.__name__}.{name}"
