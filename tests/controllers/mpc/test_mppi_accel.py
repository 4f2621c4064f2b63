"""MPPI under the robot's acceleration limits (``respect_accel``, issue 27): where the plant
declares limits, every rollout it scores and every command it sends changes the velocity by
at most a·Δt a step; on a BARN world where the limit-blind MPPI commands changes the plant
cannot follow and collides, the rate-limited one reaches the goal; the ideal loop is left as it
was, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import sidestep
from sidestep.bench.suites import barn_scenario
from sidestep.controllers.latency import held_accel
from sidestep.controllers.observation import PlantModel
from sidestep.data import barn_train
from sidestep.robot.dynamics import Unicycle
from sidestep.sim.plant import make_plant

A, ALPHA = 2.0, 4.0  # the bench robot's own max_accel (m/s²), max_angular_accel (rad/s²)
DT, H = 0.1, 0.05  # the control period, mppi's model_dt (s)


def _barn(world_id: int):
    path = str(barn_train())
    ids = [int(i) for i in np.load(path)["world_id"]]
    return barn_scenario(path, ids.index(world_id))


def _run(world_id: int, respect: object):
    plant = make_plant("ideal", {"max_accel": A, "max_angular_accel": ALPHA})
    sim = {"plant": plant, "record_info": True}
    return _barn(world_id).run(controller="mppi", params={"respect_accel": respect}, sim=sim)[0]


def _speeds(traj: np.ndarray) -> np.ndarray:
    """(v, ω) of each step of a rollout (T+1, 3) of ``model_dt`` steps: (T, 2)."""
    d = np.diff(traj, axis=0)
    return np.stack([np.hypot(d[:, 0], d[:, 1]) / H, d[:, 2] / H], axis=1)


def test_auto_holds_the_plants_limits_and_true_the_tighter_of_the_robots_and_the_plants():
    robot = Unicycle()  # 2 m/s², 4 rad/s²
    jackal = PlantModel(max_accel=20.0, max_angular_accel=25.0)
    assert held_accel(robot, None) is None  # auto: the ideal loop declares none
    assert held_accel(robot, PlantModel(latency=0.1)) is None  # a plant without limits
    assert held_accel(robot, jackal) == (20.0, 25.0)  # what the plant enforces
    assert held_accel(robot, PlantModel(max_accel=1.0)) == (1.0, np.inf)
    assert held_accel(robot, jackal, True) == (2.0, 4.0)  # true: the tighter, the robot's
    assert held_accel(robot, None, True) == (2.0, 4.0)  # the robot's own, ideal loop too
    assert held_accel(robot, PlantModel(max_accel=1.0), False) is None


@pytest.mark.parametrize("world_id", [2, 106])
def test_the_rate_limited_mppi_reaches_where_the_limit_blind_one_collides(world_id):
    blind, held = _run(world_id, False), _run(world_id, "auto")
    assert blind.status == "collided"
    assert held.status == "reached"
    assert held.metrics()["min_clearance"] > 0.05  # beyond the radius, by 5 cm at least
    # every rollout scored in the held run (the nominal and the drawn samples shown) changes
    # its speed and turn rate by at most a·model_dt a step; the blind one's by far more
    for ep, holds in ((held, True), (blind, False)):
        step = np.zeros(2)
        first = np.zeros(2)
        for k, info in enumerate(ep.info):
            vw = _speeds(info.predicted)  # its first input is the command sent
            before = ep.vw[k - 1] if k else np.zeros(2)  # the velocity it was sent from
            first = np.maximum(first, np.abs(vw[0] - before))
            for traj in np.concatenate([info.predicted[None], info.samples]):
                step = np.maximum(step, np.abs(np.diff(_speeds(traj), axis=0)).max(axis=0))
        if holds:
            assert np.all(step <= np.array([A, ALPHA]) * H + 1e-6)
            assert np.all(first <= np.array([A, ALPHA]) * DT + 1e-6)
        else:
            assert np.all(step > 5 * np.array([A, ALPHA]) * H)
            assert np.all(first > 2 * np.array([A, ALPHA]) * DT)
    # so the plant applied every command of the held run as it was sent, not the blind run's
    for ep, holds in ((held, True), (blind, False)):
        sent = np.array([_speeds(info.predicted)[0] for info in ep.info])
        gap = np.abs(sent - ep.vw).max()
        assert gap < 1e-6 if holds else gap > 0.1


def test_the_ideal_loop_is_unchanged_bit_for_bit():
    sc = sidestep.load("corridor")
    base = sc.run(controller="mppi", params={"respect_accel": False}, sim={"t_max": 4.0})[0]
    for sim in ({"t_max": 4.0}, {"t_max": 4.0, "plant": make_plant("ideal")}):
        (ep,) = sc.run(controller="mppi", sim=sim)
        np.testing.assert_array_equal(ep.x, base.x)
        np.testing.assert_array_equal(ep.u, base.u)
    # and true holds the robot's own limits there too: another run
    (own,) = sc.run(controller="mppi", params={"respect_accel": True}, sim={"t_max": 4.0})
    assert not np.array_equal(own.x, base.x)
    assert np.abs(np.diff(own.u, axis=0)).max(axis=0)[0] <= A * DT + 1e-9


def test_one_sequence_is_rate_limited_as_one_among_many():
    c = sidestep.controllers.make("mppi")
    c.reset(np.array([5.0, 0.0]))
    c.rate, c.u_prev = np.array([[0.2, 0.4], [0.1, 0.2]]), np.array([0.3, 0.1])
    lo, hi = np.array([0.0, -2.0]), np.array([0.8, 2.0])
    u = np.random.default_rng(0).uniform(-0.5, 1.5, (2, 5, 56))
    many = c.rate_limit(u.copy(), lo, hi)
    for k in range(5):  # the nominal sequence's scalar path, the samples' vectorised one
        np.testing.assert_array_equal(
            c.rate_limit(u[:, k : k + 1].copy(), lo, hi)[:, 0], many[:, k]
        )
    assert np.abs(np.diff(many, axis=2)).max() <= 0.2 + 1e-12
    assert np.all(np.abs(many[:, :, 0] - c.u_prev[:, None]) <= np.array([[0.2], [0.4]]) + 1e-12)
