"""Outcomes that belong to the method: every controller slows to its goal and stops inside the
tolerance, and a run that ends ``stuck`` names what the robot did."""

from __future__ import annotations

import numpy as np
import pytest

import sidestep
from sidestep.controllers import names
from sidestep.controllers.arrival import arrival_speed, arrive
from sidestep.controllers.base import Observation
from sidestep.sim.loop import Agent, SimConfig, Simulator
from sidestep.sim.outcomes import stuck_reason
from sidestep.world.obstacles import World

OPEN_GOAL = np.array([3.0, 1.0])


def _open_run(name: str):
    world = World()
    sensors = {
        "scan": sidestep.RangeFinder(n_beams=72, max_range=2.0),
        "proximity": sidestep.ProximitySensor(),
    }
    agent = Agent(
        controller=sidestep.make(name),
        start=np.array([0.0, 0.0, 0.0]),
        goal=OPEN_GOAL,
        radius=0.2,
        sensors=sensors,
        prior_map=world,
    )
    sim = Simulator(world, [agent], SimConfig(dt=0.1, t_max=40.0, record_scans=False), seed=0)
    (ep,) = sim.run()
    return ep, agent, world


@pytest.mark.parametrize("name", names())
def test_every_controller_slows_to_its_goal_and_stops_inside_the_tolerance(name: str) -> None:
    if name.startswith("mpc"):
        pytest.importorskip("casadi")
    ep, agent, world = _open_run(name)
    assert ep.status == "reached", ep.reason
    v_max = agent.dynamics.max_speed
    assert abs(ep.vw[-1, 0]) <= 0.15 * v_max  # arrives slowly, not at its cruising speed
    # driven on past the goal it stays inside the tolerance and comes to rest there
    ctrl, dyn, x = agent.controller, agent.dynamics, ep.x[-1].copy()
    vw = ep.vw[-1].copy()
    rng = np.random.default_rng(0)
    for k in range(30):
        scan = agent.sensors["scan"].measure(world, x, 0.0, rng)
        prox = agent.sensors["proximity"].measure(world, x)
        obs = Observation(
            t=ep.t[-1] + 0.1 * k,
            pose=x.copy(),
            velocity=vw,
            goal=agent.goal,
            dt=0.1,
            scan=scan,
            proximity=prox,
            map=world,
            goal_tolerance=agent.goal_tolerance,
        )
        u = dyn.clip(np.asarray(ctrl.compute(obs), dtype=float))
        vw = np.array(dyn.to_unicycle(x, u))
        x = dyn.step(x, u, 0.1)
        assert np.hypot(*(x[:2] - agent.goal)) <= agent.goal_tolerance + 1e-9
    assert abs(vw[0]) < 0.02


def test_the_arrival_law_takes_a_fast_unicycle_onto_the_arc_through_the_goal() -> None:
    dyn = sidestep.Unicycle()
    pose = np.array([0.0, 0.0, 0.0])
    goal = np.array([0.3, 0.1])
    v, w = arrive(dyn, pose, goal, 0.1, np.array([1.0, -2.0]))
    d = np.hypot(*goal)
    assert v == pytest.approx(arrival_speed(d, 0.1, dyn.max_accel))
    assert w == pytest.approx(2 * v * np.sin(np.arctan2(0.1, 0.3)) / d)
    # a slow command is the controller's own; the goal behind: turn toward it on the spot
    assert np.array_equal(arrive(dyn, pose, goal, 0.1, np.array([0.05, -2.0])), [0.05, -2.0])
    assert np.allclose(
        arrive(dyn, pose, np.array([-0.3, 0.1]), 0.1, np.array([1.0, 0.0])), [0.0, 2.0]
    )
    # inside half the tolerance it stops
    assert np.allclose(arrive(dyn, pose, np.array([0.04, 0.0]), 0.1, np.array([1.0, 1.0])), 0.0)


def test_dwa_arrives_past_a_disc_beside_the_line_without_circling(tmp_path) -> None:
    """The issue's case: a disc at (4, 0.1), radius 0.8, between (0, 0) and (8, 0)."""
    f = tmp_path / "disc.yaml"
    f.write_text("""name: disc
world: {margin: 0.05, obstacles: [{circle: {center: [4.0, 0.1], radius: 0.8}}]}
agents:
  - {start: [0.0, 0.0, 0.0], goal: [8.0, 0.0], radius: 0.2, sensors: {scan: {n_beams: 72, max_range: 3.0}}}
sim: {dt: 0.1, t_max: 60}
""")
    (ep,) = sidestep.load(f).run("dwa", sim={"record_scans": False})
    assert ep.status == "reached", ep.reason
    assert ep.vw[-1, 0] <= 0.15


# ------------------------------------------------------------------------------ stuck reasons
def test_a_stuck_reason_tells_circling_the_goal_from_a_loop_a_rest_and_an_oscillation() -> None:
    goal = np.array([1.0, 0.0])
    a = np.linspace(0, 4 * np.pi, 200)
    orbit = goal + 0.12 * np.c_[np.cos(a), np.sin(a)]
    assert stuck_reason(orbit, goal).startswith("circling the goal")
    loop = np.array([-3.0, 0.0]) + 0.8 * np.c_[np.cos(a), np.sin(a)]
    assert stuck_reason(loop, goal).startswith("repeating a loop")
    rest = np.array([-1.0, 0.0]) + 0.01 * np.c_[np.cos(7 * a), np.sin(5 * a)]
    assert "a local minimum" in stuck_reason(rest, goal)
    back_and_forth = np.c_[-1.0 + 0.6 * np.sin(3 * a), np.zeros_like(a)]
    assert stuck_reason(back_and_forth, goal).startswith("oscillating")


def test_the_potential_field_trap_is_named_a_local_minimum() -> None:
    (ep,) = sidestep.load("pf_trap_wall").run("potential_field", sim={"record_scans": False})
    assert ep.status == "stuck" and "a local minimum" in ep.reason
