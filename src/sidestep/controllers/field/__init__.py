"""The potential-field family: goal seeking without obstacles (:mod:`.goal`, the attractive
part of every method) and Khatib's potential field (:mod:`.potential_field`)."""

from __future__ import annotations

from .goal import GoalInfo, GoalParams, GoalSeeker
from .potential_field import PotentialField, PotentialFieldInfo, PotentialFieldParams

__all__ = [
    "GoalInfo",
    "GoalParams",
    "GoalSeeker",
    "PotentialField",
    "PotentialFieldInfo",
    "PotentialFieldParams",
]
