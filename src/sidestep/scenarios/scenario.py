"""A loaded scenario: its agents (:class:`AgentSpec`) and the :class:`Scenario` that builds a
ready-to-run simulator from them, a fresh controller per agent and run."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..controllers import make
from ..controllers.base import controller_class, current_name, override_params
from ..core.errors import ParameterError, ScenarioError
from ..core.params import Invalid, override
from ..robot.dynamics import Dynamics
from ..sensors.base import SensorModel
from ..sim.loop import Agent, SimConfig, Simulator
from ..world.obstacles import Obstacle, World
from .discs import discs_problem, random_discs
from .schema import WorldSpec


@dataclass(frozen=True, eq=False)
class AgentSpec:
    """One validated agent: a controller is made fresh from it for every run."""

    name: str
    start: np.ndarray
    goal: np.ndarray
    radius: float
    goal_tolerance: float
    dynamics: Dynamics
    sensors: dict[str, SensorModel]
    controller: str
    params: Any  # the controller's validated Params
    map: str | None = None


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario; :meth:`simulator` builds a ready-to-run :class:`Simulator`."""

    name: str
    description: str
    source: str
    agents: tuple[AgentSpec, ...]
    sim: SimConfig
    world_spec: WorldSpec
    base_dir: str
    _fixed_world: World
    safety: Any = None  # SafetyParams of a collision monitor over every agent, or None

    def world(self, seed: int | None = 0) -> World:
        """The world, with random discs drawn from ``seed`` when their own seed is unset."""
        if not self.world_spec.random_discs:
            return self._fixed_world
        keep = [(a.start[:2], a.radius) for a in self.agents] + [
            (a.goal, a.radius) for a in self.agents
        ]
        extra: list[Obstacle] = []
        for i, rd in enumerate(self.world_spec.random_discs):
            key = f"world.random_discs[{i}]"
            problem = discs_problem(rd)
            if problem:
                raise ScenarioError(self.source, f"{key}.{problem[0]}", problem[1])
            s = rd.seed if rd.seed is not None else (0 if seed is None else seed) * 1000 + i
            discs = random_discs(rd, np.random.default_rng(s), keep, self.world_spec.margin)
            if len(discs) < rd.count:
                raise ScenarioError(
                    self.source,
                    f"{key}.count",
                    (
                        f"only {len(discs)} of {rd.count} discs fit in the region (seed {s}): ask for "
                        "fewer, or make the region larger, the discs smaller, or min_gap or clearance less"
                    ),
                )
            extra += discs
        return World(self._fixed_world.obstacles + tuple(extra), self._fixed_world.bounds)

    def simulator(
        self,
        controller: str | None = None,
        params: Mapping[str, Any] | None = None,
        seed: int | None = 0,
        sim: Mapping[str, Any] | None = None,
        prior_map: Literal["world", "empty"] | None = None,
        safety: Any = None,
    ) -> Simulator:
        """A simulator for this scenario. ``controller`` replaces every agent's; ``params``
        (a mapping of overrides, or a validated ``Params``) is applied to each agent's
        parameters — the scenario's own when the controller is the scenario's; ``sim`` (a
        mapping of overrides or a :class:`SimConfig`) to the simulation settings, validated
        again; ``prior_map="world"`` gives every agent without a map of its own the static world
        as its prior map (as the agent key ``map: world`` does), ``"empty"`` gives an agent
        whose controller reads a map an empty one of the world's extent (a benchmark: the
        controller maps the obstacles with its scan). A controller that reads what its agent
        lacks is refused (:class:`~sidestep.core.errors.ParameterError`). ``safety`` wraps every
        controller in a collision monitor (True, a mapping of its parameters, or
        :class:`~sidestep.controllers.safety.SafetyParams`); None keeps the scenario's own
        ``safety`` key, False turns it off."""
        if prior_map not in (None, "world", "empty"):
            raise ParameterError(f"prior_map must be None, 'world' or 'empty', got {prior_map!r}")
        cfg = self.sim
        if isinstance(sim, SimConfig):
            cfg = sim
        elif sim:
            try:
                cfg = override(cfg, sim, "sim")
            except Invalid as e:
                raise ParameterError(f"{self.source}: override {e}") from None
        world = self.world(seed)
        guard = self.safety if safety is None else safety
        agents = [_agent(a, world, controller, params, prior_map, guard) for a in self.agents]
        try:
            return Simulator(world, agents, cfg, seed, scenario=self.name)
        except ParameterError as e:  # a controller that reads what its agent lacks: which file
            raise ParameterError(f"{self.source}: {e}") from None

    def run(
        self,
        controller: str | None = None,
        params: Mapping[str, Any] | None = None,
        seed: int | None = 0,
        sim: Mapping[str, Any] | None = None,
        prior_map: Literal["world", "empty"] | None = None,
        safety: Any = None,
    ) -> list:
        """Run to the end; the list of episodes, one per agent."""
        return self.simulator(controller, params, seed, sim, prior_map, safety).run()


def _agent(
    a: AgentSpec,
    world: World,
    controller: str | None,
    params: Any,
    prior_map: str | None,
    safety: Any = None,
) -> Agent:
    """A fresh agent of ``a`` (see :meth:`Scenario.simulator` for the arguments)."""
    name = current_name(controller) if controller else a.controller
    cls = controller_class(name)
    base = a.params if name == a.controller else cls.Params()
    if isinstance(params, cls.Params):
        p = params
    else:
        p = override_params(cls, base, params) if params else base
    ctrl = make(name, p, monitor=safety)
    choice = a.map or prior_map
    known = None
    if choice == "world":
        known = World(world.static, world.bounds)
    elif choice == "empty" and "map" in ctrl.needs:
        known = World((), world.extent())
    return Agent(
        controller=ctrl,
        start=a.start.copy(),
        goal=a.goal.copy(),
        dynamics=a.dynamics,
        radius=a.radius,
        sensors=dict(a.sensors),
        goal_tolerance=a.goal_tolerance,
        name=a.name,
        prior_map=known,
    )


__all__ = ["AgentSpec", "Scenario"]
