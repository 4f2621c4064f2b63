"""The closed loop: the settings of a run (:mod:`.config`), its agents (:mod:`.agent`), the step
and the loop (:mod:`.loop`), the swept collision check (:mod:`.collision`), the endings
(:mod:`.outcomes`), the record of a run and its metrics (:mod:`.episode`, :mod:`.metrics`), and
the contract check that runs a controller in it (:mod:`.check`).

May import: core, world, robot, sensors, planning, perception, controllers. Nothing in those
imports it: a controller never reads the simulator.
"""

from __future__ import annotations

from .agent import Agent
from .config import SimConfig
from .episode import Episode
from .loop import Simulator

__all__ = ["Agent", "Episode", "SimConfig", "Simulator"]
