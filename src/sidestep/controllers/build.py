"""Building a controller by name, the composition in plain sight: the law with its validated
parameters, the arrival law around it (:class:`.wrappers.Arriving`), and the collision monitor
around both when asked for::

    make("dwa", monitor=True)  ==  CollisionMonitor(Arriving(DynamicWindow(params)), safety)
"""

from __future__ import annotations

from typing import Any

from .base import Controller, controller_class, override_params, validate_params
from .safety import monitored
from .wrappers import Arriving


def make(name: str, params: Any = None, *, monitor: Any = None, **overrides: Any) -> Controller:
    """Build the registered controller ``name``: ``params`` is its validated ``Params`` or a
    mapping of them; ``overrides`` are applied on top and validated again. ``monitor`` (True,
    a mapping of :class:`~sidestep.controllers.safety.SafetyParams` or those) wraps it in a
    :class:`~sidestep.controllers.safety.CollisionMonitor`; None (the default) leaves it bare.
    (Not ``safety``: VFH's and others' ``safety`` is a parameter of their own.) The law comes
    wrapped in its arrival law (:func:`build`)."""
    cls = controller_class(name)
    p = validate_params(cls, params if params is not None else {})
    ctrl = build(cls, override_params(cls, p, overrides) if overrides else p)
    if monitor is None or monitor is False:
        return ctrl
    return monitored(ctrl, monitor)


def build(cls: type[Controller], params: Any = None) -> Controller:
    """``Arriving(cls(params))``, or ``cls(params)`` for a class built bare (``arrival`` False)."""
    law = cls(params)
    return Arriving(law) if cls.arrival else law


__all__ = ["build", "make"]
