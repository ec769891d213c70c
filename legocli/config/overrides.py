"""Config from outside the code: TOML files (``--config``), ``--set KEY=VALUE`` and sweep grids.

How a command's config is made: its flags (``--assignment``, ``--faults``, ``--strategy``,
``--classifier``, ``--weights``) give the starting config, as they always did; then every
``--config`` file in the order given, then every ``--set`` in the order given; a later value of a
key wins. ``mission.assignment`` is the one key a file may not change: it picks the map, the world
and the folder too, so it comes from ``--assignment`` (a file may repeat the same value).

Values are parsed to their field's type: TOML syntax (``5``, ``5.0``, ``true``, ``"text"``), or the
bare text for a text field (``--set mission.strategy=plan``); an int is taken for a float field,
and an empty value sets an optional field to none. Every problem is a :class:`ConfigError` of one
line naming where the value came from (``--set ...``, ``FILE:LINE``), the key, the value and what
is allowed; an unknown key gets the closest valid names.
"""

from __future__ import annotations

import difflib
import re
import tomllib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from legocli.config import Config, config_from_dict
from legocli.config.check import FieldError, convert, describe, toml_literal
from legocli.config.keys import Key, config_keys, tables, value_of
from legocli.errors import ConfigError

FLAG_KEYS = {"mission.assignment": "--assignment"}
"""Keys only a flag of the command may change (a file or --set may repeat the flag's value)."""


@dataclass(frozen=True)
class Override:
    """One value given from outside: ``key`` set to ``value`` (already of the field's type) by ``source``."""

    key: str
    value: Any
    source: str


def lookup(key: str, source: str) -> Key:
    """The :class:`Key` of a dotted name.

    Raises:
        ConfigError: for a name that is not a key: the closest valid names, or the known sections.
    """
    keys = config_keys()
    if key in keys:
        return keys[key]
    if key in tables():
        first = next(k for k in keys if k.startswith(key + "."))
        raise ConfigError(f"{source}: {key} is a section, not a key; set one of its keys, e.g. {first}")
    close = difflib.get_close_matches(key, list(keys), n=3, cutoff=0.6)
    section = key.split(".")[0]
    if close:
        hint = "did you mean " + ", ".join(close) + "?"
    elif section not in tables():
        hint = f"there is no section {section!r}; the sections are {', '.join(t for t in tables() if '.' not in t)}"
    else:
        hint = f"{section} has {', '.join(k for k in keys if k.startswith(section + '.'))}"
    raise ConfigError(f"{source}: unknown key {key!r}; {hint}")


def _text_field(hint: Any) -> bool:
    """Whether a field holds text (its --set value may be written bare)."""
    while get_origin(hint) is not None and get_origin(hint) is not Literal:
        hint = get_args(hint)[0]
    if get_origin(hint) is Literal:
        return all(isinstance(c, str) for c in get_args(hint))
    return hint is str


def _optional(hint: Any) -> bool:
    return type(None) in get_args(hint)


def parse_value(key: Key, text: str) -> Any:
    """A value written on the command line, as its field holds it.

    Raises:
        FieldError: for text that is not a value of the field.
    """
    text = text.strip()
    if text == "" and _optional(key.hint):
        return None
    if _text_field(key.hint) and not text.startswith(('"', "'")):
        return convert(key.hint, text, key.name)
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        raise FieldError(key.name, text, describe(key.hint)) from None
    return file_value(key, value)


def file_value(key: Key, value: Any) -> Any:
    """A value read from a TOML file, as its field holds it (``""`` is none for an optional field)."""
    if value == "" and _optional(key.hint):
        return None
    return convert(key.hint, value, key.name)


def _located(err: FieldError, override: Override) -> ConfigError:
    """The error with where its value came from: ``--set k=v: expected ...`` or ``FILE:LINE: k = v: ...``."""
    if err.key == override.key and override.source.startswith("--"):
        return ConfigError(f"{override.source}: expected {err.expected}")
    return ConfigError(f"{override.source}: {err}")


def parse_set(text: str, flag: str = "--set") -> Override:
    """One ``--set KEY=VALUE``.

    Raises:
        ConfigError: no ``=``, an unknown key, or a value its field does not accept.
    """
    name, sep, raw = text.partition("=")
    name = name.strip()
    source = f"{flag} {text}"
    if not sep or not name:
        raise ConfigError(f"{source}: expected KEY=VALUE, e.g. base.lyapunov_kp=10.0")
    key = lookup(name, source)
    try:
        return Override(name, parse_value(key, raw), source)
    except FieldError as err:
        raise _located(err, Override(name, raw, source)) from None


