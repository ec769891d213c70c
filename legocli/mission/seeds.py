"""Seed derivation: one root seed, independent child streams for each use.

The world and the episode draw from separate children of ``SeedSequence(seed)``, so a world file
plus the seed reproduces a run whether the world was generated or loaded.
"""

from __future__ import annotations

import numpy as np

WORLD_STREAM = 0
EPISODE_STREAM = 1
FAULT_STREAM = 2


def child_rng(seed: int, stream: int) -> np.random.Generator:
    """Generator for one named stream of a run's seed."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(stream + 1)[stream])
