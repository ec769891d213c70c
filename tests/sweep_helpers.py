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
        map_label="assignment1",
        timeout_s=timeout_s,
        resume=resume,
    )


def grid_spec(out_dir: Path, seeds=(0, 1, 2), key: str = "base.lyapunov_kp", values=(5.0, 10.0)):
    """A sweep of the fake episode over a one-key grid (each value a cell), writing into ``out_dir``."""
    from legocli.sweep.spec import make_cells

    config = Config().to_dict()
    grid = ((key, tuple(values)),)
    spec = fake_spec(out_dir, seeds=seeds)
    return SweepSpec(**{**spec.__dict__, "config": config, "grid": grid, "cells": make_cells(config, grid)})
