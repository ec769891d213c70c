"""Cubic joint trajectories: exact boundary conditions, known peaks, limits kept by min_duration_s."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocli.planning.cubic import CubicSegment, min_duration_s

finite = st.floats(-4.0, 4.0, allow_nan=False)
vectors = st.lists(finite, min_size=6, max_size=6)


@settings(max_examples=60, deadline=None)
@given(q0=vectors, q1=vectors, v0=vectors, v1=vectors, duration_s=st.floats(0.05, 20.0))
def test_positions_and_velocities_are_imposed_at_both_ends(q0, q1, v0, v1, duration_s):
    seg = CubicSegment.fit(q0, q1, duration_s, v0=v0, v1=v1)
    scale = 1.0 + max(map(abs, q0 + q1)) + duration_s * max(map(abs, v0 + v1))
    assert np.allclose(seg.position(0.0), q0, rtol=0, atol=1e-12 * scale)
    assert np.allclose(seg.position(duration_s), q1, rtol=0, atol=1e-9 * scale)
    assert np.allclose(seg.velocity(0.0), v0, rtol=0, atol=1e-12 * scale)
    assert np.allclose(seg.velocity(duration_s), v1, rtol=0, atol=1e-9 * scale / duration_s)


def test_rest_to_rest_peaks_are_the_textbook_values():
    q0, q1, T = np.array([0.0, 1.0, -2.0]), np.array([1.0, -1.0, 1.0]), 2.0
    seg = CubicSegment.fit(q0, q1, T)
    dq = np.abs(q1 - q0)
    assert np.allclose(np.abs(seg.velocity(T / 2)), 1.5 * dq / T)
    assert np.allclose(np.abs(seg.acceleration(0.0)), 6 * dq / T**2)
    assert np.allclose(np.abs(seg.acceleration(T)), 6 * dq / T**2)
    assert np.allclose(seg.position(T / 2), (q0 + q1) / 2)


def test_time_is_clamped_outside_the_segment():
    seg = CubicSegment.fit([0.0, 1.0], [1.0, 3.0], 1.5)
    assert np.allclose(seg.position(-1.0), [0.0, 1.0])
    assert np.allclose(seg.position(10.0), [1.0, 3.0])
    assert np.allclose(seg.velocity(10.0), 0.0)


def test_sample_covers_start_to_end_inclusive():
    seg = CubicSegment.fit([0.0, 0.0], [1.0, -2.0], 1.0)
    times, q = seg.sample(0.3)
    assert times[0] == 0.0 and times[-1] == 1.0
    assert np.all(np.diff(times) > 0) and np.all(np.diff(times) <= 0.3 + 1e-12)
    assert q.shape == (times.size, 2)
    assert np.array_equal(q[0], [0.0, 0.0]) and np.allclose(q[-1], [1.0, -2.0], atol=1e-15)
    times, _ = seg.sample(0.25)
    assert np.allclose(times, [0.0, 0.25, 0.5, 0.75, 1.0])


@pytest.mark.parametrize("seed", range(5))
def test_min_duration_respects_speed_and_acceleration_limits(seed):
    rng = np.random.default_rng(seed)
    q0, q1 = rng.uniform(-3, 3, 6), rng.uniform(-3, 3, 6)
    vmax = rng.uniform(0.5, 3.2, 6)
    amax = rng.uniform(0.5, 10.0, 6)
    T = min_duration_s(q0, q1, vmax, amax)
    seg = CubicSegment.fit(q0, q1, T)
    t = np.linspace(0.0, T, 2001)
    speed, accel = np.abs(seg.velocity(t)), np.abs(seg.acceleration(t))
    assert np.all(speed <= vmax * (1 + 1e-9)) and np.all(accel <= amax * (1 + 1e-9))
    # tight: some joint hits one of its limits
    assert (
        np.isclose(speed.max(axis=0) / vmax, 1.0, rtol=1e-4).any()
        or np.isclose(accel.max(axis=0) / amax, 1.0, rtol=1e-9).any()
    )


def test_min_duration_scalar_limits_and_floor():
    assert min_duration_s([0.0], [np.pi], np.pi, 100.0) == pytest.approx(1.5)
    assert min_duration_s([0.0], [0.06], np.pi, 1.0) == pytest.approx(0.6)  # sqrt(6 * 0.06 / 1)
    assert min_duration_s([1.0, 2.0], [1.0, 2.0], 1.0, 1.0, floor_s=0.2) == 0.2


def test_invalid_inputs_raise():
    with pytest.raises(ValueError):
        CubicSegment.fit([0.0], [1.0], 0.0)
    with pytest.raises(ValueError):
        CubicSegment.fit([0.0, 1.0], [1.0], 1.0)
    with pytest.raises(ValueError):
        min_duration_s([0.0], [1.0], 0.0, 1.0)
    with pytest.raises(ValueError):
        CubicSegment.fit([0.0], [1.0], 1.0).sample(0.0)
