"""Shared helpers of the sweep tests: a small spec over the fake episode."""

from pathlib import Path

from legocli.config import Config
from legocli.sweep.core import SweepSpec


def fake_spec(out_dir: Path, seeds=(0, 1, 2), timeout_s: float | None = 20.0, resume: bool = False, config=None):
    """A sweep of assignment 1 over ``seeds`` for the fake episode, writing into ``out_dir``."""
    return SweepSpec(
        assignment=1,
        seeds=tuple(seeds),
        config=(config or Config()).to_dict(),
        out_dir=Path(out_dir),
        map_label="maps/assignment1.txt",
        timeout_s=timeout_s,
        resume=resume,
    )
