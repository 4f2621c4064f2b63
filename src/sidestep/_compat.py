"""The module paths of the flat layout, kept importable for one release as deprecated aliases
of the layered one (``sidestep.geometry`` is :mod:`sidestep.world.geometry`, …), and the old
paths of renamed modules: importing an old path warns once (``DeprecationWarning``) and gives
the new module itself."""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings
from types import ModuleType
from typing import Any

MOVED = {
    "sidestep.params": "sidestep.core.params",
    "sidestep.errors": "sidestep.core.errors",
    "sidestep.kernels": "sidestep.core.kernels",
    "sidestep.messages": "sidestep.ros2.messages",
    "sidestep.dynamics": "sidestep.robot.dynamics",
    "sidestep.collision": "sidestep.sim.collision",
    "sidestep.episode": "sidestep.sim.episode",
    "sidestep.metrics": "sidestep.sim.metrics",
    "sidestep.outcomes": "sidestep.sim.outcomes",
    "sidestep.geometry": "sidestep.world.geometry",
    "sidestep.raycast": "sidestep.world.raycast",
    "sidestep.barn": "sidestep.world.barn",
    "sidestep.controllers.check": "sidestep.sim.check",
    "sidestep.bench.cli": "sidestep.cli.bench",
    "sidestep.logs.cli": "sidestep.cli.logs",
    "sidestep.ros2.cli": "sidestep.cli.ros2",
    "sidestep.tune.cli": "sidestep.cli.tune",
    # the modules named after Mitjans 2014, renamed
    "sidestep.controllers.bug.bug_seed": "sidestep.controllers.bug.bug_mitjans",
    "sidestep.controllers.vfh.vfh_seed": "sidestep.controllers.vfh.vfh_mitjans",
}


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old module path and loads it as the module at its new one."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        if name not in MOVED:
            return None
        return importlib.util.spec_from_loader(name, self)

    def create_module(self, spec: Any) -> ModuleType:
        new = MOVED[spec.name]
        warnings.warn(f"{spec.name} is deprecated: import {new}", DeprecationWarning, stacklevel=4)
        return importlib.import_module(new)

    def exec_module(self, module: ModuleType) -> None:
        """The new module is loaded already."""


def install() -> None:
    """Put the aliases' finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _Alias) for f in sys.meta_path):
        sys.meta_path.append(_Alias())
