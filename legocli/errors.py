"""Typed errors of legocli.

Every failure the user can cause (bad file, bad flag) is a :class:`LegoError`; the CLI turns it
into one line on stderr and exit code 2. Failures of the mission itself are recorded as values in
the outputs, not raised.
"""

from __future__ import annotations


class LegoError(Exception):
    """Base class of every error legocli reports to the user."""

    exit_code = 2


class InputFileError(LegoError):
    """A user-supplied file is malformed.

    Args:
        path: the file.
        line: 1-based line number, or None when the problem is not tied to one line.
        message: what was expected.
    """

    kind = "file"

    def __init__(self, path: str, line: int | None, message: str) -> None:
        self.path = str(path)
        self.line = line
        self.message = message
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")


class MapFormatError(InputFileError):
    """A map.txt file does not follow the format of the report (section 2.0.3)."""

    kind = "map"


class WorldFormatError(InputFileError):
    """A world file is malformed or inconsistent with its map."""

    kind = "world"


class TraceFormatError(InputFileError):
    """A trace file is not an MCAP trace written by legocli."""

    kind = "trace"


class ConfigError(LegoError):
    """A configuration value is out of range or inconsistent."""


class PlanningError(LegoError):
    """A route or motion cannot be planned (for example, an unreachable node)."""


class OutputError(LegoError):
    """An output folder cannot be written or already holds a different run."""


class WeightsError(LegoError):
    """Classifier weights are missing, unreadable or not made for this network and crop layout."""


class StrategyError(ConfigError):
    """A route strategy spec (``--strategy``) names nothing that can be loaded as a strategy."""
