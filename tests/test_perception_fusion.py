"""Which probabilities each classifier reports, and the fusion of geometry and CNN (classification/fusion.py)."""

import numpy as np
import pytest

from legocli.catalog import NUM_CLASSES
from legocli.perception.classification.fusion import MODES, class_probabilities, fuse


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


def test_each_mode_reports_its_own_probabilities():
    rng = np.random.default_rng(3)
    geometry = rng.dirichlet(np.ones(NUM_CLASSES), size=4)
    cnn = rng.dirichlet(np.ones(NUM_CLASSES), size=4)
    assert MODES == ("geometry", "cnn", "fused")
    assert class_probabilities("geometry", geometry, None) is geometry
    assert class_probabilities("cnn", geometry, cnn) is cnn
    assert np.array_equal(class_probabilities("fused", geometry, cnn), fuse(geometry, cnn))
    with pytest.raises(ValueError, match="needs the CNN"):
        class_probabilities("fused", geometry, None)


def test_fusing_a_batch_gives_each_row_what_fusing_it_alone_gives():
    # The mission fuses a look's bricks at once; the evaluation used to fuse them one by one.
    rng = np.random.default_rng(4)
    geometry = rng.dirichlet(np.full(NUM_CLASSES, 0.3), size=6)
    cnn = rng.dirichlet(np.full(NUM_CLASSES, 0.3), size=6).astype(np.float32)
    batch = fuse(geometry, cnn)
    for i in range(len(batch)):
        assert np.array_equal(batch[i], fuse(geometry[i], cnn[i]))
