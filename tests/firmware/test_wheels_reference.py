"""host/wmrfil/wheels.py on its own: the conventions, vectorisation and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from wmrfil import wheels

GEO = wheels.WheelGeometry(wheel_radius=0.05, track=0.30)  # this test's robot: the numbers below are its


def test_counter_clockwise_turn_runs_the_right_wheel_faster() -> None:
    left, right = wheels.wheel_speeds(0.2, 1.0, GEO)
    assert right > left
    np.testing.assert_allclose([left, right], [(0.2 - 0.15) / 0.05, (0.2 + 0.15) / 0.05])
    u, w = wheels.body_velocity(left, right, GEO)
    np.testing.assert_allclose([u, w], [0.2, 1.0])


def test_vectorised_over_robots() -> None:
    u = np.linspace(-1, 1, 7)
    w = np.linspace(2, -2, 7)[:, None]  # broadcasts to 7 x 7
    left, right = wheels.wheel_speeds(u, w, GEO)
    assert left.shape == right.shape == (7, 7)
    u2, w2 = wheels.body_velocity(left, right, GEO)
    np.testing.assert_allclose(u2, np.broadcast_to(u, (7, 7)), atol=1e-12)
    np.testing.assert_allclose(w2, np.broadcast_to(w, (7, 7)), atol=1e-12)


def test_wrap_angle_is_half_open_at_minus_pi() -> None:
    a = wheels.wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi, 0.5 - 4 * np.pi, 7.0]))
    np.testing.assert_allclose(a, [np.pi, np.pi, np.pi, 0.5, 7.0 - 2 * np.pi], atol=1e-12)
    assert np.all((a > -np.pi) & (a <= np.pi))


def test_pd_has_no_derivative_kick_then_differentiates() -> None:
    gains = wheels.PDGains(kff=0.05, kp=0.1, kd=0.02, dt_pd=0.1)
    state = wheels.PDState.reset((2,))
    duty, state = wheels.pd_step(state, gains, [5.0, 5.0], [1.0, 3.0])
    np.testing.assert_allclose(duty, [0.25 + 0.4, 0.25 + 0.2])
    duty, state = wheels.pd_step(state, gains, [5.0, 5.0], [3.0, 3.0])
    np.testing.assert_allclose(duty, [0.25 + 0.2 + 0.02 * (2 - 4) / 0.1, 0.25 + 0.2])
    duty, _ = wheels.pd_step(state, gains, [100.0, -100.0], [0.0, 0.0])
    np.testing.assert_array_equal(duty, [1.0, -1.0])


def test_pd_nan_gives_zero_and_resets_like_the_c_code() -> None:
    gains = wheels.PDGains(kff=0.05, kp=0.1, kd=0.02, dt_pd=0.1)
    duty, state = wheels.pd_step(wheels.PDState.reset((2,)), gains, [5.0, 5.0], [np.nan, 1.0])
    np.testing.assert_array_equal(duty[0], 0.0)
    assert list(state.primed) == [False, True]


def test_count_delta_wraps() -> None:
    now = np.array([0x10, 0xFFFFFFF0, 0x80000000, 5], dtype=np.uint32)
    before = np.array([0xFFFFFFF0, 0x10, 0, 5], dtype=np.uint32)
    np.testing.assert_array_equal(wheels.count_delta(now, before), [32, -32, -(2**31), 0])


def test_odometry_one_revolution_straight_and_across_the_wrap() -> None:
    cfg = wheels.EncoderConfig(GEO, 1320.0)
    start = wheels.OdometryState.start(0.0, 0.0, 0.0, 2**32 - 100, 2**32 - 100)
    new, u, w = wheels.odometry_step(start, cfg, 1220, 1220, 0.1)
    np.testing.assert_allclose([new.x_c, new.y_c, new.psi], [2 * np.pi * 0.05, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose([u, w], [np.pi, 0.0], atol=1e-12)
    assert int(new.counts_left) == 1220
    x_h, y_h = new.point_h(0.2)
    np.testing.assert_allclose([x_h, y_h], [2 * np.pi * 0.05 + 0.2, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: wheels.WheelGeometry(wheel_radius=0.0, track=GEO.track), "wheel_radius must be a positive"),
        (lambda: wheels.WheelGeometry(GEO.wheel_radius, track=float("nan")), "track must be a positive"),
        (lambda: wheels.PDGains(0.1, 0.1, 0.1, dt_pd=0.0), "dt_pd must be a positive"),
        (lambda: wheels.PDGains(float("inf"), 0.1, 0.1, 0.1), "kff must be finite"),
        (lambda: wheels.EncoderConfig(GEO, counts_per_rev=-1.0), "counts_per_rev must be a positive"),
        (lambda: wheels.count_delta(np.array([1.5]), np.array([0])), "encoder counts must be integers"),
    ],
)
def test_bad_input_is_named(make, message: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=message):
        make()
