"""The shipped CNN weights (classification/cnn.py): they load, classify stored crops right, bad files fail clearly."""

from pathlib import Path

import numpy as np
import pytest
import torch

from legocli.catalog import NUM_CLASSES
from legocli.errors import LegoError, WeightsError
from legocli.perception.classification.cnn import DEFAULT_WEIGHTS, CnnClassifier, save_weights
from legocli.perception.classification.network import BrickCnn, parameter_count

CROPS = Path(__file__).resolve().parent / "data" / "crops" / "crops.npz"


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
