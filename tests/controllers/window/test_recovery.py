"""The window methods' two behaviours beyond the paper (controllers/window/recovery.py): a free
circle that closes within the cap is scored as the turn on the spot it tends to, and a robot
wedged against a point ahead turns away from it until a forward arc is admissible. Both act
where a plant declares itself (``auto``); the ideal loop runs the published window."""

from __future__ import annotations

import numpy as np
import pytest

from sidestep.bench.suites import barn_scenario
from sidestep.controllers import make
from sidestep.controllers.base import Observation
from sidestep.controllers.observation import PlantModel
from sidestep.controllers.window.arcs import ray_distance
from sidestep.controllers.window.recovery import closed_circles, wanted
from sidestep.data import barn_train
from sidestep.robot.dynamics import RobotModel, Unicycle
from sidestep.scenarios import parse
from sidestep.sensors.range import RangeFinder
from sidestep.sim.plant import make_plant
from sidestep.world.obstacles import Obstacle, World
from sidestep.world.shapes import rectangle

R = 0.27  # the BARN robot's radius (m)


def _dead_end() -> World:
    """Walls 0.35 m beyond the robot's disc on either side and ahead: every arc but the
    tightest circles meets one within a few decimetres."""
    w, gap = 0.1, R + 0.35
    return World(
        (
            Obstacle(rectangle((0.0, gap + w / 2), (3.0, w))),
            Obstacle(rectangle((0.0, -gap - w / 2), (3.0, w))),
            Obstacle(rectangle((gap + w / 2, 0.0), (w, 2 * gap + 2 * w))),
        )
    )


def _context(plant: PlantModel | None, **params: object):
    c = make("dwa", **params)
    goal = np.array([3.0, 0.0])
    c.reset(goal, RobotModel(Unicycle(max_accel=2.0, max_angular_accel=4.0), radius=R))
    pose = np.zeros(3)
    scan = RangeFinder(720, fov=2 * np.pi, max_range=4.0).measure(_dead_end(), pose)
    obs = Observation(0.0, pose, np.array([0.05, 0.5]), goal, 0.1, scan, plant=plant)
    return c, c.context(obs)


def test_a_free_circle_closing_within_the_cap_opens_as_the_turn_it_tends_to():
    c, free = _context(None)  # the ideal loop: the published window, a free arc is worth the cap
    cap = free.cap
    closed = closed_circles(free.v, free.w, free.dist, cap)
    assert closed.sum() >= 5 and np.all(free.dist[closed] == cap)
    wider = (free.v > 0) & ~closed
    assert np.mean(free.dist[wider] < 0.6 * cap) > 0.9  # nearly every wider arc meets a wall
    _, turned = _context(PlantModel())  # a plant declares itself: auto acts
    phi = turned.w[closed] * c.params.horizon
    expected = ray_distance(phi, turned.points, turned.radius, cap)
    assert np.allclose(turned.dist[closed], expected)
    assert np.all(turned.dist[closed] < 0.5 * cap) and np.all(turned.admissible[closed])
    # continuous at v = 0: a closed circle of the slowest row opens as the turn on the spot at
    # its ω (the grid's columns share ω)
    row = turned.v[:, 0] > 0
    k = int(np.argmax(row))
    cols = closed[k]
    assert cols.any()
    assert np.allclose(turned.dist[k, cols], turned.dist[0, cols])
    # everything else is as in the ideal loop
    assert np.array_equal(turned.dist[~closed], free.dist[~closed])
    # true acts in the ideal loop as well, false nowhere
    _, on = _context(None, turn_circles=True)
    assert np.array_equal(on.dist, turned.dist)
    _, off = _context(PlantModel(), turn_circles=False)
    assert np.array_equal(off.dist, free.dist)


def test_the_setting_acts_where_a_plant_declares_itself():
    ideal = Observation(0.0, np.zeros(3), np.zeros(2), np.ones(2), 0.1)
    real = Observation(0.0, np.zeros(3), np.zeros(2), np.ones(2), 0.1, plant=PlantModel())
    assert not wanted("auto", ideal) and wanted("auto", real)
    assert wanted(True, ideal) and not wanted(False, real)


def _wedge(bearing_deg: float):
    """A disc of radius 0.3 m 5 mm beyond the robot's grown disc (r 0.15 m + clearance 2 cm) at
    ``bearing_deg`` left of its heading, at rest; the goal 3.4 m ahead, half-left, beyond it."""
    a, d = np.radians(bearing_deg), 0.15 + 0.02 + 0.3 + 0.005
    return parse(
        {
            "name": "wedge",
            "world": {
                "obstacles": [{"circle": {"center": [d * np.cos(a), d * np.sin(a)], "radius": 0.3}}]
            },
            "agents": [
                {
                    "start": [0.0, 0.0, 0.0],
                    "goal": [3.0, 1.5],
                    "radius": 0.15,
                    "sensors": {"scan": {"n_beams": 360, "max_range": 3.0}},
                }
            ],
            "sim": {"dt": 0.1, "t_max": 30},
        },
        "wedge",
    )


@pytest.mark.parametrize("bearing", [30.0, 45.0])
def test_a_robot_wedged_against_a_point_ahead_turns_away_and_reaches(bearing: float):
    """Every turn the window reaches from rest faces the disc, so every dist is the same and
    the heading term holds the robot facing the goal beyond it: stuck where it stands. With
    ``escape`` it turns right, away from the disc, until an arc is admissible, and gets by."""
    sc = _wedge(bearing)
    (held,) = sc.run(controller="dwa", params={"escape": False})
    assert held.status == "stuck" and "held" in held.reason, held.reason
    (ep,) = sc.run(controller="dwa", params={"escape": True}, sim={"record_info": True})
    assert ep.status == "reached", ep.reason
    escaping = [k for k, info in enumerate(ep.info) if info.escaping]
    assert escaping and escaping[0] <= 2  # it starts turning away at once
    assert all(ep.u[k][1] < 0 for k in escaping)  # to the right, away from the disc
    assert ep.clearance.min() > 0.0


def test_the_ideal_loop_runs_the_published_window():
    """``auto`` does nothing where no plant is declared: the run is the one with both off."""
    sc = _wedge(45.0)
    (ep,) = sc.run(controller="dwa")
    (off,) = sc.run(controller="dwa", params={"escape": False, "turn_circles": False})
    assert np.array_equal(ep.x, off.x) and np.array_equal(ep.u, off.u)


def test_dwa_turns_round_in_barn_221_under_the_late_jackal():
    """BARN world 221 (tuning): under ``jackal_late`` the robot misses a gap by the latency,
    then crawls round circles a few centimetres wide (v ≈ 0.04 m/s) for seconds, each free
    for the whole cap, until the stuck rule ends the run. Scored as the turns they are, it
    turns round at the window's rate and reaches."""
    path = str(barn_train())
    ids = [int(i) for i in np.load(path)["world_id"]]
    sc = barn_scenario(path, ids.index(221))
    sim = {"plant": make_plant("jackal_late")}
    (crawl,) = sc.run(controller="dwa", params={"turn_circles": False, "escape": False}, sim=sim)
    assert crawl.status == "stuck", crawl.reason
    (ep,) = sc.run(controller="dwa", sim=sim)
    assert ep.status == "reached", ep.reason
    assert ep.metrics()["min_clearance"] > 0.0
