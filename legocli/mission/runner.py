"""Running one seed end to end: inputs -> episode -> scored outputs in a folder.

Used by ``legocli run`` and by sweeps, so a sweep's per-episode folders hold exactly what a single
run writes.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from legocli.config import Config, FaultConfig, MissionConfig
from legocli.errors import LegoError, MapFormatError
from legocli.formats.mapfile import MapSpec, load_map, parse_map
from legocli.formats.textfile import read_text
from legocli.formats.world import WorldSpec, check_world, load_world
from legocli.mission.missions import MISSIONS
from legocli.resources import find_map, find_world, map_label, shipped_maps


@dataclass(frozen=True)
class RunInputs:
    """What a run needs besides the config: map, world, seed."""

    map_spec: MapSpec
    map_path: str
    world: WorldSpec
    seed: int


def default_map(assignment: int) -> Path:
    """The shipped map of an assignment (``assignment<N>``)."""
    return shipped_maps()[f"assignment{assignment}"]


def make_config(
    assignment: int,
    strategy: str = "greedy",
    faults: FaultConfig | None = None,
    classifier: str | None = None,
    cnn_weights: str | None = None,
) -> Config:
    """The default configuration for an assignment (and, for assignment 3, a route strategy).

    Args:
        assignment: 1, 2 or 3.
        strategy: assignment 3's route strategy.
        faults: the faults to inject (see ``config.FAULT_PROFILES``); None for none.
        classifier: ``geometry``, ``cnn`` or ``fused``; None for the default.
        cnn_weights: a weights file for the CNN; None for the shipped one.
    """
    cfg = Config().replace(mission=MissionConfig(assignment=assignment, strategy=strategy))
    if faults is not None:
        cfg = cfg.replace(faults=faults)
    if classifier is not None or cnn_weights is not None:
        vision = cfg.vision
        cfg = cfg.replace(
            vision=dataclasses.replace(
                vision, classifier=classifier or vision.classifier, cnn_weights=cnn_weights or vision.cnn_weights
            )
        )
    return cfg


def load_inputs(cfg: Config, seed: int, map_path: Path | None = None, world_path: Path | None = None) -> RunInputs:
    """Map and world for a run: the world file when given, else the seed's generated world.

    ``map_path`` and ``world_path`` are files or names of shipped ones (see :mod:`legocli.resources`).

    Raises:
        LegoError: bad map or world file, or a world of another assignment.
    """
    assignment = cfg.mission.assignment
    path = find_map(map_path) if map_path is not None else default_map(assignment)
    if world_path is not None:
        world_file = find_world(world_path)
        world = load_world(world_file)
        if world.assignment not in MISSIONS:
            known = ", ".join(map(str, sorted(MISSIONS)))
            raise LegoError(f"{world_file}: world is for assignment {world.assignment}, which has no mission ({known})")
        if world.assignment != assignment:
            raise LegoError(f"{world_file}: world is for assignment {world.assignment}, but the run is {assignment}")
        if map_path is not None:
            map_spec = _labelled(load_map(path))
            return RunInputs(map_spec, map_spec.path, world, seed)
        return RunInputs(parse_map(world.map_text, world.map_path), world.map_path, world, seed)
    from legocli.mission.worldgen import generate_world

    map_spec = _labelled(load_map(path))
    text = read_text(path, MapFormatError, "a map.txt file")
    world = generate_world(assignment, seed, map_spec, text, cfg)
    # Refused before the run, like a world file: a map whose areas overlap can make bricks of two
    # areas interpenetrate.
    check_world(world, f"{path} (the world of seed {seed})")
    return RunInputs(map_spec, map_spec.path, world, seed)


def _labelled(map_spec: MapSpec) -> MapSpec:
    """The map named as the outputs record it: a shipped map by its name (see ``resources.map_label``)."""
    return dataclasses.replace(map_spec, path=map_label(map_spec.path))


TRACE_NAME = "trace.mcap"


def prepare_out_dir(cfg: Config, inputs: RunInputs, out_dir: Path, force: bool = False) -> None:
    """Refuse an output folder that cannot be written or holds a different run; clear a killed run's leftovers.

    Call before :func:`run_episode` (``legocli run`` does; sweeps manage their seed folders).

    Raises:
        OutputError: with one line naming the folder and the problem; nothing is written then.
    """
    from legocli.mission.outdir import RunIdentity, prepare_run_folder

    identity = RunIdentity(cfg.mission.assignment, inputs.seed, inputs.map_path, cfg.to_dict())
    prepare_run_folder(out_dir, identity, force)


def run_episode(
    cfg: Config,
    inputs: RunInputs,
    out_dir: Path,
    command: str,
    overrides: Mapping[str, Any] | None = None,
    cell: Mapping[str, Any] | None = None,
    watch=None,
    started_s: float | None = None,
) -> dict:
    """Simulate one episode and write its folder; returns the summary (as in summary.json).

    The trace is written to a temporary name in the folder and renamed when complete, like every
    other output, so a killed run never leaves a half-written ``trace.mcap``.

    Args:
        overrides: ``{key: value}`` the config files and ``--set`` gave, recorded with the config.
        cell: a sweep cell's ``{"index", "overrides"}``, recorded when given.
        watch: a :class:`~legocli.mission.watch.Watch` (live server, window, pacing) or None; it
            observes the run, which gives the same outputs with it or without.
        started_s: the :func:`time.perf_counter` value at the command's start, from which
            ``total_wall_time_s`` counts (``legocli run`` gives its process's start); None: now.
    """
    import time

    from legocli.mission.episode import Episode
    from legocli.mission.outputs import add_total_wall_time, build_summary, write_run

    started_s = time.perf_counter() if started_s is None else started_s

    out_dir = Path(out_dir)
    recorders = []
    factory = None
    if cfg.trace.enabled:
        out_dir.mkdir(parents=True, exist_ok=True)
        partial = out_dir / f".{TRACE_NAME}.partial"

        def factory(scene):
            from legocli.sim.playback import StateCapture
            from legocli.trace.process import open_recorder

            rec = open_recorder(
                partial,
                cfg,
                seed=inputs.seed,
                command=command,
                map_spec=inputs.map_spec,
                map_path=inputs.map_path,
                map_text=inputs.world.map_text,
                world=inputs.world,
                capture=StateCapture(scene),
                overrides=overrides,
                cell=cell,
                tap=None if watch is None else watch.tap,
            )
            recorders.append(rec)
            return rec

    if watch is not None:
        factory = watch.factory(factory, inputs.map_spec, inputs.world.area_radius_m)

    try:
        gui = watch is not None and watch.options.gui
        result = Episode(cfg, inputs.map_spec, inputs.world, inputs.seed, recorder_factory=factory, gui=gui).run()
        summary = build_summary(result, inputs.world, cfg, inputs.map_path, command, overrides, cell)
        for rec in recorders:
            rec.finish(summary, result.final_bricks)
    finally:
        for rec in recorders:
            rec.close()
    if recorders:
        os.replace(out_dir / f".{TRACE_NAME}.partial", out_dir / TRACE_NAME)
    add_total_wall_time(summary, started_s)  # the trace holds no wall-clock field, so it is added last
    write_run(out_dir, result, inputs.world, summary)
    return summary
