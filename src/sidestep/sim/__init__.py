"""The closed loop, one module per idea:

- :mod:`.config` — the settings of a run (``SimConfig``) and the names of its endings;
- :mod:`.agent` — an agent (robot, sensors, controller, start, goal) and its track's record;
- :mod:`.plan` — what a step senses and computes together (the casts, the batches);
- :mod:`.sense` — the sensed world and every agent's readings;
- :mod:`.step` — the controller's command and the one plant step, x⁺ = f(x, clip(u), dt),
  that the simulator, its batches and the vector environment's lanes all take;
- :mod:`.collision` — the swept (continuous) collision check, over the pairs that
  :mod:`.screen` cannot clear for the whole step;
- :mod:`.outcomes` — the end-of-step checks and the outcome rule (collided, reached, stuck,
  timeout) and why a run was stuck;
- :mod:`.loop` — the :class:`Simulator`: plan, sense, step, check, until every agent ends;
- :mod:`.episode`, :mod:`.metrics` — the record of a run and its metrics;
- :mod:`.check` — the contract check that runs a controller in it.

May import: core, world, robot, sensors, planning, perception, controllers. Nothing in those
imports it: a controller never reads the simulator.
"""

from __future__ import annotations

from .agent import Agent
from .config import SimConfig
from .episode import Episode
from .loop import Simulator

__all__ = ["Agent", "Episode", "SimConfig", "Simulator"]
