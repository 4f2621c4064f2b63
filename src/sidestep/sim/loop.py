"""The closed loop, read like a block diagram (Mitjans 2014's VirtualArena structure):

    every step:  plan     = what is sensed and computed together      (:mod:`.plan`)
                 readings = sensor.measure(world, pose)               (:mod:`.sense`)
                 obs      = observe(t, pose, velocity, goal, readings) (controllers.observation)
                 u        = controller.compute(obs)                   (:mod:`.step`)
                 x⁺       = dynamics.step(x, u, dt)                   x(k+1) = f(x(k), u(k))
    then collision / goal / stuck / timeout checks                    (:mod:`.outcomes`).

Range finders with the same settings are cast together, in one call over agents and beams.
Agents whose controllers share a class with a vectorised law, its parameters and a unicycle
(:meth:`Controller.batch_key <sidestep.controllers.base.Controller.batch_key>`) are computed
together as well (``SimConfig.batch``): one :meth:`~sidestep.controllers.base.Controller.compute_batch`
call, one saturation and one exact integration of their arcs over the group, the same commands
and states as one by one to rounding.

Fixed step ``dt``; one ``numpy.random.Generator`` per run from its seed, so a run is
reproducible bit for bit. Other agents are discs to every agent's sensors.
"""

from __future__ import annotations

from dataclasses import asdict, is_dataclass
from typing import Any

import numpy as np

from ..controllers.observation import observe, observe_batch, scan_of
from ..sensors.range import ScanBatch
from ..world.obstacles import World
from .agent import Agent, Track
from .collision import SweptCheck
from .config import MAX_STEPS, RUNNING, TERMINAL, SimConfig  # noqa: F401 - importable from here
from .episode import Episode  # the closed loop's result, importable from here
from .outcomes import clearances, judge
from .plan import Batch, Plan, make_plan
from .real import PlantState, step_physics, step_real, timed, with_plant_scans
from .sense import Sensing, moving_states
from .step import command, command_batch, step


def _stack(rows: list[np.ndarray], width: int) -> np.ndarray:
    """Equal-length 1-D arrays as the rows of one (N, width) array."""
    return np.concatenate(rows).reshape(-1, width) if rows else np.zeros((0, width))


def physics(world: World, tracks: list[Track], cfg: SimConfig) -> Any:
    """The MuJoCo plant of a run whose plant's ``engine`` is ``mujoco`` (None otherwise): its
    robots differential drives at their tracks' start poses (:mod:`.mujoco_plant`)."""
    if cfg.plant.engine != "mujoco":
        return None
    from ..core.errors import ParameterError
    from ..robot.dynamics import DifferentialDrive, Unicycle
    from .mujoco_model import RobotBody
    from .mujoco_plant import MujocoPlant, check_engine

    for tr in tracks:
        a = tr.agent
        if not isinstance(a.dynamics, Unicycle | DifferentialDrive):
            raise ParameterError(
                f"plant engine mujoco: agent {a.name!r} is a {a.dynamics.name}; the MuJoCo "
                "robot is a differential drive (dynamics unicycle or differential_drive)"
            )
        check_engine(cfg.dt, cfg.plant, list(a.sensors.values()))
    robots = [RobotBody(tr.agent.radius, (tr.x[0], tr.x[1], tr.x[2])) for tr in tracks]
    return MujocoPlant(world, robots, cfg.plant)


