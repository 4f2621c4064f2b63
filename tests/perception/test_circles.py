"""Circle fits and the cut of a run of hits that is two discs (sidestep.perception.circles)."""

from __future__ import annotations

import numpy as np

from sidestep.perception import ObstacleTracker, fit_circles, split_pairs
from sidestep.sensors.range import RangeFinder
from sidestep.world import Circle, World


def arc(cx: float, cy: float, r: float, a0: float, a1: float, n: int) -> np.ndarray:
    a = np.linspace(a0, a1, n)
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], 1)


def test_two_overlapping_discs_are_cut_where_their_arcs_meet() -> None:
    # two discs of radius 0.5 at (0, 0) and (0.8, 0) seen from below (y < 0): the arcs meet at
    # (0.4, -0.3), the first from angle -150° to its crossing at atan2(-0.3, 0.4), the second on
    first = arc(0.0, 0.0, 0.5, np.radians(-150), np.arctan2(-0.3, 0.4), 30)
    second = arc(0.8, 0.0, 0.5, np.arctan2(-0.3, -0.4), np.radians(-30), 30)
    pts = np.vstack([first, second[1:]])
    label = np.zeros(len(pts), dtype=int)
    _, _, ok = fit_circles(pts, label)
    assert not ok[0]  # no one circle fits the two
    cut = split_pairs(pts, label, ~ok, max_radius=0.6)
    assert set(cut) == {0, 1}
    centre, radius, ok = fit_circles(pts, cut)
    assert ok.all()
    np.testing.assert_allclose(centre, [[0.0, 0.0], [0.8, 0.0]], atol=1e-6)
    np.testing.assert_allclose(radius, [0.5, 0.5], atol=1e-6)


def test_a_wall_or_one_disc_is_not_cut() -> None:
    wall = np.stack([np.linspace(0.0, 1.5, 40), np.full(40, 1.0)], 1)
    one = arc(0.0, 0.0, 0.5, -2.5, -0.5, 40)
    pts = np.vstack([wall, one + [5.0, 0.0]])
    label = np.r_[np.zeros(40, int), np.ones(40, int)]
    _, _, ok = fit_circles(pts, label)
    assert not ok[0] and ok[1]
    np.testing.assert_array_equal(split_pairs(pts, label, ~ok, max_radius=0.6), label)


def test_tracker_with_split_tracks_both_of_two_overlapping_cylinders() -> None:
    world = World.from_shapes([Circle((2.0, 0.3), 0.5), Circle((2.0, -0.45), 0.5)])
    scan = RangeFinder(n_beams=720, max_range=5.0).measure(world, np.zeros(3), 0.0)
    for split, found in ((False, 0), (True, 2)):
        tracker = ObstacleTracker(split=split)
        tracker.update(scan, np.zeros(3), 0.0)
        tr = tracker.tracks
        assert len(tr) == found
        if found:
            order = np.argsort(tr.centre[:, 1])
            np.testing.assert_allclose(tr.centre[order], [[2.0, -0.45], [2.0, 0.3]], atol=0.02)
            np.testing.assert_allclose(tr.radius, 0.5, atol=0.02)


def test_pieces_narrower_than_the_least_radius_are_not_cut_apart() -> None:
    # the two overlapping discs of the first test at a fifth of the size: a cut fits, but its
    # pieces (radius 0.1) are narrower than min_radius = 0.3, as the corners of a block's outline
    first = arc(0.0, 0.0, 0.1, np.radians(-150), np.arctan2(-0.06, 0.08), 30)
    second = arc(0.16, 0.0, 0.1, np.arctan2(-0.06, -0.08), np.radians(-30), 30)
    pts = np.vstack([first, second[1:]])
    label = np.zeros(len(pts), dtype=int)
    _, _, ok = fit_circles(pts, label)
    assert set(split_pairs(pts, label, ~ok, max_radius=0.6)) == {0, 1}
    cut = split_pairs(pts, label, ~ok, max_radius=0.6, min_radius=0.3)
    np.testing.assert_array_equal(cut, label)
