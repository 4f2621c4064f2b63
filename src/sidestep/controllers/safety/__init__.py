"""The collision monitor: a safety layer over any controller (stop, slow-down and approach
zones along the commanded arc, as Navigation2's collision monitor)."""

from __future__ import annotations

from .arcs import free_arc_length, scan_outline
from .monitor import (
    ACTIONS,
    CollisionMonitor,
    SafetyDecision,
    SafetyParams,
    monitored,
    safety_params,
)

__all__ = [
    "ACTIONS",
    "CollisionMonitor",
    "SafetyDecision",
    "SafetyParams",
    "free_arc_length",
    "monitored",
    "safety_params",
    "scan_outline",
]
