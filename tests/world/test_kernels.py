"""The compiled clearance (numba) equals the numpy path on random worlds: inside and outside
polygons (convex or not, inflated or not), discs, points on boundaries; and the kernel switch."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sidestep.core.errors import ParameterError
from sidestep.core.kernels import compiled, numba_available
from sidestep.world.geometry import Circle, Geometry, Polygon, clearance, rectangle

needs_numba = pytest.mark.skipif(
    not numba_available(), reason="numba is not installed (the fast extra)"
)


@needs_numba
@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_compiled_clearance_equals_numpy(seed):
    rng = np.random.default_rng(seed)
    shapes = [
        Circle(tuple(rng.uniform(-4, 4, 2)), float(rng.uniform(0.05, 1)))
        for _ in range(int(rng.integers(0, 6)))
    ]
    shapes += [
        rectangle(rng.uniform(-4, 4, 2), rng.uniform(0.1, 3, 2), float(rng.uniform(0, 3)))
        for _ in range(int(rng.integers(0, 6)))
    ]
    shapes.append(
        Polygon(np.array([[0, 0], [2, 0], [2, 2], [1, 0.8], [0, 2]]) + rng.uniform(-3, 3, 2))
    )
    g = Geometry.build(
        shapes, margins=rng.uniform(0, 0.3, len(shapes)) * (rng.random(len(shapes)) < 0.5)
    )
    pts = np.vstack([rng.uniform(-5, 5, (40, 2)), g.segments[:, :2], g.circles[:, :2]])
    np.testing.assert_allclose(
        clearance(pts, g, backend="numba"), clearance(pts, g, backend="numpy"), rtol=0, atol=1e-12
    )


@needs_numba
def test_compiled_clearance_of_discs_only_and_of_an_empty_world():
    g = Geometry.discs(np.array([[0.0, 0.0], [3.0, 0.0]]), np.array([1.0, 0.5]))
    assert clearance([[0.0, 2.0], [3.0, 0.0]], g, backend="numba") == pytest.approx([1.0, -0.5])
    assert np.isinf(clearance([[0.0, 0.0]], Geometry.build([]), backend="numba")).all()


def test_unknown_kernel_backend_is_named():
    with pytest.raises(ParameterError, match="unknown kernel backend 'gpu'"):
        compiled("sidestep.world._clearance_jit", "gpu")
