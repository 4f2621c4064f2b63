"""The robot's motion: dynamics models (unicycle, differential drive, bicycle, single
integrator: ``deriv``, exact ``step``, input bounds and ``clip``), registered by name in
:data:`~sidestep.robot.dynamics.DYNAMICS` over the :class:`~sidestep.robot.dynamics.DynamicsModel`
protocol, and the robot model a controller is given (dynamics, radius, footprint).

May import: :mod:`sidestep.core`, :mod:`sidestep.world`.
"""

from __future__ import annotations

from .dynamics import (
    DYNAMICS,
    MODELS,
    Bicycle,
    DifferentialDrive,
    Dynamics,
    DynamicsModel,
    RobotModel,
    SingleIntegrator,
    Unicycle,
)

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
