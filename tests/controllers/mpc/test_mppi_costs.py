"""MPPI's collision term: w_c 1{ρ < c}(1 + (c − ρ)/δ) on the grid, and on BARN the margin it
buys (the least clearance of a run, measured on the true geometry)."""

from __future__ import annotations

import numpy as np
import pytest

from sidestep.controllers.mpc.mppi_costs import CollisionCost
from sidestep.controllers.mpc.mppi_params import MPPIParams
from sidestep.data import barn_train


def test_the_collision_term_grows_by_its_weight_for_every_ramp_inside_the_margin() -> None:
    p = MPPIParams(clearance=0.09, collision_ramp=0.01)
    rho = np.array([0.5, 0.095, 0.08, 0.07, -0.01])
    cost = CollisionCost().state(np.zeros_like(rho), rho, 1000.0, p)
    assert cost == pytest.approx([0.0, 0.0, 2000.0, 3000.0, 11000.0])
    # the earlier ramp of 5 cm charges the same step a fifth of the depth
    wide = CollisionCost().state(np.zeros_like(rho), rho, 1000.0, MPPIParams(collision_ramp=0.05))
    assert wide == pytest.approx([0.0, 0.0, 1200.0, 1400.0, 3000.0])


def test_the_margin_is_kept_through_barn_181s_narrowest_gap() -> None:
    """BARN world 181 (a tuning world): its narrowest passage leaves the disc 10.5 cm a side,
    and the defaults pass it at least 5.5 cm from every cylinder (5.7 cm). With the collision
    cost's earlier 5 cm ramp the cheapest rollout cut through the margin there, the depth
    costing little beside the steps spent in it: 4.1 cm, below the 5 cm asked."""
    from sidestep.bench import parse_settings, plan
    from sidestep.bench.execute import execute

    def run(*settings: str) -> dict:
        p = plan(
            ["barn"],
            ["mppi"],
            parse_settings(list(settings), ["mppi"]),
            data=str(barn_train()),
            worlds={181},
        )
        return execute(p.tasks[0])[0]

    now = run()
    assert now["status"] == "reached", now["reason"]
    assert now["min_clearance"] >= 0.055
    before = run("mppi.collision_ramp=0.05")
    assert before["status"] == "reached"
    assert before["min_clearance"] < 0.05
