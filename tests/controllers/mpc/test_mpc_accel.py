"""The MPC's input-rate bounds (``respect_accel``, issue 27): under a plant that declares the
robot's acceleration limits, the NLP's plan changes its input by at most a·dt from the current
velocity and a·h from step to step (hard constraints of the NLP in the constrained formulation
and the IPOPT-solved cost formulation; ddp's box of each input around the one before it); off,
the first input jumps; the ideal loop is left as it was."""

from __future__ import annotations

import numpy as np
import pytest

import sidestep
from sidestep.sim.plant import make_plant

pytest.importorskip("casadi")

A = np.array([2.0, 4.0])  # the robot's own max_accel (m/s²), max_angular_accel (rad/s²)


def _run(controller: str, respect: object, t_max: float = 3.0, plant: bool = True):
    name, _, solver = controller.partition(":")
    params = {"respect_accel": respect} | ({"solver": solver} if solver else {})
    sim: dict = {"t_max": t_max, "record_info": True}
    if plant:
        sim["plant"] = make_plant("ideal", {"max_accel": A[0], "max_angular_accel": A[1]})
    return sidestep.load("corridor").run(controller=name, params=params, sim=sim)[0]


def _largest_changes(ep) -> tuple[np.ndarray, np.ndarray]:
    """The largest |u_0 − v| (from the velocity the plan starts from) and |u_i − u_{i−1}| of
    every step's plan."""
    first, step = np.zeros(2), np.zeros(2)
    for k, info in enumerate(ep.info):
        before = ep.vw[k - 1] if k else np.zeros(2)
        first = np.maximum(first, np.abs(info.inputs[0] - before))
        step = np.maximum(step, np.abs(np.diff(info.inputs, axis=0)).max(axis=0))
    return first, step


@pytest.mark.parametrize("controller", ["mpc_constrained", "mpc", "mpc:ddp"])
def test_the_plan_holds_the_plants_acceleration_limits(controller):
    held, blind = _run(controller, "auto"), _run(controller, False)
    dt, h = held.dt, 0.4  # the control period, the MPC's prediction step (s)
    first, step = _largest_changes(held)
    assert np.all(first <= A * dt + 1e-6)
    assert np.all(step <= A * h + 1e-6)
    assert first[0] > 0.99 * A[0] * dt  # the bound binds: it starts at the limit
    # limit-blind, the plan asks for a speed the plant reaches only several periods later
    assert _largest_changes(blind)[0][0] > 5 * A[0] * dt
    # and the robot still gets down the corridor
    assert held.x[-1, 0] > held.x[0, 0] + 1.0


@pytest.mark.parametrize("controller", ["mpc_constrained", "mpc:ddp"])
def test_the_ideal_loop_is_unchanged_bit_for_bit(controller):
    base = _run(controller, False, t_max=1.5, plant=False)
    ep = _run(controller, "auto", t_max=1.5, plant=False)
    np.testing.assert_array_equal(ep.x, base.x)
    np.testing.assert_array_equal(ep.u, base.u)
