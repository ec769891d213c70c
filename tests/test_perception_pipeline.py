"""The one perception pipeline (perception/pipeline.py): what it chains, what it refuses, who uses it."""

import ast
import dataclasses
import typing
from pathlib import Path

import numpy as np
import pytest
from perception_synth import PlacedBrick, render, upper_camera_pose

from legocli.catalog import NUM_CLASSES, brick
from legocli.config import Config, VisionConfig
from legocli.errors import ConfigError
from legocli.perception import CameraImages, CameraModel, CameraPoses, load_models, perceive
from legocli.perception.classification.crops import CameraView
from legocli.perception.classification.fusion import MODES, fuse
from legocli.perception.classification.geometric import classify_geometry
from legocli.perception.detection.localize import detect_bricks
from legocli.perception.pipeline import check_classifier

PACKAGE = Path(__file__).resolve().parent.parent / "legocli"


def _cfg(classifier: str) -> Config:
    cfg = Config()
    return cfg.replace(vision=dataclasses.replace(cfg.vision, classifier=classifier))


@pytest.fixture(scope="module")
def look():
    """Two standing bricks under the upper camera; the lower camera sees an empty floor."""
    cfg = Config()
    upper = CameraModel.from_config(cfg.cameras.upper)
    T_upper = upper_camera_pose(0.0, 0.0, 0.3)
    x, y = T_upper[0, 3], T_upper[1, 3]
    bricks = [PlacedBrick(brick(9), x - 0.06, y + 0.02, 0.4), PlacedBrick(brick(7), x + 0.07, y - 0.03, -1.1)]
    rgb, depth = render(upper, T_upper, bricks)
    low = cfg.cameras.lower
    lower_rgb = np.zeros((low.height_px, low.width_px, 3), np.uint8)
    lower_depth = np.full((low.height_px, low.width_px), np.float32(low.far_m))
    T_lower = T_upper.copy()
    return CameraImages(rgb, depth, lower_rgb, lower_depth), CameraPoses(T_upper, T_lower)


def test_geometry_alone_is_detect_then_classify(look):
    images, poses = look
    cfg = _cfg("geometry")
    bricks = perceive(images, poses, cfg)
    upper = CameraModel.from_config(cfg.cameras.upper)
    detections = detect_bricks(images.upper_rgb, images.upper_depth_m, upper, poses.T_world_upper, cfg.vision)
    assert len(bricks) == len(detections) == 2
    assert sorted(b.geometry.class_index for b in bricks) == [7, 9]
    for b, d in zip(bricks, detections, strict=True):
        assert b.detection.xy_world_m == d.xy_world_m
        assert b.cnn_probabilities is None
        assert np.array_equal(b.probabilities, np.asarray(classify_geometry(d).scores))
        assert b.probabilities.shape == (NUM_CLASSES,)


@pytest.mark.parametrize("mode", ["cnn", "fused"])
def test_cnn_and_fused_read_both_cameras_and_report_their_own_probabilities(look, mode):
    images, poses = look
    cfg = _cfg(mode)
    cnn = load_models(cfg)
    bricks = perceive(images, poses, cfg, cnn)
    threshold = cfg.vision.gray_threshold
    top = CameraView.from_images(
        images.upper_rgb,
        images.upper_depth_m,
        CameraModel.from_config(cfg.cameras.upper),
        poses.T_world_upper,
        threshold,
    )
    side = CameraView.from_images(
        images.lower_rgb,
        images.lower_depth_m,
        CameraModel.from_config(cfg.cameras.lower),
        poses.T_world_lower,
        threshold,
    )
    expected = cnn.predict_detections(top, [b.detection for b in bricks], side)
    for b, p in zip(bricks, expected, strict=True):
        assert np.array_equal(b.cnn_probabilities, p)
        want = p if mode == "cnn" else fuse(np.asarray(b.geometry.scores), p)
        assert np.array_equal(b.probabilities, want)


def test_an_unknown_classifier_or_a_missing_cnn_is_refused(look):
    images, poses = look
    # The config refuses an unknown classifier where it is built, before any pipeline sees it ...
    with pytest.raises(ConfigError, match='vision.classifier = "bayes": expected one of "geometry", "cnn", "fused"'):
        _cfg("bayes")
    # ... and the pipeline's own guard (for a mode given directly) knows the same names.
    allowed = typing.get_args(typing.get_type_hints(VisionConfig)["classifier"])
    assert allowed == MODES
    with pytest.raises(ConfigError, match="vision.classifier must be one of geometry, cnn, fused"):
        check_classifier("bayes")
    with pytest.raises(ValueError, match="needs the CNN"):
        perceive(images, poses, _cfg("fused"))
    assert load_models(_cfg("geometry")) is None


@pytest.mark.parametrize("user", ["mission/look.py", "learning/evaluate.py"])
def test_the_mission_and_the_evaluation_see_through_the_same_pipeline(user):
    # Neither may chain detection, classification and fusion on its own: a change to the pipeline
    # must reach both.
    tree = ast.parse((PACKAGE / user).read_text())
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    modules = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert "perceive" in imported
    assert not {"detect_bricks", "classify_geometry", "fuse", "CnnClassifier"} & (imported - {"perceive"})
    assert not any(m and m.startswith(("legocli.perception.detection", "legocli.perception.fitting")) for m in modules)
