"""Known answers for the Lyapunov law, wheel mapping, step arithmetic, and the estimator."""

import math

import pytest

from legocli.control.diffdrive import body_twist, saturate_twist, wheel_speeds
from legocli.control.estimator import PoseEstimate, PoseEstimator
from legocli.control.lyapunov import lyapunov_command
from legocli.control.timing import duration_to_steps, steps_per_control
from legocli.errors import ConfigError


def test_lyapunov_zero_error_gives_reference():
    v, w = lyapunov_command(1, 2, 0.3, 1, 2, 0.3, 0.5, 0.1, 10, 10)
    assert (v, w) == pytest.approx((0.5, 0.1))


def test_lyapunov_behind_speeds_up_ahead_slows_down():
    # Reference 0.1 m ahead along +x: the robot lags, so v grows by kp * |e|.
    v, w = lyapunov_command(0.0, 0, 0, 0.1, 0, 0, 0.5, 0, 10, 10)
    assert v == pytest.approx(0.5 + 10 * 0.1)
    assert w == pytest.approx(0.0, abs=1e-12)
    v, _ = lyapunov_command(0.1, 0, 0, 0.0, 0, 0, 0.5, 0, 10, 10)
    assert v == pytest.approx(0.5 - 10 * 0.1)


def test_lyapunov_left_of_path_turns_right():
    # 5 cm to the left of a path along +x: psi = pi/2, omega = -vd * |e|.
    v, w = lyapunov_command(0, 0.05, 0, 0, 0, 0, 0.5, 0, 10, 10)
    assert w == pytest.approx(-0.5 * 0.05)
    assert v == pytest.approx(0.5)


def test_lyapunov_heading_error_is_corrected():
    _, w = lyapunov_command(0, 0, 0.1, 0, 0, 0, 0.5, 0, 10, 10)
    assert w == pytest.approx(-1.0)


def test_lyapunov_closed_loop_error_decreases_on_a_unicycle():
    # Ideal unicycle, 5 cm behind and 2 cm beside the reference, 0.1 rad off: the along-track and
    # heading errors vanish within a second; after that transient the cross-track error (weakly
    # coupled through vd) only shrinks.
    x, y, th, dt = -0.05, 0.02, 0.1, 0.001
    lateral = [abs(y)]
    for k in range(5000):
        xr = 0.5 * (k * dt)
        v, w = lyapunov_command(x, y, th, xr, 0.0, 0.0, 0.5, 0.0, 10, 10)
        x += v * math.cos(th) * dt
        y += v * math.sin(th) * dt
        th += w * dt
        lateral.append(abs(y))
        if k == 1000:
            assert abs(x - xr) < 1e-3 and abs(th) < 2e-3
    tail = lateral[1000:]
    assert all(b <= a + 1e-12 for a, b in zip(tail, tail[1:], strict=False))
    assert tail[-1] < 0.95 * tail[0]


def test_wheel_mapping_round_trip_and_known():
    left, right = wheel_speeds(0.5, 0.0, 0.0625, 0.445)
    assert left == pytest.approx(8.0) and right == pytest.approx(8.0)
    left, right = wheel_speeds(0.0, 1.0, 0.0625, 0.445)
    assert right == pytest.approx(0.2225 / 0.0625) and left == pytest.approx(-right)
    assert body_twist(*wheel_speeds(0.3, -0.7, 0.0625, 0.445), 0.0625, 0.445) == pytest.approx((0.3, -0.7))
    assert saturate_twist(2.0, -3.0, 1.0, 1.5) == (1.0, -1.5)


def test_steps_per_control():
    assert steps_per_control(1 / 240, 1 / 120) == 2
    assert steps_per_control(0.001, 0.01) == 10
    with pytest.raises(ConfigError):
        steps_per_control(1 / 240, 1 / 100)
    with pytest.raises(ConfigError):
        steps_per_control(0.0, 0.01)
    assert duration_to_steps(1.0, 1 / 240) == 240


def test_estimator_odometry_straight_and_turn():
    est = PoseEstimator(PoseEstimate(0, 0, 0), 0.0625, 0.445, gain=0.5)
    est.predict(0.0, 0.0)
    est.predict(16.0, 16.0)  # both wheels 16 rad: 1 m forward
    assert (est.pose.x_m, est.pose.y_m, est.pose.yaw_rad) == pytest.approx((1.0, 0.0, 0.0))
    quarter = (math.pi / 2) * 0.2225 / 0.0625
    est.predict(16.0 - quarter, 16.0 + quarter)
    assert est.pose.yaw_rad == pytest.approx(math.pi / 2)
    assert est.pose.x_m == pytest.approx(1.0)


def test_estimator_correction_blends_and_wraps():
    est = PoseEstimator(PoseEstimate(0, 0, 3.1), 0.0625, 0.445, gain=0.5)
    est.correct(1.0, -1.0, -3.1)
    assert est.pose.x_m == pytest.approx(0.5) and est.pose.y_m == pytest.approx(-0.5)
    # The short way from 3.1 to -3.1 crosses pi, it does not pass through 0.
    assert abs(est.pose.yaw_rad) > 3.1
