"""The running median over neighbouring beams of a scan that declares its range noise."""

from __future__ import annotations

import numpy as np
import pytest

from sidestep.perception import denoise, median_ranges
from sidestep.perception.scan_filter import BOUND, median_spread
from sidestep.sensors import RangeFinder, Scan
from sidestep.world.geometry import Circle
from sidestep.world.obstacles import Obstacle, World

SIGMA = 0.015


def _wall_scan(sigma: float, seed: int = 0, n: int = 720) -> tuple[Scan, np.ndarray]:
    """A 270° scan of n beams in front of a flat wall 0.5 m ahead (x = 0.5), and its exact
    ranges."""
    a = np.linspace(-np.pi / 4, np.pi / 4, n)
    exact = 0.5 / np.cos(a)
    r = exact + np.random.default_rng(seed).normal(0.0, sigma, n)
    return Scan(a, r, 30.0, np.ones(n, bool), noise_std=sigma), exact


def test_a_scan_that_declares_no_noise_is_returned_as_it_is():
    scan, _ = _wall_scan(0.0)
    assert denoise(scan) is scan
    noisy, _ = _wall_scan(SIGMA)
    assert denoise(noisy, width=1) is noisy


def test_the_median_shrinks_the_noise_on_a_wall_and_declares_what_is_left():
    scan, exact = _wall_scan(SIGMA)
    out = denoise(scan, width=5)
    raw, left = scan.ranges - exact, out.ranges - exact
    assert raw.std() == pytest.approx(SIGMA, rel=0.1)
    # the median of 5 Gaussian draws spreads ≈ 0.54 σ; neighbouring medians share draws
    assert left.std() < 0.65 * raw.std()
    # the shortest return, the one that rules a clearance test, comes much nearer the wall
    assert left.min() > 0.6 * raw.min()
    assert out.noise_std == pytest.approx(SIGMA * median_spread(5))
    assert np.all(np.abs(out.ranges - scan.ranges) <= BOUND * SIGMA + 1e-12)
    assert np.array_equal(out.hit, scan.hit) and np.array_equal(out.angles, scan.angles)


def test_an_edge_stays_where_it_is_and_a_thin_obstacle_is_kept():
    n = 60
    r = np.full(n, 2.0)
    r[20:40] = 1.0  # a surface 20 beams wide: both its edges survive the median
    r[50:52] = 0.8  # two beams of a thin pole: a plain median of 5 would erase it
    hit = np.ones(n, bool)
    hit[:5] = False  # misses read the max range
    r[:5] = 30.0
    scan = Scan(np.linspace(-1.0, 1.0, n), r, 30.0, hit, noise_std=SIGMA)
    out = denoise(scan, width=5)
    assert np.array_equal(out.ranges[5:], r[5:])
    assert np.array_equal(median_ranges(r, 5)[50:52], [2.0, 2.0])  # what the plain one does
    assert np.all(out.ranges[:5] == 30.0) and not out.hit[:5].any()


def test_a_full_turn_wraps_around_and_a_part_turn_has_fewer_neighbours_at_its_ends():
    r = np.array([5.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 5.0])
    assert median_ranges(r, 3, wrap=True)[0] == 5.0  # its neighbours: 5 (last) and 1
    assert median_ranges(r, 3, wrap=False)[0] == 3.0  # itself and 1
    assert median_ranges(r, 5, wrap=True)[0] == 1.0  # 1, 5, 5, 1, 1
    assert median_ranges(r, 3, within=0.5)[0] == 5.0  # 1 sees another surface
    assert np.array_equal(median_ranges(r, 1), r)


def test_the_range_finder_declares_its_noise_on_every_scan():
    world = World((Obstacle(Circle((1.0, 0.0), 0.2)),))
    rng = np.random.default_rng(0)
    s = RangeFinder(n_beams=90, max_range=3.0, noise_std=SIGMA)
    assert s.measure(world, np.zeros(3), 0.0, rng).noise_std == SIGMA
    assert RangeFinder(n_beams=90).measure(world, np.zeros(3), 0.0, rng).noise_std == 0.0
    batch = s.cast_batch(world.geometry(0.0), np.zeros((2, 3)), rng)
    assert all(sc.noise_std == SIGMA for sc in batch.scans())
