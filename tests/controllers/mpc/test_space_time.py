"""The ``spacetime`` controller in the simulator: it lets a cylinder crossing its path pass (or
swerves round it) where driving straight collides, on its tracks and on the true states, and it
reaches a goal behind a wall."""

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
