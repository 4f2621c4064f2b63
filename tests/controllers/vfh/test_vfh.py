"""The VFH family: VFH, VFH+, VFH* and Mitjans 2014's VFH."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sidestep
from sidestep.controllers import Observation, make
from sidestep.controllers.vfh.grid import HistogramGrid
from sidestep.controllers.vfh.histogram import (
    enlarged_histogram,
    masked_histogram,
    sector_of,
    valleys,
    vfh_plus_candidates,
    vfh_steering,
)
from sidestep.controllers.vfh.vfh_mitjans import free_distance
from sidestep.core.errors import ParameterError
from sidestep.robot.dynamics import Bicycle, RobotModel, Unicycle
from sidestep.sensors.range import RangeFinder
from sidestep.sim.loop import Agent, SimConfig, Simulator
from sidestep.world.geometry import rectangle, wrap_angle
from sidestep.world.obstacles import Obstacle, World

FAMILY = ["vfh", "vfh_plus", "vfh_star", "vfh_mitjans"]


def observe(
    world: World, pose: np.ndarray, goal: np.ndarray, v: float = 0.5, max_range: float = 2.0
) -> Observation:
    # agent_id 0: a standalone scan (agent −1 would also skip the world's circles)
    scan = RangeFinder(72, max_range=max_range).measure(world, pose, agent_id=0)
    return Observation(
        0.0, np.asarray(pose, float), np.array([v, 0.0]), np.asarray(goal, float), 0.05, scan
    )


# ------------------------------------------------------------------------------ the pieces
def test_registered_with_validated_parameters() -> None:
    for name in FAMILY:
        assert make(name).name == name
        with pytest.raises(ParameterError, match="treshold"):
            make(name, treshold=1.0)
    with pytest.raises(ParameterError, match="tau_low"):
        make("vfh_plus", tau_low=500.0, tau_high=100.0)


def test_valleys_wrap_around_the_circle() -> None:
    blocked = np.ones(12, bool)
    blocked[[10, 11, 0, 1]] = False
    blocked[5] = False
    starts, lengths = valleys(blocked)
    assert sorted(zip(starts.tolist(), lengths.tolist())) == [(5, 1), (10, 4)]
    assert valleys(np.zeros(8, bool))[1].tolist() == [8]
    assert len(valleys(np.ones(8, bool))[0]) == 0


def test_wide_and_narrow_valleys_steered_as_the_paper_says() -> None:
    n, s_max = 72, 18
    blocked = np.ones(n, bool)
    blocked[10:50] = False  # a wide valley (40 sectors)
    assert vfh_steering(blocked, 60, s_max) == 49 - s_max // 2  # k_n − s_max/2 inside
    assert vfh_steering(blocked, 30, s_max) == 30  # deep inside: the target itself
    assert vfh_steering(blocked, 12, s_max) == 10 + s_max // 2
    narrow = np.ones(n, bool)
    narrow[20:27] = False
    assert vfh_steering(narrow, 0, s_max) == 23  # the centre
    cand = vfh_plus_candidates(blocked, 30, s_max)
    assert set(cand.tolist()) == {10 + 9, 49 - 9, 30}


def test_enlarged_cell_covers_its_arc() -> None:
    n = 72
    d, r = 1.0, 0.25
    h = enlarged_histogram(np.array([[d, 0.0]]), np.array([1.0]), n, r, a=1.0, b=0.0)
    gamma = np.arcsin(r / d)
    centres = wrap_angle(np.arange(n) * 2 * np.pi / n)
    assert np.array_equal(h > 0, np.abs(centres) <= gamma + 1e-9)
    h = enlarged_histogram(np.array([[0.1, 0.0]]), np.array([1.0]), n, r, 1.0, 0.0)
    assert np.all(h > 0)  # a cell inside r_{r+s} blocks every direction


def test_free_distance_of_inflated_returns() -> None:
    pts = np.array([[1.0, 0.0]])
    d = free_distance(np.array([0.0, np.pi / 2, np.arcsin(0.2) - 1e-3]), pts, 0.2, 1.5)
    assert d[0] == pytest.approx(0.8)
    assert d[1] == 1.5
    assert d[2] < 1.5


# ------------------------------------------------------------------------------ free choice
@settings(max_examples=25, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-2.5, 2.5), st.floats(-2.5, 2.5), st.floats(0.1, 0.8), st.floats(0.1, 0.8)
        ),
        min_size=1,
        max_size=6,
    ),
    st.floats(-np.pi, np.pi),
    st.floats(-np.pi, np.pi),
)
def test_chosen_direction_lies_in_a_free_sector(
    boxes: list, theta: float, goal_angle: float
) -> None:
    world = World(
        tuple(
            Obstacle(rectangle((x, y), (w, h)))
            for x, y, w, h in boxes
            if abs(x) > w / 2 + 0.3 or abs(y) > h / 2 + 0.3
        )
    )
    pose = np.array([0.0, 0.0, theta])
    goal = 3.0 * np.array([np.cos(goal_angle), np.sin(goal_angle)])
    obs = observe(world, pose, goal)
    for name in FAMILY:
        c = make(name)
        c.reset(goal, RobotModel(Unicycle(), radius=0.15))
        for _ in range(4):  # let the certainty values build up
            c.compute(obs)
            info = c.info
            k = info.chosen_sector
            if k is None:
                assert len(info.candidates) == 0
                assert name == "vfh_mitjans" or info.blocked.all()
            else:
                assert not info.blocked[k], name
                assert info.chosen == pytest.approx(float(info.sector_angles[k]))


# ------------------------------------------------------------------------------ closed loop
@pytest.mark.parametrize("scenario", ["mitjans_bug", "mitjans_multi", "corridor"])
@pytest.mark.parametrize("name", FAMILY)
def test_reaches_the_goal_without_collision(name: str, scenario: str) -> None:
    ep = sidestep.load(scenario).run(controller=name, seed=0)[0]
    assert ep.status == "reached", ep.reason
    assert ep.clearance.min() > 0


def test_vfh_plus_never_steers_into_a_masked_sector() -> None:
    sim = sidestep.load("mitjans_multi").simulator(controller="vfh_plus", sim={"record_info": True})
    ep = sim.run()[0]
    assert ep.reached
    for x, info in zip(ep.x, ep.info):
        k = info.chosen_sector
        assert k is not None and not info.masked[k]
        rel = wrap_angle(info.chosen - x[2])
        assert info.phi_right - 1e-9 <= rel <= info.phi_left + 1e-9


def test_bicycle_turning_radius_masks_what_vfh_takes() -> None:
    world = World((Obstacle(rectangle((0.6, 1.1), (0.3, 0.3))),))
    pose, goal = np.array([0.0, 0.0, 0.0]), np.array([0.0, 3.0])
    obs = observe(world, pose, goal, v=0.5)
    bicycle = RobotModel(Bicycle(wheelbase=0.5, max_steer=0.5), radius=0.15)
    chosen = {}
    for name, robot in [
        ("vfh", bicycle),
        ("vfh_plus", bicycle),
        ("vfh_plus_unicycle", RobotModel(Unicycle(), radius=0.15)),
    ]:
        c = make(name.removesuffix("_unicycle"))
        c.reset(goal, robot)
        for _ in range(6):
            c.compute(obs)
        chosen[name] = c.info
    k_vfh = chosen["vfh"].chosen_sector
    assert k_vfh == sector_of(np.pi / 2, 72)  # plain VFH heads for the goal, 90° to the left
    plus = chosen["vfh_plus"]
    assert plus.turning_radius == pytest.approx(
        Bicycle(wheelbase=0.5, max_steer=0.5).min_turning_radius
    )
    assert not plus.binary[k_vfh]  # no obstacle there...
    assert plus.masked[k_vfh]  # ...but the Ackermann steering cannot turn into it
    assert not plus.masked[plus.chosen_sector]
    assert plus.chosen_sector != k_vfh
    # a unicycle at the same speed turns tightly enough: the direction is open to it
    assert not chosen["vfh_plus_unicycle"].masked[k_vfh]


def test_masked_histogram_blocks_beyond_the_limits() -> None:
    blocked = masked_histogram(np.zeros(8, bool), 0.0, -np.pi / 4, np.pi / 2)
    assert blocked.tolist() == [False, False, False, True, True, True, True, False]


@pytest.mark.parametrize("n_g", [2, 3])
def test_vfh_star_escapes_the_dead_end_that_traps_vfh_plus(n_g: int) -> None:
    scenario = sidestep.load("vfh_dead_end")
    plus = scenario.run(controller="vfh_plus")[0]
    assert plus.status == "stuck"
    star = scenario.run(controller="vfh_star", params={"n_g": n_g})[0]
    assert star.status == "reached", star.reason
    assert star.clearance.min() > 0


def test_vfh_star_tree_starts_with_the_chosen_direction() -> None:
    sim = sidestep.load("vfh_dead_end").simulator(
        controller="vfh_star", sim={"record_info": True, "t_max": 3.0}
    )
    ep = sim.run()[0]
    for info in ep.info:
        tree = info.tree
        assert tree.depth.max() <= 3
        path = tree.path
        assert tree.parent[path[0]] == 0
        assert tree.sector[path[0]] == info.chosen_sector
        assert info.chosen_sector in info.candidates
        assert np.all(np.diff(tree.depth[path]) >= 1)


# ---------------------------------------------------------------------------------- memory
def test_grid_remembers_and_scrolls_with_the_robot() -> None:
    grid = HistogramGrid(0.1, 41, 3.0, 1.0, 15.0, recentre_distance=0.5)
    world = World((Obstacle(rectangle((1.0, 0.0), (0.2, 0.2))),))
    pose = np.array([0.0, 0.0, 0.0])
    grid.update(pose, RangeFinder(72, max_range=1.5).measure(world, pose))
    assert grid.active_cells(np.zeros(2), 1.5)[1].max() == 3.0
    pose2 = np.array([0.9, 0.0, np.pi])  # scrolled, the cell is still remembered
    grid.update(pose2, RangeFinder(1, fov=0.1, max_range=0.2).measure(World(), pose2))
    off, _cv = grid.active_cells(np.zeros(2), 1.5)
    assert np.any(np.hypot(*(off - [0.9, 0.0]).T) < 0.15)
    far = np.array([10.0, 0.0, 0.0])
    grid.update(far, RangeFinder(72, max_range=1.5).measure(World(), far))
    assert grid.cv.shape == (41, 41)
    assert not grid.cv.any()  # what fell off the window is forgotten


def _update_every_sample(grid: HistogramGrid, pose: np.ndarray, scan) -> None:
    """The grid update over every 0.7-cell sample of every beam up to the scan's range."""
    grid.recentre(pose[:2])
    n, cs = grid.size, grid.cell_size
    a = pose[2] + scan.angles
    cos, sin = np.cos(a) / cs, np.sin(a) / cs
    gx, gy = (pose[0] - grid.origin[0]) / cs, (pose[1] - grid.origin[1]) / cs
    step = 0.7 * cs
    s = np.arange(0.5 * step, scan.max_range, step)
    fx, fy = np.multiply.outer(cos, s) + gx, np.multiply.outer(sin, s) + gy
    keep = (s[None, :] < scan.ranges[:, None] - cs) & (fx >= 0) & (fx < n) & (fy >= 0) & (fy < n)
    flat = grid.cv.reshape(-1)
    idx = fx[keep].astype(np.int64) * n + fy[keep].astype(np.int64)
    flat[idx] = np.maximum(flat[idx] - grid.decrement, 0.0)
    hx, hy = gx + cos[scan.hit] * scan.ranges[scan.hit], gy + sin[scan.hit] * scan.ranges[scan.hit]
    inside = (hx >= 0) & (hx < n) & (hy >= 0) & (hy < n)
    idx = hx[inside].astype(np.int64) * n + hy[inside].astype(np.int64)
    flat[idx] = np.minimum(flat[idx] + grid.increment, grid.c_max)


