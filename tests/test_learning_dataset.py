"""The crop dataset: seeded scenes, the on-disk format, the simulator's lit rendering."""

import json

import numpy as np
import pybullet as pb
import pytest

from legocli.config import Config
from legocli.errors import LegoError
from legocli.formats.world import POSES, BrickPlacement
from legocli.learning.dataset import (
    DatasetParams,
    Split,
    generate_scene,
    generate_split,
    load_split,
    read_meta,
    save_dataset,
)
from legocli.learning.scenes import T_base_camera, camera_pose
from legocli.perception.classification.crops import CROP_SHAPE, SIDE_CROP_SHAPE
from legocli.sim.camera import render
from legocli.sim.crops import render_lit, sample_lighting
from legocli.sim.scene import Scene

PARAMS = DatasetParams()


@pytest.fixture(scope="module")
def scene_3():
    return generate_scene(11, 3, PARAMS)


def test_a_scene_holds_labelled_top_and_side_crops(scene_3):
    n = len(scene_3)
    assert n > 0
    assert scene_3.crops.shape == (n, *CROP_SHAPE) and scene_3.side.shape == (n, *SIDE_CROP_SHAPE)
    assert scene_3.crops.dtype == np.uint8 and scene_3.side.dtype == np.uint8
    assert set(scene_3.labels.tolist()) <= set(range(11))
    assert set(scene_3.poses.tolist()) <= set(range(len(POSES)))
    assert (scene_3.scenes == 3).all()
    # Every crop sees its brick: something well above the floor in both crops.
    assert (scene_3.crops[:, 3].reshape(n, -1).max(axis=1) > 30).all()
    assert (scene_3.side[:, 3].reshape(n, -1).max(axis=1) > 30).all()


def test_a_scene_depends_only_on_its_seed_and_index(scene_3):
    again = generate_scene(11, 3, PARAMS)
    for name in ("crops", "side", "labels", "poses"):
        assert np.array_equal(getattr(again, name), getattr(scene_3, name))
    other = generate_scene(12, 3, PARAMS)
    assert len(other) != len(scene_3) or not np.array_equal(other.crops, scene_3.crops)


def test_worker_processes_give_the_same_split():
    one = generate_split(5, 2, PARAMS, workers=1)
    two = generate_split(5, 2, PARAMS, workers=2)
    assert np.array_equal(one.crops, two.crops) and np.array_equal(one.labels, two.labels)


def test_dataset_folder_round_trip(tmp_path, scene_3):
    save_dataset(tmp_path, {"train": (0, 1, scene_3), "val": (1, 1, scene_3)}, PARAMS)
    meta = read_meta(tmp_path)
    assert meta["splits"]["train"] == {"seed": 0, "scenes": 1, "crops": len(scene_3)}
    back = load_split(tmp_path / "train.npz")
    assert np.array_equal(back.side, scene_3.side) and np.array_equal(back.labels, scene_3.labels)
    assert len(Split.concatenate([back, back])) == 2 * len(scene_3)


def test_foreign_files_are_reported(tmp_path):
    (tmp_path / "meta.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(LegoError, match="another format"):
        read_meta(tmp_path)
    (tmp_path / "train.npz").write_bytes(b"not a zip")
    with pytest.raises(LegoError, match="not a crop dataset"):
        load_split(tmp_path / "train.npz")
    with pytest.raises(LegoError):
        read_meta(tmp_path / "missing")


def test_render_lit_without_lighting_is_the_mission_render_and_lighting_changes_it():
    cfg = Config()
    bricks = [BrickPlacement(6, 1, (0.9, 0.0, 0.01), (0.0, 0.0, 0.0, 1.0), "standing", (0.9, 0.1, 0.1, 1.0))]
    T = camera_pose((0.0, 0.0, 0.0), T_base_camera("upper"))
    with Scene(cfg, bricks) as scene:
        rgb, depth = render(scene.client, T, cfg.cameras.upper)
        rgb_lit, depth_lit = render_lit(scene.client, T, cfg.cameras.upper, None)
        assert np.array_equal(rgb, rgb_lit) and np.array_equal(depth, depth_lit)
        lighting = sample_lighting(np.random.default_rng(3))
        rgb_other, depth_other = render_lit(scene.client, T, cfg.cameras.upper, lighting)
        assert not np.array_equal(rgb, rgb_other)
        assert np.allclose(depth, depth_other, atol=1e-5)
        assert pb.isConnected(scene.client)
