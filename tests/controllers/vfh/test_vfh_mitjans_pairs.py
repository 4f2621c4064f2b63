"""The VFH of Mitjans 2014: free distance over the (direction, return) pairs that can touch equals the
dense computation over every pair."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sidestep.controllers.vfh.vfh_mitjans import free_distance, free_distance_dense


@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(1, 300),
    st.integers(0, 200),
    st.floats(0.05, 1.0),
    st.booleans(),
)
def test_the_pruned_free_distance_equals_the_dense_one(seed, n, m, r_s, full_turn):
    rng = np.random.default_rng(seed)
    if full_turn:  # beams all the way round: intervals cross the ±π seam
        angles = np.linspace(-np.pi, np.pi, n, endpoint=False)
    else:
        fov = rng.uniform(0.3, 2 * np.pi)
        angles = rng.uniform(-fov / 2, fov / 2, n)  # any order, any spacing
    points = rng.uniform(-1, 1, (m, 2)) * rng.uniform(0.05, 6)
    got = free_distance(angles, points, r_s, 10.0)
    ref = free_distance_dense(angles, points, r_s, 10.0)
    assert np.allclose(got, ref, rtol=0, atol=1e-12)
    assert np.array_equal(got >= 10.0, ref >= 10.0)
