"""Controllers, one subpackage per family, registered by name.

>>> from sidestep.controllers import make
>>> pf = make("potential_field", k_rep=0.5)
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
from .build import make

__all__ = [
    "Controller",
    "ControllerFailure",
    "GoalUnreachable",
    "Observation",
    "ObservationBatch",
    "REGISTRY",
    "controller_class",
    "describe",
    "make",
    "names",
    "register",
]
