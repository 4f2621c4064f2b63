"""The step of a run whose plant is not the ideal one (:mod:`.plant`): the block diagram with
every box a robot has.

    readings = sensors(world, true pose, t)    a scanner with its own rate hands its latest
                                               time-stamped sweep, each beam cast from the pose
                                               at its own time (:mod:`sidestep.sensors.sweep`)
    x̂        = localiser.estimate(t)           odometry drift, noise, delay
                                               (:mod:`sidestep.sensors.localisation`)
    obs      = observe(t, x̂, v, goal, readings)   the one builder: the controller sees x̂
    u, τ_c   = controller.compute(obs)          skipped while a charged computation runs
    FIFO    ← (t + latency + U(0, jitter) + ⌈τ_c/dt⌉·dt [charged], clip(u))
    x⁺       = the actuators' response integrated over the step   (:mod:`sidestep.robot.actuators`)
               or, on the ``mujoco`` engine, MuJoCo's physics of every robot together under
               its actuators' input (:func:`step_physics`, :mod:`.mujoco_plant`)

The checks (collision, goal, stuck) and the metrics read the true state, as in the ideal step;
the episode records the input the robot had at the end of each step (``u``, ``vw``). Each agent
is computed alone (no batches): the batched laws assume one shared instant.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..controllers.observation import observe, scan_of
from ..robot.actuators import Actuator
from ..robot.dynamics import Dynamics
from ..sensors.localisation import Localiser
from ..sensors.range import RangeFinder, Scan
from ..sensors.sweep import beam_times, cast_sweep, latest_sweep, poses_at
from ..world.geometry import Geometry
from .agent import Track
from .config import SimConfig
from .plant import PlantConfig
from .step import _record, command

if TYPE_CHECKING:
    from .mujoco_plant import MujocoPlant

HISTORY = 1.0  # s of fine trajectory kept for the sweeps (beyond the slowest scan period)


def timed(agents: Any) -> bool:
    """Whether any agent has a range finder with its own clock."""
    return any(isinstance(s, RangeFinder) and s.timed for a in agents for s in a.sensors.values())


def with_plant_scans(sensors: dict[str, Any], plant: PlantConfig) -> dict[str, Any]:
    """``sensors`` with every range finder's settings replaced by the plant's ``scan_*``."""
    keys = plant.scan_keys()
    if not keys:
        return sensors
    return {k: replace(s, **keys) if isinstance(s, RangeFinder) else s for k, s in sensors.items()}


class PlantState:
    """The plant of one track: its actuators, its localiser, the scans of its timed scanners,
    the fine trajectory the sweeps read, and when a charged computation ends."""

    def __init__(self, tr: Track, plant: PlantConfig) -> None:
        n_u = tr.agent.dynamics.n_u
        rate = np.full(n_u, np.inf)
        jerk = np.full(n_u, np.inf)
        rate[:2] = plant.max_accel, plant.max_angular_accel
        jerk[:2] = plant.max_jerk, plant.max_angular_jerk
        self.plant = plant
        self.model = plant.model()
        self.actuator = Actuator(n_u, plant.time_constant, rate, jerk)
        self.localiser = Localiser(
            tr.x,
            plant.odom_noise,
            plant.odom_turn_noise,
            plant.pose_noise_xy,
            plant.pose_noise_theta,
            plant.pose_delay,
        )
        self.busy_until = 0.0
        self.elapsed = float("nan")  # this step's compute time (NaN: none computed)
        self.readings: dict[str, Any] = {}
        self.scans: dict[str, Scan] = {}
        self.times = [0.0]
        self.states = [tr.x.copy()]

    def scan(
        self,
        key: str,
        s: RangeFinder,
        geom: Geometry,
        t: float,
        rng: np.random.Generator,
        agent_id: int,
    ) -> Scan:
        """The latest sweep of scanner ``key`` at ``t`` (cast once, when it is completed)."""
        stamp = latest_sweep(s.rate, t) if s.rate is not None else t
        last = self.scans.get(key)
        if last is not None and last.stamp == stamp:
            return last
        times, states = np.array(self.times), np.array(self.states)
        if s.sweep:
            poses = poses_at(times, states, beam_times(s, stamp))
            out = cast_sweep(s, geom, poses, stamp, rng, agent_id)
        else:
            pose = poses_at(times, states, np.array([stamp]))
            sb = s.cast_batch(geom, pose, rng, [agent_id])
            out = Scan(sb.angles, sb.ranges[0], sb.max_range, sb.hit[0], stamp, sb.noise_std)
        self.scans[key] = out
        return out

    def advance(
        self, x: np.ndarray, t0: float, dt: float, dyn: Dynamics
    ) -> tuple[np.ndarray, np.ndarray]:
        """The state after the step [t0, t0 + dt) under the actuators' response, and the input
        the robot has at its end; the fine trajectory is kept for the sweeps."""
        ts = self.actuator.boundaries(t0, dt, self.plant.substep)
        for s, e in itertools.pairwise(ts):
            u = dyn.clip(self.actuator.segment(t0 + s, e - s))
            x = dyn.step(x, u, e - s)
            self.times.append(t0 + e)
            self.states.append(np.array(x, dtype=float))
        self.actuator.u = dyn.clip(self.actuator.u)
        while len(self.times) > 2 and self.times[1] < t0 + dt - HISTORY:
            del self.times[0], self.states[0]
        return x, self.actuator.u.copy()


def physical_scan(
    ps: PlantState,
    key: str,
    s: RangeFinder,
    physics: MujocoPlant,
    tr: Track,
    t: float,
    rng: np.random.Generator,
) -> Scan:
    """Scanner ``key``'s reading on the MuJoCo plant at ``t``: cast from the true pose, or,
    with a ``rate``, its latest sweep (cast once, when it is completed), from the pose at its
    stamp or, sweeping, each beam from the pose at its firing time."""
    if s.rate is None:
        return physics.scan(tr.index, s, tr.x, rng, None)
    stamp = latest_sweep(s.rate, t)
    last = ps.scans.get(key)
    if last is not None and last.stamp == stamp:
        return last
    times, states = np.array(ps.times), np.array(ps.states)
    if s.sweep:
        out = physics.sweep(tr.index, s, poses_at(times, states, beam_times(s, stamp)), rng, stamp)
    else:
        out = physics.scan(tr.index, s, poses_at(times, states, np.array([stamp]))[0], rng, stamp)
    ps.scans[key] = out
    return out


def decide(
    tr: Track,
    ps: PlantState,
    geom: Geometry,
    t: float,
    cfg: SimConfig,
    rng: np.random.Generator,
    physics: MujocoPlant | None = None,
) -> bool:
    """The first half of a step of track ``tr`` through its plant ``ps``: its readings, its
    controller's command (when it is not busy) into the actuators' FIFO; False where the run
    ended. ``geom``: the sensed world at ``t`` (the other agents as discs); ``physics``: the
    MuJoCo plant, whose rays cast the scans."""
    a = tr.agent
    c = a.controller
    dyn = a.dynamics
    plant = cfg.plant
    readings: dict[str, Any] = {}
    for key, s in a.sensors.items():
        kind = "scan" if isinstance(s, RangeFinder) else "proximity"
        if kind not in c.needs and not (kind == "scan" and cfg.record_scans):
            continue
        if isinstance(s, RangeFinder) and physics is not None:
            readings[key] = physical_scan(ps, key, s, physics, tr, t, rng)
        elif isinstance(s, RangeFinder) and s.timed:
            readings[key] = ps.scan(key, s, geom, t, rng, tr.index)
        else:
            readings[key] = s.measure(geom, tr.x, t, rng, tr.index)
    ps.elapsed = float("nan")  # no computation this step: the controller is still busy
    ps.readings = readings
    if t + 1e-9 >= ps.busy_until:
        exact = ps.localiser.exact
        pose = tr.x if exact else ps.localiser.estimate(t)
        obs = observe(
            t,
            pose,
            tr.vw,
            a.goal,
            cfg.dt,
            readings,
            needs=c.needs,
            goal_tolerance=a.goal_tolerance,
            map=a.prior_map,
            plant=ps.model,
            pose_stamp=t if exact else ps.localiser.stamp(t),
        )
        u, elapsed = command(tr, obs)
        if u is None:
            return False
        if not np.isfinite(u).all():
            tr.end("error", f"controller returned a non-finite or ill-shaped command {u!r}")
            return False
        ps.elapsed = elapsed
        delay = plant.latency
        if plant.jitter > 0:
            delay += float(rng.uniform(0.0, plant.jitter))
        if plant.charge_compute:
            ticks = max(math.ceil(elapsed / cfg.dt - 1e-9), 1) if elapsed > 0 else 0
            delay += ticks * cfg.dt
            ps.busy_until = round(t + ticks * cfg.dt, 12)
        ps.actuator.push(t + delay, dyn.clip(u))
    return True


def finish(
    tr: Track,
    ps: PlantState,
    x1: np.ndarray,
    u1: np.ndarray,
    vw: np.ndarray,
    t: float,
    cfg: SimConfig,
    rng: np.random.Generator,
) -> None:
    """The second half of a step: the localiser's update and the step's record (the state
    ``x1``, the input ``u1`` and the velocity ``vw`` the robot has at its end)."""
    if not ps.localiser.exact:
        ps.localiser.update(round(t + cfg.dt, 12), tr.x, x1, rng)
    scan = scan_of(ps.readings) if cfg.record_scans else None
    _record(tr, u1, vw, ps.elapsed, x1, scan, cfg.record_info)


def step_real(
    tr: Track,
    ps: PlantState,
    geom: Geometry,
    t: float,
    cfg: SimConfig,
    rng: np.random.Generator,
) -> None:
    """One step of track ``tr`` through its plant ``ps`` (see the module); ``geom``: the
    sensed world at ``t`` (the other agents as discs)."""
    if not decide(tr, ps, geom, t, cfg, rng):
        return
    dyn = tr.agent.dynamics
    x1, u1 = ps.advance(tr.x, t, cfg.dt, dyn)
    finish(tr, ps, x1, u1, np.array(dyn.to_unicycle(x1, u1), dtype=float), t, cfg, rng)


def step_physics(
    tracks: Sequence[Track],
    active: Sequence[Track],
    plants: Sequence[PlantState],
    physics: MujocoPlant,
    geom: Geometry,
    t: float,
    cfg: SimConfig,
    rng: np.random.Generator,
) -> None:
    """One step of every track of ``active`` on the MuJoCo plant ``physics``: each decides,
    then the physics runs the period [t, t + dt) in segments (each track's actuator
    boundaries and every ``substep``, on the physics step's grid), each robot's wheels set to
    its actuators' input over each segment (a robot whose run ended stands), and each track
    records the pose and the encoders' velocity the physics reached."""
    going = [tr for tr in active if decide(tr, plants[tr.index], geom, t, cfg, rng, physics)]
    h = physics.timestep
    n = round(cfg.dt / h)
    cuts = set(range(0, n, max(round(cfg.plant.substep / h), 1)))
    for tr in going:
        bs = plants[tr.index].actuator.boundaries(t, cfg.dt, cfg.plant.substep)
        cuts |= {min(round(b / h), n - 1) for b in bs[:-1]}
    edges = [*sorted(cuts), n]
    moving = {tr.index for tr in going}
    for tr in tracks:
        if tr.index not in moving:
            physics.drive(tr.index, 0.0, 0.0)
    for k0, k1 in itertools.pairwise(edges):
        for tr in going:
            dyn = tr.agent.dynamics
            u = dyn.clip(plants[tr.index].actuator.segment(t + k0 * h, (k1 - k0) * h))
            physics.drive(tr.index, *dyn.to_unicycle(tr.x, u))
        physics.move_obstacles(t + k0 * h)
        physics.step(k1 - k0)
        for tr in going:
            ps = plants[tr.index]
            ps.times.append(t + k1 * h)
            ps.states.append(physics.pose(tr.index))
    physics.move_obstacles(round(t + cfg.dt, 12))
    physics.mj.mj_kinematics(physics.model, physics.data)
    for tr in going:
        ps = plants[tr.index]
        dyn = tr.agent.dynamics
        ps.actuator.u = dyn.clip(ps.actuator.u)
        while len(ps.times) > 2 and ps.times[1] < t + cfg.dt - HISTORY:
            del ps.times[0], ps.states[0]
        finish(
            tr,
            ps,
            physics.pose(tr.index),
            ps.actuator.u.copy(),
            physics.velocity(tr.index),
            t,
            cfg,
            rng,
        )


__all__ = [
    "PlantState",
    "decide",
    "finish",
    "step_physics",
    "step_real",
    "timed",
    "with_plant_scans",
]
