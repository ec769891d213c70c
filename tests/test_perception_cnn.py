"""The shipped CNN weights (classification/cnn.py): they load, classify stored crops right, bad files fail clearly.

Also the numpy forward pass a run uses (classification/forward.py): it equals torch's network, its
products are exact, and its probabilities are the same bits on any thread count and in any batch.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from legocli.catalog import NUM_CLASSES
from legocli.errors import LegoError, WeightsError
from legocli.perception.classification import torchfile
from legocli.perception.classification.cnn import DEFAULT_WEIGHTS, CnnClassifier, save_weights
from legocli.perception.classification.forward import exact_product, grid_bits, on_grid
from legocli.perception.classification.layout import parameter_shapes
from legocli.perception.classification.network import BrickCnn, parameter_count

CROPS = Path(__file__).resolve().parent / "data" / "crops" / "crops.npz"


@pytest.fixture(scope="module")
def shipped():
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


def test_the_reader_gives_what_torch_load_gives():
    ours = torchfile.load(DEFAULT_WEIGHTS)
    theirs = torch.load(DEFAULT_WEIGHTS, map_location="cpu", weights_only=True)
    assert {k: v for k, v in ours.items() if k != "state_dict"} == {
        k: v for k, v in theirs.items() if k != "state_dict"
    }
    assert list(ours["state_dict"]) == list(theirs["state_dict"])
    for name, tensor in theirs["state_dict"].items():
        mine = ours["state_dict"][name]
        assert mine.dtype == tensor.numpy().dtype and np.array_equal(mine, tensor.numpy()), name


def test_the_reader_runs_no_code_from_the_file(tmp_path):
    path = tmp_path / "hostile.pt"
    torch.save({"format": "legocli-brick-cnn", "payload": Path("/etc/passwd")}, path)
    with pytest.raises(torchfile.TorchFileError, match="not allowed"):
        torchfile.load(path)
    with pytest.raises(WeightsError, match="cannot be read"):
        CnnClassifier.load(path)


def test_the_layout_names_every_parameter_of_the_torch_network():
    assert {k: tuple(v.shape) for k, v in BrickCnn().state_dict().items()} == parameter_shapes()


def test_numpy_forward_pass_equals_torch(shipped, stored):
    model = BrickCnn().eval()
    model.load_state_dict(torch.load(DEFAULT_WEIGHTS, weights_only=True)["state_dict"])
    with torch.no_grad():
        for side in (stored["side"], np.zeros_like(stored["side"])):
            top_t, side_t = (torch.from_numpy(a).float() for a in (stored["crops"], side))
            logits = model(top_t, side_t).double().numpy()
            probabilities = torch.softmax(model(top_t, side_t).double(), dim=1).numpy()
            assert np.abs(shipped.network.logits(stored["crops"], side) - logits).max() < 1e-4
            assert np.abs(shipped.predict(stored["crops"], side) - probabilities).max() < 1e-6


def test_products_of_grid_values_are_exact():
    rng = np.random.default_rng(4)
    terms = 3072
    x_bits, w_bits = grid_bits(terms)
    x = on_grid(rng.normal(size=(5, terms)) * 10.0 ** rng.integers(-3, 3, size=(5, 1)), x_bits)
    w = on_grid(rng.normal(size=(1, terms, 7)), w_bits)[0]
    x_step = np.ldexp(1.0, np.frexp(np.abs(x).max(axis=1))[1] - x_bits)[:, None]
    w_step = np.ldexp(1.0, np.frexp(np.abs(w).max())[1] - w_bits)
    x_int, w_int = (x / x_step).astype(np.int64), (w / w_step).astype(np.int64)
    assert np.array_equal(x_int * x_step, x) and np.array_equal(w_int * w_step, w)
    exact = (x_int @ w_int).astype(np.float64) * x_step * w_step  # integers below 2^52: exact as floats
    assert np.array_equal(exact_product(x, w), exact)
    assert np.array_equal(exact_product(x[:, ::-1], w[::-1]), exact)  # any order of the terms


def test_a_crop_gets_the_same_bits_alone_and_in_a_batch(shipped, stored):
    batch = shipped.predict(stored["crops"], stored["side"])
    alone = np.concatenate([shipped.predict(c, s) for c, s in zip(stored["crops"], stored["side"], strict=True)])
    assert np.array_equal(batch, alone)


PROBE = """
import hashlib, sys
import cv2, numpy as np
cv2.setNumThreads(int(sys.argv[1]))
from legocli.perception.classification.cnn import CnnClassifier
with np.load(sys.argv[2]) as data:
    p = CnnClassifier.load().predict(data["crops"], data["side"])
assert "torch" not in sys.modules, "predicting imported torch"
print(hashlib.sha256(p.tobytes()).hexdigest())
"""


def test_probabilities_are_the_same_bits_on_any_thread_count_and_without_torch():
    # A dask or ray worker runs with OPENBLAS_NUM_THREADS=1 / OMP_NUM_THREADS=1, a plain run without.
    digests = set()
    for env, cv_threads in (({}, 0), ({"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}, 1), ({}, 4)):
        done = subprocess.run(
            [sys.executable, "-c", PROBE, str(cv_threads), str(CROPS)],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, **env},
        )
        digests.add(done.stdout.strip())
    assert len(digests) == 1


def test_a_run_loads_its_models_without_torch():
    code = (
        "import sys\n"
        "import legocli.mission.episode, legocli.mission.runner\n"
        "from legocli.config import Config\n"
        "from legocli.perception.pipeline import load_models\n"
        "assert load_models(Config()) is not None\n"
        "assert 'torch' not in sys.modules, 'a run imported torch'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, env={**os.environ, "LEGOCLI_CACHE_DIR": "off"})
