"""A registered controller as a policy of :class:`~sidestep.envs.NavigateEnv`: a baseline for
learned policies and a source of demonstrations.

>>> env = NavigateEnv(scenario="mitjans_bug")
>>> policy = ControllerPolicy(env, "global_dwa")
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step(policy(obs))

The controller never reads the policy's observation vector (it would lose the scan's angles,
the pose and the map): it reads the true :class:`~sidestep.controllers.Observation` of the
step, :meth:`NavigateEnv.observation` with the readings the controller declares, and its
command is mapped back to an action, a = 2 (u − u_low) / (u_high − u_low) − 1, which the
environment maps onto the same command. A new episode (a reset) resets the controller.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..controllers import make


class ControllerPolicy:
    """Drive ``env`` (a :class:`NavigateEnv`, wrapped or not) with the registered controller
    ``name`` and its ``params`` (a mapping of overrides or its validated ``Params``).

    A controller that raises :class:`~sidestep.controllers.ControllerFailure` (e.g. a Bug
    algorithm that proves the goal unreachable) raises it from :meth:`__call__`: the caller
    ends the episode there, as the simulator would."""

    def __init__(self, env: Any, name: str, params: Mapping[str, Any] | Any = None) -> None:
        self.env = env.unwrapped
        self.controller = make(name, params)
        self._lane: Any = None

    @property
    def needs(self) -> frozenset[str]:
        return self.controller.needs

    def command(self) -> np.ndarray:
        """The controller's command for the environment's current step."""
        lane = self.env.lane
        if lane is None:
            raise RuntimeError("reset the environment before asking the policy")
        if lane is not self._lane:  # a new episode
            agent = lane.sim.agents[0]
            self.controller.reset(agent.goal, agent.model)
            self._lane = lane
        obs = self.env.observation(self.controller.needs)
        return np.asarray(self.controller.compute(obs), dtype=float)

    def __call__(self, observation: Any = None) -> np.ndarray:
        """The action for the current step (``observation``, the vector, is not read)."""
        return self.env.robot.action(self.command()).astype(np.float32)


__all__ = ["ControllerPolicy"]
