from __future__ import annotations

import numpy as np
import pytest

from sidestep.sensors.range import ProximitySensor, RangeFinder
from sidestep.world.geometry import Circle, Geometry, rectangle
from sidestep.world.obstacles import Obstacle, World


def room(half: float = 2.0) -> World:
    t = 0.1
    walls = [
        rectangle((0, half + t / 2), (2 * half + 2 * t, t)),
        rectangle((0, -half - t / 2), (2 * half + 2 * t, t)),
        rectangle((half + t / 2, 0), (t, 2 * half)),
        rectangle((-half - t / 2, 0), (t, 2 * half)),
    ]
    return World.from_shapes(walls)


def test_ranges_in_a_square_room_match_geometry():
    rf = RangeFinder(n_beams=72, max_range=10.0)
    scan = rf.measure(room(2.0), np.array([0.0, 0.0, 0.0]))
    a = scan.angles
    expected = 2.0 / np.maximum(np.abs(np.cos(a)), np.abs(np.sin(a)))
    assert scan.ranges == pytest.approx(expected, abs=1e-9)
    assert scan.hit.all()
    # the sonar of Mitjans 2014: 72 beams, every 5 degrees
    assert np.diff(a) == pytest.approx(np.full(71, np.deg2rad(5)))


def test_heading_rotates_the_scan():
    rf = RangeFinder(n_beams=4, max_range=10.0)
    w = World.from_shapes([Circle((3.0, 0.0), 0.5)])
    s0 = rf.measure(w, np.array([0.0, 0.0, 0.0]))
    s1 = rf.measure(w, np.array([0.0, 0.0, np.pi / 2]))
    # beams at -pi, -pi/2, 0, pi/2: with heading pi/2 the obstacle is on the -pi/2 beam
    assert s0.ranges[2] == pytest.approx(2.5) and s1.ranges[1] == pytest.approx(2.5)
    assert s0.points(np.array([0, 0, 0.0]))[0] == pytest.approx([2.5, 0])


def test_limited_field_of_view():
    rf = RangeFinder(n_beams=721, fov=1.5 * np.pi, max_range=30.0)
    assert rf.angles[0] == pytest.approx(-0.75 * np.pi) and rf.angles[-1] == pytest.approx(
        0.75 * np.pi
    )
    w = World.from_shapes([Circle((-3.0, 0.0), 0.5)])  # behind the robot: outside the FOV
    assert not rf.measure(w, np.zeros(3)).hit.any()


def test_misses_read_max_range_and_are_flagged():
    rf = RangeFinder(n_beams=8, max_range=1.5)
    s = rf.measure(World.from_shapes([Circle((1.0, 0.0), 0.2)]), np.zeros(3))
    assert s.hit.sum() == 1 and np.all(s.ranges[~s.hit] == 1.5)


def test_noise_and_dropout_are_seeded():
    rf = RangeFinder(n_beams=72, max_range=10.0, noise_std=0.05, dropout=0.2)
    w = room()
    a = rf.measure(w, np.zeros(3), rng=np.random.default_rng(3))
    b = rf.measure(w, np.zeros(3), rng=np.random.default_rng(3))
    c = rf.measure(w, np.zeros(3), rng=np.random.default_rng(4))
    assert np.array_equal(a.ranges, b.ranges) and not np.array_equal(a.ranges, c.ranges)
    assert 0 < (~a.hit).sum() < 72
    assert np.all(a.ranges[~a.hit] == 10.0)
    clean = RangeFinder(n_beams=72, max_range=10.0).measure(w, np.zeros(3))
    err = (a.ranges - clean.ranges)[a.hit]
    assert 0.02 < np.std(err) < 0.1


def test_sensor_parameters_are_checked():
    with pytest.raises(ValueError):
        RangeFinder(max_range=-1.0)
    with pytest.raises(ValueError):
        RangeFinder(n_beams=0)


def test_proximity_sensor_closest_points():
    w = World(
        (Obstacle(rectangle((2.0, 0.0), (1.0, 1.0))), Obstacle(Circle((0.0, 3.0), 0.5), margin=0.1))
    )
    p = ProximitySensor().measure(w, np.array([0.0, 0.0, 0.0]))
    assert list(p.ids) == [0, 1]
    assert p.distances == pytest.approx([1.5, 2.4])
    assert p.points == pytest.approx(np.array([[1.5, 0.0], [0.0, 2.4]]))
    near = ProximitySensor(max_range=2.0).measure(w, np.zeros(3))
    assert list(near.ids) == [0]


def test_other_agents_are_discs_but_not_oneself():
    g = Geometry.build([Circle((0, 0), 0.3), Circle((2, 0), 0.3)], 0.0, circle_agent=[0, 1])
    rf = RangeFinder(n_beams=4, max_range=5.0)
    scans = rf.measure_batch(g, np.array([[0, 0, 0.0], [2, 0, 0.0]]), None, [0, 1])
    assert scans[0].ranges[2] == pytest.approx(1.7)  # sees agent 1 ahead
    assert scans[1].ranges[0] == pytest.approx(1.7)  # agent 1 sees agent 0 behind
    assert scans[0].ranges[0] == pytest.approx(5.0)
    p = ProximitySensor().measure(g, np.array([0, 0, 0.0]), agent_id=0)
    assert list(p.ids) == [1]
