"""The Bug family (Bug1, Bug2, TangentBug, Mitjans 2014's Bug) on the built-in scenarios, with the
scenarios' own simulation settings: a Bug vouches for the arc it follows round an obstacle
(``Controller.progress``), so Bug1's circumnavigation is not ``stuck``.
"""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np
import pytest
import shapely

import sidestep
from sidestep.controllers import make
from sidestep.controllers.bug import mline_offset
from sidestep.core.errors import ParameterError
from sidestep.sensors.range import RangeFinder
from sidestep.sim.episode import path_length_ratio
from sidestep.sim.metrics import shortest_path_length

BUGS = ("bug1", "bug2", "tangent_bug", "bug_mitjans")
SIM = {"record_info": True, "record_scans": False}
SOLVABLE = (
    "mitjans_bug",
    "mitjans_multi",
    "pf_trap_wall",
    "pf_trap_symmetric",
    "u_trap",
    "corridor",
    "forest",
)


def _scenario(
    name: str, dynamics: str = "unicycle", scan: RangeFinder | None = None
) -> sidestep.Scenario:
    sc = sidestep.load(name)
    agents = []
    for a in sc.agents:
        if dynamics == "single_integrator":
            a = dataclasses.replace(a, dynamics=sidestep.SingleIntegrator(max_speed=1.0))
        if scan is not None:
            a = dataclasses.replace(a, sensors={"scan": scan})
        agents.append(a)
    return dataclasses.replace(sc, agents=tuple(agents))


@cache
def run(name: str, controller: str, dynamics: str = "unicycle", seed: int = 0, t_max: float = 0.0):
    """(episodes, world) of one run, shared between tests; ``t_max`` > 0 replaces the file's."""
    sim = _scenario(name, dynamics).simulator(
        controller, seed=seed, sim=SIM | ({"t_max": t_max} if t_max else {})
    )
    return sim.run(), sim.world


def _obstacle_met(world: sidestep.World, point: tuple[float, float]) -> int:
    """Index of the obstacle nearest a hit point."""
    p = shapely.Point(point)
    return int(np.argmin([shapely.Polygon(o.shape.vertices).distance(p) for o in world.obstacles]))


# ---------------------------------------------------------------------------- single integrator
@pytest.mark.parametrize("scenario", SOLVABLE)
@pytest.mark.parametrize("controller", ["bug1", "bug2"])
def test_bug1_bug2_reach_every_solvable_scenario_on_a_single_integrator(
    controller: str, scenario: str
) -> None:
    # Bug1 goes once round the whole cluster of the forest's discs: longer than its 60 s
    t_max = 120.0 if (controller, scenario) == ("bug1", "forest") else 0.0
    (ep,), _ = run(scenario, controller, "single_integrator", t_max=t_max)
    assert ep.status == "reached", ep.reason


@pytest.mark.parametrize("dynamics", ["single_integrator", "unicycle"])
@pytest.mark.parametrize("controller", ["bug1", "bug2", "tangent_bug"])
def test_an_enclosed_goal_is_reported_unreachable_after_one_loop(
    controller: str, dynamics: str
) -> None:
    (ep,), world = run("goal_enclosed", controller, dynamics)
    assert ep.status == "unreachable", ep.reason
    assert "GoalUnreachable" in ep.reason
    # one full loop round the ring: at least its outer perimeter, well before the time limit
    ring = shapely.unary_union([shapely.Polygon(o.shape.vertices) for o in world.obstacles])
    assert ep.metrics()["path_length"] >= ring.convex_hull.length
    assert ep.t[-1] < 60.0


# ---------------------------------------------------------------------------- unicycle
@pytest.mark.parametrize("scenario", ["mitjans_bug", "mitjans_multi", "u_trap", "corridor"])
@pytest.mark.parametrize("controller", BUGS)
def test_all_four_reach_the_goal_on_the_unicycle(controller: str, scenario: str) -> None:
    (ep,), _ = run(scenario, controller)
    assert ep.status == "reached", ep.reason


