"""The robot's motion: dynamics models (unicycle, differential drive, bicycle, single
integrator: ``deriv``, exact ``step``, input bounds and ``clip``), registered by name in
:data:`~sidestep.robot.base.DYNAMICS` over the :class:`~sidestep.robot.base.DynamicsModel`
protocol, and the robot model a controller is given (dynamics, radius, footprint): the protocol,
the registry and the robot model in :mod:`.base`, the built-in models and the exact unicycle
step in :mod:`.dynamics`.

May import: :mod:`sidestep.core`, :mod:`sidestep.world`.
"""

from __future__ import annotations

from .base import DYNAMICS, MODELS, Dynamics, DynamicsModel, RobotModel
from .dynamics import Bicycle, DifferentialDrive, SingleIntegrator, Unicycle

__all__ = [
    "DYNAMICS",
    "MODELS",
    "Bicycle",
    "DifferentialDrive",
    "Dynamics",
    "DynamicsModel",
    "RobotModel",
    "SingleIntegrator",
    "Unicycle",
]
