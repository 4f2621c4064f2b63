from __future__ import annotations

import numpy as np
import pytest

from sidestep.core.errors import SidestepError
from sidestep.data import barn_train
from sidestep.world.barn import load_barn, score
from sidestep.world.geometry import Circle, clearance
from sidestep.world.obstacles import Motion, Obstacle, World

BARN = barn_train()


def test_occupancy_grid_merges_cells_into_boxes():
    grid = np.zeros((6, 8), dtype=bool)
    grid[1:4, 2:5] = True  # one 3x3 block
    grid[5, :] = True  # a full row
    w = World.from_occupancy(grid, 0.5, origin=(-1.0, -1.0))
    assert len(w.obstacles) == 2
    g = w.geometry()
    # centre of cell (2, 3) is inside; centre of cell (0, 0) is free, 0.75 m from the block
    inside = np.array([-1 + 3.5 * 0.5, -1 + 2.5 * 0.5])
    free = np.array([-1 + 0.25, -1 + 0.25])
    assert clearance(inside, g)[0] < 0
    assert clearance(free, g)[0] == pytest.approx(np.hypot(0.75, 0.25))
    assert w.bounds == (-1.0, -1.0, 3.0, 2.0)


def test_moving_obstacles_follow_velocity_and_waypoint_loops():
    lin = Obstacle(Circle((0.0, 0.0), 0.2), motion=Motion(velocity=(1.0, 0.5)))
    assert lin.at(2.0).center == pytest.approx((2.0, 1.0))
    loop = Motion(waypoints=np.array([[2.0, 0.0]]), speed=1.0)  # out 2 m and back: period 4 s
    assert loop.offset(1.0) == pytest.approx([1.0, 0.0])
    assert loop.offset(3.0) == pytest.approx([1.0, 0.0])
    assert loop.offset(4.0) == pytest.approx([0.0, 0.0])
    w = World((Obstacle(Circle((0.0, 0.0), 0.2), motion=loop),))
    assert clearance([[1.0, 0.0]], w.geometry(1.0))[0] == pytest.approx(-0.2)
    assert clearance([[1.0, 0.0]], w.geometry(0.0))[0] == pytest.approx(0.8)


def test_sensed_world_is_inflated_true_world_is_not():
    w = World((Obstacle(Circle((0.0, 0.0), 1.0), margin=0.3),))
    assert clearance([[2.0, 0.0]], w.geometry(inflated=True))[0] == pytest.approx(0.7)
    assert clearance([[2.0, 0.0]], w.geometry(inflated=False))[0] == pytest.approx(1.0)


def test_barn_score_formula():
    assert score(True, 10.0, 5.0, 4) == pytest.approx(5.0 / 20.0)  # T clipped up to k·OT
    assert score(True, 30.0, 5.0, 2) == pytest.approx(5.0 / 30.0)
    assert score(True, 100.0, 5.0, 2) == pytest.approx(1 / 8)
    assert score(False, 10.0, 5.0, 2) == 0.0


def test_barn_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(SidestepError, match="not found"):
        load_barn(tmp_path / "nope.npz")
    bad = tmp_path / "bad.npz"
    np.savez(bad, world_id=np.zeros(1))
    with pytest.raises(SidestepError, match="missing key"):
        load_barn(bad)


def test_barn_worlds_load_as_circles():
    d = load_barn(BARN)
    assert len(d) == 250
    w = d.world(0)
    assert all(isinstance(o.shape, Circle) for o in w.obstacles)
    assert len(w.obstacles) == len(d.cylinders(0))
    g = w.geometry()
    start = d.start_pose[:2]
    assert clearance(start, g)[0] > 0.27  # the start pen is free for the Jackal-sized disc
