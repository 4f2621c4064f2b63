"""sidestep: collision-avoidance controllers for mobile robots, a fast 2D simulator and a
benchmark on real worlds.

>>> import sidestep
>>> episode, = sidestep.load("seed_bug").run(controller="potential_field")
>>> episode.status
'reached'
"""

from __future__ import annotations

from .controllers import Observation, make, names
from .controllers.check import ContractViolation, check_controller
from .controllers.safety import CollisionMonitor, SafetyParams
from .dynamics import Bicycle, DifferentialDrive, RobotModel, SingleIntegrator, Unicycle
from .errors import ParameterError, ScenarioError, SidestepError
from .geometry import Circle, Polygon, rectangle
from .scenarios import Scenario, load
from .sensors import ProximitySensor, RangeFinder, Scan
from .sim import Agent, Episode, SimConfig, Simulator
from .world import Motion, Obstacle, World

__version__ = "0.1.0"

__all__ = [
    "Agent", "Bicycle", "Circle", "CollisionMonitor", "ContractViolation", "DifferentialDrive", "Episode", "Motion",
    "Obstacle", "check_controller",
    "Observation", "ParameterError", "Polygon", "ProximitySensor", "RangeFinder", "RobotModel",
    "Scan", "Scenario", "ScenarioError", "SidestepError", "SimConfig", "Simulator",
    "SafetyParams", "SingleIntegrator", "Unicycle", "World", "load", "make", "names", "rectangle",
]
