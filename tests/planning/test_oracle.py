"""The omniscient oracle on small worlds whose earliest arrival is known by hand: an empty world,
a corridor that a door (a cylinder) closes until a given time, a corridor walled off for good,
and a replay of its paths at a far finer time step than it checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sidestep.planning.motions import n_headings
from sidestep.planning.oracle import OracleSettings, oracle
from sidestep.planning.spacetime import MovingDiscs
from sidestep.world.clearance import clearance
from sidestep.world.keyframes import Keyframes
from sidestep.world.obstacles import Obstacle, World
from sidestep.world.shapes import Circle, rectangle

R, V, W = 0.27, 2.0, 2.0  # the BARN robot
TAU = OracleSettings().step
H = TAU / OracleSettings().substeps
KW = {"radius": R, "max_speed": V, "max_omega": W}

# a corridor along x, its free width 1.4 m (walls at |y| ≥ 0.7), from x = 0 to 10
WALLS = (
    Obstacle(rectangle((5.0, 1.0), (14.0, 0.6))),
    Obstacle(rectangle((5.0, -1.0), (14.0, 0.6))),
)
CORRIDOR = (-0.5, -0.7, 10.5, 0.7)


def door(t_open: float, x: float = 5.0, speed: float = 20.0) -> Obstacle:
    """A cylinder (radius 0.5) across the corridor at x until ``t_open``, then out of it at
    ``speed`` (linear key frames), never back."""
    frames = ((0.0, x, 0.0), (t_open, x, 0.0), (t_open + 2.0 / speed, x, 2.0))
    motion = Keyframes(keyframes=frames, period=1000.0, interpolation="linear")
    return Obstacle(Circle((x, 0.0), 0.5), motion=motion)


def replay(answer, world: World) -> tuple[float, np.ndarray]:  # type: ignore[no-untyped-def]
    """The answer's path every 0.5 ms to its arrival (its controls integrated exactly): its
    least clearance of every obstacle (each moving one at its exact position then), its end."""
    tt, p = answer.trajectory(5e-4)
    worst = np.inf
    if world.static:
        geom = World(world.static, world.bounds).geometry(inflated=False)
        worst = float((clearance(p, geom) - R).min())
    for o in world.moving:
        c = np.asarray(o.shape.center) + np.array([o.motion.offset(t) for t in tt])
        worst = min(worst, float((np.hypot(*(p - c).T) - R - o.shape.radius).min()))
    return worst, p[-1]


def test_headings_make_the_turn_rate_a_step_of_the_lattice() -> None:
    assert n_headings(2.0, 0.2) == 16  # ω_p = (2π / 16) / 0.2 = 1.96 ≤ 2 rad/s
    assert 2 * math.pi / n_headings(1.0, 0.2) / 0.2 <= 1.0


def test_empty_world_facing_the_goal_is_the_distance_at_full_speed() -> None:
    a = oracle(World((), (-2, -5, 12, 5)), (0, 0, 0), (10, 0), goal_tolerance=1.0, t_max=20, **KW)
    assert a.status == "solved" and a.solvable
    assert 9.0 / V <= a.arrival_time <= 9.0 / V + H  # (10 − 1) m at 2 m/s
    assert a.path[0].tolist() == [0.0, 0.0, 0.0, 0.0]
    assert np.allclose(a.controls[:, 0], V)
    t, p = a.trajectory(0.01)
    assert t[-1] == pytest.approx(a.arrival_time) and np.allclose(p[:, 1], 0.0)
    assert p[-1, 0] == pytest.approx(V * a.arrival_time)


def test_empty_world_facing_away_adds_at_most_the_turn() -> None:
    """Facing away from the goal: no faster than the straight line, and no slower than turning
    π in place first (π / ω_max) then driving, to the lattice's resolution (a step)."""
    a = oracle(
        World((), (-2, -5, 12, 5)), (0, 0, math.pi), (10, 0), goal_tolerance=1.0, t_max=20, **KW
    )
    assert a.status == "solved"
    assert 9.0 / V + 0.5 < a.arrival_time <= math.pi / W + 9.0 / V + TAU


