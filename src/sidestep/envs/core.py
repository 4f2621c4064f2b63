"""What every environment here shares: the world a reset picks, the robot and sensor the
policy drives, and one episode of the simulator driven by actions (a :class:`Lane`); the
observation, action and reward, vectorised over robots, are :mod:`.spaces`'.

The simulator does the work — dynamics, the continuous collision check, the goal, stuck and
timeout checks, the run's random generator — through a :class:`~sidestep.sim.loop.Simulator` whose
agents are driven by :class:`ActionController`\\ s: a controller that returns the command the
policy chose. That controller reads nothing, so the simulator casts no scan of its own; the
lane casts the scan the policy sees once per step, from the pose the step ended at, with the
simulator's generator (a noisy sensor draws from it exactly as it would in ``sidestep run``).
The action is mapped onto the robot's input bounds by :meth:`Robot.command`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..controllers.base import Controller
from ..core.errors import ParameterError
from ..core.params import Invalid, Spec, override, validate
from ..robot.dynamics import MODELS, Dynamics
from ..scenarios import Scenario, load
from ..sensors.range import RangeFinder
from ..sim.loop import RUNNING, Agent, Simulator
from ..world.geometry import Geometry
from ..world.obstacles import World
from .spaces import ObservationScale, RewardWeights, observation_rows, reward  # importable here too

TERMINATED = ("reached", "collided", "unreachable", "error")
TRUNCATED = ("stuck", "timeout")
_SERIAL = itertools.count()


class ActionController(Controller):
    """The command a policy chose, as a controller: :attr:`command` is set before each step.

    It reads nothing (the lane senses for the policy), so a simulator that runs it casts no
    scan; its command is the policy's as it is (no arrival law: the action is what moves the
    robot, in :class:`~sidestep.envs.NavigateEnv` as in the vector environment's lanes). Not
    registered: it is not a controller a scenario could name."""

    name = "policy"
    summary = "the command a policy chose"
    arrival = False

    def __init__(self) -> None:
        super().__init__()
        self.command = np.zeros(2)

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        self.command = np.zeros(self.robot.dynamics.n_u)

    def compute(self, obs: Any) -> np.ndarray:
        self.info = None
        return self.command


# ------------------------------------------------------------------------------- the world
@dataclass(frozen=True)
class Robot:
    """The robot a policy drives: its dynamics, body radius (m) and range finder. It stays the
    same when a reset switches the world, so the spaces stay the same."""

    dynamics: Dynamics
    radius: float
    sensor: RangeFinder

    @property
    def low(self) -> np.ndarray:
        return np.asarray(self.dynamics.u_low, dtype=float)

    @property
    def high(self) -> np.ndarray:
        return np.asarray(self.dynamics.u_high, dtype=float)

    def command(self, action: np.ndarray) -> np.ndarray:
        """u = u_low + (a + 1)/2 · (u_high − u_low), ``a`` clipped to [−1, 1] (last axis)."""
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        return self.low + (a + 1.0) * 0.5 * (self.high - self.low)

    def action(self, command: np.ndarray) -> np.ndarray:
        """The action that maps onto ``command`` (the inverse of :meth:`command`)."""
        span = np.where(self.high > self.low, self.high - self.low, 1.0)
        return np.clip(2.0 * (np.asarray(command, dtype=float) - self.low) / span - 1.0, -1.0, 1.0)

    @property
    def scales(self) -> np.ndarray:
        """(max_speed, max_omega): the velocity's scale in the observation."""
        d = self.dynamics
        return np.array([float(d.max_speed), float(getattr(d, "max_omega", 1.0))])


