"""Settled bricks stay where they were placed while the world steps at the default physics rate.

A brick resting upside down on its studs is the touchiest case: with 2 dt steps (``sim.steady_stride``
2) it crept 82 mm in 20 s on seed 2118's world, which put its report 34 mm off.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from legocli.mission.runner import load_inputs, make_config
from legocli.sim.scene import Scene


def _creep_mm(stride: int, seconds: float = 10.0) -> list[float]:
    cfg = make_config(3)
    cfg = cfg.replace(sim=dataclasses.replace(cfg.sim, steady_stride=stride))
    world = load_inputs(cfg, 2118).world
    scene = Scene(cfg, world.bricks)
    try:
        before = [s.position_m for s in scene.brick_states()]
        steps = round(seconds / cfg.sim.physics_dt_s)
        scene.step(steps - steps % stride, stride)
        after = [s.position_m for s in scene.brick_states()]
    finally:
        scene.close()
    return [1000.0 * float(np.linalg.norm(np.subtract(a, b))) for a, b in zip(before, after, strict=True)]


def test_resting_bricks_stay_put_at_the_default_rate():
    cfg = make_config(3)
    creep = _creep_mm(cfg.sim.steady_stride)
    assert max(creep) < 2.0, creep


def test_the_check_sees_creep_at_long_steps():
    # the check itself can fail: at 2 dt the upside-down bricks of this world slide
    assert max(_creep_mm(2)) > 10.0
