"""The robot's motion: dynamics models (unicycle, differential drive, bicycle, single
integrator: ``deriv``, exact ``step``, input bounds and ``clip``) and the robot model a
controller is given (dynamics, radius, footprint).

May import: :mod:`sidestep.core`, :mod:`sidestep.world`.
"""

from __future__ import annotations

from .dynamics import (
    MODELS,
    Bicycle,
    DifferentialDrive,
    Dynamics,
    RobotModel,
    SingleIntegrator,
    Unicycle,
)

__all__ = ["MODELS", "Bicycle", "DifferentialDrive", "Dynamics", "RobotModel",
           "SingleIntegrator", "Unicycle"]
