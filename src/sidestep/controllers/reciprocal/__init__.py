"""Reciprocal collision avoidance among robots: ORCA (:mod:`.orca`) on the 2-D linear programs
of :mod:`.lp`."""

from __future__ import annotations

from .lp import orca_program, solve
from .orca import ORCA, ORCAInfo, ORCAParams, orca_lines

__all__ = ["ORCA", "ORCAInfo", "ORCAParams", "orca_lines", "orca_program", "solve"]
