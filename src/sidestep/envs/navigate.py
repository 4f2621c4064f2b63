"""``sidestep/Navigate-v0``: one robot driven to its goal through one of sidestep's worlds.

>>> import gymnasium, sidestep.envs
>>> env = gymnasium.make("sidestep/Navigate-v0", scenario="mitjans_bug")
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

The observation, action and reward are those of :mod:`sidestep.envs.spaces`. ``terminated`` is
true when the robot reached its goal or collided, ``truncated`` when the simulator ended the
run ``stuck`` (no progress for its stuck window) or at its time limit; ``info`` holds the
``status`` and ``reason`` of the simulator at every step, and the episode's ``metrics``
(:meth:`~sidestep.sim.loop.Episode.metrics`) at its last step. The same seed gives the same
episode: ``reset(seed=s)`` draws the world (a forest's discs, a random BARN world) and seeds
the simulator from ``s``; a reset without a seed draws its seed from the environment's
generator.

The true :class:`~sidestep.controllers.Observation` a classic controller would see at this
step — pose, velocity, goal and the readings it declares — is :meth:`NavigateEnv.observation`
(``env.unwrapped.observation(needs)``); :class:`~sidestep.envs.ControllerPolicy` reads it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ..controllers.observation import Observation, observe
from ..core.errors import ParameterError
from ..core.params import Invalid, validate
from ..robot.dynamics import Dynamics
from ..scenarios import Scenario
from ..sensors.range import ProximitySensor, RangeFinder
from .core import TERMINATED, TRUNCATED, Lane, options_scenario, robot_of, scenario_of
from .spaces import ObservationScale, RewardWeights, reward, spaces_of


def validated(cls: type, value: Any, name: str) -> Any:
    try:
        return validate(cls, value if value is not None else {}, name)
    except Invalid as e:
        raise ParameterError(str(e)) from None


class NavigateEnv(gym.Env):
    """A robot of a sidestep world, driven by a policy's actions.

    World (one of): ``scenario`` — a built-in name, a YAML file or a
    :class:`~sidestep.scenarios.Scenario`, of one agent; ``barn`` — a BARN world's index in
    ``barn_file`` (default: the data found as ``sidestep bench`` finds it) or ``"random"``;
    ``forest`` — a density (discs per m²) of the benchmark's forest. Nothing given: the forest
    of 0.15 discs per m², a new one each seed. ``reset(options={"scenario": ...})`` (or
    ``barn``, ``forest``) switches the world for this and later resets.

    Robot: ``robot`` (a dynamics model, or a mapping of ``model``, its parameters and
    ``radius``) and ``sensor`` (a :class:`~sidestep.sensors.range.RangeFinder` or a mapping of its
    fields) over the first world's own robot; they stay when the world switches.
    ``reward`` (:class:`~sidestep.envs.RewardWeights` or a mapping), ``scale``
    (:class:`~sidestep.envs.ObservationScale` or a mapping), ``sim`` (overrides of the
    scenario's :class:`~sidestep.sim.loop.SimConfig`) and ``prior_map`` (``"world"``: the static
    world is known, for controllers that read a map) complete it.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}  # noqa: RUF012 - Gymnasium's

    def __init__(
        self,
        scenario: str | Path | Scenario | None = None,
        barn: int | str | None = None,
        forest: float | None = None,
        barn_file: str | Path | None = None,
        robot: Mapping[str, Any] | Dynamics | None = None,
        sensor: Mapping[str, Any] | RangeFinder | None = None,
        reward: Mapping[str, Any] | RewardWeights | None = None,
        scale: Mapping[str, Any] | ObservationScale | None = None,
        sim: Mapping[str, Any] | None = None,
        prior_map: str | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ParameterError(
                f"render_mode: one of {', '.join(self.metadata['render_modes'])}, "
                f"got {render_mode!r}"
            )
        if prior_map not in (None, "world", "empty"):
            raise ParameterError(f"prior_map: None, 'world' or 'empty', got {prior_map!r}")
        self.source: dict[str, Any] = {
            "scenario": scenario,
            "barn": barn,
            "forest": forest,
            "barn_file": barn_file,
        }
        first = self._scenario(np.random.default_rng(0))
        self.robot = robot_of(first, robot, sensor)
        self.weights = validated(RewardWeights, reward, "reward")
        self.scale = validated(ObservationScale, scale, "scale")
        self.sim_overrides = dict(sim or {})
        self.prior_map = prior_map
        self.render_mode = render_mode
        self.observation_space, self.action_space = spaces_of(self.robot)
        self.lane: Lane | None = None
        self._fixed = None if barn == "random" else first  # the scenario of every reset
        self._figure: Any = None

    # ------------------------------------------------------------------------------ worlds
    def _scenario(
        self, rng: np.random.Generator, source: Mapping[str, Any] | None = None
    ) -> Scenario:
        s = self.source if source is None else source
        sc = scenario_of(s["scenario"], s["barn"], s["forest"], s["barn_file"], rng)
        if len(sc.agents) != 1:
            raise ParameterError(
                f"scenario {sc.name!r} has {len(sc.agents)} agents; NavigateEnv "
                "drives one (sidestep.envs.ParallelNavigateEnv drives several)"
            )
        return sc

    # ------------------------------------------------------------------------------ the API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        info = self._start(seed, options)
        self.lane.sense()  # type: ignore[union-attr]
        self._render_human()
        return self._obs(), info

    def _start(self, seed: int | None, options: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """A new episode (the generator already seeded); its first info. No scan yet."""
        switch = options_scenario(options)
        if switch is not None:  # checked before it replaces the world
            source = {
                "scenario": None,
                "barn": None,
                "forest": None,
                "barn_file": self.source["barn_file"],
                **switch,
            }
            fixed = self._scenario(np.random.default_rng(0), source)
            self.source, self._fixed = source, None if switch.get("barn") == "random" else fixed
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31))
        sc = (
            self._fixed
            if self._fixed is not None
            else self._scenario(np.random.default_rng(episode_seed))
        )
        self.lane = Lane(sc, self.robot, episode_seed, self.sim_overrides, self.prior_map)
        return {"status": "running", "reason": "", "scenario": sc.name, "seed": episode_seed}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.lane is None:
            raise RuntimeError("call reset() before step()")
        lane = self.lane
        if lane.statuses()[0] != "running":
            raise RuntimeError("the episode has ended: call reset()")
        progress = lane.step(np.asarray(action)[None])
        lane.sense()
        status, why = lane.statuses()[0], lane.reasons()[0]
        r = float(reward(self.weights, progress, [status], np.ones(1, bool), lane.sim.config.dt)[0])
        info: dict[str, Any] = {"status": status, "reason": why}
        terminated, truncated = status in TERMINATED, status in TRUNCATED
        if terminated or truncated:
            info["metrics"] = lane.metrics()[0]
        self._render_human()
        return self._obs(), r, terminated, truncated, info

    def _obs(self) -> np.ndarray:
        assert self.lane is not None
        return self.lane.observations(self.scale.goal_range)[0]

    def observation(self, needs: frozenset[str] = frozenset({"scan"})) -> Observation:
        """The :class:`~sidestep.controllers.Observation` of the current step, with the
        readings in ``needs`` (``scan``: the scan the policy sees; ``proximity``: the agent's
        proximity sensor, default range unlimited; ``map``: the prior map, see ``prior_map``):
        what the simulator would hand a classic controller at this step."""
        lane = self.lane
        if lane is None:
            raise RuntimeError("call reset() first")
        tr = lane.sim.tracks[0]
        agent = tr.agent
        prox = None
        if "proximity" in needs:
            sensor = next(
                (s for s in agent.sensors.values() if isinstance(s, ProximitySensor)),
                ProximitySensor(),
            )
            prox = sensor.measure(lane.sensed_geometry(), tr.x, lane.t, lane.sim.rng, 0)
        if "map" in needs and agent.prior_map is None:
            raise ParameterError(
                "the controller reads a map: make the environment with "
                "prior_map='world' (or 'empty')"
            )
        return observe(
            lane.t,
            tr.x,
            tr.vw,
            agent.goal,
            lane.sim.config.dt,
            {"scan": lane.last_scans[0], "proximity": prox},
            needs=needs,
            goal_tolerance=agent.goal_tolerance,
            map=agent.prior_map,
        )

    # ------------------------------------------------------------------------------ render
    def render(self) -> np.ndarray | None:
        if self.render_mode is None or self.lane is None:
            return None
        fig = self._draw()
        if self.render_mode == "rgb_array":
            fig.canvas.draw()
            return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        return None

    def _draw(self) -> Any:
        from .. import plot

        plt = plot._plt()
        if self._figure is None:
            self._figure = plt.figure(figsize=(6, 4.5), dpi=80)
        fig = self._figure
        fig.clf()
        ax = fig.add_subplot(1, 1, 1)
        lane = self.lane
        assert lane is not None
        plot.plot_episode(lane.sim.episodes(), lane.world, ax)
        scan, pose = lane.last_scans[0], lane.poses()[0]
        ends = scan.points(pose, hits_only=False)
        rays = np.full((len(ends), 3, 2), np.nan)
        rays[:, 0], rays[:, 1] = pose[:2], ends
        ax.plot(*rays.reshape(-1, 2).T, color="tab:cyan", lw=0.5, alpha=0.4)
        ax.plot(*ends[scan.hit].T, ".", color="tab:red", ms=2)
        ax.set_title(f"{lane.scenario.name}  t = {lane.t:.2f} s  {lane.statuses()[0]}")
        return fig

    def _render_human(self) -> None:
        if self.render_mode == "human" and self.lane is not None:
            from .. import plot

            self._draw()
            plot._plt().pause(1e-3)

    def close(self) -> None:
        if self._figure is not None:
            from .. import plot

            plot._plt().close(self._figure)
            self._figure = None


__all__ = ["NavigateEnv", "spaces_of"]