@pytest.mark.parametrize(
    "scenario",
    sorted(
        set(sidestep.scenarios.builtin_names())
        - {"mitjans_bug", "mitjans_multi", "u_trap", "corridor"}
    ),
)
@pytest.mark.parametrize("controller", BUGS)
def test_no_bug_collides_on_the_built_in_scenarios(controller: str, scenario: str) -> None:
    eps, _ = run(scenario, controller)
    for ep in eps:
        assert ep.status != "collided", ep.reason
        assert ep.status != "error", ep.reason


@pytest.mark.parametrize("scenario", ["mitjans_bug", "mitjans_multi", "u_trap", "corridor"])
@pytest.mark.parametrize("controller", BUGS)
def test_boundary_following_keeps_its_clearance(controller: str, scenario: str) -> None:
    (ep,), _ = run(scenario, controller)
    assert ep.metrics()["min_clearance"] > 0.1


@pytest.mark.parametrize("scenario", ["mitjans_bug", "mitjans_multi", "u_trap"])
def test_bug1_circumnavigation_is_progress_with_the_default_stuck_window(scenario: str) -> None:
    """Bug1 moves away from the goal for longer than the 10-15 s stuck window while it goes
    round; the arc it vouches for keeps the run alive, and it reaches."""
    (ep,), _ = run(scenario, "bug1")
    assert ep.status == "reached", ep.reason
    d = np.hypot(*(ep.x[:, :2] - ep.goal).T)
    best = np.minimum.accumulate(d)
    k = np.flatnonzero(d > best + 0.05)  # steps spent farther than the best so far
    assert len(k) * ep.dt > sidestep.load(scenario).sim.stuck_window


def test_a_repeated_loop_is_not_progress() -> None:
    """The odometer counts each place on its first two passes: a third time round is not."""
    from sidestep.controllers.bug import BoundaryOdometer

    odo = BoundaryOdometer(tolerance=0.3)
    a = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    circle = np.c_[np.cos(a), np.sin(a)] * 2.0  # perimeter 4π m
    for lap in range(3):
        before = odo.total
        for q in circle:
            odo.update(q)
        gained = odo.total - before
        if lap < 2:
            assert gained > 0.9 * 4 * np.pi
        else:
            assert gained < 0.1 * 4 * np.pi
    assert odo.arc > 3 * 0.99 * 4 * np.pi


# ---------------------------------------------------------------------------- defining properties
@pytest.mark.parametrize("dynamics", ["single_integrator", "unicycle"])
@pytest.mark.parametrize("scenario", ["mitjans_bug", "mitjans_multi", "u_trap", "forest"])
def test_bug2_leaves_only_on_the_m_line(scenario: str, dynamics: str) -> None:
    (ep,), _ = run(scenario, "bug2", dynamics)
    info = ep.info[-1]
    start, goal = np.array(info.m_line[0]), np.array(info.m_line[1])
    tol = make("bug2").params.mline_tolerance + 1.0 * ep.dt  # one step at 1 m/s
    assert info.leave_points, "Bug2 never left a boundary"
    for lp in info.leave_points:
        off, along = mline_offset(np.array(lp), start, goal)
        assert abs(off) <= tol and 0.0 <= along <= 1.0
        assert np.hypot(*(np.array(lp) - goal)) < np.hypot(*(start - goal))


@pytest.mark.parametrize("dynamics", ["single_integrator", "unicycle"])
@pytest.mark.parametrize("scenario", ["mitjans_bug", "mitjans_multi", "u_trap", "pf_trap_wall"])
def test_bug1_path_is_at_least_one_perimeter_of_each_obstacle_it_meets(
    scenario: str, dynamics: str
) -> None:
    (ep,), world = run(scenario, "bug1", dynamics)
    assert ep.reached
    info = ep.info[-1]
    met = {_obstacle_met(world, h) for h in info.hit_points}
    perimeter = sum(shapely.Polygon(world.obstacles[i].shape.vertices).length for i in met)
    assert met and ep.metrics()["path_length"] >= perimeter
    # and each circumnavigation (one per hit point) is longer than that obstacle's sensed boundary
    assert len(info.perimeters) == len(info.hit_points)
    for loop, h in zip(info.perimeters, info.hit_points):
        o = world.obstacles[_obstacle_met(world, h)]
        assert loop >= shapely.Polygon(o.shape.vertices).buffer(o.margin).length


