"""The one validator of configuration values: the type, choices and range of every field.

Every section of :mod:`legocli.config` calls :func:`check_section` from its ``__post_init__``, so a
value is checked wherever a config is built: in code, from a TOML file or ``--set``
(:mod:`legocli.config.overrides`), or from a recorded ``config`` (a trace, a sweep job). What a
field accepts comes from its annotation alone: ``float`` (an int is taken as a float), ``int``,
``bool``, ``str``, ``X | None``, ``Literal[...]``, ``tuple[X, ...]``, a section dataclass, and
``Annotated[X, Bounds(...)]`` for a range (the aliases :data:`Positive`, :data:`NonNegative`, ...).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import types
import typing
from dataclasses import dataclass
from typing import Annotated, Any, Literal, get_args, get_origin

from legocli.errors import ConfigError


@dataclass(frozen=True)
class Bounds:
    """The range a number must lie in (None: no bound on that side); ``odd`` for odd whole numbers."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    odd: bool = False

    def allows(self, value: float) -> bool:
        """Whether ``value`` lies in the range."""
        return not (
            (self.gt is not None and not value > self.gt)
            or (self.ge is not None and not value >= self.ge)
            or (self.lt is not None and not value < self.lt)
            or (self.le is not None and not value <= self.le)
            or (self.odd and value % 2 != 1)
        )

    def describe(self) -> str:
        """``> 0``, ``>= 0 and < 1``, ``odd``..."""
        bounds = ((">", self.gt), (">=", self.ge), ("<", self.lt), ("<=", self.le))
        parts = [f"{op} {bound:g}" for op, bound in bounds if bound is not None]
        return " and ".join(parts + (["odd"] if self.odd else []))


Positive = Annotated[float, Bounds(gt=0)]
"""A number > 0 (a length, a duration, a rate...)."""
NonNegative = Annotated[float, Bounds(ge=0)]
"""A number >= 0."""
Probability = Annotated[float, Bounds(ge=0, lt=1)]
"""A probability (or fraction) in [0, 1)."""
PositiveInt = Annotated[int, Bounds(ge=1)]
"""A whole number >= 1."""
Count = Annotated[int, Bounds(ge=0)]
"""A whole number >= 0."""


class FieldError(ConfigError):
    """A config value its field does not accept.

    Args:
        key: the dotted key, e.g. ``sim.physics_dt_s``.
        value: the value given.
        expected: what the field accepts, e.g. ``a number > 0``.
        keys: every key the problem involves (default: ``(key,)``), so a caller can name the
            file or ``--set`` that gave one of them.
    """

    def __init__(self, key: str, value: Any, expected: str, keys: tuple[str, ...] | None = None) -> None:
        self.key, self.value, self.expected = key, value, expected
        self.keys = keys or (key,)
        super().__init__(f"{key} = {toml_literal(value)}: expected {expected}")


def toml_literal(value: Any) -> str:
    """``value`` written as a TOML value (a config value: number, bool, string, array; None as ``""``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value) if math.isfinite(value) or isinstance(value, int) else str(value)
    if value is None:
        return '""'
    if isinstance(value, str):
        # A JSON string is a TOML basic string, but for DEL, which TOML wants escaped.
        return json.dumps(value).replace("\x7f", "\\u007f")
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    return repr(value)


def describe(hint: Any) -> str:
    """What a field of this annotation accepts, in words."""
    origin = get_origin(hint)
    if origin is Annotated:
        base, *meta = get_args(hint)
        ranges = [m.describe() for m in meta if isinstance(m, Bounds)]
        return " ".join([describe(base), *ranges])
    if origin is Literal:
        return "one of " + ", ".join(toml_literal(c) for c in get_args(hint))
    if _optional(hint) is not None:
        return f"{describe(_optional(hint))} (or empty for none)"
    if origin is tuple:
        return f"an array of {describe(get_args(hint)[0])}s"
    if dataclasses.is_dataclass(hint):
        return f"a [{hint.__name__}] table"
    return {bool: "true or false", int: "a whole number", float: "a number", str: "text"}.get(hint, str(hint))


def _optional(hint: Any) -> Any:
    """``X`` for ``X | None``, else None."""
    if get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in get_args(hint) if a is not type(None)]
        if len(args) == 1 and len(get_args(hint)) == 2:
            return args[0]
    return None


def convert(hint: Any, value: Any, key: str) -> Any:
    """``value`` as the field of annotation ``hint`` holds it (an int becomes a float for a float field).

    Raises:
        FieldError: naming ``key``, the value and what the field accepts.
    """
    origin = get_origin(hint)
    if origin is Annotated:
        base, *meta = get_args(hint)
        try:
            out = convert(base, value, key)
        except FieldError:
            raise FieldError(key, value, describe(hint)) from None
        if not all(m.allows(out) for m in meta if isinstance(m, Bounds)):
            raise FieldError(key, value, describe(hint))
        return out
    if origin is Literal:
        if any(type(c) is type(value) and c == value for c in get_args(hint)):
            return value
        raise FieldError(key, value, describe(hint))
    inner = _optional(hint)
    if inner is not None:
        return None if value is None else convert(inner, value, key)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise FieldError(key, value, describe(hint))
        return tuple(convert(get_args(hint)[0], v, key) for v in value)
    ok = {
        bool: lambda v: isinstance(v, bool),
        int: lambda v: isinstance(v, int) and not isinstance(v, bool),
        float: lambda v: isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v),
        str: lambda v: isinstance(v, str),
    }.get(hint, lambda v: isinstance(v, hint))
    if not ok(value):
        raise FieldError(key, value, describe(hint) + (" (finite)" if hint is float else ""))
    return float(value) if hint is float else value


@functools.cache
def field_hints(cls: type) -> dict[str, Any]:
    """Field name -> resolved annotation (``Annotated`` kept) of a section dataclass, in field order."""
    hints = typing.get_type_hints(cls, include_extras=True)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def check_section(section: Any, prefix: str) -> None:
    """Check (and normalise: ints to floats) every field of a section, from ``__post_init__``.

    Args:
        section: the dataclass instance (frozen: converted values are set through ``object``).
        prefix: its dotted name in the config, e.g. ``base`` or ``cameras.upper``.

    Raises:
        FieldError: for the first field whose value it does not accept.
    """
    for name, hint in field_hints(type(section)).items():
        value = getattr(section, name)
        out = convert(hint, value, f"{prefix}.{name}" if prefix else name)
        if out is not value:
            object.__setattr__(section, name, out)
