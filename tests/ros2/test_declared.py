"""What the controller node declares to its controller (``node.plant``, sidestep.ros2.declared):
the preset's figures without its delay, which the node measures and predicts over itself, and
its lidar's range noise on the scans; a bad name is refused naming the parameter. In the closed
loop over real DDS: a noisy lidar's slot that stops ``dwa`` told nothing is passed by ``dwa``
told ``node.plant=jackal``."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import yaml
from _ros import closed_loop, nodes
from _worlds import slot

from sidestep.controllers.observation import Observation
from sidestep.core.params import Invalid, validate
from sidestep.ros2.declared import declare, declared_plant
from sidestep.ros2.env import rclpy_location
from sidestep.ros2.settings import NodeSettings
from sidestep.sensors.range import Scan
from sidestep.sim.plant import make_plant

needs_ros = pytest.mark.skipif(
    rclpy_location() is None, reason='rclpy absent: pip install "sidestep[ros]"'
)


def test_the_node_declares_the_presets_figures_but_not_its_delay():
    model, sigma = declared_plant("jackal")
    jackal = make_plant("jackal")
    assert model is not None and not model.late  # the node predicts over its own measured delay
    assert model.pose_noise_xy == jackal.pose_noise_xy and model.noisy
    assert model.time_constant == jackal.time_constant and model.max_accel == jackal.max_accel
    assert sigma == jackal.scan_noise == 0.015
    assert declared_plant(None) == (None, 0.0) and declared_plant("ideal") == (None, 0.0)


def test_a_declared_plant_reaches_the_observation_and_its_scan():
    scan = Scan(np.zeros(3), np.ones(3), 5.0, np.ones(3, dtype=bool))
    obs = Observation(0.0, np.zeros(3), np.zeros(2), np.ones(2), 0.1, scan)
    model, sigma = declared_plant("jackal")
    seen = declare(obs, model, sigma)
    assert seen.plant is model and seen.scan is not None and seen.scan.noise_std == 0.015
    assert np.array_equal(seen.scan.ranges, scan.ranges)
    own = declare(replace(obs, scan=replace(scan, noise_std=0.03)), model, sigma)
    assert own.scan is not None and own.scan.noise_std == 0.03  # a scan's own σ is kept
    assert declare(obs, None, 0.0) is obs


def test_a_plant_that_cannot_be_read_is_refused_naming_the_parameter():
    with pytest.raises(Invalid, match="node.plant.*nonesuch"):
        validate(NodeSettings, {"plant": "nonesuch"}, "node")
    assert validate(NodeSettings, {"plant": "jackal"}, "node").plant == "jackal"


@pytest.fixture
def ros(tmp_path, monkeypatch):
    yield from nodes(tmp_path, monkeypatch)


def _slot(tmp) -> str:
    """``tests/_worlds.py``'s slot as a scenario file: 3 cm wider than the disc of radius
    0.15 m plus dwa's 2 cm clearance on either side, a 360-beam lidar with σ = 15 mm."""
    path = tmp / "slot.yaml"
    path.write_text(yaml.safe_dump(slot(0.015, goal_tolerance=0.25)))
    return str(path)


@needs_ros
@pytest.mark.parametrize("plant, reached", [(None, False), ("jackal", True)])
def test_dwa_told_the_lidars_noise_passes_the_slot_it_refuses_untold(ros, tmp_path, plant, reached):
    """The simulator publishes the noisy lidar's scans as LaserScans, which carry no σ. Told
    nothing, ``dwa`` takes them as exact and the nearest noisy returns on the jambs close the
    slot: it stops before it. Told ``node.plant=jackal`` (σ 15 mm), it reads them through the
    median and drives through; the status says what it was told."""
    sets = ["node.radius=0.15", "node.control_rate=10", "node.goal_tolerance=0.2"]
    if plant:
        sets.append(f"node.plant={plant}")
    out, status = closed_loop(ros, _slot(tmp_path), ["--controller", "dwa"], sets)
    assert (out["status"] == "reached") is reached, out["reason"]
    assert status and status[-1]["plant"] == plant
