"""One observation builder: the simulator, a ROS 2 node's conversion of its messages, a log
replay and the learning environment hand a controller the same Observation for the same
robot state, scan and goal — goal tolerance included."""

from __future__ import annotations

import importlib
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

import sidestep
from sidestep.controllers import (
    GOAL_TOLERANCE,
    Controller,
    Observation,
    observe,
    observe_batch,
)
from sidestep.logs.bagdata import BagData
from sidestep.ros2 import messages as m
from sidestep.ros2.settings import NodeSettings
from sidestep.sensors.range import Proximity, Scan, ScanBatch
from sidestep.sim import Agent

replay_module = importlib.import_module("sidestep.logs.replay")  # the package exports replay()
TOLERANCE = 0.3  # not the default: a producer that falls back to its own shows


class Recording(Controller):
    """Drives a fixed command and keeps every observation it is given."""

    name = "recording"
    arrival = False

    def __init__(self, u=(0.75, 0.5)) -> None:
        super().__init__()
        self.u = np.array(u, dtype=float)
        self.seen: list[Observation] = []

    @property
    def needs(self) -> frozenset[str]:
        return frozenset({"scan"})

    def compute(self, obs: Observation) -> np.ndarray:
        self.seen.append(obs)
        self.info = None
        return self.u.copy()


def _scenario():
    s = sidestep.load("corridor")  # its walls are within the sonar's range at the start
    return replace(s, agents=(replace(s.agents[0], goal_tolerance=TOLERANCE),))


def _simulated() -> Observation:
    """The simulator's observation at its second step (t = dt: moved, with a velocity)."""
    sim = _scenario().simulator(seed=0)
    rec = Recording()
    sim.agents[0].controller = rec
    sim.reset()
    sim.step()
    sim.step()
    return rec.seen[1]


def _ros(obs: Observation) -> Observation:
    """The controller node's observation of the messages that carry ``obs``'s fields."""
    x, y, th = obs.pose
    qx, qy, qz, qw = m.quaternion_from_yaw(th)
    odom = SimpleNamespace(
        pose=SimpleNamespace(
            pose=SimpleNamespace(
                position=SimpleNamespace(x=x, y=y, z=0.0),
                orientation=SimpleNamespace(x=qx, y=qy, z=qz, w=qw),
            )
        ),
        twist=SimpleNamespace(
            twist=SimpleNamespace(
                linear=SimpleNamespace(x=obs.velocity[0]),
                angular=SimpleNamespace(z=obs.velocity[1]),
            )
        ),
    )
    goal = SimpleNamespace(
        pose=SimpleNamespace(position=SimpleNamespace(x=obs.goal[0], y=obs.goal[1]))
    )
    s = obs.scan
    laser = SimpleNamespace(
        angle_min=s.angles[0],
        angle_max=s.angles[-1],
        angle_increment=s.angles[1] - s.angles[0],
        range_min=0.0,
        range_max=s.max_range,
        ranges=np.where(s.hit, s.ranges, np.inf),
    )
    settings = NodeSettings(goal_tolerance=TOLERANCE, control_rate=1.0 / obs.dt)
    return m.observation_from(
        obs.t,
        m.pose_from_odometry(odom),
        m.goal_from_pose(goal),
        laser,
        settings,
        frozenset({"scan"}),
    )


def _replayed(obs: Observation, monkeypatch) -> Observation:
    """Replay's observation of a bag whose scans and odometry are ``obs``'s, one ``dt`` apart."""
    rec = Recording()
    monkeypatch.setattr(replay_module, "make", lambda name, params=None: rec)
    ns = np.array([round(obs.t * 1e9), round((obs.t + obs.dt) * 1e9)], dtype=np.int64)
    data = BagData(
        path="memory",
        topics={},
        scan_ns=ns,
        scans=[obs.scan, obs.scan],
        odom_ns=ns,
        odom_pose=np.array([obs.pose, obs.pose]),
        odom_twist=np.array([obs.velocity, obs.velocity]),
        cmd_ns=np.zeros(0, dtype=np.int64),
        cmd=np.zeros((0, 2)),
        goal=obs.goal.copy(),
    )
    replay_module.replay(data, "recording", goal_tolerance=TOLERANCE)
    return rec.seen[0]