def scenario_of(
    scenario: str | Path | Scenario | None = None,
    barn: int | str | None = None,
    forest: float | None = None,
    barn_file: str | Path | None = None,
    rng: np.random.Generator | None = None,
) -> Scenario:
    """The scenario one of the options names: ``scenario`` (a built-in name, a YAML file or a
    :class:`~sidestep.scenarios.Scenario`), ``barn`` (a world's index in ``barn_file``, or
    ``"random"``: one drawn from ``rng``) or ``forest`` (a density, discs per m²)."""
    from ..bench.suites import barn_scenario, forest_scenario, resolve_barn

    given = [
        k for k, v in (("scenario", scenario), ("barn", barn), ("forest", forest)) if v is not None
    ]
    if len(given) > 1:
        raise ParameterError(f"give one of scenario, barn, forest (got {', '.join(given)})")
    if isinstance(scenario, Scenario):
        return scenario
    if scenario is not None:
        return load(scenario)
    if barn is not None:
        path = str(resolve_barn(None if barn_file is None else str(barn_file)))
        from ..bench.suites import _barn

        n = len(_barn(path))
        if barn == "random":
            index = int((rng or np.random.default_rng()).integers(n))
        elif isinstance(barn, (int, np.integer)) and not isinstance(barn, bool) and 0 <= barn < n:
            index = int(barn)
        else:
            raise ParameterError(f"barn: a world index in [0, {n - 1}] or 'random', got {barn!r}")
        return barn_scenario(path, index)
    density = 0.15 if forest is None else forest
    if isinstance(density, bool) or not isinstance(density, (int, float)) or not density > 0:
        raise ParameterError(f"forest: a density (discs per m², > 0), got {forest!r}")
    return forest_scenario(float(density))


def robot_of(
    scenario: Scenario,
    robot: Mapping[str, Any] | Dynamics | None = None,
    sensor: Mapping[str, Any] | RangeFinder | None = None,
) -> Robot:
    """The robot: ``robot`` (a dynamics model, or a mapping of ``model``, its parameters and
    ``radius``) and ``sensor`` (a :class:`RangeFinder` or a mapping of its fields) over the
    first agent of ``scenario``."""
    a = scenario.agents[0]
    dyn, radius = a.dynamics, a.radius
    try:
        if isinstance(robot, Mapping):
            d = dict(robot)
            radius = d.pop("radius", radius)
            if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not radius > 0:
                raise Invalid("robot.radius", f"must be a number > 0, got {radius!r}")
            model = d.pop("model", None)
            if model is None and d:
                dyn = override(dyn, d, "robot")
            elif model is not None:
                if model not in MODELS:
                    raise Invalid(
                        "robot.model", f"unknown model {model!r} (known: {', '.join(MODELS)})"
                    )
                dyn = validate(MODELS[model], d, "robot")
        elif robot is not None:
            dyn = robot
        scan = next((s for s in a.sensors.values() if isinstance(s, RangeFinder)), RangeFinder())
        if isinstance(sensor, Mapping):
            scan = validate(RangeFinder, {**_fields(scan), **dict(sensor)}, "sensor")
        elif sensor is not None:
            scan = sensor
    except Invalid as e:
        raise ParameterError(str(e)) from None
    return Robot(dyn, float(radius), scan)


def _fields(spec: Spec) -> dict[str, Any]:
    return {k: getattr(spec, k) for k in type(spec).__pydantic_fields__}


