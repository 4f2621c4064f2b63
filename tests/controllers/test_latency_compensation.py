"""Latency compensation (sidestep.controllers.latency): the pose a command will act on,
predicted from the controller's own commands, is the pose the plant brings the robot to; the
ideal loop predicts nothing."""

from __future__ import annotations

import numpy as np
import pytest

import sidestep
from sidestep.controllers import make
from sidestep.controllers.base import Controller, Observation
from sidestep.controllers.latency import Compensation, reframe
from sidestep.controllers.observation import PlantModel, observe
from sidestep.controllers.window.dwa import DynamicWindow
from sidestep.robot.dynamics import Unicycle
from sidestep.sensors.range import RangeFinder, Scan
from sidestep.sim.loop import Agent, SimConfig, Simulator
from sidestep.sim.plant import PlantConfig, make_plant
from sidestep.world.geometry import rectangle
from sidestep.world.obstacles import World


class Scripted(Controller):
    """Drives a fixed script of (v, ω) by time and predicts, at every step, the pose its
    command will find (kept with the time it applies)."""

    name = "scripted_latency_test"
    arrival = False

    def __init__(self, script) -> None:
        super().__init__()
        self.script = script
        self.predicted: list[tuple[float, np.ndarray, np.ndarray]] = []

    def reset(self, goal, robot=None):
        super().reset(goal, robot)
        self.compensation = Compensation("auto")
        self.predicted = []
        self.scans: list[tuple[float, np.ndarray]] = []

    def compute(self, obs: Observation) -> np.ndarray:
        ahead = self.compensation.predict(obs, self.dynamics)
        if obs.scan is not None:
            self.scans.append((obs.t, ahead.scan.points(ahead.pose)))
        self.predicted.append((obs.t + self.compensation.delay, ahead.pose, ahead.velocity))
        v, w = next(u for t_end, u in self.script if obs.t < t_end - 1e-9)
        u = self.drive(obs, v, w)
        self.compensation.record(obs, u)
        return u


SCRIPT = [(0.6, (1.0, 0.0)), (1.5, (1.6, 0.9)), (2.2, (0.4, -1.5)), (9.0, (1.2, 0.3))]


def exact_jackal(**keys):
    """The jackal_late plant without its random parts (pose noise, jitter)."""
    quiet = {"pose_noise_xy": 0.0, "pose_noise_theta": 0.0, "jitter": 0.0}
    return make_plant("jackal_late", {**quiet, **keys})


def run(ctrl, plant, t_max=3.0):
    fast = Unicycle(max_speed=2.0, max_omega=2.0)
    a = Agent(ctrl, start=[0.0, 0.0, 0.3], goal=[50.0, 0.0], dynamics=fast)
    sim = Simulator(World(), [a], SimConfig(dt=0.1, t_max=t_max, plant=plant), seed=1)
    (ep,) = sim.run()
    return ep


@pytest.mark.parametrize(
    "keys",
    [
        {},  # jackal_late: 0.1 s latency, a 25 ms old pose, τ = 50 ms, the Jackal's limits
        {"latency": 0.2, "pose_delay": 0.0},
        {"latency": 0.1, "max_accel": 1.5, "max_angular_accel": 3.0, "time_constant": 0.0},
        {"latency": 0.0, "charge_compute": True},  # the command one period late
    ],
)
def test_the_predicted_pose_is_the_pose_the_plant_reaches(keys):
    ctrl = Scripted(SCRIPT)
    ep = run(ctrl, exact_jackal(**keys))
    times = {round(float(t), 6): i for i, t in enumerate(ep.t)}
    checked = 0
    for t_apply, pose, vel in ctrl.predicted:
        i = times.get(round(t_apply, 6))
        if i is None or i >= len(ep.x):
            continue
        np.testing.assert_allclose(pose, ep.x[i], atol=1e-9)
        np.testing.assert_allclose(vel, ep.vw[i - 1], atol=1e-9)
        checked += 1
    assert checked >= 20  # straight, the arcs and the turns of the script
    # the prediction is not the observed pose: the robot moves ~0.1–0.3 m over the delay
    gaps = [
        np.hypot(*(p[:2] - ep.x[i][:2])) for (t, p, _), i in zip(ctrl.predicted, times.values())
    ]
    assert max(gaps) > 0.1


class ScriptedScanning(Scripted):
    name = "scripted_scanning_latency_test"
    needs = frozenset({"scan"})


def test_the_scan_seen_from_the_predicted_pose_keeps_its_returns_where_they_are():
    """The scan is taken at t (a 40 Hz lidar, no sweep) while the pose estimate is of an
    earlier step: the returns, re-expressed from the pose predicted at t + L, lie where the
    true pose at t puts them."""
    world = World.from_shapes(
        [rectangle((2.5, 0.0), (0.4, 3.0)), rectangle((1.0, 1.5), (3.0, 0.3))]
    )
    ctrl = ScriptedScanning(SCRIPT)
    scan = RangeFinder(n_beams=90, max_range=4.0)
    a = Agent(ctrl, start=[0.0, 0.0, 0.3], goal=[50.0, 0.0], sensors={"scan": scan})
    a.dynamics = Unicycle(max_speed=2.0, max_omega=2.0)
    plant = exact_jackal(scan_sweep=False, scan_noise=0.0)
    (ep,) = Simulator(world, [a], SimConfig(dt=0.1, t_max=1.5, plant=plant), seed=1).run()
    truth = {round(float(t), 6): x for t, x in zip(ep.t, ep.x, strict=False)}
    checked = 0
    for t, pts in ctrl.scans[1:]:
        seen = ep.scans[int(round(t / 0.1))] if ep.scans is not None else None
        if seen is None or not len(pts):
            continue
        np.testing.assert_allclose(pts, seen.points(truth[round(t, 6)]), atol=1e-9)
        checked += 1
    assert checked >= 5


