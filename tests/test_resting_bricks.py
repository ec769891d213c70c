"""Settled bricks stay where they were placed while the world steps at the default physics rate.

A brick resting upside down on its studs is the touchiest case: with 2 dt steps alone
(``sim.steady_stride`` 2) it crept 82 mm within 3 s on seed 2118's world, which put its report 34 mm
off. The default takes long steps only while the scene's sleeper has every brick asleep
(:mod:`legocli.sim.sleeper`), so the same world stays put.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from legocli.mission.runner import load_inputs, make_config
from legocli.sim.scene import Scene


def _creep_mm(stride: int, sleeper: bool = True, seconds: float = 10.0) -> tuple[list[float], int]:
    """Each brick's displacement after ``seconds`` of steady control steps, and the long steps taken."""
    cfg = make_config(3)
    cfg = cfg.replace(sim=dataclasses.replace(cfg.sim, steady_stride=stride))
    world = load_inputs(cfg, 2118).world
    scene = Scene(cfg, world.bricks)
    if not sleeper:
        scene.sleeper = None
    long_steps = 0
    try:
        before = [s.position_m for s in scene.brick_states()]
        per_control = cfg.sim.steps_per_control
        for _ in range(round(seconds / cfg.sim.control_dt_s)):
            scene.step(per_control, stride)  # as the control loop steps a steady phase
            long_steps += scene._stride > 1
        after = [s.position_m for s in scene.brick_states()]
    finally:
        scene.close()
    return [1000.0 * float(np.linalg.norm(np.subtract(a, b))) for a, b in zip(before, after, strict=True)], long_steps


def test_resting_bricks_stay_put_at_the_default_rate():
    cfg = make_config(3)
    assert cfg.sim.steady_stride == 2
    creep, long_steps = _creep_mm(cfg.sim.steady_stride)
    assert max(creep) < 2.0, creep
    assert long_steps > 500  # of 600 control steps: the bricks sleep within a second


def test_the_check_sees_creep_at_long_steps_without_the_sleeper():
    # the check itself can fail: at 2 dt, awake, the upside-down bricks of this world slide
    creep, _ = _creep_mm(2, sleeper=False)
    assert max(creep) > 10.0, creep
