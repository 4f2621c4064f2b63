"""The tracks' velocity estimates (sidestep.perception.tracks) against hand-worked values: the
least-squares slope lags a centre that accelerates, the quadratic fit's derivative at the last
sighting does not; the quadratic's acceleration and heading rate of a centre on a straight line
and on a circle."""

from __future__ import annotations

import numpy as np

from sidestep.perception import poly_acceleration, poly_velocity, slope, turn_rate


def test_the_quadratic_fit_differentiates_an_accelerating_centre_at_its_last_sighting():
    # x = t², y = 3t at t = 0, 0.1, …, 0.9: the velocity at t = 0.9 is (1.8, 3)
    t = np.arange(10) * 0.1
    xy = np.stack([t**2, 3 * t], axis=-1)[None]
    np.testing.assert_allclose(poly_velocity(t[None], xy), [[1.8, 3.0]], atol=1e-9)
    # the slope is the velocity at the mean time, 0.45 s: (0.9, 3)
    np.testing.assert_allclose(slope(t[None], xy), [[0.9, 3.0]], atol=1e-9)


def test_missing_samples_are_ignored_and_too_few_fall_back_to_the_slope():
    t = np.array([[np.nan, np.nan, 0.0, 0.1, 0.2, 0.3], [np.nan] * 4 + [0.0, 0.1]])
    x = np.where(np.isfinite(t), 2 * t**2 - t, np.nan)
    xy = np.stack([x, np.zeros_like(x)], axis=-1)
    v = poly_velocity(t, xy)
    np.testing.assert_allclose(v[0], [4 * 0.3 - 1, 0.0], atol=1e-9)
    np.testing.assert_allclose(v[1], slope(t[1:], xy[1:])[0], atol=1e-12)  # two samples
    np.testing.assert_allclose(v[1], [(0.02 - 0.1) / 0.1, 0.0], atol=1e-9)


def test_a_centre_accelerating_on_a_straight_line_does_not_turn():
    # x = 1 + t², y = 0: a = (2, 0) exactly (a quadratic), u × a = 0
    t = np.arange(10) * 0.1
    xy = np.stack([1 + t**2, np.zeros(10)], axis=-1)[None]
    a = poly_acceleration(t[None], xy)
    np.testing.assert_allclose(a, [[2.0, 0.0]], atol=1e-9)
    assert turn_rate(poly_velocity(t[None], xy), a)[0] == 0.0


def test_the_heading_rate_of_a_centre_on_a_circle_is_its_angular_rate():
    # (2 cos ωt, 2 sin ωt) with ω = 0.5 rad/s, sighted every 0.1 s for 0.9 s: |u| = 1 m/s,
    # the acceleration 0.5 m/s² towards the centre, ω = (u × a)/|u|² = 0.5 (the quadratic
    # through an arc of 0.45 rad misses its third-order term: 0.477, within 5 %); clockwise,
    # −0.5
    t = np.arange(10) * 0.1
    for w in (0.5, -0.5):
        xy = np.stack([2 * np.cos(w * t), 2 * np.sin(w * t)], axis=-1)[None]
        est = turn_rate(poly_velocity(t[None], xy), poly_acceleration(t[None], xy))
        np.testing.assert_allclose(est, [w], rtol=0.05)


def test_too_few_or_too_slow_centres_have_no_acceleration_or_heading_rate():
    t = np.array([[np.nan] * 7 + [0.0, 0.1, 0.2]])
    xy = np.stack([t**2, t], axis=-1)
    assert np.all(poly_acceleration(t, xy) == 0.0)  # three samples fix a quadratic exactly
    u, a = np.array([[0.05, 0.0]]), np.array([[0.0, 1.0]])
    assert turn_rate(u, a, min_speed=0.1)[0] == 0.0
