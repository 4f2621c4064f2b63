"""sidestep: collision-avoidance controllers for mobile robots, a fast 2D simulator and a
benchmark on real worlds.

The package is layered; each layer imports only those below it (``docs/architecture.md``):
core → world → robot → sensors → planning → perception → controllers → sim → scenarios, and
the adapters on top: plot, ros2, logs, bench, envs, tune, cli.

>>> import sidestep
>>> episode, = sidestep.load("mitjans_bug").run(controller="potential_field")
>>> episode.status
'reached'
"""

from __future__ import annotations

from . import _compat
from .controllers import Arriving, Observation, make, names
from .controllers.safety import CollisionMonitor, SafetyParams
from .core.errors import ParameterError, ScenarioError, SidestepError
from .robot import Bicycle, DifferentialDrive, RobotModel, SingleIntegrator, Unicycle
from .scenarios import Scenario, load
from .sensors import ProximitySensor, RangeFinder, Scan
from .sim import Agent, Episode, SimConfig, Simulator
from .sim.check import ContractViolation, check_controller
from .world import Circle, Motion, Obstacle, Polygon, World, rectangle

_compat.install()  # the flat layout's module paths, deprecated

__version__ = "0.1.0"

__all__ = [
    "Agent",
    "Arriving",
    "Bicycle",
    "Circle",
    "CollisionMonitor",
    "ContractViolation",
    "DifferentialDrive",
    "Episode",
    "Motion",
    "Observation",
    "Obstacle",
    "ParameterError",
    "Polygon",
    "ProximitySensor",
    "RangeFinder",
    "RobotModel",
    "SafetyParams",
    "Scan",
    "Scenario",
    "ScenarioError",
    "SidestepError",
    "SimConfig",
    "Simulator",
    "SingleIntegrator",
    "Unicycle",
    "World",
    "check_controller",
    "load",
    "make",
    "names",
    "rectangle",
]
