"""What the controller node declares to its controller about the robot it drives
(``node.plant``): the figures of a plant preset or YAML file (docs/plant.md) — the actuators'
response and acceleration limits, the pose estimate's noise, the lidar's range noise — as the
simulator declares its own plant (:meth:`sidestep.sim.plant.PlantConfig.model`), so that what
a controller does where a plant declares itself (the window methods' median over a noisy scan,
``turn_circles`` and ``escape``; mppi's memory under a noisy pose) acts on the robot as it does
under the same preset in simulation.

The delay is not declared: the node measures it (the odometry's age, the step's own time) and
predicts over it itself (:mod:`.delay`, ``node.compensate_delay``), so the model declares no
latency, no pose delay and no charged compute, and a controller's own latency prediction,
which acts where a delay is declared, does not predict a second time. A scan's range noise
σ is the preset's ``scan_noise`` (a ``LaserScan`` carries none); without one the scan is
taken as exact.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

from ..controllers.observation import Observation, PlantModel
from ..sim.plant import make_plant


@lru_cache(maxsize=8)
def declared_plant(spec: str | None) -> tuple[PlantModel | None, float]:
    """The plant model the node declares for ``spec`` (a preset's name or a YAML file; None:
    none, the ideal loop) and the range noise σ (m) of its lidar. Raises
    :class:`~sidestep.core.errors.ParameterError` naming ``node.plant`` for one that cannot
    be read."""
    if spec is None:
        return None, 0.0
    cfg = make_plant(spec, {}, "node.plant")
    model = cfg.model()
    if model is None:
        return None, 0.0
    return replace(model, latency=0.0, pose_delay=0.0, charged=False), float(cfg.scan_noise or 0.0)


def declare(obs: Observation, model: PlantModel | None, scan_noise: float) -> Observation:
    """``obs`` with the declared plant ``model`` and, on a scan that declares no noise of its
    own, the range noise ``scan_noise``; ``obs`` itself where nothing is declared."""
    if model is None:
        return obs
    scan = obs.scan
    if scan is not None and scan_noise > 0 and not scan.noise_std:
        scan = replace(scan, noise_std=scan_noise)
    return replace(obs, plant=model, scan=scan)


__all__ = ["declare", "declared_plant"]
