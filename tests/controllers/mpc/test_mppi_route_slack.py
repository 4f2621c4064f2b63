"""MPPI's cost-to-go under a declared pose noise (``route_slack``, issue 27): its lethal cells
are grown by the clearance less k·σ_xy, so a gap that the grid closes at the full clearance is a
way under a plant that declares σ_xy and lethal in the ideal loop; a narrower one is lethal under
both; nothing changes where no pose noise is declared."""

from __future__ import annotations

import numpy as np
import pytest

from sidestep.bench.suites import barn_scenario
from sidestep.controllers import make
from sidestep.controllers.base import Observation
from sidestep.controllers.observation import PlantModel
from sidestep.data import barn_train
from sidestep.robot.dynamics import RobotModel, Unicycle
from sidestep.sensors.range import RangeFinder
from sidestep.sim.plant import make_plant
from sidestep.world.obstacles import Obstacle, World
from sidestep.world.shapes import rectangle

R, C = 0.27, 0.09  # the BARN robot's radius, mppi's clearance (m)
NOISY = PlantModel(pose_noise_xy=0.02)  # the Jackal's declared σ_xy, no delay; k = 2


def _wall_with_gap(width: float) -> World:
    """A wall 0.2 m thick across x = 2 m, from y = ±width/2 to ±4 m."""
    h = width / 2
    return World(
        (
            Obstacle(rectangle((2.0, (h + 4.0) / 2), (0.2, 4.0 - h))),
            Obstacle(rectangle((2.0, -(h + 4.0) / 2), (0.2, 4.0 - h))),
        )
    )


def _cost_to_go_at_start(width: float, plant: PlantModel | None) -> float:
    """D at the robot's start (0, 0) after one step before the wall, the goal at (4, 0)."""
    world = _wall_with_gap(width)
    goal = np.array([4.0, 0.0])
    c = make("mppi", samples=100, time_steps=20)
    c.reset(goal, RobotModel(Unicycle(), radius=R))
    pose = np.zeros(3)
    scan = RangeFinder(720, fov=1.5 * np.pi, max_range=6.0).measure(world, pose)
    c.compute(Observation(0.0, pose, np.zeros(2), goal, 0.1, scan, plant=plant))
    inner = getattr(c, "inner", c)
    assert inner._ctg is not None
    return float(inner._lookup(inner._ctg, inner.params.plan_resolution, pose[None, :2])[0])


def test_the_slack_is_the_declared_pose_noise_and_none_without_it():
    c = make("mppi")
    inner = getattr(c, "inner", c)
    assert inner.route_slack(None) == 0.0
    assert inner.route_slack(PlantModel(latency=0.1, pose_delay=0.025)) == 0.0
    assert inner.route_slack(NOISY) == pytest.approx(2 * 0.02)  # k = 2
    assert make("mppi", route_slack=10.0).route_slack(NOISY) == pytest.approx(C)  # at most c


def test_a_gap_narrowed_within_the_declared_noise_is_a_way_under_the_plant_only():
    # a planning cell holds the least clearance of its fine cells, so the cost-to-go closes a
    # gap up to about a planning cell (0.1 m) wider than 2·(R + C) = 0.72 m, by where the cells
    # fall: this 0.80 m gap is lethal in the ideal loop, and a way under the declared noise
    ideal = _cost_to_go_at_start(0.80, None)
    noisy = _cost_to_go_at_start(0.80, NOISY)
    # the way through the gap, 4 m: at most 1 + w_inf = 3 per metre outside the lethal cells,
    # and at least one lethal cell (50 per metre, 0.1 m) where the full clearance is asked
    assert noisy < 3.0 * 4.0
    assert ideal > noisy + (50.0 - 3.0) * 0.1
    # a gap that leaves the disc less than the clearance less k·σ_xy a side stays lethal:
    # 0.60 m, 3 cm a side against 9 − 2 · 2 = 5 cm
    narrow = _cost_to_go_at_start(0.60, NOISY)
    assert narrow > noisy + (50.0 - 3.0) * 0.1


def test_mppi_crosses_barn_250_under_the_late_jackal():
    """BARN world 250 (tuning): its way is a gap of about 0.75 m between discs, 2·(R + C) =
    0.72 m; under ``jackal_late`` the memory's returns, each scan placed at its own noisy pose
    estimate, closed it in the cost-to-go at the full clearance and MPPI wandered before it
    until the stuck rule ended the run. With the slack it is crossed with no collision."""
    path = str(barn_train())
    ids = [int(i) for i in np.load(path)["world_id"]]
    sc = barn_scenario(path, ids.index(250))
    sim = {"plant": make_plant("jackal_late")}
    (ep,) = sc.run(controller="mppi", sim=sim)
    assert ep.status == "reached", ep.status
    assert ep.metrics()["min_clearance"] > 0.0
