"""Controllers, one subpackage per family, registered by name.

>>> from sidestep.controllers import make
>>> pf = make("potential_field", k_rep=0.5)
"""

from __future__ import annotations

import importlib
import pkgutil

from .base import (
    REGISTRY,
    Controller,
    ControllerFailure,
    GoalUnreachable,
    Observation,
    ObservationBatch,
    controller_class,
    describe,
    make,
    register,
)

_loaded = False


def _load_all() -> None:
    """Import every public module of this package and its family subpackages (each registers
    its classes); modules whose name starts with ``_`` are private helpers and are skipped.

    Done on first use of the registry so that ``import sidestep`` stays light; heavy
    back-ends (CasADi) are imported inside the controllers that use them.
    """
    global _loaded
    if _loaded:
        return
    for m in pkgutil.walk_packages(__path__, f"{__name__}."):
        if not m.name.rsplit(".", 1)[-1].startswith("_") and m.name not in (
                f"{__name__}.base", f"{__name__}.check"):
            importlib.import_module(m.name)
    _loaded = True


def names() -> list[str]:
    """Every registered controller name, sorted."""
    _load_all()
    return sorted(REGISTRY)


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
