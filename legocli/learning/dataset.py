"""The classifier's dataset: crops of settled bricks rendered by the simulator, with randomisation.

Generation, scene by scene (scene ``k`` of a split with seed ``s`` draws from
``default_rng(SeedSequence([s, k]))`` alone, so any number of worker processes gives the same
data): an assignment 3 world of four areas is sampled (:func:`legocli.mission.sampling.sample_assignment3`:
0-3 bricks per area, any class, standing, lying or upside down, as the missions see them) with
random colours, dropped and settled by the physics; each area with bricks is photographed by the
two cameras from :attr:`DatasetParams.views_per_area` stop poses (random approach heading, stop
error, random or default lighting); camera noise is added to the colour and the depth; every brick
of the area gives one top crop and one side crop (:mod:`legocli.perception.classification.crops`) around its true
box, with a small error of centre and yaw (a detection's), the top crop turned by a random half
turn (a quarter turn for near-square boxes, whose long side a detection may take either way).

Folder format (``meta.json`` + one ``.npz`` per split)::

    meta.json   {"format": "legocli-brick-crops", "version": 1, "crop": {width_px, height_px,
                 pixel_m, height_unit_m, channels}, "classes": [...], "params": {...},
                 "splits": {"train": {"seed", "scenes", "crops"}, "val": {...}}}
    train.npz   crops  uint8 (N, 4, 40, 64)  top crops: red, green, blue, height above floor / 0.5 mm
                side   uint8 (N, 4, 32, 32)  side crops (lower camera), same channels
                labels int64 (N,)            class index 0-10
                poses  uint8 (N,)            index into formats.world.POSES (the drop pose)
                scenes int32 (N,)            scene index within the split
    val.npz     the same, from the held-out validation seed

This module is part of the classifier's tool side (with training and evaluation): it builds
worlds with the mission's sampler, so it sits above :mod:`legocli.mission`.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from legocli.catalog import BRICKS
from legocli.config import Config
from legocli.errors import LegoError
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import POSES
from legocli.learning.scenes import T_base_camera, brick_box, camera_pose, random_colour, stop_pose
from legocli.perception.camera import CameraModel
from legocli.perception.classification.crops import CROP_SHAPE, SIDE_CROP_SHAPE, CameraView, crop_layout

FORMAT = "legocli-brick-crops"
VERSION = 1
AREAS_XY_M = ((0.0, 0.0), (2.0, 0.0), (0.0, 2.0), (2.0, 2.0))
"""Area centres of a dataset scene, metres: far enough apart that a view holds one area."""


@dataclass(frozen=True)
class DatasetParams:
    """How a dataset is randomised (recorded in ``meta.json``).

    Attributes:
        views_per_area: photographs of each area with bricks per scene.
        stop_sigma_xy_m: stop position error per axis, metres.
        stop_sigma_yaw_rad: stop heading error, radians.
        default_lighting_fraction: share of views with the renderer's default light (the mission's).
        centre_sigma_m: error of the crop centre per axis (a detection's), metres.
        yaw_sigma_rad: error of the crop's yaw, radians.
        rgb_noise_max: the colour noise's standard deviation is uniform in [0, this], gray levels.
        depth_noise_max_m: the depth noise's standard deviation is uniform in [0, this], metres.
        square_ratio: boxes whose short side is at least this fraction of the long one are cropped
            along either side.
    """

    views_per_area: int = 2
    stop_sigma_xy_m: float = 0.03
    stop_sigma_yaw_rad: float = 0.03
    default_lighting_fraction: float = 0.25
    centre_sigma_m: float = 0.0025
    yaw_sigma_rad: float = math.radians(3.0)
    rgb_noise_max: float = 4.0
    depth_noise_max_m: float = 0.0005
    square_ratio: float = 0.8


@dataclass(frozen=True)
class Split:
    """Crops of one split (see the module docstring for the arrays)."""

    crops: np.ndarray
    side: np.ndarray
    labels: np.ndarray
    poses: np.ndarray
    scenes: np.ndarray

    def __len__(self) -> int:
        return int(self.labels.shape[0])

    @staticmethod
    def concatenate(parts: list[Split]) -> Split:
        """One split of several, in order."""
        if not parts:
            return _empty_split()
        return Split(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in dataclasses.fields(Split)))


def _empty_split() -> Split:
    return Split(
        np.zeros((0, *CROP_SHAPE), np.uint8),
        np.zeros((0, *SIDE_CROP_SHAPE), np.uint8),
        np.zeros(0, np.int64),
        np.zeros(0, np.uint8),
        np.zeros(0, np.int32),
    )


def scene_rng(split_seed: int, scene: int) -> np.random.Generator:
    """The generator of scene ``scene`` of a split: depends on these two numbers only."""
    return np.random.default_rng(np.random.SeedSequence([split_seed, scene]))


def _noisy(photo, rng: np.random.Generator, params: DatasetParams) -> tuple[np.ndarray, np.ndarray]:
    """The photo's colour and depth with Gaussian noise of random strength."""
    rgb_sigma = rng.uniform(0.0, params.rgb_noise_max)
    depth_sigma = rng.uniform(0.0, params.depth_noise_max_m)
    rgb = np.clip(photo.rgb + rng.normal(0.0, rgb_sigma, photo.rgb.shape), 0, 255).astype(np.uint8)
    depth = (photo.depth_m + rng.normal(0.0, depth_sigma, photo.depth_m.shape)).astype(np.float32)
    return rgb, depth


def _jittered_box(brick_class: int, T_world_brick: np.ndarray, rng: np.random.Generator, params: DatasetParams):
    centre, yaw, size_long, size_short = brick_box(brick_class, T_world_brick)
    turns = 4 if size_short >= params.square_ratio * size_long else 2
    yaw += 2 * math.pi / turns * int(rng.integers(turns)) + rng.normal(0.0, params.yaw_sigma_rad)
    dx, dy = rng.normal(0.0, params.centre_sigma_m, size=2)
    return (centre[0] + dx, centre[1] + dy), yaw


def generate_scene(split_seed: int, scene: int, params: DatasetParams, cfg: Config | None = None) -> Split:
    """The crops of one scene (see the module docstring).

    Args:
        split_seed: the split's seed.
        scene: index of the scene in the split.
        params: randomisation settings.
        cfg: physics, world and camera settings (default: ``Config()``, a mission's).
    """
    from legocli.mission.sampling import sample_assignment3
    from legocli.sim.crops import sample_lighting, settle_and_photograph

    cfg = cfg or Config()
    rng = scene_rng(split_seed, scene)
    map_spec = MapSpec("<dataset>", (0.0, -2.0), AREAS_XY_M, (), ())
    bricks = [
        dataclasses.replace(b, colour_rgba=random_colour(rng))
        for b in sample_assignment3(map_spec, cfg.world.area_radius_m, rng)
    ]
    T_base_upper, T_base_lower = T_base_camera("upper"), T_base_camera("lower")
    views, view_areas = [], []
    for area, centre in enumerate(AREAS_XY_M, start=1):
        if not any(b.area == area for b in bricks):
            continue
        for _ in range(params.views_per_area):
            heading = float(rng.uniform(-math.pi, math.pi))
            base = stop_pose(centre, heading, cfg, rng, params.stop_sigma_xy_m, params.stop_sigma_yaw_rad)
            lighting = None if rng.random() < params.default_lighting_fraction else sample_lighting(rng)
            views.append((camera_pose(base, T_base_upper), cfg.cameras.upper, lighting))
            views.append((camera_pose(base, T_base_lower), cfg.cameras.lower, lighting))
            view_areas.append(area)
    if not views:
        return _empty_split()
    poses, photos = settle_and_photograph(bricks, views, cfg)
    upper_model = CameraModel.from_config(cfg.cameras.upper)
    lower_model = CameraModel.from_config(cfg.cameras.lower)
    tops, sides, labels, pose_ids = [], [], [], []
    for k, area in enumerate(view_areas):
        upper, lower = photos[2 * k], photos[2 * k + 1]
        top_view = CameraView.from_images(
            *_noisy(upper, rng, params), upper_model, upper.T_world_camera, cfg.vision.gray_threshold
        )
        side_view = CameraView.from_images(
            *_noisy(lower, rng, params), lower_model, lower.T_world_camera, cfg.vision.gray_threshold
        )
        for b, T_world_brick in zip(bricks, poses, strict=True):
            if b.area != area:
                continue
            centre, yaw = _jittered_box(b.brick_class, T_world_brick, rng, params)
            tops.append(top_view.top_crop(centre, yaw))
            sides.append(side_view.side_crop(centre))
            labels.append(b.brick_class)
            pose_ids.append(POSES.index(b.pose))
    n = len(labels)
    return Split(
        np.stack(tops),
        np.stack(sides),
        np.asarray(labels, np.int64),
        np.asarray(pose_ids, np.uint8),
        np.full(n, scene, np.int32),
    )


def _generate_chunk(split_seed: int, scenes: list[int], params: DatasetParams, cfg: Config | None) -> Split:
    return Split.concatenate([generate_scene(split_seed, k, params, cfg) for k in scenes])


def generate_split(
    split_seed: int,
    n_scenes: int,
    params: DatasetParams,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
    cfg: Config | None = None,
) -> Split:
    """The crops of scenes ``0 .. n_scenes - 1`` of a split, in scene order.

    Args:
        split_seed: the split's seed.
        n_scenes: number of scenes.
        params: randomisation settings.
        workers: processes rendering in parallel (1: in this process); the data do not depend on it.
        progress: called with the number of scenes just finished.
        cfg: physics, world and camera settings (default: ``Config()``).
    """
    chunk = 10
    chunks = [list(range(i, min(i + chunk, n_scenes))) for i in range(0, n_scenes, chunk)]
    parts: list[Split] = []
    if workers <= 1:
        for scenes in chunks:
            parts.append(_generate_chunk(split_seed, scenes, params, cfg))
            if progress:
                progress(len(scenes))
        return Split.concatenate(parts)
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(_generate_chunk, split_seed, scenes, params, cfg) for scenes in chunks]
        for future, scenes in zip(futures, chunks, strict=True):
            parts.append(future.result())
            if progress:
                progress(len(scenes))
    return Split.concatenate(parts)


