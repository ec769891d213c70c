"""Route strategies by their spec: the built-in ones and users' own, loaded the same way.

A spec is one of:

* ``greedy`` or ``plan``: the built-in strategies (:mod:`legocli.planning.strategy`);
* ``FILE.py:NAME``: the callable ``NAME`` of a Python file (a relative path is taken from the
  current folder; :func:`resolve_spec` makes it absolute, so the workers of a sweep find it
  wherever they run on this machine);
* ``package.module:NAME``: the callable ``NAME`` of an importable module.

The callable is a strategy: ``strategy(graph, state, roles) -> Decision``, the contract of
:mod:`legocli.planning.decisions` (``examples/nearest_first.py`` is a complete one). A spec that
cannot be loaded raises :class:`~legocli.errors.StrategyError`: one line, exit code 2.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType

from legocli.config import Config
from legocli.errors import StrategyError
from legocli.planning.strategy import Decision, greedy_decision, plan_decision

Strategy = Callable[..., Decision]
"""``strategy(graph, state, roles) -> Decision``."""
BUILT_IN: dict[str, Strategy] = {"greedy": greedy_decision, "plan": plan_decision}
"""The built-in strategies by name."""
FORMS = "greedy, plan, FILE.py:NAME or package.module:NAME"

_FILE_MODULES: dict[Path, object] = {}


def _split(spec: str, label: str) -> tuple[str, str]:
    where, sep, name = spec.rpartition(":")
    if not sep or not where or not name.isidentifier():
        raise StrategyError(f"{label} {spec}: expected {FORMS}")
    return where, name


def is_file_spec(spec: str) -> bool:
    """Whether a spec names a Python file (``FILE.py:NAME``)."""
    return spec not in BUILT_IN and spec.rpartition(":")[0].endswith(".py")


def resolve_spec(spec: str, label: str = "--strategy") -> str:
    """The spec as a run records it, after checking that it loads: a file's path made absolute.

    Raises:
        StrategyError: when it does not load (see :func:`load_strategy`).
    """
    if is_file_spec(spec):
        where, name = _split(spec, label)
        spec = f"{Path(where).expanduser().resolve()}:{name}"
    load_strategy(spec, label)
    return spec


def with_loaded_strategy(cfg: Config, overrides: Mapping[str, object] = MappingProxyType({})) -> Config:
    """``cfg`` with its ``mission.strategy`` as :func:`resolve_spec` makes it, after checking it loads.

    Args:
        cfg: a command's config.
        overrides: what its ``--config`` files and ``--set`` changed: a strategy from there is
            named ``mission.strategy`` in an error, one from the flag ``--strategy``.

    Raises:
        StrategyError: when it does not load.
    """
    label = "mission.strategy" if "mission.strategy" in overrides else "--strategy"
    spec = resolve_spec(cfg.mission.strategy, label)
    if spec == cfg.mission.strategy:
        return cfg
    return cfg.replace(mission=dataclasses.replace(cfg.mission, strategy=spec))


def load_strategy(spec: str, label: str = "mission.strategy") -> Strategy:
    """The strategy a spec names.

    Args:
        spec: see the module docstring.
        label: what to call the spec in an error message (the flag or config key it came from).

    Raises:
        StrategyError: for a spec of no known form, a missing file or module, one that fails to
            import, a missing name, or a name that is not callable.
    """
    if spec in BUILT_IN:
        return BUILT_IN[spec]
    where, name = _split(spec, label)
    module = _load_file(spec, where, label) if where.endswith(".py") else _import(spec, where, label)
    if not hasattr(module, name):
        raise StrategyError(f"{label} {spec}: {where} has no {name!r}")
    strategy = getattr(module, name)
    if not callable(strategy):
        raise StrategyError(f"{label} {spec}: {name} is a {type(strategy).__name__}, not a callable strategy")
    return strategy


def _load_file(spec: str, where: str, label: str):
    path = Path(where).expanduser()
    if not path.is_file():
        raise StrategyError(f"{label} {spec}: no such file {where}")
    path = path.resolve()
    if path in _FILE_MODULES:
        return _FILE_MODULES[path]
    # A module name of its own per file, so two users' files named alike do not collide.
    digest = hashlib.sha256(str(path).encode("utf-8")).hexdigest()[:12]
    module_name = f"legocli_user_strategy_{digest}"
    module_spec = importlib.util.spec_from_file_location(module_name, path)
    if module_spec is None or module_spec.loader is None:
        raise StrategyError(f"{label} {spec}: {where} is not a Python file")
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[module_name] = module  # dataclasses and pickling look their module up here
    try:
        module_spec.loader.exec_module(module)
    except Exception as err:  # noqa: BLE001 - whatever the user's file raises is one line of bad input
        del sys.modules[module_name]
        raise StrategyError(f"{label} {spec}: cannot load {where}: {_describe(err)}") from None
    _FILE_MODULES[path] = module
    return module


def _import(spec: str, module_name: str, label: str):
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        raise StrategyError(f"{label} {spec}: no module named {err.name or module_name!r}") from None
    except Exception as err:  # noqa: BLE001 - as for a file
        raise StrategyError(f"{label} {spec}: cannot import {module_name}: {_describe(err)}") from None


def _describe(err: Exception) -> str:
    if isinstance(err, SyntaxError):
        return f"SyntaxError: {err.msg} (line {err.lineno})"
    return f"{type(err).__name__}: {err}"
