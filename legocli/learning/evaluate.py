"""Evaluation of the classifiers on assignment 3 worlds the training never saw.

For each seed the mission's own world is generated (:func:`legocli.mission.worldgen.generate_world`,
assignment 3: 0-3 bricks per area in every pose) and settled. Each area with bricks is looked at
as the mission does: the base at its stop pose (random approach heading, stop error), both cameras
rendered from the TRUE pose with the renderer's default light, the pixels interpreted with the
ESTIMATED pose (the true one plus the pose sensor's noise), and the images go through the
mission's own pipeline, :func:`legocli.perception.pipeline.perceive`, with the ``fused``
classifier, which also yields the geometric scores and the CNN's probabilities. Each detection is
matched to the nearest true brick (within :data:`MATCH_RADIUS_M`, one to one) and scored three
ways: geometry, the CNN (top and side crops) and their fusion. A true brick without a detection
counts as missed, for all three alike.

The stop and the estimate draw from ``child_rng(seed, EVAL_STREAM)``, a stream no mission uses.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import cache
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from legocli.catalog import NUM_CLASSES
from legocli.config import MAPS_DIR, Config
from legocli.geometry.transforms import invert
from legocli.learning.metrics import confusion_matrix, confusion_report
from legocli.learning.scenes import T_base_camera, brick_box, camera_pose, stop_pose

EVAL_STREAM = 7
"""Child stream of a seed for the evaluation's stop poses and pose estimates."""
MATCH_RADIUS_M = 0.03
"""A detection this close to a true brick's box centre is that brick's, metres."""
STOP_SIGMA_XY_M = 0.02
"""Stop position error per axis, metres."""
STOP_SIGMA_YAW_RAD = 0.02
"""Stop heading error, radians."""
DEFAULT_MAP = MAPS_DIR / "assignment3.txt"
METHODS = ("geometry", "cnn", "fused")


@dataclass(frozen=True)
class BrickOutcome:
    """How one true brick was seen.

    Attributes:
        seed: world seed.
        area: area 1-4.
        brick_class: true class.
        pose: drop pose of the world file (``standing``, ``lying``, ``upside_down``).
        detected: whether a detection was matched to it.
        geometry: the geometric scores (11), empty when not detected.
        cnn: the CNN probabilities (11), empty when not detected.
        fused: the fused probabilities (11), empty when not detected.
    """

    seed: int
    area: int
    brick_class: int
    pose: str
    detected: bool
    geometry: tuple[float, ...] = ()
    cnn: tuple[float, ...] = ()
    fused: tuple[float, ...] = ()


def _config(weights: str | None, cfg: Config | None = None) -> Config:
    """The configuration of the evaluated looks: ``cfg`` (default: the defaults) with assignment 3,
    classifier ``fused`` and these weights."""
    cfg = cfg or Config()
    return cfg.replace(
        mission=dataclasses.replace(cfg.mission, assignment=3),
        vision=dataclasses.replace(cfg.vision, classifier="fused", cnn_weights=weights),
    )


@cache
def _cnn(weights: str | None):
    """The CNN with these weights, loaded once per process."""
    from legocli.perception.pipeline import load_models

    return load_models(_config(weights))


def _match(centres_xy: list[tuple[float, float]], truth_xy: list[tuple[float, float]]) -> dict[int, int]:
    """Greedy one-to-one matching, nearest pairs first: true index -> detection index."""
    pairs = sorted((math.dist(c, t), i, j) for j, c in enumerate(centres_xy) for i, t in enumerate(truth_xy))
    out: dict[int, int] = {}
    used: set[int] = set()
    for d, i, j in pairs:
        if d <= MATCH_RADIUS_M and i not in out and j not in used:
            out[i] = j
            used.add(j)
    return out