def test_the_ideal_loop_is_not_predicted():
    ctrl = Scripted(SCRIPT)
    ep = run(ctrl, PlantConfig(), t_max=1.0)
    assert ctrl.compensation.delay == 0.0
    assert len(ctrl.predicted) >= 9
    for (t, pose, _), t_obs, x in zip(ctrl.predicted, ep.t, ep.x, strict=False):
        assert t == pytest.approx(float(t_obs))  # the time observed, no delay added
        np.testing.assert_array_equal(pose, x)  # the pose observed, as it is


def test_compensation_off_returns_the_observation_itself():
    obs = observe(1.0, [0, 0, 0], [1.0, 0.0], [5, 0], 0.1, plant=PlantModel(latency=0.1))
    assert Compensation(False).predict(obs) is obs
    assert Compensation("auto").predict(obs) is not obs
    still = observe(1.0, [0, 0, 0], [1.0, 0.0], [5, 0], 0.1, plant=PlantModel(max_accel=2.0))
    assert Compensation("auto").predict(still) is still  # a plant without delay
    assert Compensation(True).predict(still) is not still


def test_a_reframed_scan_has_the_same_points_in_the_world():
    angles = np.linspace(-2.0, 2.0, 31)
    ranges = np.linspace(0.5, 3.0, 31)
    scan = Scan(angles, ranges, 4.0, ranges < 2.5)
    pose, to = np.array([1.0, -2.0, 0.4]), np.array([1.3, -1.8, 0.9])
    moved = reframe(scan, pose, to)
    np.testing.assert_allclose(moved.points(to), scan.points(pose), atol=1e-12)
    np.testing.assert_array_equal(moved.hit, scan.hit)


def forest_run(compensate: bool, hold: float = 0.0):
    """``dwa`` through the forest scenario at 10 Hz under jackal_late without its random
    parts: one period of command latency, a stale pose, τ = 50 ms (without the hysteresis on
    the chosen arc unless ``hold``: the prediction alone)."""
    sc = sidestep.load("forest")
    sim = {"dt": 0.1, "plant": exact_jackal()}
    (ep,) = sc.run("dwa", params={"latency_compensation": compensate, "hold": hold}, sim=sim)
    return ep


def test_dwa_with_compensation_clears_the_forest_where_the_late_window_is_stuck():
    ideal = sidestep.load("forest").run("dwa", sim={"dt": 0.1})[0]
    assert ideal.status == "reached"  # the ideal loop's
    late = forest_run(compensate=False)
    assert late.status == "stuck"  # planning from where the robot was, 0.1–0.2 s ago
    ahead = forest_run(compensate=True)
    assert ahead.status == "reached"
    held = forest_run(compensate=True, hold=DynamicWindow.Params().hold)  # the defaults
    assert held.status == "reached"


def test_the_dynamic_window_reads_the_plants_tighter_acceleration():
    ctrl = DynamicWindow()
    ctrl.reset(np.array([5.0, 0.0]))
    scan = Scan(np.linspace(-1.5, 1.5, 31), np.full(31, 4.0), 4.0, np.zeros(31, bool))
    for plant, width in ((None, 2 * 2.0 * 0.1), (PlantModel(max_accel=0.5), 2 * 0.5 * 0.1)):
        obs = observe(0.0, [0, 0, 0], [0.5, 0.0], [5, 0], 0.1, {"scan": scan}, plant=plant)
        ctrl.compute(obs)
        lo, hi = ctrl.info.dynamic_window[:2]
        assert hi - lo == pytest.approx(width)


@pytest.mark.parametrize("name", ["spacetime", "mppi"])
def test_the_search_starts_where_the_late_command_will_find_the_robot(name):
    # a robot at the origin at 1 m/s, its command 0.1 s late: the plan starts 0.1 m ahead
    # (the plant's declared latency), and from the observed pose where nothing is declared
    scan = Scan(np.linspace(-2.0, 2.0, 81), np.full(81, 8.0), 8.0, np.zeros(81, bool))
    starts = {}
    for plant in (None, PlantModel(latency=0.1)):
        ctrl = make(name)
        ctrl.reset(np.array([6.0, 0.0]))
        # the command of the step before, 1 m/s ahead, applies at t = 0 under the late plant
        before = observe(-0.1, [0, 0, 0], [1.0, 0.0], [6, 0], 0.1, {"scan": scan}, plant=plant)
        ctrl.compensation.record(before, np.array([1.0, 0.0]))
        obs = observe(0.0, [0, 0, 0], [1.0, 0.0], [6, 0], 0.1, {"scan": scan}, plant=plant)
        ctrl.compute(obs)
        starts[plant is None] = np.asarray(ctrl.info.predicted)[0, :2]
    np.testing.assert_allclose(starts[True], [0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(starts[False], [0.1, 0.0], atol=1e-9)