# ------------------------------------------------------------------------------- a lane
class Lane:
    """One episode of ``scenario`` from ``seed``: a :class:`~sidestep.sim.loop.Simulator` whose
    agents (every agent of the scenario, each as ``robot``) are driven by actions.

    ``prior_map`` (``"world"``, ``"empty"`` or None) is the agents' map as in
    :meth:`Scenario.simulator`; ``sim`` overrides the scenario's settings."""

    def __init__(
        self,
        scenario: Scenario,
        robot: Robot,
        seed: int,
        sim: Mapping[str, Any] | None = None,
        prior_map: str | None = None,
    ) -> None:
        self.scenario, self.robot, self.seed = scenario, robot, seed
        self.serial = next(_SERIAL)  # tells one episode from the next
        try:
            cfg = override(scenario.sim, {**dict(sim or {}), "record_scans": False}, "sim")
        except Invalid as e:
            raise ParameterError(str(e)) from None
        world = scenario.world(seed)
        self.controllers = [ActionController() for _ in scenario.agents]
        agents = []
        for a, c in zip(scenario.agents, self.controllers):
            sensors = {k: s for k, s in a.sensors.items() if not isinstance(s, RangeFinder)}
            choice = a.map or prior_map
            known = (
                World(world.static, world.bounds)
                if choice == "world"
                else World((), world.extent())
                if choice == "empty"
                else None
            )
            agents.append(
                Agent(
                    controller=c,  # bare: the policy's action moves the robot (arrival False)
                    start=a.start.copy(),
                    goal=a.goal.copy(),
                    dynamics=robot.dynamics,
                    radius=robot.radius,
                    sensors={"scan": robot.sensor, **sensors},
                    goal_tolerance=a.goal_tolerance,
                    name=a.name,
                    prior_map=known,
                )
            )
        self.sim = Simulator(world, agents, cfg, seed, scenario=scenario.name)
        self.moving = bool(world.moving)
        self.span: tuple[float, float] | None = None  # x extent of world, start, goal (m)
        self.shifted: tuple[float, Geometry, Geometry] | None = None  # the vector env's layout
        self.n = len(agents)
        self.goals = np.array([a.goal for a in agents])
        self.distance = self.goal_distance()
        self.last_scan: np.ndarray | None = None  # (n, B) ranges of the latest scans
        self.last_scans: list = []  # the latest Scan of each agent

    def observations(self, goal_range: float) -> np.ndarray:
        """The observation rows (n, ·) of the lane's robots from their latest scans
        (:func:`.spaces.observation_rows`; ``goal_range``: the goal distance scaled to 1)."""
        assert self.last_scan is not None, "observations before the first sense()"
        return observation_rows(
            self.last_scan,
            self.robot.sensor.max_range,
            self.poses(),
            self.goals,
            self.velocities(),
            self.robot.scales,
            goal_range,
        )

    @property
    def world(self) -> World:
        return self.sim.world

    @property
    def t(self) -> float:
        return self.sim.t

    def poses(self) -> np.ndarray:
        return np.array([tr.x for tr in self.sim.tracks])

    def velocities(self) -> np.ndarray:
        return np.array([tr.vw for tr in self.sim.tracks])

    def statuses(self) -> list[str]:
        return [tr.status for tr in self.sim.tracks]

    def reasons(self) -> list[str]:
        return [tr.reason for tr in self.sim.tracks]

    def goal_distance(self) -> np.ndarray:
        p = self.poses()
        return np.hypot(self.goals[:, 0] - p[:, 0], self.goals[:, 1] - p[:, 1])

    def sensed_geometry(self) -> Geometry:
        """What the range finders see now: the inflated world and every agent's disc (each
        sensor skips its own), as the simulator's sensing builds it."""
        g = self.world.geometry(self.t, inflated=True)
        if self.n < 2:
            return g
        discs = Geometry.discs(
            self.poses()[:, :2], np.full(self.n, self.robot.radius), np.arange(self.n)
        )
        return Geometry.concat([g, discs])

    def sense(
        self, geometry: Geometry | None = None, offset: np.ndarray | None = None
    ) -> np.ndarray:
        """(n, B) ranges from the agents' poses; ``geometry`` (the lane's, or lanes merged
        with this one moved by ``offset``) defaults to :meth:`sensed_geometry`."""
        poses = self.poses()
        if offset is not None:
            poses[:, :2] += offset
        g = self.sensed_geometry() if geometry is None else geometry
        scans = self.robot.sensor.measure_batch(g, poses, self.sim.rng, np.arange(self.n))
        self.last_scans = scans
        self.last_scan = np.array([s.ranges for s in scans])
        return self.last_scan

    def step(self, actions: np.ndarray) -> np.ndarray:
        """Apply ``actions`` (n, n_u) in [−1, 1] for one ``dt``; the reward terms' raw parts:
        (n,) progress (m) of the agents that ran this step (0 for the others)."""
        commands = self.robot.command(np.asarray(actions, dtype=float).reshape(self.n, -1))
        if not np.all(np.isfinite(commands)):
            raise ValueError(f"actions must be finite, got {actions!r}")
        ran = np.array([s == RUNNING for s in self.statuses()])
        for c, u in zip(self.controllers, commands):
            c.command = u
        before = self.distance
        self.sim.step()
        self.distance = self.goal_distance()
        return np.where(ran, before - self.distance, 0.0)

    def metrics(self) -> list[dict[str, Any]]:
        """Every agent's episode metrics (``Episode.metrics()``) so far."""
        return [e.metrics() for e in self.sim.episodes()]


def options_scenario(options: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The world a reset's ``options`` name (``scenario``, ``barn``, ``forest``, ``barn_file``),
    or None; any other key is an error."""
    if not options:
        return None
    known = {"scenario", "barn", "forest", "barn_file"}
    bad = sorted(set(options) - known)
    if bad:
        raise ParameterError(
            f"reset options: unknown key {bad[0]!r} (known: {', '.join(sorted(known))})"
        )
    return {k: options[k] for k in known if k in options}


__all__ = [
    "TERMINATED",
    "TRUNCATED",
    "ActionController",
    "Lane",
    "ObservationScale",
    "RewardWeights",
    "Robot",
    "observation_rows",
    "reward",
    "robot_of",
    "scenario_of",
]