def evaluate_seed(
    seed: int, weights: str | None = None, map_path: str | None = None, cfg: Config | None = None
) -> list[BrickOutcome]:
    """Outcomes of every brick of one seed's assignment 3 world (see the module docstring).

    Args:
        seed: world seed.
        weights: CNN weights file (None: the shipped ones).
        map_path: map file (None: ``maps/assignment3.txt``).
        cfg: world, camera, vision and pose-noise settings (None: the defaults); its assignment is 3.
    """
    from legocli.formats.mapfile import parse_map
    from legocli.mission.seeds import child_rng
    from legocli.mission.worldgen import generate_world
    from legocli.perception.pipeline import CameraImages, CameraPoses, perceive
    from legocli.sim.crops import settle_and_photograph

    cfg = _config(weights, cfg)
    path = Path(map_path) if map_path else DEFAULT_MAP
    text = path.read_text()
    map_spec = parse_map(text, path)
    world = generate_world(3, seed, map_spec, text, cfg)
    rng = child_rng(seed, EVAL_STREAM)
    T_base_upper, T_base_lower = T_base_camera("upper"), T_base_camera("lower")
    areas = sorted({b.area for b in world.bricks})
    views, estimates = [], []
    for area in areas:
        heading = float(rng.uniform(-math.pi, math.pi))
        base = stop_pose(map_spec.areas_xy[area - 1], heading, cfg, rng, STOP_SIGMA_XY_M, STOP_SIGMA_YAW_RAD)
        noise = rng.normal(size=3) * (cfg.base.pose_noise_xy_m, cfg.base.pose_noise_xy_m, cfg.base.pose_noise_yaw_rad)
        views.append((camera_pose(base, T_base_upper), cfg.cameras.upper, None))
        views.append((camera_pose(base, T_base_lower), cfg.cameras.lower, None))
        estimated = tuple(float(v) for v in np.add(base, noise))
        estimates.append((camera_pose(estimated, T_base_upper), camera_pose(estimated, T_base_lower)))
    if not views:
        return []
    poses, photos = settle_and_photograph(world.bricks, views, cfg)
    cnn = _cnn(weights)
    out = []
    for k, (area, (T_world_upper, T_world_lower)) in enumerate(zip(areas, estimates, strict=True)):
        upper, lower = photos[2 * k], photos[2 * k + 1]
        images = CameraImages(upper.rgb, upper.depth_m, lower.rgb, lower.depth_m)
        bricks = perceive(images, CameraPoses(T_world_upper, T_world_lower), cfg, cnn)
        # Detections are in the estimated frame; compare them with the truth in the true frame.
        T_true_est = upper.T_world_camera @ invert(T_world_upper)
        centres = [tuple((T_true_est @ [*b.detection.xy_world_m, 0.0, 1.0])[:2]) for b in bricks]
        members = [i for i, b in enumerate(world.bricks) if b.area == area]
        truth = [brick_box(world.bricks[i].brick_class, poses[i])[0] for i in members]
        matched = _match(centres, truth)
        for k, i in enumerate(members):
            b = world.bricks[i]
            if k not in matched:
                out.append(BrickOutcome(seed, area, b.brick_class, b.pose, False))
                continue
            seen = bricks[matched[k]]
            out.append(
                BrickOutcome(
                    seed,
                    area,
                    b.brick_class,
                    b.pose,
                    True,
                    tuple(float(v) for v in seen.geometry.scores),
                    tuple(float(v) for v in seen.cnn_probabilities),
                    tuple(float(v) for v in seen.probabilities),
                )
            )
    return out


@dataclass(frozen=True)
class Evaluation:
    """All outcomes of an evaluation, with its confusion matrices."""

    seeds: tuple[int, ...]
    outcomes: tuple[BrickOutcome, ...]

    @property
    def missed(self) -> int:
        """True bricks without a detection."""
        return sum(not o.detected for o in self.outcomes)

    def confusion(self, method: str, pose: str | None = None) -> np.ndarray:
        """(11, 11) counts of (true, predicted) for ``geometry``, ``cnn`` or ``fused``, detected bricks only."""
        seen = [o for o in self.outcomes if o.detected and (pose is None or o.pose == pose)]
        if not seen:
            return np.zeros((NUM_CLASSES, NUM_CLASSES), np.int64)
        true = [o.brick_class for o in seen]
        predicted = [int(np.argmax(getattr(o, method))) for o in seen]
        return confusion_matrix(np.asarray(true), np.asarray(predicted))

    def to_dict(self) -> dict:
        """JSON-ready report: per method the confusion and accuracy, overall and per pose."""
        poses = sorted({o.pose for o in self.outcomes})
        return {
            "seeds": list(self.seeds),
            "bricks": len(self.outcomes),
            "missed": self.missed,
            "methods": {
                m: {
                    "all": confusion_report(self.confusion(m)),
                    "by_pose": {p: confusion_report(self.confusion(m, p)) for p in poses},
                }
                for m in METHODS
            },
            "outcomes": [dataclasses.asdict(o) for o in self.outcomes],
        }


def evaluate(
    seeds: list[int],
    weights: str | None = None,
    map_path: str | None = None,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
    cfg: Config | None = None,
) -> Evaluation:
    """Evaluate the three classifiers on the worlds of these seeds.

    Args:
        seeds: world seeds.
        weights: CNN weights file (None: the shipped ones).
        map_path: map file (None: ``maps/assignment3.txt``).
        workers: processes (1: in this process); the results do not depend on it.
        progress: called with each finished seed.
        cfg: the settings of :func:`evaluate_seed` (None: the defaults).
    """
    outcomes: list[BrickOutcome] = []
    if workers <= 1:
        for seed in seeds:
            outcomes += evaluate_seed(seed, weights, map_path, cfg)
            if progress:
                progress(seed)
    else:
        context = get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=context) as pool:
            futures = [pool.submit(evaluate_seed, seed, weights, map_path, cfg) for seed in seeds]
            for seed, future in zip(seeds, futures, strict=True):
                outcomes += future.result()
                if progress:
                    progress(seed)
    return Evaluation(tuple(seeds), tuple(outcomes))
