"""The MPC's per-call geometry compiled (numba, :mod:`sidestep.controllers.mpc._plans_jit`) and
as array operations: the braking test and the obstacle memory give the same answers."""

from __future__ import annotations

import numpy as np
import pytest

from sidestep.controllers.mpc.obstacles import PointMemory
from sidestep.controllers.mpc.plans import enters_within
from sidestep.core.kernels import numba_available

needs_numba = pytest.mark.skipif(
    not numba_available(), reason="numba is not installed (the fast extra)"
)


def _readings(seed: int, n: int):
    """Readings of a robot among scattered points: clusters around a wandering centre, some
    non-finite (a broken sensor), and now and then an empty one."""
    rng = np.random.default_rng(seed)
    for t in range(n):
        q = rng.uniform(-1, 1, (rng.integers(0, 30), 2)) * 0.3 + rng.uniform(-2, 2, 2)
        r = np.full(len(q), 0.05)
        if t % 17 == 5 and len(q):
            q[0, 1] = np.nan
        if t % 23 == 7 and len(q) > 1:
            r[1] = np.inf
        yield t * 0.05, q, r


@needs_numba
@pytest.mark.parametrize("memory", [0.0, 2.0])
def test_the_compiled_memory_keeps_the_same_points(memory: float) -> None:
    a, b = PointMemory(memory, backend="numba"), PointMemory(memory, backend="numpy")
    sizes = []
    for t, q, r in _readings(1, 300):
        (qa, ra), (qb, rb) = a.update(q, r, t), b.update(q, r, t)
        np.testing.assert_array_equal(qa, qb)
        np.testing.assert_array_equal(ra, rb)
        sizes.append(len(a.points))
    assert memory == 0 or max(sizes) > 100  # the memory held many points, merged by cell


@needs_numba
def test_the_compiled_braking_test_gives_the_same_answers() -> None:
    rng = np.random.default_rng(2)
    memory = PointMemory(2.0, backend="numpy")
    answers = []
    for i, (t, q, r) in enumerate(_readings(3, 200)):
        q, r = memory.update(q, r, t)
        pose = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-3, 3)]
        us = np.column_stack([rng.uniform(-1, 1, 20), rng.uniform(-2, 2, 20)])
        if i % 7 == 0:
            us[:, 1] = 0.0  # straight: the series of the chord factors
        for holonomic in (False, True):
            for radius, distance in ((0.05, 0.1), (0.15, 0.3), (0.3, 0.8)):
                args = (pose, us, 0.12, holonomic, q, r, radius, distance)
                a, b = enters_within(*args, backend="numba"), enters_within(*args, backend="numpy")
                assert a == b, args
                answers.append(a)
    assert 0.2 < np.mean(answers) < 0.8  # both answers were met often


@needs_numba
def test_the_compiled_sector_selection_picks_the_same_discs() -> None:
    from sidestep.controllers.mpc.obstacles import sectors

    rng = np.random.default_rng(5)
    for i in range(300):
        K = int(rng.integers(1, 120))
        q, r = rng.uniform(-3, 3, (K, 2)), rng.uniform(0, 0.1, K)
        if i % 10 == 0:  # ties in clearance: the same point twice
            q[K // 2] = q[0]
            r[K // 2] = r[0]
        pose = rng.uniform(-1, 1, 3)
        for M in (4, 8, 24):
            a = sectors(pose, q, r, 0.15, M, backend="numba")
            b = sectors(pose, q, r, 0.15, M, backend="numpy")
            np.testing.assert_array_equal(a, b)
            assert len(a) == min(M, K) and len(set(a.tolist())) == len(a)
