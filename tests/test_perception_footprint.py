"""Rectangle fits of sampled footprints (perception/footprint.py)."""

import math

import numpy as np
import pytest

from legocli.perception.fitting.footprint import Footprint, fit_footprint, refine_with_misses, wrap_half_turn

SPACING_M = 0.002


def _sampled(centre, yaw_rad, short_m, long_m, grid_angle_rad, phase):
    """Grid samples (the pixels) inside the rectangle, and those of the one-pixel ring outside it."""
    n = 60
    i, j = np.meshgrid(np.arange(-n, n), np.arange(-n, n))
    g = np.column_stack([(i.ravel() + phase[0]), (j.ravel() + phase[1])]) * SPACING_M
    c, s = math.cos(grid_angle_rad), math.sin(grid_angle_rad)
    xy = g @ np.array([[c, s], [-s, c]]) + centre
    rect = Footprint(tuple(centre), yaw_rad, short_m, long_m)
    local = rect.to_local(xy)
    excess = np.max(np.abs(local) - np.array([long_m, short_m]) / 2, axis=1)
    return xy[excess <= 0], xy[(excess > 0) & (excess < 1.5 * SPACING_M)]


def _axis_error_deg(a, b, period=math.pi):
    return abs(math.degrees((a - b + period / 2) % period - period / 2))


@pytest.mark.parametrize("case", range(12))
def test_fit_and_refine_recover_a_sampled_rectangle(case):
    rng = np.random.default_rng(case)
    short_m, long_m = [(0.0315, 0.0635), (0.0315, 0.1275), (0.0315, 0.0955)][case % 3]
    centre = rng.uniform(-0.3, 0.3, 2)
    yaw = rng.uniform(-math.pi, math.pi)
    inside, outside = _sampled(centre, yaw, short_m, long_m, rng.uniform(0, math.pi), rng.uniform(0, 1, 2))
    fit = fit_footprint(inside, SPACING_M)
    assert -math.pi / 2 <= fit.yaw_rad < math.pi / 2
    assert _axis_error_deg(fit.yaw_rad, yaw) < 2.5
    assert np.hypot(*(np.asarray(fit.centre_xy_m) - centre)) < 0.001
    assert fit.size_long_m == pytest.approx(long_m, abs=0.002)
    assert fit.size_short_m == pytest.approx(short_m, abs=0.002)
    sharp = refine_with_misses(fit, inside, outside, SPACING_M)
    assert _axis_error_deg(sharp.yaw_rad, yaw) < 1.0
    assert np.hypot(*(np.asarray(sharp.centre_xy_m) - centre)) < 0.0005
    assert sharp.size_long_m == pytest.approx(long_m, abs=0.0015)


def test_refinement_of_the_smallest_square_stays_within_two_degrees():
    # Without side faces (a camera straight above), a 15-pixel side constrains yaw only to ~1 deg.
    rng = np.random.default_rng(42)
    refined = []
    for _ in range(30):
        yaw = rng.uniform(-math.pi, math.pi)
        inside, outside = _sampled(np.zeros(2), yaw, 0.0315, 0.0315, rng.uniform(0, 1.5), rng.uniform(0, 1, 2))
        sharp = refine_with_misses(fit_footprint(inside, SPACING_M), inside, outside, SPACING_M)
        refined.append(_axis_error_deg(sharp.yaw_rad, yaw, math.pi / 2))
    assert np.median(refined) < 0.6
    assert max(refined) < 2.0


def test_long_axis_is_reported_and_wrapped():
    inside, _ = _sampled(np.array([1.0, 2.0]), 0.3, 0.0315, 0.0635, 0.1, (0.3, 0.6))
    fit = fit_footprint(inside, SPACING_M)
    # The brick's long side points along yaw + pi/2 (its y axis): wrapped into [-pi/2, pi/2).
    assert _axis_error_deg(fit.yaw_rad, 0.3) < 2.5
    assert fit.size_long_m > fit.size_short_m


def test_wrap_half_turn():
    assert wrap_half_turn(math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_half_turn(3.0) == pytest.approx(3.0 - math.pi)
    assert wrap_half_turn(-0.2) == pytest.approx(-0.2)


def test_too_few_points_raise():
    with pytest.raises(ValueError):
        fit_footprint(np.zeros((2, 2)), SPACING_M)
