"""The real per-seed function of a sweep: one ``legocli run`` in a worker process."""

from __future__ import annotations

from pathlib import Path

from legocli.sweep.job import SeedJob


def run_seed(job: SeedJob, out_dir: Path) -> dict:
    """Generate the seed's world, simulate the episode and write its folder, as ``legocli run`` does.

    Every worker builds its own PyBullet client inside the episode and closes it at the end.

    Returns:
        The summary (the content of ``summary.json``).
    """
    from legocli.config import config_from_dict
    from legocli.mission.runner import load_inputs, run_episode
    from legocli.trace.process import write_in_process

    # Every core already runs an episode: a trace writer process per episode would only compete.
    write_in_process()
    cfg = config_from_dict(job.config)
    map_path = Path(job.map_path) if job.map_path is not None else None
    inputs = load_inputs(cfg, job.seed, map_path)
    return run_episode(cfg, inputs, out_dir, job.command, job.overrides, job.cell)
