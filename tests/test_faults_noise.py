"""Image degradations of fault injection (sim/camera_noise.py): known answers and determinism."""

import math

import numpy as np
import pytest

from legocli.sim.camera_noise import (
    Lighting,
    add_depth_noise,
    add_intensity_noise,
    blur,
    relight,
    sample_lighting,
)


def _image(h=40, w=60):
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[10:30, 20:40] = (200, 100, 50)
    return rgb


def test_neutral_lighting_changes_nothing_and_black_stays_black():
    rgb = _image()
    assert np.array_equal(relight(rgb, Lighting()), rgb)
    lit = relight(rgb, Lighting((1.3, 0.7, 1.1), 0.5, 1.0))
    assert np.all(lit[rgb.sum(axis=2) == 0] == 0)


def test_channel_gain_scales_each_channel():
    rgb = np.full((4, 4, 3), 100, np.uint8)
    lit = relight(rgb, Lighting((1.2, 0.5, 3.0)))
    assert np.all(lit[..., 0] == 120) and np.all(lit[..., 1] == 50) and np.all(lit[..., 2] == 255)


def test_gradient_brightens_one_side_and_darkens_the_other():
    rgb = np.full((21, 41, 3), 100, np.uint8)
    lit = relight(rgb, Lighting(gradient=0.2, direction_rad=0.0))  # brighter towards the image right
    assert lit[10, 20, 0] == 100
    assert lit[10, 40, 0] > 100 > lit[10, 0, 0]
    # The corners along the direction change by the full 20 %.
    down = relight(rgb, Lighting(gradient=0.2, direction_rad=math.atan2(20, 40)))
    assert down[20, 40, 0] == 120 and down[0, 0, 0] == 80


def test_blur_spreads_an_edge_and_keeps_the_mean():
    rgb = _image()
    out = blur(rgb, 5)
    assert out.dtype == np.uint8 and out.shape == rgb.shape
    assert 0 < out[10, 19, 0] < 200  # the edge is no longer sharp
    assert abs(float(out.mean()) - float(rgb.mean())) < 1.0
    assert np.array_equal(blur(rgb, 1), rgb) and np.array_equal(blur(rgb, 0), rgb)
    with pytest.raises(ValueError):
        blur(rgb, 4)


def test_intensity_noise_has_its_sigma_and_is_seeded():
    rgb = np.full((200, 200, 3), 128, np.uint8)
    a = add_intensity_noise(rgb, 5.0, np.random.default_rng(3))
    b = add_intensity_noise(rgb, 5.0, np.random.default_rng(3))
    assert np.array_equal(a, b)
    assert abs(float(a.astype(float).std()) - 5.0) < 0.1
    assert np.array_equal(add_intensity_noise(rgb, 0.0, np.random.default_rng(3)), rgb)
    assert add_intensity_noise(np.zeros((5, 5, 3), np.uint8), 50.0, np.random.default_rng(0)).min() == 0


def test_depth_noise_has_its_sigma_and_stays_non_negative():
    depth = np.full((100, 100), 3.0, np.float32)
    out = add_depth_noise(depth, 0.002, np.random.default_rng(1))
    assert out.dtype == np.float32
    assert abs(float(out.std()) - 0.002) < 1e-4 and abs(float(out.mean()) - 3.0) < 1e-3
    assert add_depth_noise(np.zeros((10, 10), np.float32), 1.0, np.random.default_rng(1)).min() >= 0.0


def test_sampled_lighting_lies_in_its_ranges():
    rng = np.random.default_rng(5)
    for _ in range(200):
        light = sample_lighting(rng, 0.15, 0.2)
        assert all(0.85 <= g <= 1.15 for g in light.gain_rgb)
        assert 0.0 <= light.gradient <= 0.2 and -math.pi <= light.direction_rad <= math.pi
    assert sample_lighting(np.random.default_rng(9), 0.1, 0.1) == sample_lighting(np.random.default_rng(9), 0.1, 0.1)