def save_split(path: Path, split: Split) -> None:
    """Write one split as a compressed ``.npz``."""
    np.savez_compressed(path, **{f.name: getattr(split, f.name) for f in dataclasses.fields(Split)})


def load_split(path: Path) -> Split:
    """Read one split written by :func:`save_split`.

    Raises:
        LegoError: when the file is missing or is not a split of the current crop format.
    """
    try:
        with np.load(path) as data:
            split = Split(*(data[f.name] for f in dataclasses.fields(Split)))
    except (OSError, KeyError, ValueError) as err:
        raise LegoError(f"{path}: not a crop dataset split ({err})") from err
    shapes = (split.crops.shape[1:], split.side.shape[1:])
    if split.crops.dtype != np.uint8 or shapes != (CROP_SHAPE, SIDE_CROP_SHAPE):
        raise LegoError(f"{path}: crops of shapes {shapes}, expected {(CROP_SHAPE, SIDE_CROP_SHAPE)}")
    return split


def save_dataset(
    folder: Path, splits: dict[str, tuple[int, int, Split]], params: DatasetParams, config: dict | None = None
) -> None:
    """Write a dataset folder.

    Args:
        folder: created if needed.
        splits: name -> ``(seed, scenes, split)``.
        params: the randomisation it was made with.
        config: ``Config.to_dict()`` it was rendered with, when not the defaults (recorded as ``config``).
    """
    folder.mkdir(parents=True, exist_ok=True)
    for name, (_, _, split) in splits.items():
        save_split(folder / f"{name}.npz", split)
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "crop": crop_layout(),
        "classes": [b.name for b in BRICKS],
        "poses": list(POSES),
        "params": dataclasses.asdict(params),
        "splits": {name: {"seed": s, "scenes": n, "crops": len(sp)} for name, (s, n, sp) in splits.items()},
    }
    if config is not None:
        meta["config"] = config
    (folder / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")


def read_meta(folder: Path) -> dict:
    """``meta.json`` of a dataset folder.

    Raises:
        LegoError: when it is missing or is not a dataset of this format and version.
    """
    try:
        meta = json.loads((folder / "meta.json").read_text())
    except (OSError, ValueError) as err:
        raise LegoError(f"{folder}: not a crop dataset ({err})") from err
    if meta.get("format") != FORMAT or meta.get("version") != VERSION or meta.get("crop") != crop_layout():
        raise LegoError(f"{folder}: a dataset of another format or crop layout")
    return meta
