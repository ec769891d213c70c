"""The missions: one module per assignment of the course, registered by number.

Each module defines a :class:`~legocli.mission.missions.base.Mission` as ``MISSION``: what its rig
needs, how its world is sampled, how it runs, how it is scored and how its OUTPUT.txt lines read.
A new mission is one new module here and one line in :data:`MISSIONS`; nothing else in legocli
asks which assignment a run is.
"""

from __future__ import annotations

import importlib

from legocli.errors import ConfigError

MISSIONS: dict[int, str] = {
    1: "assignment1",
    2: "assignment2",
    3: "assignment3",
}
"""Assignment number -> the module (in this package) defining its ``MISSION``. Modules are imported
when a mission is asked for, so the numbers are known without loading the simulator."""


def get_mission(number: int):
    """The mission of an assignment number.

    Raises:
        ConfigError: for a number with no mission.
    """
    if number not in MISSIONS:
        known = ", ".join(str(n) for n in sorted(MISSIONS))
        raise ConfigError(f"assignment {number!r}: no such mission (expected one of {known})")
    return importlib.import_module(f"{__name__}.{MISSIONS[number]}").MISSION
