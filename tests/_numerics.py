"""Comparisons of a compiled kernel with its numpy twin, in rounding units.

The two forms of a kernel evaluate the same formulas in the same order, but not with the same
elementary functions: numba calls the C library's ``acos``/``atan2``, numpy may call its own
vectorised ones (SIMD builds chosen for the CPU at run time), and each is correct to about one
rounding unit, not identical. So a test that compares them states its tolerance in units in the
last place (ulp) of a stated scale, never as bit-for-bit equality, and holds on any CPU.
"""

from __future__ import annotations

import numpy as np

# the rounding units within which the two forms of a kernel must agree: each elementary function
# is within 1 ulp of the true value on either side, and a few of them enter each figure
MAX_ULP = 4


def assert_ulp_close(
    actual: np.ndarray, desired: np.ndarray, scale: float | np.ndarray = 0.0, max_ulp: int = MAX_ULP
) -> None:
    """|actual − desired| ≤ max_ulp · ulp(max(|actual|, |desired|, scale)), element by element,
    with infinities and NaNs in the same places. ``scale`` is the magnitude the errors are
    relative to where a figure is a small difference of larger ones (an arc length (θ − Δ)/κ
    carries the rounding of angles of order 2π/|κ|): the ulp of the larger of the figure and its
    scale."""
    a, d = np.asarray(actual, dtype=float), np.asarray(desired, dtype=float)
    assert a.shape == d.shape, (a.shape, d.shape)
    finite = np.isfinite(a) & np.isfinite(d)
    same = (a == d) | (np.isnan(a) & np.isnan(d))
    assert np.all(finite | same), "infinities or NaNs in different places"
    big = np.maximum(np.maximum(np.abs(a), np.abs(d)), np.broadcast_to(scale, a.shape))
    ulps = np.where(finite, np.abs(a - d) / np.spacing(np.where(finite, big, 1.0)), 0.0)
    worst = float(ulps.max(initial=0.0))
    assert worst <= max_ulp, f"the two forms differ by {worst:.1f} ulp (at most {max_ulp})"