def test_a_door_makes_the_robot_wait_until_it_passes_then_drive() -> None:
    """The door (x = 5) closes the corridor until t = 3 s, then leaves at 20 m/s. The robot's
    centre cannot be past x = 5 − (0.5 + 0.27) while it is shut, so the earliest arrival (within
    0.5 m of x = 10) is 3 + (9.5 − 4.23) / 2 = 5.635 s; the oracle's is no earlier and within a
    step and its slack of it."""
    world = World((*WALLS, door(3.0)), CORRIDOR)
    a = oracle(world, (0, 0, 0), (10, 0), goal_tolerance=0.5, t_max=20, **KW)
    exact = 3.0 + (9.5 - (5.0 - 0.77)) / V
    assert a.status == "solved"
    assert exact <= a.arrival_time <= exact + TAU + H
    worst, end = replay(a, world)
    assert worst > 0 and math.hypot(end[0] - 10, end[1]) <= 0.5 + 1e-9


def test_a_door_that_opens_before_the_robot_comes_costs_nothing() -> None:
    world = World((*WALLS, door(1.0, x=8.0)), CORRIDOR)
    a = oracle(world, (0, 0, 0), (10, 0), goal_tolerance=0.5, t_max=20, **KW)
    assert a.status == "solved" and 9.5 / V <= a.arrival_time <= 9.5 / V + H


def test_a_door_that_never_opens_is_unsolvable() -> None:
    """The door shut past the time limit: the search runs out of nodes (the corridor is small)
    and says so, not 'unknown'."""
    world = World((*WALLS, door(50.0)), CORRIDOR)
    a = oracle(world, (0, 0, 0), (10, 0), goal_tolerance=0.5, t_max=3.0, **KW)
    assert a.status == "unsolvable" and a.solvable is False and a.arrival_time is None
    assert "no arrival by 3 s" in a.reason


def test_a_wall_across_the_way_is_unsolvable_at_once() -> None:
    world = World((*WALLS, Obstacle(rectangle((5.0, 0.0), (0.2, 2.0)))), CORRIDOR)
    a = oracle(world, (0, 0, 0), (10, 0), goal_tolerance=0.5, t_max=100, **KW)
    assert a.status == "unsolvable" and a.expanded == 0
    assert "wall the goal off" in a.reason


def test_the_node_limit_answers_unknown_not_unsolvable() -> None:
    world = World((*WALLS, door(3.0)), CORRIDOR)
    a = oracle(
        world,
        (0, 0, 0),
        (10, 0),
        goal_tolerance=0.5,
        t_max=20,
        settings=OracleSettings(max_nodes=50),
        **KW,
    )
    assert a.status == "unknown" and a.solvable is None and "search limit hit" in a.reason


def test_a_start_in_collision_is_unsolvable() -> None:
    world = World((Obstacle(Circle((0.3, 0.0), 0.5)),), (-5, -5, 5, 5))
    a = oracle(world, (0, 0, 0), (4, 0), goal_tolerance=0.5, t_max=10, **KW)
    assert a.status == "unsolvable" and "start" in a.reason


def test_moving_discs_bound_the_obstacle_over_each_bin() -> None:
    """The bounding disc of each bin holds the cylinder at every time of the bin, checked at a
    hundred times finer, across a fast swing and a jump at the period."""
    motion = Keyframes(keyframes=((0.0, 0.0, 0.0), (0.5, 3.0, 0.0), (1.0, 3.0, 2.0)), period=1.3)
    world = World((Obstacle(Circle((0.0, 0.0), 0.5), motion=motion),))
    h = 0.025
    discs = MovingDiscs.build(world, h, 3.0, fine=10)
    ts = np.linspace(0, 3.0, 30001)
    b = np.minimum((ts / h).astype(int), discs.n_bins - 1)
    p = motion.positions(ts)
    d = np.hypot(*(p - discs.centres[b, 0]).T) + 0.5
    assert (d <= discs.radii[b, 0] + 1e-12).all()


def test_moving_polygons_are_refused() -> None:
    from sidestep.world.obstacles import Linear

    box = Obstacle(rectangle((0.0, 0.0), (1.0, 1.0)), motion=Linear(velocity=(1.0, 0.0)))
    with pytest.raises(ValueError, match="moving circles only"):
        MovingDiscs.build(World((box,)), 0.025, 1.0)
