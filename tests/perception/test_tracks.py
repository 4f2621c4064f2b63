"""The tracks' velocity estimates (sidestep.perception.tracks) against hand-worked values: the
least-squares slope lags a centre that accelerates, the quadratic fit's derivative at the last
sighting does not."""

from __future__ import annotations

import numpy as np

from sidestep.perception import poly_velocity, slope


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
