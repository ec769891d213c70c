"""The shipped CNN weights (classification/cnn.py): they load, classify stored crops right, bad files fail clearly;
the numpy network (forward.py, torchfile.py) equals torch's and a prediction imports no torch."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from legocli.catalog import NUM_CLASSES
from legocli.errors import LegoError, WeightsError
from legocli.perception.classification.cnn import DEFAULT_WEIGHTS, CnnClassifier, save_weights
from legocli.perception.classification.layout import state_keys
from legocli.perception.classification.network import BrickCnn, parameter_count

CROPS = Path(__file__).resolve().parent / "data" / "crops" / "crops.npz"


@pytest.fixture(scope="module")
def shipped():
    return CnnClassifier.load()


@pytest.fixture(scope="module")
def torch_model():
    """The shipped weights in torch's own network, read by torch."""
    torch.set_num_threads(1)
    model = BrickCnn()
    model.load_state_dict(torch.load(DEFAULT_WEIGHTS, weights_only=True)["state_dict"])
    return model.eval()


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


def test_the_layout_names_the_torch_networks_state_dict():
    assert state_keys() == list(BrickCnn().state_dict())


def test_numpy_inference_equals_torch_on_real_and_random_crops(shipped, stored, torch_model):
    rng = np.random.default_rng(0)
    noise_top = rng.integers(0, 256, size=(8, *stored["crops"].shape[1:]), dtype=np.uint8)
    noise_side = rng.integers(0, 256, size=(8, *stored["side"].shape[1:]), dtype=np.uint8)
    no_side = np.zeros_like(stored["side"])
    for top, side in ((stored["crops"], stored["side"]), (stored["crops"], no_side), (noise_top, noise_side)):
        with torch.no_grad():
            logits = torch_model(torch.from_numpy(top).float(), torch.from_numpy(side).float())
        expected = torch.softmax(logits, dim=1).double().numpy()
        ours = shipped.predict(top, side)
        assert np.max(np.abs(shipped.network.logits(top, side) - logits.numpy())) <= 1e-4
        assert np.max(np.abs(ours - expected)) <= 1e-5
        assert np.array_equal(ours.argmax(axis=1), expected.argmax(axis=1))


def test_the_torch_free_reader_returns_what_torch_load_does():
    from legocli.perception.classification import torchfile

    ours = torchfile.load(DEFAULT_WEIGHTS)
    theirs = torch.load(DEFAULT_WEIGHTS, weights_only=True)
    assert ours.keys() == theirs.keys()
    assert all(ours[k] == theirs[k] for k in ours if k != "state_dict")
    assert list(ours["state_dict"]) == list(theirs["state_dict"])
    for key, tensor in theirs["state_dict"].items():
        assert ours["state_dict"][key].dtype == tensor.numpy().dtype, key
        assert np.array_equal(ours["state_dict"][key], tensor.numpy()), key


def test_the_reader_keeps_views_strides_and_refuses_views_past_their_storage(tmp_path):
    from legocli.perception.classification import torchfile

    base = torch.arange(24, dtype=torch.float64).reshape(4, 6)
    path = tmp_path / "views.pt"
    torch.save({"t": base.t(), "slice": base[1:, 2:4], "half": base.half(), "flag": base > 5}, path)
    ours, theirs = torchfile.load(path), torch.load(path, weights_only=True)
    for key in theirs:
        assert np.array_equal(ours[key], theirs[key].numpy()), key
    with pytest.raises(torchfile.TorchFileError, match="past its storage"):
        torchfile._rebuild_tensor(np.zeros(4, np.float32), 2, (2, 2), (2, 1))


def test_a_weights_file_that_needs_code_is_refused(tmp_path):
    path = tmp_path / "code.pt"
    torch.save({"format": "legocli-brick-cnn", "callable": np.add}, path)
    with pytest.raises(WeightsError, match="cannot be read.*not allowed"):
        CnnClassifier.load(path)


def test_weights_with_a_parameter_of_another_network_are_refused(tmp_path):
    path = tmp_path / "w.pt"
    save_weights(path, BrickCnn(), {})
    payload = torch.load(path, weights_only=True)
    payload["state_dict"]["head.9.weight"] = torch.zeros(3)
    torch.save(payload, path)
    with pytest.raises(WeightsError, match="do not fit.*unknown parameters head.9.weight"):
        CnnClassifier.load(path)


def test_loading_the_mission_models_and_predicting_imports_no_torch():
    code = (
        "import sys, numpy as np\n"
        "from legocli.config import Config\n"
        "from legocli.perception.pipeline import load_models\n"
        "cnn = load_models(Config())\n"
        "with np.load(sys.argv[1]) as data:\n"
        "    p = cnn.predict(data['crops'][:3], data['side'][:3])\n"
        "assert p.shape == (3, 11), p.shape\n"
        "print('torch' in sys.modules)\n"
    )
    done = subprocess.run([sys.executable, "-c", code, str(CROPS)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"