def _environment(obs: Observation) -> Observation:
    """NavigateEnv's observation after one step under the simulator's command."""
    pytest.importorskip("gymnasium")
    from sidestep.envs import NavigateEnv

    env = NavigateEnv(scenario=_scenario())
    env.reset(seed=0)
    env.step(env.robot.action(Recording().u).astype(np.float32))
    return env.observation(frozenset({"scan"}))


def _assert_same(a: Observation, b: Observation, atol: float = 0.0) -> None:
    assert (a.t, a.dt, a.goal_tolerance) == pytest.approx((b.t, b.dt, b.goal_tolerance), abs=1e-12)
    for f in ("pose", "velocity", "goal"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=atol, err_msg=f)
    assert a.proximity is None and b.proximity is None and a.map is None and b.map is None
    np.testing.assert_allclose(a.scan.angles, b.scan.angles, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.scan.ranges, b.scan.ranges)
    np.testing.assert_array_equal(a.scan.hit, b.scan.hit)
    assert a.scan.max_range == b.scan.max_range


def test_the_four_producers_build_the_same_observation(monkeypatch):
    sim = _simulated()
    assert sim.t == sim.dt > 0 and sim.goal_tolerance == TOLERANCE
    assert sim.velocity.tolist() == [0.75, 0.5] and sim.scan.hit.any()
    _assert_same(_ros(sim), sim, atol=1e-12)  # the heading went through a quaternion
    _assert_same(_replayed(sim, monkeypatch), sim)
    _assert_same(_environment(sim), sim)


def test_every_producer_defaults_to_one_goal_tolerance():
    assert NodeSettings().goal_tolerance == GOAL_TOLERANCE
    assert Agent(Recording(), [0, 0, 0], [1, 0]).goal_tolerance == GOAL_TOLERANCE
    assert observe(0.0, np.zeros(3), np.zeros(2), np.ones(2), 0.1).goal_tolerance == GOAL_TOLERANCE
    assert (
        observe_batch(0.0, np.zeros((2, 3)), np.zeros((2, 2)), np.ones((2, 2)), 0.1)
        .observation(1)
        .goal_tolerance
        == GOAL_TOLERANCE
    )


def _scan(n: int, r: float) -> Scan:
    return Scan(np.linspace(-1, 1, n), np.full(n, r), 4.0, np.ones(n, dtype=bool))


def test_observe_hands_only_what_the_controller_declares():
    near, far = _scan(5, 1.0), _scan(5, 2.0)
    prox = Proximity(points=np.zeros((1, 2)), distances=np.array([0.5]), ids=np.zeros(1, dtype=int))
    readings = {"sonar": far, "scan": near, "bumper": prox}
    pose = np.array([1.0, 2.0, 0.5])
    o = observe(1.5, pose, [0.2, 0.1], [3, 4], 0.05, readings, needs={"scan", "map"}, map="grid")
    assert o.scan is near and o.proximity is None and o.map == "grid"  # the one named scan
    assert o.pose is not pose and o.pose.tolist() == pose.tolist()  # a copy
    o = observe(1.5, pose, [0.2, 0.1], [3, 4], 0.05, readings, needs={"proximity"}, map="grid")
    assert o.scan is None and o.proximity is prox and o.map is None
    o = observe(0.0, pose, [0, 0], [0, 0], 0.1, [far, prox])  # a sequence, no needs: all given
    assert o.scan is far and o.proximity is prox


def test_a_batch_row_is_the_observation_of_that_robot():
    rng = np.random.default_rng(0)
    pose, vel, goal = rng.normal(size=(3, 3)), rng.normal(size=(3, 2)), rng.normal(size=(3, 2))
    sb = ScanBatch(np.linspace(-1, 1, 4), rng.uniform(0.5, 3, (3, 4)), 3.0, np.ones((3, 4), bool))
    tol = [0.1, 0.2, 0.3]
    batch = observe_batch(2.0, pose, vel, goal, 0.1, sb, np.array(tol))
    for i in range(3):
        row = batch.observation(i)
        one = observe(2.0, pose[i], vel[i], goal[i], 0.1, [sb.scan(i)], goal_tolerance=tol[i])
        assert (
            (row.t, row.dt, row.goal_tolerance)
            == (one.t, one.dt, one.goal_tolerance)
            == (2.0, 0.1, tol[i])
        )
        for f in ("pose", "velocity", "goal"):
            assert getattr(row, f).tolist() == getattr(one, f).tolist()
        assert row.scan.ranges.tolist() == one.scan.ranges.tolist() == sb.ranges[i].tolist()
