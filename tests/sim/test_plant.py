"""The plant of a run (sidestep.sim.plant, sidestep.sim.real): latency, the actuators'
response and limits, the pose estimate the controller sees, the scanner's own clock, compute
charged to the command, and the ideal loop kept bit for bit."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import sidestep
from sidestep.controllers.base import Controller, Observation
from sidestep.sensors.range import RangeFinder
from sidestep.sim.loop import Agent, SimConfig, Simulator
from sidestep.sim.plant import PlantConfig, make_plant
from sidestep.world.geometry import rectangle
from sidestep.world.obstacles import World


class StepCommand(Controller):
    """v = 0 before ``t_step`` s, then ``speed``; ω = 0. Keeps what it was shown."""

    name = "step_command_test"

    def __init__(self, t_step: float = 0.0, speed: float = 0.5, sleep: float = 0.0) -> None:
        super().__init__()
        self.t_step, self.speed, self.sleep = t_step, speed, sleep
        self.seen: list[Observation] = []

    def reset(self, goal, robot=None):
        super().reset(goal, robot)
        self.seen = []

    def compute(self, obs: Observation) -> np.ndarray:
        self.seen.append(obs)
        if self.sleep:
            time.sleep(self.sleep)
        return np.array([self.speed if obs.t >= self.t_step - 1e-9 else 0.0, 0.0])


class Scanning(StepCommand):
    name = "scanning_test"
    needs = frozenset({"scan"})


def run(ctrl, plant=None, dt=0.1, t_max=2.0, world=None, sensors=None, start=(0.0, 0.0, 0.0)):
    a = Agent(ctrl, start=list(start), goal=[50.0, 0.0], sensors=sensors or {})
    cfg = SimConfig(dt=dt, t_max=t_max, plant=plant or PlantConfig())
    sim = Simulator(world or World(), [a], cfg, seed=3)
    (ep,) = sim.run()
    return ep


def first_move(ep) -> int:
    """The index of the first step in which the robot moved."""
    return int(np.flatnonzero(np.diff(ep.x[:, 0]) > 0)[0])


@pytest.mark.parametrize("k", [1, 3])
def test_latency_delays_the_response_by_exactly_the_latency(k):
    ideal = run(StepCommand(t_step=0.5))
    late = run(StepCommand(t_step=0.5), PlantConfig(latency=k * 0.1))
    assert first_move(ideal) == 5
    assert first_move(late) == 5 + k
    n = len(ideal.x) - k
    np.testing.assert_allclose(late.x[k : k + n, 0], ideal.x[:n, 0], atol=1e-12)


def test_the_first_order_lag_follows_one_minus_exp():
    tau = 0.3
    ep = run(StepCommand(speed=1.0), PlantConfig(time_constant=tau), t_max=1.5)
    t = (np.arange(len(ep.vw)) + 1) * 0.1  # each record is the velocity at its step's end
    np.testing.assert_allclose(ep.vw[:, 0], 1.0 - np.exp(-t / tau), atol=1e-9)
    # the position is the integral of the response: ∫ (1 − e^(−s/τ)) ds, to the substep's error
    x_exact = t - tau * (1.0 - np.exp(-t / tau))
    np.testing.assert_allclose(ep.x[1:, 0], x_exact, atol=2e-3)


def test_the_plant_clips_an_over_limit_command_to_the_acceleration_limit():
    a_max = 0.8
    ep = run(StepCommand(speed=1.0), PlantConfig(max_accel=a_max), t_max=2.0)
    dv = np.diff(np.concatenate([[0.0], ep.vw[:, 0]]))
    assert dv.max() <= a_max * 0.1 + 1e-9
    np.testing.assert_allclose(ep.vw[:5, 0], a_max * 0.1 * np.arange(1, 6), atol=1e-9)
    assert ep.vw[-1, 0] == pytest.approx(1.0)  # the command is reached, at the limited rate


def test_the_controller_sees_the_late_estimate_while_the_checks_use_the_truth():
    ctrl = StepCommand(speed=0.5)
    plant = PlantConfig(pose_delay=0.2)
    ep = run(ctrl, plant, t_max=1.0)
    seen = np.array([o.pose for o in ctrl.seen])
    np.testing.assert_allclose(seen[2:], ep.x[: len(seen) - 2], atol=1e-12)  # two steps old
    np.testing.assert_allclose(seen[:2], [ep.x[0], ep.x[0]])
    # a wall ahead: the estimate lags behind, the collision is judged where the robot truly is
    wall = World.from_shapes([rectangle((1.5, 0.0), (0.2, 2.0))])
    ideal = run(StepCommand(speed=0.5), world=wall, t_max=10.0)
    late = run(StepCommand(speed=0.5), PlantConfig(pose_delay=0.5), world=wall, t_max=10.0)
    assert ideal.status == late.status == "collided"
    assert len(late.t) == len(ideal.t)
    np.testing.assert_allclose(late.x, ideal.x)


def test_the_noisy_estimate_scatters_round_the_truth_by_its_sigma():
    ctrl = StepCommand(speed=0.5)
    ep = run(ctrl, PlantConfig(pose_noise_xy=0.02, pose_noise_theta=0.01), t_max=20.0)
    seen = np.array([o.pose for o in ctrl.seen])
    err = seen[1:] - ep.x[1 : len(seen)]
    assert np.std(err[:, :2]) == pytest.approx(0.02, rel=0.15)
    assert np.std(err[:, 2]) == pytest.approx(0.01, rel=0.15)
    assert np.abs(ep.x[:, 1]).max() == 0.0  # the truth drives straight: ω = 0


def test_a_10_hz_lidar_hands_a_20_hz_controller_the_last_sweep_with_its_stamp():
    ctrl = Scanning(speed=0.5)
    wall = World.from_shapes([rectangle((3.0, 0.0), (0.2, 4.0))])
    ep = run(
        ctrl,
        dt=0.05,
        t_max=1.0,
        world=wall,
        sensors={"scan": RangeFinder(rate=10.0, n_beams=8, max_range=10.0)},
    )
    assert ep.status == "timeout"
    for o in ctrl.seen:
        assert o.scan.stamp == pytest.approx(math.floor(o.t * 10 + 1e-9) / 10)
    # the ranges are those of the pose at the stamp: the same scan twice, then the next sweep
    ahead = [o.scan.ranges[4] for o in ctrl.seen]
    assert ahead[0] == ahead[1] and ahead[2] == ahead[3] and ahead[1] > ahead[2] > ahead[4]
    i = 4  # t = 0.2: swept from the pose at 0.2
    assert ahead[i] == pytest.approx(2.9 - ep.x[i, 0])


def test_a_sweep_while_turning_differs_from_an_instantaneous_scan():
    class Turning(Scanning):
        def compute(self, obs):
            super().compute(obs)
            return np.array([0.0, 2.0])

    wall = World.from_shapes([rectangle((2.0, 0.0), (0.2, 8.0))])
    scans = {}
    for sweep in (False, True):
        c = Turning()
        run(
            c,
            dt=0.1,
            t_max=1.0,
            world=wall,
            sensors={"scan": RangeFinder(rate=10.0, sweep=sweep, max_range=10.0)},
        )
        scans[sweep] = np.array([o.scan.ranges for o in c.seen[3:]])
    assert not np.allclose(scans[False], scans[True])


def test_charged_compute_delays_a_slow_controllers_command_by_its_ticks():
    sleep = 0.15
    ctrl = StepCommand(speed=0.5, sleep=sleep)
    ep = run(ctrl, PlantConfig(charge_compute=True), t_max=1.5)
    ticks = math.ceil(ep.compute_time[0] / 0.1)
    assert ticks >= 2  # it slept 0.15 s: at least two steps of 0.1 s
    assert first_move(ep) == ticks
    # and it is busy meanwhile: the next computation starts when the command applies
    assert ctrl.seen[1].t == pytest.approx(ticks * 0.1)
    free = run(StepCommand(speed=0.5, sleep=sleep), t_max=1.5)
    assert first_move(free) == 0


def test_the_ideal_preset_is_the_loop_of_today_bit_for_bit():
    sc = sidestep.load("corridor")
    base = sc.simulator(controller="dwa", sim={"t_max": 6.0}).run()[0]
    ideal = sc.simulator(controller="dwa", sim={"t_max": 6.0, "plant": make_plant("ideal")})
    assert not ideal.real
    (ep,) = ideal.run()
    np.testing.assert_array_equal(ep.x, base.x)
    # the plant's own step with the ideal figures moves the robot the same, bit for bit
    forced = sc.simulator(controller="dwa", sim={"t_max": 6.0})
    forced.real = True
    forced.reset()
    (ep2,) = forced.run()
    np.testing.assert_array_equal(ep2.x, base.x)
    np.testing.assert_array_equal(ep2.u, base.u)


def test_the_jackal_preset_drives_a_scenario_with_every_effect_on():
    plant = make_plant("jackal")
    assert plant.charge_compute and plant.scan_rate == 40.0 and plant.scan_sweep
    sim = sidestep.load("corridor").simulator(controller="dwa", sim={"plant": plant})
    assert sim.agents[0].sensors["scan"].rate == 40.0  # the preset's lidar clock
    (ep,) = sim.run()
    assert ep.status == "reached" and ep.extra["plant"] == "jackal"


def test_the_plant_declares_its_pose_noise():
    late = make_plant("jackal_late").model()
    assert late is not None and late.noisy
    assert (late.pose_noise_xy, late.pose_noise_theta) == (0.02, 0.0175)
    for keys in ({"pose_noise_xy": 0.01}, {"pose_noise_theta": 0.01}):
        m = make_plant("ideal", {"latency": 0.1, **keys}).model()
        assert m is not None and m.noisy, keys
    exact = make_plant("ideal", {"latency": 0.1, "time_constant": 0.05, "scan_noise": 0.01}).model()
    assert exact is not None and not exact.noisy
    assert make_plant("ideal").model() is None


def test_jitter_must_stay_below_dt():
    with pytest.raises(ValueError, match="jitter"):
        SimConfig(dt=0.05, plant=PlantConfig(jitter=0.05))
