"""The config as TOML: what ``legocli config show`` prints and ``--config`` reads back unchanged.

One table per section (``[sim]``, ``[base]``, ..., ``[cameras.upper]``), every key with its value
(an unset optional value is written ``""``); with ``explain``, each key's unit and meaning follow
it as a comment with what it allows (from the sections' docs and types, :mod:`legocli.config.keys`), so
the text stays valid TOML.
"""

from __future__ import annotations

import inspect
from typing import Annotated, Any, Literal, get_origin

from legocli.config import Config
from legocli.config.check import describe, toml_literal
from legocli.config.keys import config_keys, plain, tables, value_of


def _summary(cls: type) -> str:
    """First line of a section's docstring."""
    return plain(inspect.cleandoc(cls.__doc__ or "").splitlines()[0]) if cls.__doc__ else ""


def dump_toml(cfg: Config, explain: bool = False, header: str | None = None) -> str:
    """The config as TOML text.

    Args:
        cfg: the config.
        explain: add each key's unit and one-line meaning as a comment.
        header: a comment line for the top (without ``#``), e.g. how the config was made.
    """
    lines = [f"# {header}"] if header else []
    table = None
    for key in config_keys().values():
        if key.table != table:
            table = key.table
            lines += ["", f"[{table}]"]
            if explain:
                lines.append(f"# {_summary(tables()[table])}")
        value: Any = value_of(cfg, key.name)
        line = f"{key.field} = {toml_literal(value)}"
        if explain:
            line += f"  # [{key.unit}] {key.doc}"
            if get_origin(key.hint) in (Annotated, Literal):  # a range or a choice: say which
                line += f" Allowed: {describe(key.hint)}."
        lines.append(line)
    return "\n".join(lines).lstrip("\n") + "\n"
