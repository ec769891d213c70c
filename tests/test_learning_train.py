"""Training the brick CNN: a tiny run learns, and the same seed gives the same weights."""

import numpy as np
import pytest
import torch

from legocli.catalog import NUM_CLASSES
from legocli.learning.dataset import DatasetParams, generate_split
from legocli.learning.train import TrainSettings, augment, train

CHANCE = 1.0 / NUM_CLASSES


@pytest.fixture(scope="module")
def tiny():
    """~200 training and ~70 validation crops from scenes of their own seeds."""
    params = DatasetParams(views_per_area=2)
    return generate_split(100, 16, params), generate_split(101, 6, params)


def _weights(model) -> dict:
    return {k: v.clone() for k, v in model.state_dict().items()}


def test_a_tiny_run_beats_chance_clearly(tiny):
    train_split, val_split = tiny
    settings = TrainSettings(seed=1, epochs=6, batch_size=32, threads=1)
    result = train(train_split, val_split, settings)
    assert len(result.history) == 6
    assert result.history[-1].train_loss < result.history[0].train_loss
    assert result.history[-1].val_accuracy > 3 * CHANCE
    assert result.val_confusion.sum() == len(val_split)


def test_same_seed_same_weights_other_seed_other_weights(tiny):
    train_split, val_split = tiny
    subset = type(train_split)(*(a[:96] for a in vars(train_split).values()))
    settings = TrainSettings(seed=4, epochs=1, batch_size=32, threads=1)
    a = _weights(train(subset, val_split, settings).model)
    b = _weights(train(subset, val_split, settings).model)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    c = _weights(train(subset, val_split, TrainSettings(seed=5, epochs=1, batch_size=32, threads=1)).model)
    assert any(not torch.equal(a[k], c[k]) for k in a)


def test_training_leaves_global_torch_state_alone(tiny):
    train_split, val_split = tiny
    subset = type(train_split)(*(a[:32] for a in vars(train_split).values()))
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    threads = torch.get_num_threads()
    train(subset, val_split, TrainSettings(seed=0, epochs=1, batch_size=32, threads=1))
    assert torch.equal(torch.rand(3), expected)
    assert torch.get_num_threads() == threads
    assert not torch.are_deterministic_algorithms_enabled()


def test_augment_mirrors_and_blanks_only():
    generator = torch.Generator().manual_seed(0)
    top = torch.arange(2 * 4 * 40 * 64, dtype=torch.float32).reshape(2, 4, 40, 64)
    side = torch.ones(2, 4, 32, 32)
    out_top, out_side = augment(top, side, generator, side_dropout=1.0)
    assert not out_side.any()
    for k in range(2):
        assert any(torch.equal(out_top[k], t) for t in (top[k], top[k].flip(1), top[k].flip(2), top[k].flip(1, 2)))
    assert np.isclose(float(top.sum()), float(out_top.sum()))