def parse_grid(text: str) -> tuple[str, tuple[Any, ...]]:
    """One ``--grid KEY=V1,V2,...``: the key and its values (in order, each of the field's type).

    Raises:
        ConfigError: no ``=``, an unknown key, no value, a repeated value or one its field does not accept.
    """
    name, sep, raw = text.partition("=")
    name = name.strip()
    source = f"--grid {text}"
    if not sep or not name or not raw.strip():
        raise ConfigError(f"{source}: expected KEY=V1,V2,..., e.g. base.lyapunov_kp=5,10")
    key = lookup(name, source)
    values = []
    for part in raw.split(","):
        try:
            values.append(parse_value(key, part))
        except FieldError as err:
            raise ConfigError(f"{source}: {part.strip()!r} is not {err.expected}") from None
    if len(set(map(repr, values))) != len(values):
        raise ConfigError(f"{source}: a value is repeated")
    return name, tuple(values)


_TABLE_RE = re.compile(r"^\s*\[\s*([^\[\]]+?)\s*\]")
_KEY_RE = re.compile(r"^\s*([A-Za-z0-9_.\-\"' ]+?)\s*=")


def _line_of(text: str, key: str) -> int | None:
    """The line of a file that sets a dotted key (best effort: tables and dotted keys; None if not found)."""
    table = ""
    for number, line in enumerate(text.splitlines(), start=1):
        if m := _TABLE_RE.match(line):
            table = m.group(1).replace('"', "").replace("'", "").replace(" ", "")
        elif m := _KEY_RE.match(line):
            name = m.group(1).replace('"', "").replace("'", "").replace(" ", "")
            if (f"{table}.{name}" if table else name) == key:
                return number
    return None


def _leaves(data: dict, prefix: str = "") -> Iterable[tuple[str, Any]]:
    for name, value in data.items():
        key = f"{prefix}.{name}" if prefix else name
        if isinstance(value, dict) and key not in config_keys():
            yield from _leaves(value, key)
        else:
            yield key, value


def read_file(path: str | Path) -> list[Override]:
    """The values a TOML config file sets, checked key by key.

    Raises:
        ConfigError: unreadable file, bad TOML (with its line), unknown key or bad value (with its line).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"--config {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"--config {path}: cannot read it ({getattr(err, 'strerror', None) or err})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{path}: not valid TOML: {err}") from None
    out = []
    for name, value in _leaves(data):
        line = _line_of(text, name)
        source = f"{path}:{line}" if line else str(path)
        key = lookup(name, source)
        try:
            out.append(Override(name, file_value(key, value), source))
        except FieldError as err:
            raise ConfigError(f"{source}: {err}") from None
    return out


def apply(cfg: Config, overrides: Sequence[Override]) -> Config:
    """``cfg`` with the overrides applied in order (a later one wins), checked as a whole.

    Raises:
        ConfigError: for a value the config refuses (naming the override that gave it), or a change
            of a key in :data:`FLAG_KEYS`.
    """
    data = cfg.to_dict()
    for o in overrides:
        *path, leaf = o.key.split(".")
        node = data
        for part in path:
            node = node[part]
        node[leaf] = o.value
    try:
        out = config_from_dict(data)
    except FieldError as err:
        culprit = next((o for o in reversed(overrides) if o.key in err.keys), None)
        if culprit is None:
            raise
        raise _located(err, culprit) from None
    for key, flag in FLAG_KEYS.items():
        for o in overrides:
            given = value_of(cfg, key)
            if o.key == key and o.value != given:
                raise ConfigError(
                    f"{o.source}: {key} = {toml_literal(o.value)}, but the command runs {toml_literal(given)}; "
                    f"choose it with {flag}"
                )
    return out


def as_dict(overrides: Iterable[Override]) -> dict[str, Any]:
    """``{key: value}`` of the overrides, the last value of each key (JSON-ready: as recorded)."""
    out: dict[str, Any] = {}
    for o in overrides:
        out[o.key] = list(o.value) if isinstance(o.value, tuple) else o.value
    return out


def load_config(base: Config, files: Sequence[str | Path] = (), sets: Sequence[str] = ()) -> tuple[Config, dict]:
    """The config of a command: ``base`` (from its flags), then the files in order, then the ``--set`` values.

    Returns:
        ``(config, overrides)``: the effective config and ``{key: value}`` of every value the files
        and ``--set`` gave that differs from ``base`` (as recorded in ``summary.json`` and spelled
        out as ``--set`` in reproducing commands: applied to ``base`` it gives the config; a value
        equal to the flags' is left out, so a whole file from ``config show`` adds only what it changes).

    Raises:
        ConfigError: one line naming the file and line or the ``--set``, the key, the value and what is allowed.
    """
    overrides = [o for path in files for o in read_file(path)] + [parse_set(s) for s in sets]
    cfg = apply(base, overrides)
    changed = {k: v for k, v in as_dict(overrides).items() if v != _plain(value_of(base, k))}
    return cfg, changed


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def set_text(key: str, value: Any) -> str:
    """``KEY=VALUE`` for ``--set`` that :func:`parse_set` reads back as ``value``."""
    if value is None:
        return f"{key}="
    simple = isinstance(value, str) and value == value.strip() and value and not value.startswith(('"', "'"))
    return f"{key}={value if simple else toml_literal(value)}"
