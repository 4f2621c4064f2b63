"""The ``spacetime`` controller in the simulator: it lets a cylinder crossing its path pass (or
swerves round it) where driving straight collides, on its tracks and on the true states, it
reaches a goal behind a wall, and it tracks two cylinders that the scan sees as one."""

from __future__ import annotations

from typing import Any

import pytest

from sidestep.scenarios import parse


def _scenario(obstacles: list[dict[str, Any]], goal=(8.0, 0.0)) -> Any:
    data = {
        "name": "space_time_test",
        "world": {"bounds": [-3.0, -6.0, 11.0, 6.0], "obstacles": obstacles},
        "agents": [
            {
                "start": [0.0, 0.0, 0.0],
                "goal": list(goal),
                "radius": 0.27,
                "goal_tolerance": 0.5,
                "dynamics": {"model": "unicycle", "max_speed": 2.0, "max_omega": 2.0},
                "sensors": {"scan": {"n_beams": 360, "fov": 4.712, "max_range": 10.0}},
            }
        ],
        "sim": {"dt": 0.1, "t_max": 20.0, "stuck_window": 30.0},
    }
    return parse(data, "space_time_test")


# a cylinder crossing x = 4 downwards at 2 m/s: at y = 0 at t = 2 s, when the straight run at
# 2 m/s gets there
CROSSING = {
    "circle": {"center": [4.0, 4.0], "radius": 0.5},
    "motion": {
        "type": "keyframes",
        "period": 40.0,
        "keyframes": [[0.0, 4.0, 4.0], [4.0, 4.0, -4.0], [40.0, 4.0, -4.0]],
        "interpolation": "linear",
    },
}


def test_driving_straight_collides_with_the_crossing_cylinder():
    from _controllers import Constant

    from sidestep.sim.loop import Simulator

    sc = _scenario([CROSSING])
    sim = sc.simulator("mppi")
    sim = Simulator(sc.world(0), [sim.agents[0]], sc.sim)
    sim.agents[0].controller = Constant((2.0, 0.0))
    (ep,) = sim.run()
    assert ep.status == "collided", ep.reason


@pytest.mark.parametrize("perception", ["tracks", "ground_truth"])
def test_spacetime_lets_the_crossing_cylinder_pass(perception):
    (ep,) = _scenario([CROSSING]).run("spacetime", {"perception": perception})
    assert ep.status == "reached", ep.reason
    assert ep.metrics()["min_clearance"] > 0


def test_spacetime_reaches_a_goal_behind_a_wall():
    wall = {"rectangle": {"center": [4.0, 0.0], "size": [0.4, 4.0]}}
    (ep,) = _scenario([wall]).run("spacetime")
    assert ep.status == "reached", ep.reason


def _tracked(times, xs, ys, **params: Any) -> Any:
    """A ``spacetime`` controller whose tracker holds one track of radius 0.5 m sighted at
    ``times`` at (``xs``, ``ys``)."""
    import numpy as np

    from sidestep.controllers import make
    from sidestep.robot.dynamics import RobotModel, Unicycle

    c = make("spacetime", **params)
    c.reset(np.array([9.0, 0.0]), RobotModel(Unicycle(max_speed=2.0), radius=0.27))
    tr = c.tracker.tracks
    h = tr.history
    t = np.full((1, h), np.nan)
    xy = np.full((1, h, 2), np.nan)
    t[0, h - len(times) :] = times
    xy[0, h - len(times) :, 0], xy[0, h - len(times) :, 1] = xs, ys
    tr.times, tr.past = t, xy
    tr.centre, tr.radius = xy[:, -1].copy(), np.array([0.5])
    tr.seen, tr.velocity = np.array([times[-1]]), np.zeros((1, 2))
    return c


def test_an_occluded_track_coasts_at_its_quadratic_velocity():
    import numpy as np

    # x = 1 + t², sighted at 0, 0.1, …, 0.9 s; unseen since: at 1.3 s it is predicted at
    # x(0.9) + x'(0.9)·0.4 = 1.81 + 1.8·0.4 = 2.53, moving at 1.8 m/s
    t = np.arange(10) * 0.1
    c = _tracked(t, 1 + t**2, np.zeros(10), track_history=10)
    d = c.discs(1.3)
    np.testing.assert_allclose(d.centre, [[2.53, 0.0]], atol=1e-9)
    np.testing.assert_allclose(d.velocity, [[1.8, 0.0]], atol=1e-9)


def test_a_young_track_is_predicted_from_its_second_sighting():
    import numpy as np

    c = _tracked(np.array([0.0, 0.1]), np.array([4.0, 3.9]), np.array([0.0, 0.0]))
    d = c.discs(0.1)
    np.testing.assert_allclose(d.velocity, [[-1.0, 0.0]], atol=1e-9)
    off = _tracked(
        np.array([0.0, 0.1]), np.array([4.0, 3.9]), np.array([0.0, 0.0]), young_tracks=False
    )
    assert len(off.discs(0.1)) == 0


def test_two_cylinders_seen_as_one_are_tracked_apart() -> None:
    # DynaBARN world 46: from 10.4 s cylinders 20 and 23 overlap in the scan (one run of hits
    # that no circle fits); untracked (split_merged=false), 23 struck the robot at 11.0 s
    from sidestep.cli.scenario import run_scenario

    sim = run_scenario("dynabarn:46").simulator(controller="spacetime")
    while not sim.done:
        sim.step()
    assert str(sim.tracks[0].status) == "reached"


def _circling(centre, radius, rate, phase, period=20.0) -> dict[str, Any]:
    """A cylinder of 0.5 m on the circle of ``radius`` about ``centre`` at ``rate`` rad/s from
    the angle ``phase``: key frames every 0.05 s, linear between them."""
    import numpy as np

    t = np.arange(0.0, period + 1e-9, 0.05)
    a = phase + rate * t
    x, y = centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)
    keys = [[float(ti), float(xi), float(yi)] for ti, xi, yi in zip(t, x, y)]
    return {
        "circle": {"center": keys[0][1:], "radius": 0.5},
        "motion": {
            "type": "keyframes",
            "period": period,
            "keyframes": keys,
            "interpolation": "linear",
        },
    }


def test_a_turning_cylinder_strikes_the_constant_velocity_planner_and_not_the_turning_one():
    # clockwise at 0.9 rad/s (2.7 m/s) on the circle of 3 m about (6, 3), from (3, 3) heading
    # up, over the top and down the far side to (6, 0) on the robot's line at 5.2 s, heading
    # at the robot: each straight tangent of the constant-velocity prediction leads off the
    # arc, which the turning prediction (CTRV) follows
    sc = _scenario([_circling((6.0, 3.0), 3.0, -0.9, 3.14159)], goal=(9.0, 0.0))
    (straight,) = sc.run("spacetime", {"prediction": "velocity"})
    assert straight.status == "collided", straight.reason
    assert "struck by it" in straight.reason
    (turning,) = sc.run("spacetime", {"prediction": "turn"})
    assert turning.status == "reached", turning.reason
    assert turning.metrics()["min_clearance"] > 0