def test_tangent_bug_is_shorter_than_bug2_on_mitjans_multi() -> None:
    (tb,), _ = run("mitjans_multi", "tangent_bug")
    (b2,), _ = run("mitjans_multi", "bug2")
    assert tb.reached and b2.reached
    assert tb.metrics()["path_length"] < b2.metrics()["path_length"]


def test_the_literal_rule_of_mitjans_2014_loops_in_the_u_trap() -> None:
    """Leaving at every passed edge (Mitjans 2014's §2.1.2 rule) sends the robot back into the U."""
    (ep,) = _scenario("u_trap").run(
        "bug_mitjans", {"leave_closer": False}, sim={"record_scans": False}
    )
    assert ep.status == "stuck", ep.reason


def test_bug_mitjans_follows_the_side_with_fewer_obstructed_beams() -> None:
    (ep,), _ = run("mitjans_bug", "bug_mitjans")
    first = next(i for i in ep.info if i.mode == "obstacle_following")
    # the rectangle is centred below the start-goal line: more of it on the right
    assert first.side == "right"


# ---------------------------------------------------------------------------- sensing
@pytest.mark.parametrize("controller", BUGS)
def test_noise_and_dropouts_do_not_make_any_bug_collide_on_mitjans_bug(controller: str) -> None:
    sc = _scenario(
        "mitjans_bug", scan=RangeFinder(n_beams=72, max_range=1.5, noise_std=0.02, dropout=0.1)
    )
    for seed in range(20):
        (ep,) = sc.run(
            controller, seed=seed, sim={"record_scans": False, "t_max": 40.0, "stuck_window": 40.0}
        )
        assert ep.status != "collided", f"seed {seed}: {ep.reason}"
        assert ep.status != "error", f"seed {seed}: {ep.reason}"


# ---------------------------------------------------------------------------- info, plots, metrics
@pytest.mark.parametrize("controller", BUGS)
def test_info_holds_mode_hit_and_leave_points(controller: str) -> None:
    (ep,), _ = run("mitjans_bug", controller)
    modes = {i.mode for i in ep.info}
    assert len(modes) >= 2
    last = ep.info[-1]
    assert len(last.hit_points) >= 1 and len(last.leave_points) >= 1
    assert all(np.all(np.isfinite(p)) for p in last.hit_points)


def test_plot_colours_the_path_by_mode() -> None:
    from matplotlib import pyplot as plt

    from sidestep.plot.bug import mode_masks, plot_bug

    (ep,), world = run("u_trap", "bug1")
    masks = mode_masks(ep)
    assert {m for _, _, m in masks} == {"motion to goal", "boundary following", "returning"}
    covered = np.logical_or.reduce([m for m, _, _ in masks])
    assert covered.all()
    ax = plot_bug(ep, world)
    labels = {t.get_text() for t in ax.get_legend().get_texts()}
    assert {"hit points", "leave points", "returning"} <= labels
    plt.close(ax.figure)


def test_path_length_ratio_is_at_least_one_up_to_the_goal_tolerance() -> None:
    for name in ("mitjans_bug", "u_trap"):
        for c in BUGS:
            (ep,), world = run(name, c)
            best = shortest_path_length(world, ep.x[0, :2], ep.goal, ep.radius)
            assert path_length_ratio(ep, world) >= (best - ep.goal_tolerance - 0.05) / best
    (ep,), world = run("goal_enclosed", "bug2")
    assert np.isnan(path_length_ratio(ep, world))


def test_an_unknown_parameter_is_named() -> None:
    with pytest.raises(ParameterError, match="follow_distanse"):
        make("bug2", follow_distanse=0.3)
    with pytest.raises(ParameterError, match="turn"):
        make("bug1", turn="sideways")


def test_example_runs_headless(tmp_path) -> None:
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[3] / "examples" / "07_bug_family.py"
    spec = importlib.util.spec_from_file_location("bug_family_example", path)
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    rows = mod.main(tmp_path, ("mitjans_bug",))
    assert {r["status"] for r in rows} == {"reached"}
    assert (tmp_path / "bug_family_mitjans_bug.png").is_file()
