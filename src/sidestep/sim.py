"""The closed loop, read like a block diagram (the seed's VirtualArena structure):

    for each agent:  reading = sensor.measure(world, pose)        (RangeFinder, ProximitySensor)
                     u       = controller.compute(observation)
                     x⁺      = dynamics.step(x, u, dt)            x(k+1) = f(x(k), u(k))
    then collision / goal / stuck / timeout checks.

Fixed step ``dt``; one ``numpy.random.Generator`` per run from its seed, so a run is
reproducible bit for bit. Other agents are discs to every agent's sensors.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, is_dataclass
from typing import Any

import numpy as np
from pydantic import model_validator

from .collision import SweptCheck
from .controllers.base import Controller, ControllerFailure, Observation
from .dynamics import Dynamics, RobotModel, Unicycle
from .episode import Episode  # noqa: F401 - the closed loop's result, importable from here
from .errors import ParameterError
from .geometry import Geometry, clearance
from .outcomes import stuck_reason
from .params import Spec, param, params_model
from .sensors import Proximity, ProximitySensor, RangeFinder, Scan
from .world import World

TERMINAL = ("reached", "collided", "stuck", "timeout", "unreachable", "error")
RUNNING = "running"
MAX_STEPS = 1_000_000  # steps of one run: more is a typo in dt or t_max, and would not end


@params_model
class SimConfig(Spec):
    """Simulation settings (validated on construction: ``dt`` must not exceed ``t_max``)."""

    dt: float = param(0.1, "time step (s)", gt=0)
    t_max: float = param(60.0, "time limit (s): the run ends 'timeout'", gt=0)
    stuck_window: float = param(
        10.0, "window (s): no progress toward the goal, nor any the controller vouches for "
        "(Controller.progress), for this long ends the run 'stuck'", gt=0,
    )
    stuck_progress: float = param(
        0.05, "progress (m) the closest distance to the goal, or the controller's vouched "
        "progress, must gain within the window", ge=0,
    )
    record_scans: bool = param(True, "keep every scan in the episode (for plots)")
    record_info: bool = param(False, "keep controller.info (a new object each step) at every step")
    path_ratio: bool = param(
        False, "add path_length_ratio (path over the shortest disc path, computed once per world)"
    )

    @model_validator(mode="after")
    def _dt_within_t_max(self) -> SimConfig:
        if self.dt > self.t_max:
            raise ValueError(f"dt ({self.dt:g} s) must not exceed t_max ({self.t_max:g} s)")
        if self.t_max / self.dt > MAX_STEPS:
            raise ValueError(f"t_max / dt = {self.t_max / self.dt:.3g} steps; at most {MAX_STEPS:,}")
        return self


@dataclass(eq=False)
class Agent:
    """A robot: dynamics, a body of ``radius`` m, sensors, a controller, a start and a goal.

    ``prior_map`` (a :class:`~sidestep.world.World` or an
    :class:`~sidestep.planning.OccupancyGrid`) is what the robot knows of the world in advance;
    it reaches the controller as ``Observation.map`` (None, the default, means no map).
    """

    controller: Controller
    start: np.ndarray
    goal: np.ndarray
    dynamics: Dynamics = field(default_factory=Unicycle)
    radius: float = 0.2
    sensors: dict[str, RangeFinder | ProximitySensor] = field(default_factory=dict)
    goal_tolerance: float = 0.1
    name: str = "robot"
    footprint: tuple[tuple[float, float], ...] | None = None
    prior_map: Any = None  # a World or OccupancyGrid known in advance, passed as Observation.map

    def __post_init__(self) -> None:
        self.start = np.asarray(self.start, dtype=float).reshape(3)
        self.goal = np.asarray(self.goal, dtype=float).reshape(-1)[:2]

    def readings(self) -> frozenset[str]:
        """What this agent can give its controller: ``scan`` (a RangeFinder), ``proximity``
        (a ProximitySensor), ``map`` (a prior map)."""
        kinds = {"scan" if isinstance(s, RangeFinder) else "proximity" for s in self.sensors.values()}
        return frozenset(kinds | ({"map"} if self.prior_map is not None else set()))

    def check_readings(self) -> None:
        """Refuse a controller that needs a reading this agent lacks (before any run)."""
        missing = sorted(self.controller.needs - self.readings())
        if missing:
            how = {"scan": "a RangeFinder in sensors (scenario: sensors: {scan: {}})",
                   "proximity": "a ProximitySensor in sensors (scenario: sensors: {proximity: {}})",
                   "map": "a prior map (prior_map=, scenario agent key map: world, or --map world)"}
            raise ParameterError(
                f"agent {self.name!r}: controller {self.controller.name!r} with these parameters "
                f"reads {', '.join(missing)}, which the agent lacks; give it "
                + "; ".join(how[m] for m in missing))

    @property
    def model(self) -> RobotModel:
        return RobotModel(self.dynamics, self.radius, self.footprint)


class _Track:
    """Per-agent bookkeeping during a run."""

    def __init__(self, agent: Agent, index: int) -> None:
        self.agent = agent
        self.index = index
        self.x = agent.start.copy()
        self.vw = np.zeros(2)
        self.xs = [self.x.copy()]
        self.us: list[np.ndarray] = []
        self.vws: list[np.ndarray] = []
        self.ct: list[float] = []
        self.clear: list[float] = []
        self.scans: list[Scan] = []
        self.infos: list[Any] = []
        self.interventions: list[str] = []  # a collision monitor's zone at every step
        self.status = RUNNING
        self.reason = ""
        d = float(np.hypot(*(agent.goal - self.x[:2])))
        self.best = d
        self.best_t = 0.0
        self.vouched = 0.0  # the controller's progress() when the stuck clock last restarted
        self.x_before = self.x.copy()  # the pose at the start of the latest step

    def end(self, status: str, reason: str) -> None:
        if self.status == RUNNING:
            self.status, self.reason = status, reason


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
        self.seed = seed
        self.scenario = scenario
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.t = 0.0
        self.k = 0
        self.tracks = [_Track(a, i) for i, a in enumerate(self.agents)]
        for a in self.agents:
            a.controller.reset(a.goal, a.model)
        self._sweep = SweptCheck(self.world)
        c0 = self._clearances(self.tracks, self.world.geometry(0.0, inflated=False))
        for tr, c in zip(self.tracks, c0):
            tr.clear.append(float(c))

    @property
    def done(self) -> bool:
        return all(tr.status != RUNNING for tr in self.tracks)

    # ---------------------------------------------------------------------------- geometry
    def _agent_geometry(self) -> Geometry | None:
        if len(self.tracks) < 2:
            return None
        pos = np.array([tr.x[:2] for tr in self.tracks])
        radii = np.array([tr.agent.radius for tr in self.tracks])
        return Geometry.discs(pos, radii, np.arange(len(self.tracks)))

    def _clearances(self, tracks: list[_Track], true_geom: Geometry) -> np.ndarray:
        """Signed distance from each agent's body to the nearest obstacle or other agent."""
        pos = np.array([tr.x[:2] for tr in tracks])
        rad = np.array([tr.agent.radius for tr in tracks])
        c = clearance(pos, true_geom) - rad
        if len(self.tracks) > 1:
            every = np.array([o.x[:2] for o in self.tracks])
            every_r = np.array([o.agent.radius for o in self.tracks])
            d = np.hypot(pos[:, None, 0] - every[None, :, 0], pos[:, None, 1] - every[None, :, 1])
            d = d - every_r[None, :] - rad[:, None]
            d[np.arange(len(tracks)), [tr.index for tr in tracks]] = np.inf
            c = np.minimum(c, d.min(axis=1))
        return c

    # -------------------------------------------------------------------------------- step
    def _sense(self, active: list[_Track]) -> dict[int, dict[str, Any]]:
        sensed_world = self.world.geometry(self.t, inflated=True)
        agents_geom = self._agent_geometry()
        geom = sensed_world if agents_geom is None else Geometry.concat([sensed_world, agents_geom])
        readings: dict[int, dict[str, Any]] = {tr.index: {} for tr in active}
        # range finders with the same settings are cast together, vectorised over agents
        groups: dict[tuple[str, RangeFinder], list[_Track]] = {}
        for tr in active:
            needs = tr.agent.controller.needs
            for key, s in tr.agent.sensors.items():
                # a sensor nobody reads is not simulated (scans are kept for plots if asked)
                kind = "scan" if isinstance(s, RangeFinder) else "proximity"
                if kind not in needs and not (kind == "scan" and self.config.record_scans):
                    continue
                if isinstance(s, RangeFinder):
                    groups.setdefault((key, s), []).append(tr)
                else:
                    readings[tr.index][key] = s.measure(geom, tr.x, self.t, self.rng, tr.index)
        for (key, s), trs in groups.items():
            poses = np.array([tr.x for tr in trs])
            scans = s.measure_batch(geom, poses, self.rng, [tr.index for tr in trs])
            for tr, sc in zip(trs, scans):
                readings[tr.index][key] = sc
        return readings

    def step(self) -> None:
        """Advance every running agent by one step of ``dt``."""
        cfg = self.config
        active = [tr for tr in self.tracks if tr.status == RUNNING]
        if not active:
            return
        readings = self._sense(active)
        for tr in active:
            a = tr.agent
            r = readings[tr.index]
            scan = r.get("scan")
            prox = next((v for v in r.values() if isinstance(v, Proximity)), None)
            if scan is None:
                scan = next((v for v in r.values() if isinstance(v, Scan)), None)
            needs = a.controller.needs  # a controller sees only what it declares
            obs = Observation(
                t=self.t, pose=tr.x.copy(), velocity=tr.vw.copy(), goal=a.goal.copy(),
                dt=cfg.dt, scan=scan if "scan" in needs else None,
                proximity=prox if "proximity" in needs else None,
                map=a.prior_map if "map" in needs else None, goal_tolerance=a.goal_tolerance,
            )
            t0 = time.perf_counter()
            try:
                u = np.asarray(a.controller.compute(obs), dtype=float)
            except ControllerFailure as e:
                tr.end(e.status, f"{type(e).__name__}: {e}")
                continue
            except Exception as e:  # noqa: BLE001 - a failing controller ends its episode only
                tr.end("error", f"controller raised {type(e).__name__}: {e}")
                continue
            elapsed = time.perf_counter() - t0
            if u.shape != (a.dynamics.n_u,) or not np.all(np.isfinite(u)):
                tr.end("error", f"controller returned a non-finite or ill-shaped command {u!r}")
                continue
            u = a.dynamics.clip(u)
            tr.us.append(u)
            tr.vw = np.array(a.dynamics.to_unicycle(tr.x, u))
            tr.vws.append(tr.vw)
            tr.ct.append(elapsed)
            if cfg.record_scans and scan is not None:
                tr.scans.append(scan)
            if cfg.record_info:
                tr.infos.append(a.controller.info)  # made afresh by each compute: no copy
            act = getattr(a.controller, "intervention", None)  # a CollisionMonitor's zone
            if act is not None:
                tr.interventions.append(act)
            tr.x_before = tr.x.copy()
            tr.x = a.dynamics.step(tr.x, u, cfg.dt)
            tr.xs.append(tr.x.copy())
        self.t = round((self.k + 1) * cfg.dt, 12)
        self.k += 1
        self._check(active)

    def _check(self, active: list[_Track]) -> None:
        cfg = self.config
        active = [tr for tr in active if tr.status == RUNNING]
        if not active:
            return
        g1 = self.world.geometry(self.t, inflated=False)
        cs = self._clearances(active, g1)
        t0 = round((self.k - 1) * cfg.dt, 12)  # the start of this step, as self.t was
        swept = self._sweep.contacts(self.tracks, active, t0, cfg.dt, g1, cs)
        for tr, c in zip(active, cs):
            self._judge(tr, float(c), swept.get(tr.index))

    def _judge(self, tr: _Track, c: float, contact: str | None) -> None:
        """The end-of-step outcome of one running track: its clearance ``c`` (m) at the end of
        the step and the swept check's ``contact`` (its reason, or None): collided, reached,
        stuck (no progress toward the goal, nor any the controller vouches for, for
        ``stuck_window`` s; the reason says what the robot did) or timeout."""
        cfg = self.config
        a = tr.agent
        tr.clear.append(c)
        d = float(np.hypot(*(a.goal - tr.x[:2])))
        if contact is not None:
            tr.end("collided", contact)
        elif c < 0:
            tr.end("collided", f"collision at t={self.t:.2f} s, x=({tr.x[0]:.2f}, {tr.x[1]:.2f})")
        elif d <= a.goal_tolerance:
            tr.end("reached", f"goal reached at t={self.t:.2f} s")
        elif d < tr.best - cfg.stuck_progress:
            tr.best, tr.best_t = d, self.t
        if tr.status != RUNNING:
            return
        vouched = a.controller.progress()
        if vouched is not None and vouched >= tr.vouched + cfg.stuck_progress:
            tr.vouched, tr.best_t = vouched, self.t
        if self.t - tr.best_t >= cfg.stuck_window:
            window = np.array(tr.xs[-(int(round(cfg.stuck_window / cfg.dt)) + 1):])
            tr.end(
                "stuck",
                f"no progress toward the goal for {cfg.stuck_window:g} s "
                f"(closest {tr.best:.2f} m, now {d:.2f} m): {stuck_reason(window, a.goal)}",
            )
        elif self.t >= cfg.t_max - 1e-9:
            tr.end("timeout", f"time limit {cfg.t_max:g} s reached {d:.2f} m from the goal")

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
            params = asdict(a.controller.params) if is_dataclass(a.controller.params) else {}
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
                    extra=dict(a.controller.stats()),
                    interventions=np.array(tr.interventions) if tr.interventions else None,
                )
            )
            if self.config.path_ratio:
                from .metrics import path_length_ratio

                out[-1].extra["path_length_ratio"] = path_length_ratio(out[-1], self.world)
        return out
