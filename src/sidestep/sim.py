"""The closed loop, read like a block diagram (the seed's VirtualArena structure):

    for each agent:  reading = sensor.measure(world, pose)        (RangeFinder, ProximitySensor)
                     u       = controller.compute(observation)
                     x⁺      = dynamics.step(x, u, dt)            x(k+1) = f(x(k), u(k))
    then collision / goal / stuck / timeout checks.

Fixed step ``dt``; one ``numpy.random.Generator`` per run from its seed, so a run is
reproducible bit for bit. Other agents are discs to every agent's sensors.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field, is_dataclass
from typing import Any

import numpy as np

from .config import non_negative, param, positive
from .controllers.base import Controller, ControllerFailure, Observation
from .dynamics import Dynamics, RobotModel, Unicycle, unicycle_step
from .geometry import (
    Geometry,
    clearance,
    point_segment_distance,
    segment_segment_distance,
)
from .sensors import Proximity, ProximitySensor, RangeFinder, Scan
from .world import World

TERMINAL = ("reached", "collided", "stuck", "timeout", "unreachable", "error")
RUNNING = "running"


@dataclass(frozen=True)
class SimConfig:
    """Simulation settings."""

    dt: float = param(0.1, "time step (s)", check=positive)
    t_max: float = param(60.0, "time limit (s): the run ends 'timeout'", check=positive)
    stuck_window: float = param(
        10.0, "window (s): no progress toward the goal for this long ends the run 'stuck'",
        check=positive,
    )
    stuck_progress: float = param(
        0.05, "progress (m) the closest distance to the goal must gain within the window",
        check=non_negative,
    )
    record_scans: bool = param(True, "keep every scan in the episode (for plots)")
    record_info: bool = param(False, "keep a copy of controller.info at every step")
    path_ratio: bool = param(
        False, "add path_length_ratio (path over the shortest disc path, computed once per world)"
    )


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
        # a controller that needs a reading the agent lacks gets the default sensor for it
        needs = getattr(self.controller, "needs", frozenset())
        if "scan" in needs and "scan" not in self.sensors:
            self.sensors["scan"] = RangeFinder()
        if "proximity" in needs and "proximity" not in self.sensors:
            self.sensors["proximity"] = ProximitySensor()

    @property
    def model(self) -> RobotModel:
        return RobotModel(self.dynamics, self.radius, self.footprint)


@dataclass(eq=False)
class Episode:
    """Everything that happened to one agent in one run, step by step.

    Arrays: ``t`` (K+1,), ``x`` (K+1, 3), ``u`` (K, n_u) applied inputs, ``vw`` (K, 2) the same in
    unicycle terms (v, ω), ``compute_time`` (K,) seconds per controller call, ``clearance``
    (K+1,) signed distance (m) from the robot's body to the nearest obstacle or agent.
    """

    agent: str
    controller: str
    params: dict[str, Any]
    goal: np.ndarray
    radius: float
    goal_tolerance: float
    dt: float
    seed: int | None
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    vw: np.ndarray
    compute_time: np.ndarray
    clearance: np.ndarray
    status: str
    reason: str
    scans: list[Scan] | None = None
    info: list[dict[str, Any]] | None = None
    scenario: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def reached(self) -> bool:
        return self.status == "reached"

    def metrics(self) -> dict[str, Any]:
        from .metrics import episode_metrics

        return episode_metrics(self)

    def to_dict(self, arrays: bool = True) -> dict[str, Any]:
        """JSON-ready summary (and, with ``arrays``, the step arrays as lists)."""
        d: dict[str, Any] = {
            "scenario": self.scenario,
            "agent": self.agent,
            "controller": self.controller,
            "params": self.params,
            "seed": self.seed,
            "status": self.status,
            "reason": self.reason,
            "metrics": self.metrics(),
        }
        if arrays:
            d.update(
                t=self.t.tolist(),
                x=self.x.tolist(),
                u=self.u.tolist(),
                compute_time=self.compute_time.tolist(),
                clearance=self.clearance.tolist(),
            )
        return d

    def rows(self) -> list[dict[str, float]]:
        """A tidy table, one row per step (``pandas.DataFrame(ep.rows())``)."""
        k = len(self.u)
        return [
            {
                "t": float(self.t[i]),
                "x": float(self.x[i, 0]),
                "y": float(self.x[i, 1]),
                "theta": float(self.x[i, 2]),
                "v": float(self.vw[i, 0]) if i < k else np.nan,
                "omega": float(self.vw[i, 1]) if i < k else np.nan,
                "compute_time": float(self.compute_time[i]) if i < k else np.nan,
                "clearance": float(self.clearance[i]),
            }
            for i in range(len(self.t))
        ]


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
        self.infos: list[dict[str, Any]] = []
        self.status = RUNNING
        self.reason = ""
        d = float(np.hypot(*(agent.goal - self.x[:2])))
        self.best = d
        self.best_t = 0.0
        self.x_before = self.x.copy()  # the pose at the start of the latest step

    def end(self, status: str, reason: str) -> None:
        if self.status == RUNNING:
            self.status, self.reason = status, reason


# ------------------------------------------------------------------ continuous collision check
_SWEEP_EPS_T = 2.0**-34  # sub-intervals shorter than this fraction of dt are not split further
_SWEEP_MAX_INTERVALS = 64  # per pair
_SWEEP_TIME_RES = 2.0**-12  # once an overlap is found, the time of the first one to dt / 4096


class _SweptCheck:
    """Continuous collision check of one step: each robot's disc swept along its exact path
    against the obstacles and the other agents swept along theirs.

    Paths. The input is constant over a step, so a robot's centre moves on a circular arc
    (unicycle, differential drive, bicycle: ``unicycle_step`` evaluates it at any τ ∈ [0, dt])
    or on the straight chord (ω = 0, single integrator). Obstacles translate (a constant
    velocity, or a loop of waypoints); other agents move on their own arcs. The test is made in
    relative motion: primitive j (a polygon edge, or a circle taken as a degenerate segment
    with radius ρ_j) belongs to a body displaced by d(τ) since the start of the step, and the
    robot of radius r overlaps it at τ iff dist(q(τ), S_j) < r + ρ_j with q(τ) = p(τ) − d(τ).
    The boundary suffices: a disc clear at the start of the step cannot get into a polygon
    without crossing its boundary (and the end-of-step signed clearance still flags a run that
    starts inside one).

    Bound. On a sub-interval of length h, q(τ) is within δ(h) = A·h²/8 + s·h/2 of the point that
    moves linearly between its end values, where A bounds ‖q̈‖ (v·|ω| for an arc, its exact
    centripetal acceleration, summed over the two bodies; 0 on straight lines and at constant
    velocity) and s is the speed of a waypoint-loop obstacle, which may turn a corner inside the
    sub-interval (linear interpolation errs by at most max‖q̈‖·h²/8 on a twice differentiable
    path, by at most s·h/2 on a path of speed s). For an arc alone δ is its sagitta, to second
    order. Hence dist(chord, S_j) − δ(h) is a lower bound of dist(q(τ), S_j) over the
    sub-interval, and the exact distance at any instant is an upper bound of its minimum.

    Method: branch and bound in time, vectorised over the pairs. An agent whose end-of-step
    clearance exceeds its chord's length plus the most any other body moved and δ(dt) touched
    nothing and is not tested further (most steps). For the others the whole step is screened
    against every primitive and agent at once, from the chord's midpoint (its distance less half
    the chord) and then with the exact segment-segment distance of the chord; pairs whose lower
    bound is at least r + ρ are clear. The
    rest are bisected: the exact distance at each midpoint either confirms an overlap or the two
    halves are bounded again, δ shrinking as h² (as h at a waypoint corner). Once an overlap is
    confirmed only earlier sub-intervals are pursued, down to dt/4096, so the instant reported is
    the first at which the disc touches (or comes within δ(dt/4096) of touching) to dt/4096.

    Exactness. Where the relative motion is linear (ω = 0 against a static or constant-velocity
    body), δ = 0 and the screen alone is exact. Otherwise the test is exact up to the
    bisection's floor: a sub-interval still undecided at 2⁻³⁴·dt is decided by its chord, an
    error of at most δ(2⁻³⁴·dt), under 1e-9 m for relative speeds under 20 m/s at dt ≤ 1 s.
    Only where more than 64 sub-intervals per pair stay undecided (a body sliding along another
    at exactly the contact distance) are they decided by their lower bounds (conservative),
    with an error of at most δ at that depth.
    """

    def __init__(self, world: World) -> None:
        st, mv = world.static, world.moving
        n = len(st) + len(mv)
        self.world = world
        self.kind = np.zeros(n, dtype=np.int64)  # 0 static, 1 constant velocity, 2 waypoint loop
        self.vel = np.zeros((n, 2))
        self.speed = np.zeros(n)
        self.motions: list[Any] = [None] * n
        index = [i for i, o in enumerate(world.obstacles) if o.motion is None]
        index += [i for i, o in enumerate(world.obstacles) if o.motion is not None]
        self.world_index = np.array(index, dtype=np.int64)
        for m, o in enumerate(mv):
            j = len(st) + m
            self.motions[j] = o.motion
            if o.motion.velocity is not None:
                self.kind[j], self.vel[j] = 1, o.motion.velocity
            else:
                self.kind[j], self.speed[j] = 2, o.motion.speed
        # bounds on how far an obstacle moves in a unit of time (any kind; waypoint loops only)
        self.max_shift = float(max(np.hypot(*self.vel.T).max(initial=0.0),
                                   self.speed.max(initial=0.0)))
        self.max_loop_speed = float(self.speed.max(initial=0.0))
        self._prims: tuple[Geometry, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._last: tuple[float, Geometry] | None = None  # the world at the end of the last step

    @staticmethod
    def _flatten(geom: Geometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every edge and circle as a segment (K, 4) (a circle: its centre twice) with a radius
        (K,) and an owner (K,)."""
        c = geom.circles
        seg = np.vstack([geom.segments, np.column_stack([c[:, :2], c[:, :2]])])
        rho = np.concatenate([np.zeros(len(geom.segments)), c[:, 2]])
        owner = np.concatenate([geom.seg_owner, geom.circle_owner]).astype(np.int64)
        return seg, rho, owner

    def _primitives(self, geom: Geometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._prims is None or self._prims[0] is not geom:  # the static world is one object
            self._prims = (geom, *self._flatten(geom))
        return self._prims[1:]

    def contacts(self, tracks: list[_Track], active: list[_Track], t0: float, dt: float,
                 g1: Geometry, clear: np.ndarray) -> dict[int, str]:
        """The reason of every agent of ``active`` whose disc overlapped an obstacle or another
        agent during the step from ``t0`` to ``t0 + dt`` (``g1``: the true world at its end,
        ``clear``: the end-of-step clearance of each agent of ``active``)."""
        g0 = self._last[1] if self._last is not None and self._last[0] == t0 else \
            self.world.geometry(t0, inflated=False)
        self._last = (t0 + dt, g1)
        # an agent whose end clearance exceeds how far anything could have come closer during
        # the step (chord lengths plus deviations, summed over both bodies) touched nothing
        step = [math.hypot(*(tr.x[:2] - tr.x_before[:2])) for tr in active]
        others = max(step) + self.max_shift * dt if len(tracks) > 1 else self.max_shift * dt
        acc_max = max(abs(tr.vw[0] * tr.vw[1]) for tr in active)
        slack = others + self.max_loop_speed * dt / 2 + 2 * acc_max * dt**2 / 8
        near = [tr for tr, c, l in zip(active, clear, step) if c - l - slack <= 0]
        if not near:
            return {}
        n = len(tracks)
        moved = np.zeros(n, dtype=bool)
        moved[[tr.index for tr in active]] = True
        x0 = np.array([tr.x_before if m else tr.x for tr, m in zip(tracks, moved)], dtype=float)
        p1 = np.array([tr.x[:2] for tr in tracks], dtype=float)
        vw = np.array([tr.vw if m else (0.0, 0.0) for tr, m in zip(tracks, moved)], dtype=float)
        radius = np.array([tr.agent.radius for tr in tracks], dtype=float)
        self.x0, self.p1, self.v, self.w, self.dt = x0, p1, vw[:, 0], vw[:, 1], dt
        acc = np.abs(vw[:, 0] * vw[:, 1])
        ia = np.array([tr.index for tr in near], dtype=np.int64)
        p0 = x0[:, :2]

        seg, rho, owner = self._primitives(g0)
        cands = []
        if len(seg):
            b = p1[ia, None, :]
            if self.world.moving:  # each primitive's displacement over the step
                b = b - (self._flatten(g1)[0][:, :2] - seg[:, :2])[None, :, :]
            dev = acc[ia, None] * dt**2 / 8 + self.speed[owner][None, :] * dt / 2
            contact = radius[ia, None] + rho[None, :]
            ai, pj = self._screen(p0[ia, None, :], b, seg[None, :, :], contact + dev)
            if len(ai):
                o = owner[pj]
                cands.append({
                    "agent": ia[ai], "seg": seg[pj], "contact": contact[ai, pj],
                    "kind": self.kind[o], "other": o, "acc": acc[ia[ai]], "speed": self.speed[o],
                })
        if n > 1:
            b = p1[ia, None, :] - (p1 - p0)[None, :, :]
            pts = np.hstack([p0, p0])
            contact = radius[ia, None] + radius[None, :]
            reach = contact + (acc[ia, None] + acc[None, :]) * dt**2 / 8
            reach[np.arange(len(ia)), ia] = -np.inf  # not against itself
            ai, k = self._screen(p0[ia, None, :], b, pts[None, :, :], reach)
            if len(ai):
                cands.append({
                    "agent": ia[ai], "seg": pts[k], "contact": contact[ai, k],
                    "kind": np.full(len(k), 3), "other": k, "acc": acc[ia[ai]] + acc[k],
                    "speed": np.zeros(len(k)),
                })
        if not cands:
            return {}
        c = {key: np.concatenate([d[key] for d in cands]) for key in cands[0]}
        self.t0 = t0
        tau, which = self._bisect(c, n)
        out: dict[int, str] = {}
        for i in np.flatnonzero(np.isfinite(tau)):
            j = which[i]
            pos = self._positions(np.array([i]), np.array([tau[i]]))[0]
            if c["kind"][j] == 3:
                what = f"agent {tracks[int(c['other'][j])].agent.name!r}"
            else:
                what = f"obstacle {int(self.world_index[c['other'][j]])}"
            out[int(i)] = (f"collision at t={t0 + tau[i]:.3f} s, x=({pos[0]:.2f}, {pos[1]:.2f}), "
                           f"with {what} (swept between the poses of t={t0:.2f} and "
                           f"t={t0 + dt:.2f} s)")
        return out

    @staticmethod
    def _screen(a: np.ndarray, b: np.ndarray, seg: np.ndarray, reach: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """Index pairs (row, column) of the chords [a, b] that come closer than ``reach`` to
        ``seg`` (all broadcast to the shape of ``reach``): a cheap test from the chord's
        midpoint first (dist(mid) − half its length), the exact distance for those it keeps."""
        mid, half = 0.5 * (a + b), 0.5 * np.hypot(*np.moveaxis(b - a, -1, 0))
        ai, pj = np.nonzero(point_segment_distance(mid, seg) - half < reach)
        if not len(ai):
            return ai, pj
        shape = reach.shape
        a_, b_ = np.broadcast_to(a, shape + (2,))[ai, pj], np.broadcast_to(b, shape + (2,))[ai, pj]
        s_ = np.broadcast_to(seg, shape + (4,))[ai, pj]
        keep = segment_segment_distance(a_, b_, s_) < reach[ai, pj]
        return ai[keep], pj[keep]

    def _positions(self, idx: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Centres of the agents ``idx`` at times ``tau`` into the step, on their exact paths."""
        x0, w = self.x0[idx], self.w[idx]
        lerp = x0[:, :2] + (tau / self.dt)[:, None] * (self.p1[idx] - x0[:, :2])
        if not np.any(w != 0):
            return lerp
        arc = unicycle_step(x0, self.v[idx], w, tau)[:, :2]
        return np.where((w == 0)[:, None], lerp, arc)

    def _relative(self, c: dict[str, np.ndarray], j: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q(τ) = p(τ) − d(τ) of candidates ``j``: the robot relative to the other's motion."""
        q = self._positions(c["agent"][j], tau)
        kind, other = c["kind"][j], c["other"][j]
        v = kind == 1
        if v.any():
            q[v] -= self.vel[other[v]] * tau[v, None]
        a = kind == 3
        if a.any():
            k = other[a]
            q[a] -= self._positions(k, tau[a]) - self.x0[k, :2]
        for r in np.flatnonzero(kind == 2):  # waypoint loops: rare, and only near a contact
            m = self.motions[other[r]]
            q[r] -= m.offset(self.t0 + tau[r]) - m.offset(self.t0)
        return q

    def _bisect(self, c: dict[str, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
        """Earliest overlapping instant τ (inf: none) per agent, and the candidate giving it."""
        dt = self.dt
        best = np.full(n, np.inf)
        which = np.full(n, -1, dtype=np.int64)
        j = np.arange(len(c["agent"]))
        a, b = np.zeros(len(j)), np.full(len(j), dt)
        qa, qb = self._relative(c, j, a), self._relative(c, j, b)
        while len(j):
            # an agent with a known overlap only needs its earlier intervals, to dt / 4096
            found = best[c["agent"][j]]
            fine = (a < found) & np.isfinite(found) & (b - a < _SWEEP_TIME_RES * dt)
            if fine.any():  # an earlier graze not ruled out at this resolution: report it
                self._record(best, which, c["agent"][j[fine]], a[fine], j[fine])
            keep = (a < found) & ~fine
            j, a, b, qa, qb = j[keep], a[keep], b[keep], qa[keep], qb[keep]
            if not len(j):
                break
            seg, contact, ag = c["seg"][j], c["contact"][j], c["agent"][j]
            m = 0.5 * (a + b)
            qm = self._relative(c, j, m)
            hit = point_segment_distance(qm, seg) < contact
            if hit.any():
                order = np.lexsort((m[hit], ag[hit]))
                hj, hm, hag = j[hit][order], m[hit][order], ag[hit][order]
                first = np.r_[True, hag[1:] != hag[:-1]]
                better = hm[first] < best[hag[first]]
                best[hag[first][better]] = hm[first][better]
                which[hag[first][better]] = hj[first][better]
            h = 0.5 * (b - a)
            dev = c["acc"][j] * h**2 / 8 + c["speed"][j] * h / 2
            j2 = np.concatenate([j, j])
            a2, b2 = np.concatenate([a, m]), np.concatenate([m, b])
            qa2, qb2 = np.concatenate([qa, qm]), np.concatenate([qm, qb])
            chord = segment_segment_distance(qa2, qb2, c["seg"][j2]) - c["contact"][j2]
            lower = chord - np.concatenate([dev, dev])
            open_ = lower < 0
            final = np.concatenate([h, h]) < _SWEEP_EPS_T * dt
            if final.any():  # too short to split: decided by the chord (error ≤ δ(h))
                d = open_ & final & (chord < 0)
                self._record(best, which, c["agent"][j2[d]], a2[d], j2[d])
                open_ &= ~final
            if open_.sum() > _SWEEP_MAX_INTERVALS * len(c["agent"]):  # degenerate: lower bounds
                self._record(best, which, c["agent"][j2[open_]], a2[open_], j2[open_])
                break
            j, a, b, qa, qb = j2[open_], a2[open_], b2[open_], qa2[open_], qb2[open_]
        return best, which

    @staticmethod
    def _record(best: np.ndarray, which: np.ndarray, ag: np.ndarray, tau: np.ndarray,
                j: np.ndarray) -> None:
        for i, t, k in zip(ag, tau, j):
            if t < best[i]:
                best[i], which[i] = t, k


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
        self._sweep = _SweptCheck(self.world)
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
            obs = Observation(
                t=self.t, pose=tr.x.copy(), velocity=tr.vw.copy(), goal=a.goal.copy(),
                dt=cfg.dt, scan=scan, proximity=prox, map=a.prior_map,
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
                tr.infos.append(dict(a.controller.info))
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
            a = tr.agent
            c = float(c)
            tr.clear.append(c)
            d = float(np.hypot(*(a.goal - tr.x[:2])))
            if tr.index in swept:
                tr.end("collided", swept[tr.index])
            elif c < 0:
                tr.end("collided", f"collision at t={self.t:.2f} s, x=({tr.x[0]:.2f}, {tr.x[1]:.2f})")
            elif d <= a.goal_tolerance:
                tr.end("reached", f"goal reached at t={self.t:.2f} s")
            elif d < tr.best - cfg.stuck_progress:
                tr.best, tr.best_t = d, self.t
            if tr.status != RUNNING:
                continue
            if self.t - tr.best_t >= cfg.stuck_window:
                tr.end(
                    "stuck",
                    f"no progress toward the goal for {cfg.stuck_window:g} s "
                    f"(closest {tr.best:.2f} m, now {d:.2f} m): a local minimum",
                )
            elif self.t >= cfg.t_max - 1e-9:
                tr.end("timeout", f"time limit {cfg.t_max:g} s reached {d:.2f} m from the goal")

    def run(self) -> list[Episode]:
        """Step until every agent has ended; one :class:`Episode` per agent."""
        while not self.done:
            self.step()
        return self.episodes()

    def episodes(self) -> list[Episode]:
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
                )
            )
            if self.config.path_ratio:
                from .metrics import path_length_ratio

                out[-1].extra["path_length_ratio"] = path_length_ratio(out[-1], self.world)
        return out
