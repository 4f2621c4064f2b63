"""The closed loop, read like a block diagram (the seed's VirtualArena structure):

    for each agent:  reading = sensor.measure(world, pose)        (RangeFinder, ProximitySensor)
                     u       = controller.compute(observation)
                     x⁺      = dynamics.step(x, u, dt)            x(k+1) = f(x(k), u(k))
    then collision / goal / stuck / timeout checks.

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

import time
from dataclasses import asdict, dataclass, is_dataclass, replace
from typing import Any

import numpy as np

from ..controllers.base import (
    ControllerFailure,
    Observation,
    ObservationBatch,
)
from ..robot.dynamics import unicycle_steps
from ..sensors.range import Proximity, ProximitySensor, RangeFinder, Scan, ScanBatch
from ..world.geometry import Geometry, clearance, disc_clearance
from ..world.obstacles import World
from .agent import Agent, Track
from .collision import SweptCheck
from .config import MAX_STEPS, RUNNING, TERMINAL, SimConfig  # noqa: F401 - importable from here
from .episode import Episode  # noqa: F401 - the closed loop's result, importable from here
from .outcomes import stuck_reason


class _Batch:
    """Running tracks whose controllers :meth:`Controller.compute_batch` computes together:
    one class, its parameters and dynamics, and the scan of one range finder (``scan_key``)."""

    def __init__(self, tracks: list[Track], scan_key: str | None) -> None:
        self.tracks = tracks
        self.controllers = [tr.agent.controller for tr in tracks]
        self.cls = type(self.controllers[0])
        self.dynamics = tracks[0].agent.dynamics
        self.scan_key = scan_key
        self.sensor = None if scan_key is None else tracks[0].agent.sensors[scan_key]
        self.cast = -1  # its cast among the plan's
        self.rows: np.ndarray | None = None  # the batch's rows of the cast (None: all, in order)
        self.index = np.array([tr.index for tr in tracks], dtype=np.int64)


@dataclass
class _Plan:
    """What a step of the running agents ``key`` senses and computes (see Simulator._plan)."""

    key: tuple[int, ...]
    batches: list[_Batch]
    singles: list[Track]
    proximity: list[tuple[Track, str, ProximitySensor]]
    casts: list[tuple[str, RangeFinder, list[Track], np.ndarray, list[bool]]]
    rows: list[dict[int, int]]  # each cast's row of each track (by its index)


def _stack(rows: list[np.ndarray], width: int) -> np.ndarray:
    """Equal-length 1-D arrays as the rows of one (N, width) array."""
    return np.concatenate(rows).reshape(-1, width) if rows else np.zeros((0, width))


def _plain(s: RangeFinder) -> bool:
    """Whether a range finder's scans are its cast (:meth:`RangeFinder.cast_batch`): a subclass
    that overrides ``measure_batch`` (one that rounds them as a LaserScan sends them) is asked
    for its scans instead, and its agents are computed alone."""
    return type(s).measure_batch is RangeFinder.measure_batch


def _scan_key(agent: Agent) -> str | None:
    """The sensor whose scan the agent's controller reads, as :meth:`Simulator.step` picks it
    (``scan``, else the one range finder); None where that is not one range finder."""
    s = agent.sensors.get("scan")
    if s is not None:
        return "scan" if isinstance(s, RangeFinder) else None
    keys = [k for k, s in agent.sensors.items() if isinstance(s, RangeFinder)]
    return keys[0] if len(keys) == 1 else None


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
        self.tracks = [Track(a, i) for i, a in enumerate(self.agents)]
        self._planned: _Plan | None = None
        self._sensed_last: tuple[Geometry, Geometry] | None = None
        self._radii = np.array([a.radius for a in self.agents], dtype=float)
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
    def _agent_geometry(self, pos: np.ndarray | None = None) -> Geometry | None:
        if len(self.tracks) < 2:
            return None
        if pos is None:
            pos = np.array([tr.x[:2] for tr in self.tracks])
        return Geometry.discs(pos, self._radii, np.arange(len(self.tracks)))

    def _sensed_geometry(self, pos: np.ndarray) -> Geometry:
        """The sensed world at ``self.t`` with the agents' discs at ``pos`` (N, 2): the world's
        arrays and the discs' owners and ids are the same from step to step, so only the
        circles are joined anew (Geometry.concat's arrays, with fewer copies)."""
        world = self.world.geometry(self.t, inflated=True)
        if len(self.tracks) < 2:
            return world
        last = self._sensed_last
        if last is None or last[0] is not world:
            geom = Geometry.concat([world, self._agent_geometry(pos)])
            self._sensed_last = (world, geom)
            return geom
        circ = np.column_stack([pos, self._radii])
        return replace(last[1], circles=np.concatenate([world.circles, circ]),
                       ray_circles=np.concatenate([world.ray_circles, circ]))

    def _clearances(self, tracks: list[Track], true_geom: Geometry,
                    pos: np.ndarray | None = None, every: np.ndarray | None = None) -> np.ndarray:
        """Signed distance from each agent's body to the nearest obstacle or other agent
        (``pos``: the tracks' positions, ``every``: all agents', gathered here where None)."""
        if pos is None:
            pos = np.array([tr.x[:2] for tr in tracks])
        every_r = self._radii
        rad = every_r[[tr.index for tr in tracks]]
        c = clearance(pos, true_geom) - rad
        if len(self.tracks) > 1:
            if every is None:
                every = np.array([o.x[:2] for o in self.tracks])
            own = np.array([tr.index for tr in tracks], dtype=np.int64)
            c = np.minimum(c, disc_clearance(pos, rad, own, every, every_r))
        return c

    # -------------------------------------------------------------------------------- step
    def _sense(self, active: list[Track], x: np.ndarray | None = None,
               plan: _Plan | None = None) -> tuple[dict[int, dict[str, Any]], list[ScanBatch | None]]:
        """Every running agent's readings, and the scans of each range finder of the plan's
        casts as one :class:`ScanBatch` (None for one with its own ``measure_batch``). The scan
        objects of an agent computed in a batch are not made unless scans are recorded (the
        batch reads its rows). ``x``: every track's state (N, 3), gathered here where None;
        ``plan``: :meth:`_plan`'s."""
        plan = plan or self._plan(active)
        if x is None:
            x = _stack([tr.x for tr in self.tracks], 3)
        geom = self._sensed_geometry(x[:, :2])
        readings: dict[int, dict[str, Any]] = {tr.index: {} for tr in active}
        for tr, key, s in plan.proximity:
            readings[tr.index][key] = s.measure(geom, tr.x, self.t, self.rng, tr.index)
        casts: list[ScanBatch | None] = []
        for key, s, trs, ids, lazy in plan.casts:
            if not _plain(s):  # a range finder that shapes its scans: its own measure_batch
                for tr, sc in zip(trs, s.measure_batch(geom, x[ids], self.rng, ids)):
                    readings[tr.index][key] = sc
                casts.append(None)
                continue
            sb = s.cast_batch(geom, x[ids], self.rng, ids)
            casts.append(sb)
            for k, tr in enumerate(trs):
                if not lazy[k]:
                    readings[tr.index][key] = sb.scan(k)
        return readings, casts

    def _plan(self, active: list[Track]) -> _Plan:
        """What a step of ``active`` senses and computes (kept while the same agents run): the
        proximity sensors, the range finders cast together (with the agents whose scan
        objects are not made), the batches and the tracks computed alone."""
        key = tuple(tr.index for tr in active)
        if self._planned is not None and self._planned.key == key:
            return self._planned
        cfg = self.config
        groups: dict[tuple, list[Track]] = {}
        singles = []
        for tr in active:
            k = self._batch_key(tr) if cfg.batch else None
            if k is None:
                singles.append(tr)
            else:
                groups.setdefault(k, []).append(tr)
        batches = []
        for k, trs in groups.items():
            if len(trs) < 2:
                singles.extend(trs)
            else:
                batches.append(_Batch(trs, k[-2]))
        singles.sort(key=lambda tr: tr.index)
        lazy = set() if cfg.record_scans else \
            {(tr.index, b.scan_key) for b in batches if b.scan_key is not None for tr in b.tracks}
        # range finders with the same settings are cast together, vectorised over agents
        rf: dict[tuple[str, RangeFinder], list[Track]] = {}
        proximity = []
        for tr in active:
            needs = tr.agent.controller.needs
            for skey, s in tr.agent.sensors.items():
                # a sensor nobody reads is not simulated (scans are kept for plots if asked)
                kind = "scan" if isinstance(s, RangeFinder) else "proximity"
                if kind not in needs and not (kind == "scan" and cfg.record_scans):
                    continue
                if isinstance(s, RangeFinder):
                    rf.setdefault((skey, s), []).append(tr)
                else:
                    proximity.append((tr, skey, s))
        casts = [(skey, s, trs, np.array([tr.index for tr in trs], dtype=np.int64),
                  [(tr.index, skey) in lazy for tr in trs])
                 for (skey, s), trs in rf.items()]
        rows = [{tr.index: k for k, tr in enumerate(trs)} for trs in rf.values()]
        where = {sk: i for i, sk in enumerate(rf)}
        for b in batches:
            if b.scan_key is not None:
                b.cast = where[b.scan_key, b.sensor]
                row = rows[b.cast]
                r = [row[tr.index] for tr in b.tracks]
                b.rows = None if r == list(range(len(row))) else np.array(r)
        self._planned = _Plan(key, batches, singles, proximity, casts, rows)
        return self._planned

    @staticmethod
    def _batch_key(tr: Track) -> tuple | None:
        """What agents computed together share (Controller.batch_key, the scan's sensor);
        None: computed alone (no vectorised law, a reading beside the scan, several range
        finders without one named ``scan``, a range finder with its own ``measure_batch``, a
        controller whose robot is not the agent's)."""
        a = tr.agent
        c = a.controller
        if c.robot.dynamics is not a.dynamics or c.robot.radius != a.radius:
            return None
        k = type(c).batch_key(c)
        needs = c.needs
        if k is None or not needs <= {"scan"}:
            return None
        key = _scan_key(a) if "scan" in needs else None
        if "scan" in needs and (key is None or not _plain(a.sensors[key])):
            return None
        return (*k, key, None if key is None else a.sensors[key])

    def step(self) -> None:
        """Advance every running agent by one step of ``dt``."""
        cfg = self.config
        active = [tr for tr in self.tracks if tr.status == RUNNING]
        if not active:
            return
        plan = self._plan(active)
        x = _stack([tr.x for tr in self.tracks], 3)  # every state (and goal), gathered once
        many = plan.batches or len(active) >= 8
        goal = _stack([tr.agent.goal for tr in self.tracks], 2) if many else None
        readings, casts = self._sense(active, x, plan)
        for b in plan.batches:
            self._step_batch(b, readings, casts, x[b.index], goal[b.index])
        for tr in plan.singles:
            self._step_one(tr, readings[tr.index])
        self.t = round((self.k + 1) * cfg.dt, 12)
        self.k += 1
        self._check(active, x if many else None, goal)

    def _step_batch(self, b: _Batch, readings: dict[int, dict[str, Any]],
                    casts: list[ScanBatch | None], x: np.ndarray, goal: np.ndarray) -> None:
        """One step of a batch: its commands by one compute_batch call, saturated and
        integrated over the batch; where the call raises or returns no (N, n_u) array, each
        track is computed alone (its controller's own error ends its own run). ``x``, ``goal``:
        the batch's states (N, 3) and goals (N, 2)."""
        cfg = self.config
        trs, dyn = b.tracks, b.dynamics
        scan = None
        if b.scan_key is not None:
            sb = casts[b.cast]
            scan = sb if b.rows is None else sb.take(b.rows)
        obs = ObservationBatch(
            t=self.t, pose=x, velocity=_stack([tr.vw for tr in trs], 2),
            goal=goal, dt=cfg.dt, scan=scan,
            goal_tolerance=np.array([tr.agent.goal_tolerance for tr in trs], dtype=float))
        t0 = time.perf_counter()
        try:
            u = np.asarray(b.cls.compute_batch(b.controllers, obs, grouped=True), dtype=float)
        except Exception:  # noqa: BLE001 - computed again one by one, where errors are judged
            u = None
        elapsed = time.perf_counter() - t0
        if u is None or u.shape != (len(trs), dyn.n_u):
            for tr in trs:
                r = readings[tr.index]
                if b.scan_key is not None and b.scan_key not in r:
                    r[b.scan_key] = casts[b.cast].scan(self._planned.rows[b.cast][tr.index])
                self._step_one(tr, r)
            return
        bad = ~np.isfinite(u).all(axis=1)
        uc = dyn.clip(u)
        vw = uc.copy()  # a unicycle's input is its (v, ω)
        x1 = unicycle_steps(x, uc, cfg.dt)  # each row as Unicycle.step moves one robot
        share = elapsed / len(trs)
        scans = cfg.record_scans and scan is not None
        for k, (tr, c, uk, vk, xk) in enumerate(zip(trs, b.controllers, uc, vw, x1)):
            if bad[k]:
                tr.end("error", f"controller returned a non-finite or ill-shaped command {u[k]!r}")
                continue
            tr.us.append(uk)
            tr.vw = vk
            tr.vws.append(vk)
            tr.ct.append(share)
            if scans:
                tr.scans.append(readings[tr.index][b.scan_key])
            if cfg.record_info:
                tr.infos.append(c.info)
            act = getattr(c, "intervention", None)
            if act is not None:
                tr.interventions.append(act)
            tr.x_before = tr.x
            tr.x = xk
            tr.xs.append(xk)

    def _step_one(self, tr: Track, r: dict[str, Any]) -> None:
        """One step of a track computed alone: its observation, its controller's command,
        saturated, recorded and integrated."""
        cfg = self.config
        a = tr.agent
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
            return
        except Exception as e:  # noqa: BLE001 - a failing controller ends its episode only
            tr.end("error", f"controller raised {type(e).__name__}: {e}")
            return
        elapsed = time.perf_counter() - t0
        if u.shape != (a.dynamics.n_u,) or not np.all(np.isfinite(u)):
            tr.end("error", f"controller returned a non-finite or ill-shaped command {u!r}")
            return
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

    def _check(self, active: list[Track], x0: np.ndarray | None = None,
               goal: np.ndarray | None = None) -> None:
        """The end-of-step checks of the tracks of ``active`` still running (``x0``, ``goal``:
        every track's state at the start of the step and its goal; None: the swept check and
        the outcome rule read them from the tracks)."""
        cfg = self.config
        active = [tr for tr in active if tr.status == RUNNING]
        if not active:
            return
        g1 = self.world.geometry(self.t, inflated=False)
        every = _stack([tr.x for tr in self.tracks], 3)[:, :2]
        idx = None if len(active) == len(self.tracks) else [tr.index for tr in active]
        pos = every if idx is None else every[idx]
        cs = self._clearances(active, g1, pos, every)
        t0 = round((self.k - 1) * cfg.dt, 12)  # the start of this step, as self.t was
        chord = None
        if x0 is not None:
            p0 = x0[:, :2] if idx is None else x0[idx, :2]
            chord = np.hypot(pos[:, 0] - p0[:, 0], pos[:, 1] - p0[:, 1])
        swept = self._sweep.contacts(self.tracks, active, t0, cfg.dt, g1, cs, chord=chord)
        if goal is None:  # a few tracks: each distance to the goal in _judge
            for tr, c in zip(active, cs.tolist()):
                self._judge(tr, c, swept.get(tr.index))
            return
        goal = goal if idx is None else goal[idx]
        d = np.hypot(goal[:, 0] - pos[:, 0], goal[:, 1] - pos[:, 1])  # each to its goal
        for tr, c, dk in zip(active, cs.tolist(), d.tolist()):
            self._judge(tr, c, swept.get(tr.index), dk)

    def _judge(self, tr: Track, c: float, contact: str | None, d: float | None = None) -> None:
        """The end-of-step outcome of one running track: its clearance ``c`` (m) at the end of
        the step and the swept check's ``contact`` (its reason, or None): collided, reached,
        stuck (no progress toward the goal, nor any the controller vouches for, for
        ``stuck_window`` s; the reason says what the robot did) or timeout. ``d``: its distance
        to the goal (m), computed here where None."""
        cfg = self.config
        a = tr.agent
        tr.clear.append(c)
        if d is None:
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
                from .episode import path_length_ratio

                out[-1].extra["path_length_ratio"] = path_length_ratio(out[-1], self.world)
        return out
