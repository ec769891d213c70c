"""Work perception reuses (issue 17) gives what computing it again gives, to the bit."""

import math

import numpy as np
import pytest
from test_perception_templates import _samples_of

import legocli.perception.fitting.hypotheses as hypotheses
from legocli.config import CamerasConfig
from legocli.perception.camera import CameraModel
from legocli.perception.fitting import posefit
from legocli.perception.fitting.footprint import Footprint
from legocli.perception.fitting.match import Placement
from legocli.perception.fitting.template_cache import all_templates


def _template(index: int, rest: str):
    return next(t for t in all_templates() if t.brick.index == index and t.rest == rest)


def test_a_memoized_result_is_computed_once_per_key():
    samples = _samples_of(Placement(_template(2, "standing"), (0.0, 0.0), 0.2))
    calls = []
    assert samples.memoized("a", lambda: calls.append(1) or 5) == 5
    assert samples.memoized("a", lambda: calls.append(1) or 6) == 5
    assert samples.memoized("b", lambda: calls.append(1) or 7) == 7
    assert len(calls) == 2


def test_template_fits_asked_twice_are_made_once_and_are_the_same(monkeypatch):
    template = _template(2, "lying_px")
    truth = Placement(template, (0.31, -0.42), 0.9)
    samples = _samples_of(truth)
    boxes = [Footprint(truth.centre_xy_m, truth.yaw_rad + math.radians(2.0), 0.057, 0.063)]
    fresh = _samples_of(truth)
    computed = hypotheses._scored_placements(template, boxes, 0.031, fresh)
    calls = []
    original = hypotheses._scored_placements
    monkeypatch.setattr(hypotheses, "_scored_placements", lambda *a: calls.append(1) or original(*a))
    first = hypotheses.scored_placements(template, boxes, 0.031, samples)
    second = hypotheses.scored_placements(template, boxes, 0.031, samples)
    assert len(calls) == 1
    assert first == second == computed
    assert first is not second  # callers get their own list


def test_the_rotation_grids_are_the_ones_the_search_made_each_time():
    coarse = np.arange(-posefit.SEARCH_RAD, posefit.SEARCH_RAD + posefit.COARSE_STEP_RAD / 2, posefit.COARSE_STEP_RAD)
    deltas, cos_d, sin_d = posefit._rotations(-1, -1)
    assert np.array_equal(deltas, coarse)
    assert np.array_equal(cos_d[:, 0], np.cos(coarse)) and np.array_equal(sin_d[:, 0], np.sin(coarse))
    first, last = 7, 11
    step = posefit.COARSE_STEP_RAD
    fine = np.arange(coarse[first] - step, coarse[last] + step * 1.001, posefit.SEARCH_STEP_RAD)
    deltas, cos_d, sin_d = posefit._rotations(first, last)
    assert np.array_equal(deltas, fine) and np.array_equal(sin_d[:, 0], np.sin(fine))


@pytest.mark.parametrize("name", ["upper", "lower"])
def test_backprojecting_an_image_is_backprojecting_its_pixels(name):
    model = CameraModel.from_config(getattr(CamerasConfig(), name))
    rng = np.random.default_rng(2600)
    depth = rng.uniform(0.5, 3.5, (model.height_px, model.width_px)).astype(np.float32)
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    T[:3, 3] = [0.9, 0.1, 3.0]
    u, v = model.pixel_grid()
    expected = model.backproject_pixels(u, v, depth, T)
    assert np.array_equal(model.backproject(depth, T), expected)
    assert np.array_equal(model.backproject(depth, T), expected)  # the second call, from the kept rays
