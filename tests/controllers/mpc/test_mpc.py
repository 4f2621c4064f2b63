"""The potential-field MPC: the paper's claims (N = 1 is the potential field and stalls; N = 6
escapes both trap configurations), the solver fallbacks, and the horizon study."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")

import sidestep
from sidestep.controllers import make
from sidestep.controllers.base import Observation
from sidestep.core.errors import ParameterError
from sidestep.robot.dynamics import RobotModel, SingleIntegrator, Unicycle
from sidestep.sensors.range import Proximity, ProximitySensor
from sidestep.world.geometry import clearance

ROOT = Path(__file__).resolve().parents[3]


def _obs(world, pose, goal, velocity=(0.0, 0.0)) -> Observation:
    pose = np.asarray(pose, dtype=float)
    return Observation(
        t=0.0,
        pose=pose,
        velocity=np.asarray(velocity, dtype=float),
        goal=np.asarray(goal, dtype=float),
        dt=0.05,
        proximity=ProximitySensor().measure(world, pose),
        map=world,
    )


@pytest.mark.parametrize("scenario", ["pf_trap_wall", "pf_trap_symmetric"])
@pytest.mark.parametrize("obstacles", ["proximity", "map"])
def test_horizon_one_is_the_potential_field(scenario: str, obstacles: str) -> None:
    """N = 1, small step, single integrator: the first move points along −∇U of potential_field."""
    sc = sidestep.load(scenario)
    world, goal = sc.world(0), sc.agents[0].goal
    robot = RobotModel(SingleIntegrator(max_speed=1.0), radius=0.15)
    k_att, k_rep, rho_0 = 1.0, 0.5, 1.0
    pf = make("potential_field", k_att=k_att, k_rep=k_rep, rho_0=rho_0)
    mpc = make(
        "mpc",
        horizon=1,
        step=1e-3,
        goal_weight=k_att / 2,
        beta=1.0,
        k_rep=k_rep,
        rho_0=rho_0,
        input_weight=[1e-9, 1e-9],
        rate_weight=[0.0, 0.0],
        restarts=False,
        obstacles=obstacles,
    )
    rng = np.random.default_rng(1)
    x0, y0, x1, y1 = world.extent()
    cosines = []
    true_geom = world.geometry(0.0, inflated=True)
    while len(cosines) < 100:
        q = rng.uniform([x0, y0], [x1, y1])
        if float(clearance(q, true_geom)[0]) < 0.15 + 0.05 or np.hypot(*(q - goal)) < 0.2:
            continue
        pose = np.array([q[0], q[1], rng.uniform(-np.pi, np.pi)])
        obs = _obs(world, pose, goal)
        for c in (pf, mpc):
            c.reset(goal, robot)
        pf.compute(obs)
        mpc.compute(obs)
        move = mpc.info.predicted[1, :2] - pose[:2]
        force = pf.info.force
        assert mpc.info.success, mpc.info.status
        cosines.append(float(move @ force / (np.linalg.norm(move) * np.linalg.norm(force))))
    assert min(cosines) >= 0.99


@pytest.mark.parametrize("scenario", ["pf_trap_wall", "pf_trap_symmetric"])
def test_paper_table(scenario: str) -> None:
    """potential_field and mpc N = 1 stall in both configurations; mpc N = 6 reaches the goal,
    and without its restarts (the warm-started local solve alone) stalls too."""
    sc = sidestep.load(scenario)
    assert sc.run(controller="potential_field")[0].status == "stuck"
    assert sc.run(controller="mpc", params={"horizon": 1})[0].status == "stuck"
    ep = sc.run(controller="mpc", params={"horizon": 6})[0]
    assert ep.status == "reached", ep.reason
    m = ep.metrics()
    assert m["min_clearance"] > 0 and m["mpc_failures"] == 0 and m["mpc_restarts"] > 0
    local = sc.run(controller="mpc", params={"horizon": 6, "restarts": False})[0]
    assert local.status == "stuck", local.reason
    assert local.metrics()["mpc_restarts"] == 0


def test_info_and_plot() -> None:
    from sidestep.plot.mpc import plot_cost_terms, plot_horizons

    sc = sidestep.load("corridor")
    ep = sc.run(controller="mpc", params={"horizon": 6}, sim={"record_info": True, "t_max": 3.0})[0]
    info = ep.info[10]
    assert info.predicted.shape == (7, 3) and info.inputs.shape == (6, 2)
    assert set(info.cost) == {"goal", "repulsion", "input", "rate", "terminal", "slack"}
    assert info.success and info.fallback is None
    # the plan starts at the pose the controller saw
    assert np.allclose(info.predicted[0], ep.x[10])
    ax = plot_horizons(ep, sc.world(0), at=[0.0, 1.0, 2.0])
    assert len(ax.lines) >= 4
    plot_cost_terms(ep)


@pytest.mark.parametrize("solver", ["ipopt", "ddp"])
def test_solver_failure_falls_back_to_the_shifted_plan_then_stops(solver: str) -> None:
    sc = sidestep.load("corridor")
    world, goal = sc.world(0), sc.agents[0].goal
    robot = RobotModel(Unicycle(), radius=0.15)
    c = make("mpc", horizon=6, step=0.4, solver=solver)
    c.reset(goal, robot)
    obs = _obs(world, [-4.0, 0.0, 0.0], goal)
    c.compute(obs)
    assert c.info.success
    plan = c.info.inputs.copy()
    # one iteration to an unreachable tolerance: every solve now hits the iteration limit (a
    # warm start from the optimum alone can converge in one iteration to the default tolerance)
    c.params = dataclasses.replace(c.params, max_iter=1, tol=1e-14)
    u = c.compute(obs)
    assert not c.info.success and c.info.fallback == "shifted"
    assert np.allclose(u, plan[0])  # 0.05 s into a 0.4 s step: still the first input
    for _ in range(60):  # the whole 2.4 s plan is used up after 48 calls of 0.05 s
        u = c.compute(obs)
    assert c.info.fallback == "stop" and np.allclose(u, 0.0)
    s = c.stats()
    assert (
        s["mpc_failures"] == 61 and s["mpc_fallback_shifted"] >= 40 and s["mpc_fallback_stop"] >= 1
    )


@pytest.mark.parametrize("solver", ["ipopt", "ddp"])
def test_nan_obstacles_never_crash(solver: str) -> None:
    c = make("mpc", horizon=4, restarts=False, solver=solver)
    c.reset(np.array([3.0, 0.0]), RobotModel(Unicycle(), radius=0.15))
    prox = Proximity(np.array([[np.nan, 0.0]]), np.array([1.0]), np.array([0]))
    obs = Observation(
        t=0.0,
        pose=np.zeros(3),
        velocity=np.zeros(2),
        goal=np.array([3.0, 0.0]),
        dt=0.05,
        proximity=prox,
    )
    u = c.compute(obs)
    assert np.all(np.isfinite(u)) and np.allclose(u, 0.0)
    assert c.info.fallback == "stop" and c.stats()["mpc_failures"] == 1


def test_other_obstacle_sources_and_constrained_formulation() -> None:
    """The known map, discs at range returns, and clearance as constraints all drive the robot."""
    runs = [
        ("corridor", "mpc", {"obstacles": "map"}),
        ("corridor", "mpc", {"obstacles": "scan"}),
        ("pf_trap_wall", "mpc_constrained", {}),
    ]
    for scenario, name, params in runs:
        known = "world" if params.get("obstacles") == "map" else None
        ep = sidestep.load(scenario).run(controller=name, params=params, prior_map=known)[0]
        assert ep.status == "reached", (scenario, name, params, ep.reason)
        assert ep.metrics()["min_clearance"] > 0


def test_the_constrained_solves_without_mumps_scaling_give_the_scaled_plans() -> None:
    """The clearance-constrained problem is solved with MUMPS's permuting and scaling off (a
    third of each solve): from the same warm starts, the plans, costs and iteration counts are
    those of IPOPT's automatic scaling, to the solver's tolerance."""
    from sidestep.controllers.mpc import ipopt

    sc = sidestep.load("pf_trap_wall")
    world, goal = sc.world(0), sc.agents[0].goal
    c = make("mpc_constrained")
    c.reset(goal, RobotModel(Unicycle(), radius=0.2))
    calls = []
    solve = c._solve

    def both(ocp, x_hat, u_guess, par, lo, hi, lam0):
        r = solve(ocp, x_hat, u_guess, par, lo, hi, lam0)
        scaled = ipopt.get(
            dataclasses.replace(
                ocp.shape, options=(("mumps_permuting_scaling", 7), ("mumps_scaling", 77))
            )
        )
        calls.append((r, solve(scaled, x_hat, u_guess, par, lo, hi, lam0)))
        return r

    c._solve = both
    pose = np.array([*sc.agents[0].start[:2], 0.0])
    for _ in range(15):
        c.compute(_obs(world, pose, goal, (0.5, 0.0)))
        pose = pose + [0.1, 0.0, 0.0]
    assert "mumps_permuting_scaling" in dict(ipopt._options(c._ocp().shape, [], [])[1]["ipopt"])
    assert len(calls) >= 15
    for r, ref in calls:
        assert r.ok and ref.ok
        assert abs(r.iterations - ref.iterations) <= 2
        assert r.cost == pytest.approx(ref.cost, rel=1e-5, abs=1e-6)
        assert np.allclose(r.w, ref.w, atol=1e-4)


def test_parameters_are_validated() -> None:
    with pytest.raises(ParameterError, match="horizn"):
        make("mpc", horizn=3)
    with pytest.raises(ParameterError, match="horizon"):
        make("mpc", horizon=0)
    with pytest.raises(ParameterError, match="safety_distance"):
        make("mpc", safety_distance=0.2)  # only mpc_constrained has it


def test_import_stays_light() -> None:
    code = "import sys, sidestep; sidestep.controllers.names(); print('casadi' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT / "src")},
        check=True,
    )
    assert out.stdout.strip() == "False"


def test_horizon_study_example(tmp_path: Path) -> None:
    sys.path.insert(0, str(ROOT / "examples"))
    import importlib

    study = importlib.import_module("08_mpc_horizon_study")
    rows = study.main(
        [
            "--horizons",
            "1",
            "6",
            "--seeds",
            "1",
            "--scenarios",
            "pf_trap_symmetric",
            "--terminal-weights",
            "0",
            "--out",
            str(tmp_path),
        ]
    )
    assert [r["success"] for r in rows] == [0.0, 1.0]
    assert study.smallest_n(rows) == {("pf_trap_symmetric", 0.0): 6}
    assert (tmp_path / "table.md").read_text().count("pf_trap_symmetric") == 3
    assert (tmp_path / "study.png").stat().st_size > 0
