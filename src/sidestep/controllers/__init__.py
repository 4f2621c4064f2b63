"""Controllers, one subpackage per family, registered by name.

>>> from sidestep.controllers import make
>>> pf = make("potential_field", k_rep=0.5)

Layer: above perception. May import: core, world, robot, sensors, planning, perception;
never the simulator (a controller sees only its Observation) nor anything above.
"""

from __future__ import annotations

from .base import (
    REGISTRY,
    Controller,
    ControllerFailure,
    GoalUnreachable,
    Observation,
    ObservationBatch,
    controller_class,
    describe,
    names,
    register,
)
from .build import build, make
from .observation import GOAL_TOLERANCE, observe, observe_batch
from .wrappers import Arriving, Wrapper

__all__ = [
    "GOAL_TOLERANCE",
    "REGISTRY",
    "Arriving",
    "Controller",
    "ControllerFailure",
    "GoalUnreachable",
    "Observation",
    "ObservationBatch",
    "Wrapper",
    "build",
    "controller_class",
    "describe",
    "make",
    "names",
    "observe",
    "observe_batch",
    "register",
]
