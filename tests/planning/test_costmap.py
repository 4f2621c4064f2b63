"""The shared rolling costmap (:mod:`sidestep.planning.costmap`): marking returns, free-space
clearing, the window rolling with the robot, the prior map layer and inflation, each against
values worked out by hand; one build per step however many controllers read it; and a gap that
scans marked from a noisy pose estimate close in the memory stays open with ``noisy_clearing``."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sidestep.controllers import make
from sidestep.controllers.base import Observation
from sidestep.controllers.observation import PlantModel
from sidestep.planning import Costmap, CostmapConfig, OccupancyGrid, inflation_cost
from sidestep.robot.dynamics import RobotModel, Unicycle
from sidestep.sensors.range import RangeFinder, Scan
from sidestep.world.geometry import Circle
from sidestep.world.obstacles import Obstacle, World


def scan(angles, ranges, max_range=5.0, hit=None) -> Scan:
    a, r = np.asarray(angles, float), np.asarray(ranges, float)
    return Scan(a, r, max_range, np.ones(len(a), bool) if hit is None else np.asarray(hit))


def obs(t, pose, s, goal=(2.0, 0.0), map=None) -> Observation:
    return Observation(
        t, np.asarray(pose, float), np.zeros(2), np.asarray(goal, float), 0.1, s, map=map
    )


def cells(cm: Costmap) -> set[tuple[int, int]]:
    return {tuple(int(v) for v in rc) for rc in np.argwhere(cm.grid.occupied)}


def test_marking_puts_each_return_in_its_cell_of_the_fixed_window():
    # window: the box of (0, 0) and the goal (2, 0) grown by 1 m, 0.5 m cells, one more per axis
    cm = Costmap(CostmapConfig(0.5, "fixed", 1.0), goal=(2.0, 0.0))
    cm.update(obs(0.0, (0, 0, 0), scan([0.0, np.pi / 2], [1.2, 0.7])))
    assert cm.grid.origin == (-1.0, -1.0) and cm.grid.shape == (5, 9)  # ⌈2/.5⌉+1, ⌈4/.5⌉+1
    # (1.2, 0): col ⌊2.2/.5⌋ = 4, row ⌊1/.5⌋ = 2;  (0, 0.7): col 2, row ⌊1.7/.5⌋ = 3
    assert cells(cm) == {(2, 4), (3, 2)}
    assert {tuple(c) for c in cm.fresh} == {(2, 4), (3, 2)} and cm.changed
    # a beam that hits nothing marks nothing; a return outside the window is dropped
    cm.update(obs(0.1, (0, 0, 0), scan([np.pi, 0.0], [5.0, 9.0], max_range=10, hit=[False, True])))
    assert cells(cm) == {(2, 4), (3, 2)} and not cm.changed and not len(cm.fresh)


def test_a_marked_cell_the_scan_sees_through_is_cleared():
    cfg = CostmapConfig(0.5, "fixed", 1.0, clearing=True, protect=0.1)
    cm = Costmap(cfg, goal=(2.0, 0.0))
    cm.update(obs(0.0, (0, 0, 0), scan([0.0], [1.2])))
    assert cells(cm) == {
        (2, 4)
    }  # centre (1.25, 0.25): ‖c‖ = 1.2748, its corners' bearings 0 … 0.4636
    # a beam at 0.2 rad crosses it; farthest corner + two cells: 1.2748 + 0.5(√2/2 + 2) = 2.628
    short = Costmap(cfg, goal=(2.0, 0.0))
    short.update(obs(0.0, (0, 0, 0), scan([0.0], [1.2])))
    short.update(obs(0.1, (0, 0, 0), scan([0.2], [2.5])))  # returns short of 2.628: kept
    assert (2, 4) in cells(short)
    first = cm.grid
    cm.update(obs(0.1, (0, 0, 0), scan([0.2], [3.0])))  # beyond: free again
    # the new return (3 cos .2, 3 sin .2) = (2.940, 0.596): col ⌊3.94/.5⌋ = 7, row ⌊1.596/.5⌋ = 3
    assert cells(cm) == {(3, 7)}
    assert cm.previous is first and first.occupied[2, 4]  # copied on write: the old grid stays
    # a beam outside the cell's angular interval does not clear it
    other = Costmap(cfg, goal=(2.0, 0.0))
    other.update(obs(0.0, (0, 0, 0), scan([0.0], [1.2])))
    other.update(obs(0.1, (0, 0, 0), scan([0.6], [4.0], hit=[False])))
    assert cells(other) == {(2, 4)}


def test_protect_keeps_cells_near_a_current_return():
    cm = Costmap(CostmapConfig(0.5, "fixed", 1.0, clearing=True, protect=0.5), goal=(2.0, 0.0))
    cm.update(obs(0.0, (0, 0, 0), scan([0.0], [1.2])))
    # a beam through the cell (centre (1.25, 0.25)) whose neighbour beam returns 0.35 m from it
    cm.update(obs(0.1, (0, 0, 0), scan([0.2, 0.05], [3.0, 1.6])))
    assert (2, 4) in cells(cm)


def test_the_extended_window_grows_by_whole_cells_as_the_robot_moves():
    cm = Costmap(CostmapConfig(0.5, "extend", 1.0), goal=(1.0, 0.0))
    cm.update(obs(0.0, (0, 0, 0), scan([0.0], [4.0], hit=[False]), goal=(1, 0)))
    assert cm.grid.origin == (-1.0, -1.0) and cm.grid.shape == (4, 6)  # (-1, -1) – (2, 1)
    first = cm.grid
    # at (3, 0) a return behind it at (1.7, 0.2): cell (row ⌊1.2/.5⌋ = 2, col ⌊2.7/.5⌋ = 5)
    d = np.array([1.7 - 3.0, 0.2])
    cm.update(obs(0.1, (3, 0, 0), scan([np.arctan2(d[1], d[0])], [np.hypot(*d)]), goal=(1, 0)))
    assert cm.previous is first
    # grown by ⌈(3 + 1 − 2)/.5⌉ = 4 columns on the right, the lattice (and the cell) kept
    assert cm.grid.origin == (-1.0, -1.0) and cm.grid.shape == (4, 10)
    assert cells(cm) == {(2, 5)}
    # a return outside the window is dropped and the window stays
    cm.update(obs(0.2, (3, 0, 0), scan([0.0], [2.0]), goal=(1, 0)))
    assert cm.grid.shape == (4, 10) and cells(cm) == {(2, 5)}


def test_the_regridded_window_follows_the_sensor_reach_and_keeps_its_cells():
    cm = Costmap(CostmapConfig(0.5, "regrid", 1.0), goal=(1.0, 0.0))
    # edge = 1 + max_range = 2, and max(1, edge/4) = 1 m more: the box (-1, -1) – (2, 1) ∪ the
    # robot ± 3
    cm.update(
        obs(0.0, (0, 0, 0), scan([np.arctan2(0.1, 0.6)], [np.hypot(0.6, 0.1)], 1.0), goal=(1, 0))
    )
    assert cm.regridded and cm.grid.origin == (-3.0, -3.0) and cm.grid.shape == (12, 12)
    assert cells(cm) == {(6, 7)}  # (0.6, 0.1): row ⌊3.1/.5⌋, col ⌊3.6/.5⌋
    cm.update(obs(0.1, (1, 0, 0), scan([0.0], [1.0], 1.0, hit=[False]), goal=(1, 0)))
    assert not cm.regridded and cm.grid.shape == (12, 12)  # the reach ±2 is still inside
    # at (2, 0): 2 + 2 > 3, the grid grown by whole cells over the box, the robot ± 3 and the
    # old grid: (-3, -3) – (5, 3), the lattice and the old cell where they were
    cm.update(obs(0.2, (2, 0, 0), scan([0.0], [1.0], 1.0, hit=[False]), goal=(1, 0)))
    assert cm.regridded and cm.grid.origin == (-3.0, -3.0) and cm.grid.shape == (12, 16)
    assert cells(cm) == {(6, 7)}


def test_the_prior_map_layer():
    # an OccupancyGrid's cells by their centres: (0.25, 0.25) in the window from (-3, -3)
    prior = OccupancyGrid(np.array([[True, False]]), 0.5, (0.0, 0.0))
    cm = Costmap(CostmapConfig(0.5, "regrid", 1.0, prior=True), goal=(1.0, 0.0))
    cm.update(obs(0.0, (0, 0, 0), scan([0.0], [1.0], 1.0, hit=[False]), (1, 0), map=prior))
    assert cells(cm) == {(6, 6)}
    # a World: the cells whose centre lies within prior_reach 0.3 of the disc (1, 1), r = 0.1,
    # i.e. within 0.4 of (1, 1): the centres (0.75 | 1.25, 0.75 | 1.25), 0.354 away
    world = World((Obstacle(Circle((1.0, 1.0), 0.1), 0.0),))
    cm = Costmap(CostmapConfig(0.5, "regrid", 1.0, prior=True, prior_reach=0.3), goal=(1.0, 0.0))
    cm.update(obs(0.0, (0, 0, 0), scan([0.0], [1.0], 1.0, hit=[False]), (1, 0), map=world))
    assert cells(cm) == {(7, 7), (7, 8), (8, 7), (8, 8)}
    # without the layer the map is not read
    cm = Costmap(CostmapConfig(0.5, "regrid", 1.0), goal=(1.0, 0.0))
    cm.update(obs(0.0, (0, 0, 0), scan([0.0], [1.0], 1.0, hit=[False]), (1, 0), map=world))
    assert not cm.grid.occupied.any()


def test_inflation_marks_the_disc_of_cells_within_reach_and_costs_fall_with_clearance():
    # a return on the centre (0.05, 0.05) of cell (10, 10); 0.1 m cells within 0.305 m: the
    # integer offsets with k² + l² ≤ 9, 29 of them (1 + 4·3 + 4·4: axes, and (±1|±2, ±1|±2))
    cm = Costmap(CostmapConfig(0.1, "fixed", 1.0, reach=0.305), goal=(0.0, 0.0))
    cm.update(obs(0.0, (0, 0, 0), scan([np.pi / 4], [0.05 * np.sqrt(2)]), goal=(0, 0)))
    got = np.argwhere(cm.grid.occupied) - 10
    assert len(got) == 29 and np.all(np.sum(got**2, axis=1) <= 9)
    # the distance transform from the marked cells, once per grid
    one = Costmap(CostmapConfig(0.5, "fixed", 1.0), goal=(0.0, 0.0))
    one.update(obs(0.0, (0, 0, 0), scan([np.pi / 4], [0.25 * np.sqrt(2)]), goal=(0, 0)))
    d = one.distance()
    assert d[2, 2] == 0 and d[2, 3] == 0.5 and np.isclose(d[3, 3], 0.5 * np.sqrt(2))
    assert d[0, 0] == pytest.approx(np.sqrt(8) * 0.5) and one.distance() is d
    # costmap_2d's inflation as a cost per metre: lethal at contact, 1 + w(1 − ρ/ρ_inf) within
    c = inflation_cost(np.array([-0.1, 0.0, 0.15, 0.3, 0.5]), 0.3, 2.0, 50.0)
    assert np.allclose(c, [50.0, 50.0, 2.0, 1.0, 1.0])


ROBOT = RobotModel(Unicycle(), 0.15)


def _ring(n=90, r=1.0) -> Scan:
    return scan(np.linspace(-np.pi, np.pi, n, endpoint=False), np.full(n, r))


def test_two_readers_in_one_step_share_one_build():
    cm = Costmap(CostmapConfig(0.05, "fixed", 4.0, clearing=True, protect=0.1, noisy_clearing=True))
    a, b, alone = (make("mppi", samples=64, time_steps=10) for _ in range(3))
    a.shared_costmap = b.shared_costmap = cm
    goal = np.array([3.0, 0.0])
    for c in (a, b, alone):
        c.reset(goal, ROBOT)
    assert a.costmap is cm and b.costmap is cm and alone.costmap is not cm
    for k in range(3):
        o = obs(0.1 * k, (0.1 * k, 0, 0), _ring(), goal=goal)
        ua, ub, u1 = a.compute(o), b.compute(o), alone.compute(o)
        assert cm.builds == k + 1  # one build a step, whichever reader came first
        assert np.array_equal(ua, ub) and np.array_equal(ua, u1)  # a shared costmap changes nothing
        assert np.array_equal(a._grid, alone._grid) and np.shares_memory(a._grid, b._grid)
    # a reader that needs other layers cannot share this one
    dwa = make("global_dwa")
    dwa.shared_costmap = cm
    with pytest.raises(ValueError, match="shared costmap"):
        dwa.reset(goal, ROBOT)


def test_an_update_is_built_once_per_observation():
    cm = Costmap(CostmapConfig(0.5, "fixed", 1.0), goal=(2.0, 0.0))
    o = obs(0.0, (0, 0, 0), scan([0.0], [1.2]))
    g = cm.update(o).grid
    assert cm.update(o).grid is g and cm.builds == 1
    # the same time with another scan object (a new observation) is another step's
    cm.update(obs(0.0, (0, 0, 0), scan([0.0], [1.2])))
    assert cm.builds == 2


def _gap_in_memory(noisy_clearing: bool, seed: int, pose_noise: tuple[float, float]) -> float:
    """The memory's clearance (m: the distance to the nearest marked cell) at the centre of a
    0.6 m gap between two discs 2 m ahead, where the last scan puts it, after 30 scans of a
    robot standing still whose pose estimate has the white noise ``pose_noise`` (σ_xy, σ_θ)
    and whose lidar has σ 15 mm (the jackal preset's figures)."""
    discs = [(2.0, 0.45), (2.0, -0.45), (3.0, 0.9), (3.0, -0.9), (1.2, 0.8)]
    world = World([Obstacle(Circle(c, 0.15)) for c in discs])
    lidar = RangeFinder(720, fov=1.5 * np.pi, max_range=5.0, noise_std=0.015)
    sxy, sth = pose_noise
    plant = PlantModel(pose_noise_xy=sxy, pose_noise_theta=sth)
    cfg = CostmapConfig(0.05, "fixed", 1.0, clearing=True, noisy_clearing=noisy_clearing)
    cm = Costmap(cfg, goal=(3.0, 0.0))
    rng = np.random.default_rng(seed)
    true = np.zeros(3)
    est = true
    for k in range(30):
        est = true + rng.normal(0.0, [sxy, sxy, sth])
        o = Observation(0.1 * k, est, np.zeros(2), np.array([3.0, 0.0]), 0.1, None, plant=plant)
        cm.update(replace(o, scan=lidar.measure(world, true, rng=rng)))
    c, s = np.cos(est[2]), np.sin(est[2])
    centre = est[:2] + 2.0 * np.array([c, s])  # the gap's centre, (2, 0) in the robot's frame
    row, col = cm.grid.cell(centre[None])[0]
    return float(cm.distance()[row, col])


def test_under_pose_noise_the_current_scan_keeps_a_gap_open_that_the_memory_smears_shut():
    # exact poses: the gap's half-width, 0.3 m, to the cells' rounding, either way
    exact = [_gap_in_memory(flag, 0, (0.0, 0.0)) for flag in (False, True)]
    assert exact[0] == exact[1] == pytest.approx(0.3, abs=0.01)
    # 2 cm and 1°: every scan is the world displaced by its own pose error, and the cells they
    # marked smear the discs' sides into the gap, which the two-cell margins never clear; the
    # current scan, wherever it sees, keeps the gap within a cell of its width
    noise = (0.02, 0.0175)
    kept = [_gap_in_memory(True, seed, noise) for seed in range(5)]
    smeared = [_gap_in_memory(False, seed, noise) for seed in range(5)]
    assert min(kept) >= 0.3 - 0.05 - 1e-9
    assert min(smeared) <= 0.2 + 1e-9
    assert all(a > b for a, b in zip(kept, smeared))


def test_noisy_clearing_changes_nothing_where_the_plant_declares_no_pose_noise():
    world = World([Obstacle(Circle((2.0, 0.45), 0.15)), Obstacle(Circle((2.0, -0.45), 0.15))])
    lidar = RangeFinder(360, fov=1.5 * np.pi, max_range=5.0)
    grids = []
    for flag in (False, True):
        cm = Costmap(CostmapConfig(0.05, "fixed", 1.0, clearing=True, noisy_clearing=flag))
        for k, plant in enumerate((None, PlantModel(latency=0.1), None)):
            pose = np.array([0.3 * k, 0.05 * k, 0.1 * k])
            s = lidar.measure(world, pose)
            cm.update(
                Observation(0.1 * k, pose, np.zeros(2), np.array([3.0, 0.0]), 0.1, s, plant=plant)
            )
        grids.append(cm.grid.occupied)
    assert np.array_equal(grids[0], grids[1]) and grids[0].any()
