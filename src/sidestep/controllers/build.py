"""Building a controller by name: its validated parameters, and the collision monitor around it
when asked for (the monitor wraps a controller; the contract in :mod:`.base` does not know it)."""

from __future__ import annotations

from typing import Any

from .base import Controller, controller_class, override_params, validate_params
from .safety import monitored


def make(name: str, params: Any = None, *, monitor: Any = None, **overrides: Any) -> Controller:
    """Build the registered controller ``name``: ``params`` is its validated ``Params`` or a
    mapping of them; ``overrides`` are applied on top and validated again. ``monitor`` (True,
    a mapping of :class:`~sidestep.controllers.safety.SafetyParams` or those) wraps it in a
    :class:`~sidestep.controllers.safety.CollisionMonitor`; None (the default) leaves it bare.
    (Not ``safety``: VFH's and others' ``safety`` is a parameter of their own.)"""
    cls = controller_class(name)
    p = validate_params(cls, params if params is not None else {})
    ctrl = cls(override_params(cls, p, overrides) if overrides else p)
    if monitor is None or monitor is False:
        return ctrl
    return monitored(ctrl, monitor)


__all__ = ["make"]