def test_grid_update_stops_sampling_where_no_beam_or_cell_is_left() -> None:
    """A long-range lidar over a small grid: the update samples a beam only up to the farthest
    return and the grid's far corner, and marks the cells of sampling every beam to its range."""
    rng = np.random.default_rng(5)
    posts = tuple(Obstacle(rectangle(tuple(rng.uniform(-6, 6, 2)), (0.3, 0.3))) for _ in range(25))
    world = World(posts)
    lidar = RangeFinder(360, fov=1.5 * np.pi, max_range=30.0)
    fast = HistogramGrid(0.1, 51, 3.0, 1.0, 15.0, recentre_distance=0.5)
    ref = HistogramGrid(0.1, 51, 3.0, 1.0, 15.0, recentre_distance=0.5)
    marked = []
    for _ in range(30):
        pose = np.array([*rng.uniform(-4, 4, 2), rng.uniform(-np.pi, np.pi)])
        scan = lidar.measure(world, pose)
        fast.update(pose, scan)
        _update_every_sample(ref, pose, scan)
        assert np.array_equal(fast.origin, ref.origin) and np.array_equal(fast.cv, ref.cv)
        marked.append(int((ref.cv > 0).sum()))
    assert max(marked) > 20 and min(marked) > 0  # returns were marked at every step


