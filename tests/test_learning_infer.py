"""The shipped CNN weights: they load, classify stored crops right, and bad files are clear errors."""

import ast
from pathlib import Path

import numpy as np
import pytest
import torch

from legocli.catalog import NUM_CLASSES
from legocli.errors import LegoError, WeightsError
from legocli.learning.infer import DEFAULT_WEIGHTS, CnnClassifier, fuse, save_weights
from legocli.learning.model import BrickCnn, parameter_count

CROPS = Path(__file__).resolve().parent / "data" / "crops" / "crops.npz"
PACKAGE = Path(__file__).resolve().parent.parent / "legocli"


@pytest.fixture(scope="module")
def shipped():
    torch.set_num_threads(1)
    return CnnClassifier.load()


@pytest.fixture(scope="module")
def stored():
    with np.load(CROPS) as data:
        return {k: data[k] for k in data.files}


def test_shipped_weights_are_package_data_and_small():
    assert DEFAULT_WEIGHTS.is_file()
    assert DEFAULT_WEIGHTS.stat().st_size < 2_000_000
    assert parameter_count(BrickCnn()) * 4 < 2_000_000


def test_shipped_weights_give_the_expected_class_on_stored_crops(shipped, stored):
    probabilities = shipped.predict(stored["crops"], stored["side"])
    assert probabilities.shape == (len(stored["labels"]), NUM_CLASSES)
    assert np.allclose(probabilities.sum(axis=1), 1.0)
    assert np.array_equal(probabilities.argmax(axis=1), stored["labels"])
    assert (probabilities.max(axis=1) > 0.8).all()


def test_top_crops_alone_still_classify_every_class_but_the_upside_down_twins(shipped, stored):
    predicted = shipped.predict(stored["crops"]).argmax(axis=1)
    # Upside down, X1_Y2_Z2 and X1_Y2_Z2_TWINFILLET have the same flat bottom seen from above.
    twins = np.isin(stored["labels"], (2, 4)) & (stored["poses"] == 2)
    assert np.array_equal(predicted[~twins], stored["labels"][~twins])


def test_one_crop_is_a_batch_of_one_and_bad_shapes_are_refused(shipped, stored):
    assert shipped.predict(stored["crops"][0], stored["side"][0]).shape == (1, NUM_CLASSES)
    assert shipped.predict(stored["crops"][:0]).shape == (0, NUM_CLASSES)
    with pytest.raises(ValueError):
        shipped.predict(stored["crops"][:2], stored["side"][:1])


def test_missing_weights_are_a_clear_error(tmp_path):
    with pytest.raises(WeightsError, match="not found") as info:
        CnnClassifier.load(tmp_path / "nope.pt")
    assert isinstance(info.value, LegoError)


def test_corrupt_weights_are_a_clear_error(tmp_path):
    damaged = tmp_path / "damaged.pt"
    damaged.write_bytes(DEFAULT_WEIGHTS.read_bytes()[:5000])
    with pytest.raises(WeightsError, match="cannot be read"):
        CnnClassifier.load(damaged)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(WeightsError, match="not a legocli brick CNN"):
        CnnClassifier.load(foreign)


def test_weights_of_another_network_are_refused(tmp_path):
    path = tmp_path / "w.pt"
    save_weights(path, BrickCnn(), {"note": "untrained"})
    assert CnnClassifier.load(path).info == {"note": "untrained"}
    payload = torch.load(path, weights_only=True)
    payload["state_dict"].pop(next(iter(payload["state_dict"])))
    torch.save(payload, path)
    with pytest.raises(WeightsError, match="do not fit"):
        CnnClassifier.load(path)


def test_fusion_is_a_floored_normalised_product():
    geometry = np.eye(NUM_CLASSES)[3]
    cnn = np.full(NUM_CLASSES, 0.01)
    cnn[5] = 0.9
    fused = fuse(geometry, cnn)
    assert fused.sum() == pytest.approx(1.0)
    assert fused.argmax() == 3  # geometry sure, the CNN not so sure of another class
    both = fuse(geometry, np.eye(NUM_CLASSES)[3] * 0.99 + 0.001)
    assert both[3] > 0.99
    split = fuse(np.full(NUM_CLASSES, 1 / NUM_CLASSES), cnn)
    assert split.argmax() == 5  # geometry undecided: the CNN decides
    assert fuse(np.stack([geometry, geometry]), np.stack([cnn, cnn])).shape == (2, NUM_CLASSES)


@pytest.mark.parametrize("module", ["crop", "model", "infer"])
def test_run_time_modules_import_neither_the_simulator_nor_the_mission(module):
    tree = ast.parse((PACKAGE / "learning" / f"{module}.py").read_text())
    names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    names |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not any(n.startswith(("legocli.sim", "legocli.mission", "pybullet")) for n in names)
