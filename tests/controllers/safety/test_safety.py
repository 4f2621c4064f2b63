"""The collision monitor: its geometry, its zones, off by default, on over any controller (no
collision on the built-in scenarios nor on BARN worlds where the bare controller collides),
its interventions in the metrics and the plots, its keys in Python, scenario files and on the
command line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import sidestep
from sidestep.cli.app import main
from sidestep.controllers.safety import (
    CollisionMonitor,
    SafetyParams,
    free_arc_length,
    scan_outline,
)
from sidestep.core.errors import ParameterError
from sidestep.data import barn_train
from sidestep.robot.dynamics import RobotModel, Unicycle
from sidestep.scenarios import builtin_names, parse
from sidestep.sensors.range import RangeFinder, Scan

ROOT = Path(__file__).resolve().parents[3]
BARN = barn_train()
WALL = """
name: wall_ahead
world:
  obstacles: [{rectangle: {center: [2.0, 0.0], size: [0.2, 3.0]}}]
agents:
  - {start: [-1.0, 0.0, 0.0], goal: [4.0, 0.0], radius: 0.2,
     dynamics: {max_speed: 2.0, max_accel: 1.0}, sensors: {scan: {n_beams: 180, max_range: 5.0}}}
sim: {dt: 0.1, t_max: 20, stuck_window: 5}
"""


# ---------------------------------------------------------------------------------- geometry
def test_free_arc_length_straight_and_on_an_arc() -> None:
    # straight: a point 2 m ahead, 0.1 m aside, met by a disc of 0.2 at x − √(0.2² − 0.1²)
    s = free_arc_length(np.array([[2.0, 0.1]]), 0.2, 0.0, 10.0)
    assert s == pytest.approx(2.0 - math.sqrt(0.04 - 0.01))
    assert free_arc_length(np.array([[2.0, 0.5]]), 0.2, 0.0, 10.0) == 10.0  # passes beside it
    assert free_arc_length(np.array([[-1.0, 0.0]]), 0.2, 0.0, 10.0) == 10.0  # behind
    assert free_arc_length(np.array([[0.1, 0.0]]), 0.2, 0.0, 10.0) == 0.0  # already touching
    # an arc of radius 1 about (0, 1): the point (1, 1) a quarter turn on, met δ before it
    R, rho = 0.2, 1.0
    delta = math.acos((rho**2 + rho**2 - R**2) / (2 * rho * rho))
    s = free_arc_length(np.array([[1.0, 1.0]]), R, 1.0 / rho, 10.0)
    assert s == pytest.approx(rho * (math.pi / 2 - delta))
    # turning right the same point is never met; a point on the right arc is
    assert free_arc_length(np.array([[1.0, 1.0]]), R, -1.0, 10.0) == 10.0
    s = free_arc_length(np.array([[1.0, -1.0]]), R, -1.0, 10.0)
    assert s == pytest.approx(rho * (math.pi / 2 - delta))
    # the arc tends to the straight line as κ → 0
    assert free_arc_length(np.array([[2.0, 0.1]]), 0.2, 1e-4, 10.0) == pytest.approx(
        2.0 - math.sqrt(0.03), abs=1e-3
    )


def test_scan_outline_joins_returns_closer_than_the_gap() -> None:
    """Neighbouring returns 0.1 m apart are joined by points every 0.02 m (4 between each
    pair); the one 0.4 rad away (0.39 m) is left alone; every added point lies on a chord."""
    angles = np.array([-0.1, 0.0, 0.1, 0.5])
    scan = Scan(angles, np.ones(4), 3.0, np.ones(4, dtype=bool))
    pts = scan_outline(scan, max_gap=0.2, spacing=0.02)
    assert len(pts) == 4 + 2 * (math.ceil(2 * math.sin(0.05) / 0.02) - 1)
    assert np.all(np.hypot(*pts.T) <= 1.0 + 1e-12) and np.all(np.hypot(*pts.T) > 0.99)
    assert len(scan_outline(scan, max_gap=0.05, spacing=0.02)) == 4  # nothing joined


# ------------------------------------------------------------------------------ the wrapper
def test_off_by_default_and_the_scan_declared() -> None:
    assert not isinstance(sidestep.make("vfh"), CollisionMonitor)
    ep = sidestep.load("mitjans_bug").run(controller="potential_field")[0]
    assert ep.interventions is None and not any(k.startswith("safety") for k in ep.metrics())
    m = sidestep.make("goal", monitor=True)
    assert isinstance(m, CollisionMonitor) and m.needs == {"scan"} and m.inner.needs == set()
    assert m.name == "goal" and m.params == m.inner.params
    # an agent without a scan is refused before the run
    agent = sidestep.Agent(m, start=[0, 0, 0], goal=[1, 0])
    with pytest.raises(ParameterError, match="scan"):
        agent.check_readings()


def test_parameters_are_validated() -> None:
    with pytest.raises(ParameterError, match="time_to_colision"):
        sidestep.make("goal", monitor={"time_to_colision": 1.0})
    with pytest.raises(ParameterError, match="slow_ratio"):
        CollisionMonitor(sidestep.make("goal"), slow_ratio=0.0)
    assert CollisionMonitor(sidestep.make("goal"), {"padding": 0.05}).safety == SafetyParams(
        padding=0.05
    )


def test_stop_zone_from_the_braking_distance() -> None:
    """Straight at a wall: the command passes while the free distance exceeds the braking
    distance v·dt + v²/(2a) plus the margins, and is stopped once it does not."""
    ctrl = CollisionMonitor(
        sidestep.make("goal"),
        time_to_collision=0.0,
        slow_ratio=1.0,
        predict_moving=False,
        padding=0.0,
        stop_margin=0.05,
    )
    ctrl.reset(
        np.array([10.0, 0.0]), RobotModel(Unicycle(max_speed=2.0, max_accel=1.0), radius=0.2)
    )
    world = parse(
        {
            "agents": [{"start": [0, 0], "goal": [1, 0]}],
            "world": {"obstacles": [{"rectangle": {"center": [3.0, 0], "size": [0.2, 4]}}]},
        }
    ).world()
    d_b = 2.0 * 0.1 + 2.0**2 / 2  # 2.2 m at 2 m/s, a = 1 m/s², dt = 0.1 s
    for x, stopped in (
        (2.9 - 0.2 - d_b - 0.05 - 0.02, False),
        (2.9 - 0.2 - d_b - 0.05 + 0.02, True),
    ):
        pose = np.array([x, 0.0, 0.0])
        scan = RangeFinder(n_beams=721, max_range=6.0).measure(world, pose)
        obs = sidestep.Observation(
            t=0.0,
            pose=pose,
            velocity=np.array([2.0, 0.0]),
            goal=np.array([10.0, 0.0]),
            dt=0.1,
            scan=scan,
        )
        v = ctrl.compute(obs)[0]
        assert (v == 0.0) == stopped, (x, v, ctrl.decision)
        assert ctrl.intervention == ("stop" if stopped else "none")


def test_blind_robot_stops_short_of_a_wall() -> None:
    """goal drives straight into the wall at 2 m/s; with the monitor it stops, clear."""
    sc = parse(__import__("yaml").safe_load(WALL))
    off = sc.run(controller="goal")[0]
    assert off.status == "collided"
    on = sc.run(controller="goal", safety=True)[0]
    assert on.status == "stuck" and on.metrics()["min_clearance"] > 0.05
    m = on.metrics()
    assert m["safety_approach_count"] >= 1 and m["safety_stop_time"] > 0
    assert on.interventions is not None and len(on.interventions) == len(on.u)
    assert set(on.interventions) <= {"none", "approach", "slow", "stop", "evade"}


QUICK = ["goal", "vfh", "vfh_mitjans", "potential_field", "bug1", "bubble_band", "tangent_bug"]
SLOW = ["mppi", "mpc", "mpc_constrained", "dwa", "cvm"]


def _no_collision(name: str, scenario: str) -> None:
    sc = sidestep.load(scenario)
    known = "empty" if name == "bubble_band" else None
    eps = sc.run(controller=name, safety=True, prior_map=known)
    bad = [(e.agent, e.reason) for e in eps if e.status in ("collided", "error")]
    assert not bad, (name, scenario, bad)


@pytest.mark.parametrize("scenario", builtin_names())
@pytest.mark.parametrize("name", QUICK)
def test_no_collision_on_the_builtin_scenarios(name: str, scenario: str) -> None:
    _no_collision(name, scenario)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", builtin_names())
@pytest.mark.parametrize("name", SLOW)
def test_no_collision_on_the_builtin_scenarios_slow(name: str, scenario: str) -> None:
    pytest.importorskip("casadi")
    _no_collision(name, scenario)


# BARN worlds where the bare controller collides (sidestep bench barn, docs/bench.md)
BARN_COLLISIONS = {"vfh": [19, 55, 73], "potential_field": [49, 85]}


@pytest.mark.parametrize("name", sorted(BARN_COLLISIONS))
def test_no_collision_on_barn_worlds_where_it_collided(name: str) -> None:
    from sidestep.bench import parse_settings, plan
    from sidestep.bench.execute import execute

    worlds = set(BARN_COLLISIONS[name])
    off = plan(["barn"], [name], parse_settings([], [name]), data=str(BARN), worlds=worlds)
    on = plan(
        ["barn"], [name], parse_settings([], [name], monitor=True), data=str(BARN), worlds=worlds
    )
    assert {t.id for t in off.tasks}.isdisjoint(t.id for t in on.tasks)
    before = [execute(t)[0]["status"] for t in off.tasks]
    after = [execute(t)[0] for t in on.tasks]
    assert before == ["collided"] * len(worlds)
    assert all(r["status"] in ("reached", "stuck", "timeout") for r in after), [
        (r["scenario"], r["status"], r["reason"]) for r in after
    ]


# ------------------------------------------------------------------ scenario key, CLI, plots
def test_scenario_key_and_command_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    import yaml

    data = yaml.safe_load(WALL)
    data["safety"] = {"time_to_collision": 0.5}
    sc = parse(data, "wall.yaml")
    sim = sc.simulator(controller="goal")
    c = sim.agents[0].controller
    assert isinstance(c, CollisionMonitor) and c.safety.time_to_collision == 0.5
    assert not isinstance(
        sc.simulator(controller="goal", safety=False).agents[0].controller, CollisionMonitor
    )
    data["safety"] = {"time_to_colision": 0.5}
    with pytest.raises(sidestep.ScenarioError, match=r"safety\.time_to_colision"):
        parse(data, "wall.yaml")
    f = tmp_path / "wall.yaml"
    f.write_text(WALL)
    assert main(["run", str(f), "-c", "goal", "--safety", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "stuck" and out["safety_stop_count"] >= 1
    assert main(["run", str(f), "-c", "goal", "--set", "safety.stop_margin=0.2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "stuck"
    assert main(["run", str(f), "-c", "goal", "--set", "safety.bogus=1"]) == 2
    assert "safety.bogus" in capsys.readouterr().err


def test_plots_draw_the_interventions() -> None:
    from sidestep import plot

    sc = parse(__import__("yaml").safe_load(WALL))
    ep = sc.run(controller="goal", safety=True)[0]
    fig = plot.figure(ep, sc.world())
    labels = [
        t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()
    ]
    assert any(lab.startswith("monitor: stop") for lab in labels)
    assert any(len(ax.patches) for ax in fig.axes[1:])  # the shaded spans over the inputs