class Simulator:
    """Runs agents in a world with a fixed step until every agent has ended.

    >>> sim = Simulator(world, [agent], SimConfig(dt=0.1), seed=0)
    >>> episode, = sim.run()
    """

    def __init__(
        self,
        world: World,
        agents: list[Agent],
        config: SimConfig | None = None,
        seed: int | None = 0,
        scenario: str = "",
    ) -> None:
        self.world = world
        self.agents = list(agents)
        for a in self.agents:
            a.check_readings()
        self.config = config or SimConfig()
        for a in self.agents:
            a.sensors = with_plant_scans(a.sensors, self.config.plant)
        # the plant of a robot (sim.real) where it is not the ideal loop's
        self.real = not self.config.plant.ideal or timed(self.agents)
        self.seed = seed
        self.scenario = scenario
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.t = 0.0
        self.k = 0
        self.tracks = [Track(a, i) for i, a in enumerate(self.agents)]
        self._planned: Plan | None = None
        self.radii = np.array([a.radius for a in self.agents], dtype=float)
        self.sensing = Sensing(self.world, self.radii)
        for a in self.agents:
            a.controller.reset(a.goal, a.model)
        self.sweep = SweptCheck(self.world)
        self.plants = [PlantState(tr, self.config.plant) for tr in self.tracks] if self.real else []
        self.physics = physics(self.world, self.tracks, self.config) if self.real else None
        c0 = clearances(self.tracks, self.radii, self.world.geometry(0.0, inflated=False))
        for tr, c in zip(self.tracks, c0):
            tr.clear.append(float(c))

    @property
    def done(self) -> bool:
        return all(tr.status != RUNNING for tr in self.tracks)

    def tick(self) -> None:
        """The clock one step on: k ← k + 1, t = k·dt (rounded to 1e-12 s, so that t never
        drifts from a multiple of dt)."""
        self.t = round((self.k + 1) * self.config.dt, 12)
        self.k += 1

    def _plan(self, active: list[Track]) -> Plan:
        """What a step of ``active`` senses and computes (:func:`.plan.make_plan`), kept while
        the same agents run."""
        key = tuple(tr.index for tr in active)
        if self._planned is None or self._planned.key != key:
            self._planned = make_plan(active, self.config)
        return self._planned

    # -------------------------------------------------------------------------------- step
    def step(self) -> None:
        """Advance every running agent by one step of ``dt``: sense, then each batch and each
        track computed alone observe, compute and move (:func:`.step.step`), then the clock
        and the checks."""
        active = [tr for tr in self.tracks if tr.status == RUNNING]
        if not active:
            return
        if self.real:
            x = _stack([tr.x for tr in self.tracks], 3)
            geom = self.sensing.geometry(self.t, x[:, :2])
            if self.physics is not None:
                step_physics(
                    self.tracks,
                    active,
                    self.plants,
                    self.physics,
                    geom,
                    self.t,
                    self.config,
                    self.rng,
                )
            for tr in active if self.physics is None else ():
                step_real(tr, self.plants[tr.index], geom, self.t, self.config, self.rng)
            self.tick()
            self._check(active, x)
            return
        plan = self._plan(active)
        x = _stack([tr.x for tr in self.tracks], 3)  # every state (and goal), gathered once
        many = plan.batches or len(active) >= 8
        goal = _stack([tr.agent.goal for tr in self.tracks], 2) if many else None
        readings, casts = self.sensing.sense(plan, active, x, self.t, self.rng)
        for b in plan.batches:
            assert goal is not None, "a step with batches gathers the goals"
            self._step_batch(b, readings, casts, x[b.index], goal[b.index])
        for tr in plan.singles:
            self._step_alone(tr, readings[tr.index])
        self.tick()
        self._check(active, x if many else None, goal)

    def _step_batch(
        self,
        b: Batch,
        readings: dict[int, dict[str, Any]],
        casts: list[ScanBatch | None],
        x: np.ndarray,
        goal: np.ndarray,
    ) -> None:
        """One step of a batch: its observations side by side, its commands by one
        compute_batch call, then :func:`.step.step` over the batch; where the call fails each
        track is computed alone (its controller's own error ends its own run). ``x``,
        ``goal``: the batch's states (N, 3) and goals (N, 2)."""
        cfg = self.config
        trs = b.tracks
        scan = None
        if b.scan_key is not None:
            sb = casts[b.cast]
            assert sb is not None, "a batch's range finder is cast"
            scan = sb if b.rows is None else sb.take(b.rows)
        obs = observe_batch(
            self.t,
            x,
            _stack([tr.vw for tr in trs], 2),
            goal,
            cfg.dt,
            scan,
            np.array([tr.agent.goal_tolerance for tr in trs], dtype=float),
        )
        u, elapsed = command_batch(b.cls, b.controllers, obs, b.dynamics.n_u)
        if u is None:
            for tr in trs:
                r = readings[tr.index]
                if b.scan_key is not None and b.scan_key not in r:
                    sb, planned = casts[b.cast], self._planned
                    assert sb is not None and planned is not None, "the batch's scans are cast"
                    r[b.scan_key] = sb.scan(planned.casts[b.cast].rows[tr.index])
                self._step_alone(tr, r)
            return
        key = b.scan_key
        scans = (
            [readings[tr.index][key] for tr in trs]
            if cfg.record_scans and scan is not None and key is not None
            else None
        )
        step(
            trs,
            u,
            cfg.dt,
            x=x,
            compute_time=elapsed / len(trs),
            scans=scans,
            record_info=cfg.record_info,
        )

    def _step_alone(self, tr: Track, r: dict[str, Any]) -> None:
        """One step of a track computed alone: its observation (what its controller declares
        it reads), its controller's command, then :func:`.step.step`."""
        cfg = self.config
        a = tr.agent
        obs = observe(
            self.t,
            tr.x,
            tr.vw,
            a.goal,
            cfg.dt,
            r,
            needs=a.controller.needs,
            goal_tolerance=a.goal_tolerance,
            map=a.prior_map,
            obstacles=(
                moving_states(self.world, self.t) if "obstacles" in a.controller.needs else None
            ),
        )
        u, elapsed = command(tr, obs)
        if u is None:
            return
        scan = scan_of(r) if cfg.record_scans else None
        step([tr], u[None], cfg.dt, compute_time=elapsed, scans=[scan], record_info=cfg.record_info)

    def _check(
        self, active: list[Track], x0: np.ndarray | None = None, goal: np.ndarray | None = None
    ) -> None:
        """The end-of-step checks (:mod:`.outcomes`) of the tracks of ``active`` still running
        (``x0``, ``goal``: every track's state at the start of the step and its goal; None:
        the swept check and the outcome rule read them from the tracks)."""
        cfg = self.config
        active = [tr for tr in active if tr.status == RUNNING]
        if not active:
            return
        g1 = self.world.geometry(self.t, inflated=False)
        every = _stack([tr.x for tr in self.tracks], 3)[:, :2]
        idx = None if len(active) == len(self.tracks) else [tr.index for tr in active]
        pos = every if idx is None else every[idx]
        cs = clearances(active, self.radii, g1, pos, every)
        t0 = round((self.k - 1) * cfg.dt, 12)  # the start of this step, as self.t was
        chord = None
        if x0 is not None:
            p0 = x0[:, :2] if idx is None else x0[idx, :2]
            chord = np.hypot(pos[:, 0] - p0[:, 0], pos[:, 1] - p0[:, 1])
        swept = self.sweep.contacts(self.tracks, active, t0, cfg.dt, g1, cs, chord=chord)
        if goal is None:  # a few tracks: each distance to the goal in judge
            for tr, c in zip(active, cs.tolist()):
                judge(tr, c, swept.get(tr.index), self.t, cfg)
            return
        goal = goal if idx is None else goal[idx]
        d = np.hypot(goal[:, 0] - pos[:, 0], goal[:, 1] - pos[:, 1])  # each to its goal
        for tr, c, dk in zip(active, cs.tolist(), d.tolist()):
            judge(tr, c, swept.get(tr.index), self.t, cfg, dk)

    def run(self) -> list[Episode]:
        """Step until every agent has ended; one :class:`Episode` per agent."""
        while not self.done:
            self.step()
        return self.episodes()

    def episodes(self) -> list[Episode]:
        """One :class:`Episode` per agent, in the scenario's order, of the steps taken so far.

        Called after :meth:`run` (which returns it) or at any point of a run stepped by hand:
        the time, state, input, compute-time and clearance arrays are copies, which stepping on
        leaves as they are; an agent still running is reported as ``timeout`` with the reason
        "simulation stopped". The controller's ``stats()`` go into ``extra``, with
        ``path_length_ratio`` when ``SimConfig.path_ratio`` is set.
        """
        out = []
        for tr in self.tracks:
            a = tr.agent
            n_u = a.dynamics.n_u
            k = len(tr.us)
            p = a.controller.params
            params = asdict(p) if is_dataclass(p) and not isinstance(p, type) else {}
            out.append(
                Episode(
                    agent=a.name,
                    controller=a.controller.name,
                    params=params,
                    goal=a.goal.copy(),
                    radius=a.radius,
                    goal_tolerance=a.goal_tolerance,
                    dt=self.config.dt,
                    seed=self.seed,
                    t=np.arange(len(tr.xs)) * self.config.dt,
                    x=np.array(tr.xs),
                    u=np.array(tr.us).reshape(k, n_u),
                    vw=np.array(tr.vws).reshape(k, 2),
                    compute_time=np.array(tr.ct),
                    clearance=np.array(tr.clear),
                    status=tr.status if tr.status != RUNNING else "timeout",
                    reason=tr.reason or "simulation stopped",
                    scans=tr.scans if self.config.record_scans else None,
                    info=tr.infos if self.config.record_info else None,
                    scenario=self.scenario,
                    extra=dict(a.controller.stats())
                    | (tr.collision.record() if tr.collision is not None else {}),
                    interventions=np.array(tr.interventions) if tr.interventions else None,
                )
            )
            if self.real:
                name = self.config.plant.name
                out[-1].extra["plant"] = "custom" if name == "ideal" else name
            if self.config.path_ratio:
                from .episode import path_length_ratio

                out[-1].extra["path_length_ratio"] = path_length_ratio(out[-1], self.world)
        return out
