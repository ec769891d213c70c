"""The config's keys as the user writes them (``base.lyapunov_kp``), with their types, units and docs.

The keys are found by walking :class:`~legocli.config.Config`'s dataclasses, so a field added to a
section is a key at once. Its one-line meaning is its entry in the section's ``Attributes:``
docstring section (parsed once); its unit comes from a ``[unit]`` at the start of that entry, else
from the name's suffix (``_m``, ``_s``, ``_rad``, ``_mps``, ...), else from its type.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import re
from dataclasses import dataclass
from typing import Any, Literal, get_args, get_origin

from legocli.config import Config
from legocli.config.check import field_hints

SUFFIX_UNITS = (
    ("_radps2", "rad/s²"),
    ("_mps2", "m/s²"),
    ("_radps", "rad/s"),
    ("_mps", "m/s"),
    ("_per_s", "1/s"),
    ("_rad", "rad"),
    ("_nm", "N·m"),
    ("_px", "px"),
    ("_hz", "Hz"),
    ("_m", "m"),
    ("_s", "s"),
)
"""Name suffixes and their units, longest first (``_per_s`` before ``_s``)."""


@dataclass(frozen=True)
class Key:
    """One settable value of the config.

    Attributes:
        name: the dotted key, e.g. ``cameras.upper.width_px``.
        table: the TOML table it is written in, e.g. ``cameras.upper``.
        field: the field's name in its section, e.g. ``width_px``.
        hint: the field's annotation (what :func:`legocli.config.check.convert` accepts).
        unit: its unit, e.g. ``m``, ``rad/s``, ``count``.
        doc: its meaning, one line.
    """

    name: str
    table: str
    field: str
    hint: Any
    unit: str
    doc: str


_ROLE_RE = re.compile(r":[a-z]+:`~?([^`]+)`|``([^`]+)``")


def plain(text: str) -> str:
    """Docstring text without its reStructuredText markup (``:attr:`x``` and ````x```` become ``x``)."""
    return _ROLE_RE.sub(lambda m: m.group(1) or m.group(2), text)


@functools.cache
def field_docs(cls: type) -> dict[str, str]:
    """Field name -> its ``Attributes:`` entry of the class docstring, on one line, without markup."""
    lines = plain(inspect.cleandoc(cls.__doc__ or "")).splitlines()
    if "Attributes:" not in lines:
        return {}
    docs: dict[str, str] = {}
    names: list[str] = []
    indent = None
    for line in lines[lines.index("Attributes:") + 1 :]:
        if not line.strip():
            continue
        depth = len(line) - len(line.lstrip())
        indent = depth if indent is None else indent
        if depth < indent:
            break
        if depth == indent:
            head, _, text = line.strip().partition(":")
            names = [n.strip() for n in head.split(",")]
            for n in names:
                docs[n] = text.strip()
        else:
            for n in names:
                docs[n] = f"{docs[n]} {line.strip()}"
    return docs


def unit_of(name: str, hint: Any, doc: str) -> tuple[str, str]:
    """``(unit, doc without its [unit] tag)`` of a field."""
    if doc.startswith("[") and "]" in doc:
        unit, _, rest = doc[1:].partition("]")
        return unit, rest.strip()
    for suffix, unit in SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit, doc
    while get_origin(hint) is not None and get_origin(hint) is not Literal and get_args(hint):
        hint = get_args(hint)[0]  # Annotated[X, ...] and X | None: X
    if get_origin(hint) is Literal:
        return "choice", doc
    return {bool: "true/false", int: "count", float: "1", str: "text"}.get(hint, "-"), doc


def _walk(cls: type, prefix: str) -> list[Key]:
    keys = []
    for name, hint in field_hints(cls).items():
        dotted = f"{prefix}.{name}" if prefix else name
        if dataclasses.is_dataclass(hint):
            keys += _walk(hint, dotted)
            continue
        unit, doc = unit_of(name, hint, field_docs(cls).get(name, ""))
        keys.append(Key(dotted, prefix, name, hint, unit, doc))
    return keys


@functools.cache
def config_keys() -> dict[str, Key]:
    """Every key of the config, in the order of its sections and fields."""
    return {k.name: k for k in _walk(Config, "")}


@functools.cache
def tables() -> dict[str, type]:
    """TOML table name -> its section class (``sim``, ..., ``cameras``, ``cameras.upper``, ...)."""
    out: dict[str, type] = {}

    def walk(cls: type, prefix: str) -> None:
        for name, hint in field_hints(cls).items():
            if dataclasses.is_dataclass(hint):
                dotted = f"{prefix}.{name}" if prefix else name
                out[dotted] = hint
                walk(hint, dotted)

    walk(Config, "")
    return out


def value_of(cfg: Config, key: str) -> Any:
    """The value of a dotted key in a config."""
    node: Any = cfg
    for part in key.split("."):
        node = getattr(node, part)
    return node


def flat(cfg: Config) -> dict[str, Any]:
    """Every key of the config with its value."""
    return {key: value_of(cfg, key) for key in config_keys()}
