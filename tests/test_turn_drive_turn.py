"""Turn-drive-turn timing (report ch. 4.1) with known answers."""

import math

import pytest

from legocli.planning.turn_drive_turn import heading_to, plan_drive, plan_turn, stop_pose_facing


def test_turn_takes_the_short_way_at_constant_rate():
    t = plan_turn(math.radians(350), math.radians(10), 0.5)
    assert t.omega_radps == pytest.approx(0.5)
    assert t.duration_s == pytest.approx(math.radians(20) / 0.5)
    t = plan_turn(0.0, -math.pi / 2, 0.3)
    assert t.omega_radps == pytest.approx(-0.3)
    assert t.duration_s == pytest.approx((math.pi / 2) / 0.3)


def test_small_turn_slows_down_so_the_ramps_cancel():
    t = plan_turn(0.0, 0.02, 0.5, 2.0)  # sqrt(2 * 0.02) = 0.2 rad/s < 0.5
    assert t.omega_radps == pytest.approx(0.2)
    assert t.duration_s == pytest.approx(0.1)
    assert t.duration_s >= abs(t.omega_radps) / 2.0 - 1e-12
    assert plan_turn(1.0, 1.0, 0.5, 2.0).duration_s == 0.0


def test_drive_duration_is_distance_over_speed_plus_the_ramp():
    d = plan_drive(0, 0, 3, 4, 0.5, 1.0)
    assert d.duration_s == pytest.approx(10.0 + 0.5)
    assert d.heading_rad == pytest.approx(math.atan2(4, 3))
    # Ramp up for 0.5 s covers 0.125 m; then uniform motion at 0.5 m/s.
    assert d.progress(0.5) == pytest.approx((0.125, 0.5))
    assert d.progress(5.0) == pytest.approx((0.125 + 0.5 * 4.5, 0.5))
    x, y, yaw, v = d.reference(5.25)
    assert (x, y) == pytest.approx((0.6 * 2.5, 0.8 * 2.5)) and v == pytest.approx(0.5)
    assert d.reference(20.0) == pytest.approx((3.0, 4.0, math.atan2(4, 3), 0.0))


def test_short_drive_is_a_triangle_and_ends_at_rest():
    d = plan_drive(0, 0, 0.09, 0, 0.5, 1.0)  # v_peak = sqrt(0.09) = 0.3 m/s
    assert d.peak_speed_mps == pytest.approx(0.3)
    assert d.duration_s == pytest.approx(0.6)
    assert d.progress(0.3) == pytest.approx((0.045, 0.3))
    assert d.progress(0.6) == pytest.approx((0.09, 0.0))
    assert plan_drive(1, 1, 1, 1, 0.5, 1.0).duration_s == 0.0


@pytest.mark.parametrize(("dx", "dy"), [(1, 1), (-1, 1), (-1, -1), (1, -1)])
def test_heading_in_every_quadrant(dx, dy):
    assert heading_to(0, 0, dx, dy) == pytest.approx(math.atan2(dy, dx))


def test_stop_pose_puts_the_target_at_the_stop_distance_ahead():
    x, y, yaw = stop_pose_facing(-3.0, 2.9, -3.0, 0.0, 0.9)
    assert (x, y, yaw) == pytest.approx((-3.0, 2.0, math.pi / 2))
    x, y, yaw = stop_pose_facing(1.0, 1.0, 1.0, 1.0, 0.9)  # standing on the target: no NaN
    assert all(math.isfinite(v) for v in (x, y, yaw))
    assert math.hypot(x - 1.0, y - 1.0) == pytest.approx(0.9)