@pytest.mark.parametrize("name", ["vfh", "vfh_star"])
def test_memory_stays_bounded_over_a_long_run(name: str) -> None:
    posts = tuple(
        Obstacle(rectangle((x, 0.9 * (-1) ** i), (0.3, 0.3)))
        for i, x in enumerate(range(-10, 11, 2))
    )
    agent = Agent(
        make(name),
        start=[-14.0, 0.0, 0.0],
        goal=[14.0, 0.0],
        radius=0.15,
        sensors={"scan": RangeFinder(72, max_range=2.0)},
    )
    sim = Simulator(World(posts), [agent], SimConfig(dt=0.05, t_max=60.0, record_info=True))
    ep = sim.run()[0]
    assert ep.reached
    shapes = {info.grid_shape for info in ep.info}
    assert shapes == {(101, 101)}
    origins = np.array([info.grid_origin for info in ep.info])
    assert origins[:, 0].max() - origins[:, 0].min() > 101 * 0.1  # it scrolled past its size


# ----------------------------------------------------------------------------------- plots
def test_figures_draw_histogram_and_rotational_command(tmp_path) -> None:
    from sidestep.plot import save
    from sidestep.plot.vfh import figure_histogram, plot_omega, plot_polar_histogram

    for name in FAMILY:
        sim = sidestep.load("mitjans_bug").simulator(
            controller=name, sim={"record_info": True, "t_max": 3.0}
        )
        ep = sim.run()[0]
        fig = figure_histogram(ep, sim.world, at=2.0)
        polar = fig.axes[1]
        assert len(polar.patches) == len(ep.info[40].sector_angles)  # one bar per sector
        ax = plot_omega(ep)
        assert np.allclose(ax.lines[0].get_ydata(), ep.vw[:, 1])
        ax.figure.clf()
        assert save(fig, tmp_path / f"{name}.png").stat().st_size > 0
        ax = plot_polar_histogram(ep.info[10])
        assert any(line.get_label() == "chosen" for line in ax.lines)
        save(ax.figure, tmp_path / f"{name}_polar.png")
        save(plot_omega(ep).figure, tmp_path / f"{name}_omega.png")
