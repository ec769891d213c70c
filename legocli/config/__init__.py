"""Configuration as data: one frozen dataclass per subsystem, units in the field names.

A :class:`Config` is serialised to JSON into every run's outputs (``summary.json``) and trace, so a
result can be reproduced from its files. Derived values are properties, never stored twice.

The sections live in :mod:`legocli.config.robot` (sim, base, cameras, arm), :mod:`legocli.config.task`
(vision, baskets, world, mission, trace) and :mod:`legocli.config.faults` (faults and the profiles of
``--faults``); every value is checked when its section is built (:mod:`legocli.config.check`).
From outside the code: TOML files and ``--set section.key=value`` (:mod:`legocli.config.overrides`),
``legocli config show`` (:mod:`legocli.config.toml`), the keys and their docs (:mod:`legocli.config.keys`).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from typing import Any

from legocli.config.check import check_section, field_hints
from legocli.config.faults import FAULT_PROFILES, FaultConfig, fault_profile
from legocli.config.robot import ArmConfig, BaseConfig, CameraConfig, CamerasConfig, SimConfig
from legocli.config.task import BasketConfig, MissionConfig, TraceConfig, VisionConfig, WorldConfig
from legocli.errors import ConfigError

# The shipped files (urdf/, maps/, worlds/), found with importlib.resources: see legocli/resources.py.
from legocli.resources import BRICK_URDF_DIR, MAPS_DIR, ROBOT_URDF, URDF_DIR, WORLDS_DIR


@dataclass(frozen=True)
class Config:
    """Everything that determines a run, apart from the seed, the map and the world."""

    sim: SimConfig = field(default_factory=SimConfig)
    base: BaseConfig = field(default_factory=BaseConfig)
    arm: ArmConfig = field(default_factory=ArmConfig)
    baskets: BasketConfig = field(default_factory=BasketConfig)
    cameras: CamerasConfig = field(default_factory=CamerasConfig)
    vision: VisionConfig = field(default_factory=VisionConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    mission: MissionConfig = field(default_factory=MissionConfig)
    trace: TraceConfig = field(default_factory=TraceConfig)
    faults: FaultConfig = field(default_factory=FaultConfig)

    def __post_init__(self) -> None:
        check_section(self, "")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready nested dict."""
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        """Canonical JSON (sorted keys), as recorded in outputs."""
        return json.dumps(self.to_dict(), sort_keys=True)

    def replace(self, **sections: Any) -> Config:
        """A copy with whole sections replaced, e.g. ``cfg.replace(mission=MissionConfig(2))``."""
        return dataclasses.replace(self, **sections)


def _build(cls: type, data: Any, where: str) -> Any:
    if not isinstance(data, dict):
        raise ConfigError(f"config {where or 'root'}: expected an object, got {data!r}")
    hints = field_hints(cls)
    kwargs = {}
    for key, value in data.items():
        if key not in hints:
            raise ConfigError(f"config {where + '.' if where else ''}{key}: unknown key")
        sub = hints[key]
        kwargs[key] = _build(sub, value, f"{where}.{key}" if where else key) if dataclasses.is_dataclass(sub) else value
    try:
        return cls(**kwargs)
    except TypeError as err:  # a required field missing (a camera without its size)
        raise ConfigError(f"config {where or 'root'}: {err}") from None


def config_from_dict(data: dict[str, Any]) -> Config:
    """Rebuild a :class:`Config` from :meth:`Config.to_dict` output (e.g. a trace's metadata).

    Missing keys keep their defaults; every value goes through the sections' checks.

    Raises:
        ConfigError: for an unknown key or a value its field does not accept.
    """
    return _build(Config, data, "")


__all__ = [
    "BRICK_URDF_DIR",
    "FAULT_PROFILES",
    "MAPS_DIR",
    "ROBOT_URDF",
    "URDF_DIR",
    "WORLDS_DIR",
    "ArmConfig",
    "BaseConfig",
    "BasketConfig",
    "CameraConfig",
    "CamerasConfig",
    "Config",
    "FaultConfig",
    "MissionConfig",
    "SimConfig",
    "TraceConfig",
    "VisionConfig",
    "WorldConfig",
    "config_from_dict",
    "fault_profile",
]
