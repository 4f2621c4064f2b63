"""The model-predictive family does not collide: MPPI in the potential field's symmetric trap
and in the U, the MPC in U traps deeper than ``u_trap`` (``tests/data/u_trap_deep.yaml``, kept
out of the built-in list) and on BARN worlds where it used to collide; a plan that enters an
obstacle within the braking distance brakes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sidestep
from sidestep.controllers import make
from sidestep.controllers.base import Observation
from sidestep.data import barn_train
from sidestep.robot.dynamics import RobotModel, Unicycle
from sidestep.sensors.range import RangeFinder

ROOT = Path(__file__).resolve().parents[3]
DEEP = ROOT / "tests" / "data" / "u_trap_deep.yaml"
BARN = barn_train()


def _clear(ep: sidestep.Episode) -> None:
    assert ep.status != "collided", ep.reason
    assert ep.metrics()["min_clearance"] > 0


@pytest.mark.parametrize("scenario", ["pf_trap_symmetric", "u_trap"])
def test_mppi_defaults_do_not_collide(scenario: str) -> None:
    """With its defaults MPPI reached into the obstacles here: every sample around a nominal
    sequence at full speed entered them, so their average did too; now it brakes and the next
    samples start from standstill."""
    ep = sidestep.load(scenario).run(controller="mppi")[0]
    _clear(ep)
    assert ep.status == "reached", ep.reason


def test_mppi_brakes_when_every_sample_collides() -> None:
    world = sidestep.load("corridor").world(0)
    ctrl = make("mppi", samples=200, time_steps=20, ancillary=False)  # Gaussian samples only
    ctrl.reset(np.array([10.0, 0.0]), RobotModel(Unicycle(), radius=0.15))
    pose = np.array([0.0, 0.3, np.pi / 2])  # facing the corridor's wall, about 0.3 m away
    obs = Observation(
        t=0.0,
        pose=pose,
        velocity=np.array([1.0, 0.0]),
        goal=np.array([10.0, 0.0]),
        dt=0.05,
        scan=RangeFinder(max_range=3.0).measure(world, pose),
    )
    ctrl.u_nom[:] = [1.0, 0.0]  # heading into the wall at full speed
    ctrl.params = type(ctrl.params)(**{**ctrl.params.__dict__, "std": (1e-3, 1e-3)})
    v, _ = ctrl.compute(obs)
    assert ctrl.info.braked and v == 0.0 and ctrl.stats()["mppi_brakes"] == 1


@pytest.mark.parametrize("name", ["mpc", "mpc_constrained"])
@pytest.mark.parametrize("scenario", ["u_trap", str(DEEP)])
def test_mpc_in_deep_u_traps_does_not_collide(name: str, scenario: str) -> None:
    """A proximity sensor sees one point of the U at a time; the MPC now remembers the points it
    saw and brakes before a plan enters one."""
    pytest.importorskip("casadi")
    _clear(sidestep.load(scenario).run(controller=name)[0])


@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_a_plan_into_an_obstacle_within_the_braking_distance_brakes(backend: str) -> None:
    from functools import partial

    from sidestep.controllers.mpc import plans

    enters_within = partial(plans.enters_within, backend=backend)
    us = np.tile([1.0, 0.0], (6, 1))
    q, r = np.array([[0.5, 0.0]]), np.array([0.0])
    assert enters_within(np.zeros(3), us, 0.4, False, q, r, 0.15, 0.5)
    assert not enters_within(np.zeros(3), us, 0.4, False, q, r, 0.15, 0.3)  # beyond d_b
    assert not enters_within(np.zeros(3), us, 0.4, False, q + [0.0, 0.2], r, 0.15, 1.0)


@pytest.mark.parametrize("horizon", [6])
def test_the_paper_table_still_holds(horizon: int) -> None:
    """Mitjans 2014's result with the new obstacle memory and brake: N = 6 escapes both traps."""
    pytest.importorskip("casadi")
    for scenario in ("pf_trap_wall", "pf_trap_symmetric"):
        ep = sidestep.load(scenario).run(controller="mpc", params={"horizon": horizon})[0]
        assert ep.status == "reached", (scenario, ep.reason)


# BARN worlds where the MPC collided before (lidar returns as obstacles: obstacles=scan); in
# 242 `mpc` grazed a cylinder at 2 m/s that its braking test missed: the obstacle memory keeps one
# return per 5 cm cell, and the test now reads the current scan's every return beside it
BARN_WORLDS = [1, 91, 242]


@pytest.mark.parametrize("name", ["mpc", "mpc_constrained"])
def test_mpc_on_barn_worlds_where_it_collided(name: str) -> None:
    pytest.importorskip("casadi")
    from sidestep.bench import parse_settings, plan
    from sidestep.bench.execute import execute

    sets = [f"{name}.obstacles=scan"] + ([f"{name}.solver=ddp"] if name == "mpc" else [])
    p = plan(
        ["barn"], [name], parse_settings(sets, [name]), data=str(BARN), worlds=set(BARN_WORLDS)
    )
    recs = [execute(t)[0] for t in p.tasks]
    assert all(r["status"] != "collided" for r in recs), [
        (r["scenario"], r["reason"]) for r in recs
    ]
