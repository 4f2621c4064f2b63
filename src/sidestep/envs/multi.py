"""A PettingZoo ``ParallelEnv`` over sidestep's multi-agent scenarios (``swap``,
``crowd_crossing``, any scenario file): every agent of the scenario a robot driven by its own
policy, each robot an obstacle to the others' sensors and collision checks (the simulator's
rule for agents).

>>> env = ParallelNavigateEnv(scenario="swap")
>>> observations, infos = env.reset(seed=0)
>>> while env.agents:
...     actions = {a: env.action_space(a).sample() for a in env.agents}
...     observations, rewards, terminations, truncations, infos = env.step(actions)

Per agent: the observation, action and reward of :mod:`sidestep.envs.spaces` (the agents share
the robot: ``robot`` and ``sensor`` as in :class:`~sidestep.envs.NavigateEnv`), terminated on
reached or collided, truncated on stuck or timeout; an agent that ended leaves ``agents`` and
stays where it stopped, an obstacle to the others. ``infos[agent]`` holds its ``status`` and
``reason`` and, at its last step, its episode ``metrics``. One ray cast per step senses every
agent.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from ..core.errors import ParameterError
from ..robot.dynamics import Dynamics
from ..scenarios import Scenario
from ..sensors.range import RangeFinder
from .core import TERMINATED, TRUNCATED, Lane, robot_of, scenario_of
from .navigate import validated
from .spaces import ObservationScale, RewardWeights, reward, spaces_of


class ParallelNavigateEnv(ParallelEnv):
    """Every agent of ``scenario`` (a built-in name, a YAML file or a
    :class:`~sidestep.scenarios.Scenario`; default ``swap``) driven by its own policy."""

    metadata: dict[str, Any] = {  # noqa: RUF012 - PettingZoo reads it from the class
        "name": "sidestep_navigate_v0",
        "render_modes": ["rgb_array", "human"],
        "render_fps": 20,
    }

    def __init__(
        self,
        scenario: str | Path | Scenario = "swap",
        robot: Mapping[str, Any] | Dynamics | None = None,
        sensor: Mapping[str, Any] | RangeFinder | None = None,
        reward: Mapping[str, Any] | RewardWeights | None = None,
        scale: Mapping[str, Any] | ObservationScale | None = None,
        sim: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ParameterError(f"render_mode: one of rgb_array, human, got {render_mode!r}")
        self.scenario = scenario_of(scenario)
        self.robot = robot_of(self.scenario, robot, sensor)
        self.weights = validated(RewardWeights, reward, "reward")
        self.scale = validated(ObservationScale, scale, "scale")
        self.sim_overrides = dict(sim or {})
        self.render_mode = render_mode
        self.possible_agents = [a.name for a in self.scenario.agents]
        if len(set(self.possible_agents)) != len(self.possible_agents):
            raise ParameterError(f"scenario {self.scenario.name!r}: two agents share a name")
        self._spaces = spaces_of(self.robot)
        self.agents: list[str] = []
        self.lane: Lane | None = None
        self._rng = np.random.default_rng()
        self._figure: Any = None

    @functools.cache  # noqa: B019 - one space object per agent, as PettingZoo asks
    def observation_space(self, agent: str) -> Any:
        return self._spaces[0]

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> Any:
        return self._spaces[1]

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        episode_seed = int(seed) if seed is not None else int(self._rng.integers(2**31))
        self.lane = Lane(self.scenario, self.robot, episode_seed, self.sim_overrides)
        self.agents = list(self.possible_agents)
        self.lane.sense()
        obs = self._observations()
        return obs, {a: {"status": "running", "reason": ""} for a in self.agents}

    def step(self, actions: Mapping[str, np.ndarray]) -> tuple[dict, dict, dict, dict, dict]:
        lane = self.lane
        if lane is None:
            raise RuntimeError("call reset() before step()")
        unknown = sorted(set(actions) - set(self.agents))
        if unknown:
            raise ParameterError(f"actions for agents not in the episode: {', '.join(unknown)}")
        a = np.zeros((lane.n, self.robot.dynamics.n_u))
        for i, name in enumerate(self.possible_agents):
            if name in actions:
                a[i] = np.asarray(actions[name], dtype=float)
        live = [name in self.agents for name in self.possible_agents]
        progress = lane.step(a)
        lane.sense()
        statuses, reasons = lane.statuses(), lane.reasons()
        r = reward(self.weights, progress, statuses, np.array(live), lane.sim.config.dt)
        obs_all = self._observations()
        infos: dict[str, dict[str, Any]] = {}
        obs, rewards, term, trunc = {}, {}, {}, {}
        metrics = None
        for i, name in enumerate(self.possible_agents):
            if not live[i]:
                continue
            obs[name], rewards[name] = obs_all[name], float(r[i])
            term[name], trunc[name] = statuses[i] in TERMINATED, statuses[i] in TRUNCATED
            infos[name] = {"status": statuses[i], "reason": reasons[i]}
            if term[name] or trunc[name]:
                metrics = lane.metrics() if metrics is None else metrics
                infos[name]["metrics"] = metrics[i]
        self.agents = [n for n in self.agents if not (term[n] or trunc[n])]
        if self.render_mode == "human":
            self.render()
        return obs, rewards, term, trunc, infos

    def _observations(self) -> dict[str, np.ndarray]:
        assert self.lane is not None
        rows = self.lane.observations(self.scale.goal_range)
        return {name: rows[i] for i, name in enumerate(self.possible_agents) if name in self.agents}

    def render(self) -> np.ndarray | None:
        if self.render_mode is None or self.lane is None:
            return None
        from .. import plot

        plt = plot._plt()
        if self._figure is None:
            self._figure = plt.figure(figsize=(6, 5), dpi=80)
        fig = self._figure
        fig.clf()
        ax = fig.add_subplot(1, 1, 1)
        plot.plot_episode(self.lane.sim.episodes(), self.lane.world, ax)
        ax.set_title(f"{self.scenario.name}  t = {self.lane.t:.2f} s")
        fig.canvas.draw()
        if self.render_mode == "human":
            plt.pause(1e-3)
            return None
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        if self._figure is not None:
            from .. import plot

            plot._plt().close(self._figure)
            self._figure = None


__all__ = ["ParallelNavigateEnv"]
