"""A collision monitor over any controller, as Navigation2's ``nav2_collision_monitor`` is a
layer between a controller and the robot: it passes the command on, slows it or stops it.

Every step the wrapped controller's command (v, ω) is held constant and rolled out as an arc
of curvature κ = ω / v; s* is the arc length the robot's disc — radius r (the circumscribed
circle of a polygonal footprint) plus ``padding`` — can travel along it before it meets a point
of the scan's outline (:func:`.arcs.scan_outline`). With the braking distance

    d_b(v) = |v| dt + v² / (2 a)        (one control period at v, then braking at a)

where a is ``deceleration`` (the robot's ``max_accel`` by default) and dt the control period,
three zones act in turn, each on the command the one before left, the slowest winning:

1. **approach** (``time_to_collision`` T > 0): the time to collision along the arc s*/|v| is
   kept at least T by scaling (v, ω) together (the arc is kept): f = min(1, s* / (T |v|));
2. **slow**: if s* < d_b(v) + ``stop_margin`` + ``slow_margin``, (v, ω) are scaled by
   ``slow_ratio`` of the controller's command;
3. **stop**: if s* < d_b(v) + ``stop_margin``, the robot cannot go on at v and still stop
   before contact: v = 0 (ω is kept with ``rotate_in_place`` where the body is a disc, which
   sweeps nothing when it turns on the spot).

With ``predict_moving``, obstacles that move are tracked in the scans
(:class:`~sidestep.perception.ObstacleTracker`) and predicted at constant velocity, c + u τ for
τ ≤ ``prediction_time``; of the scales f ∈ {f_zones, f_zones/2, 0} the one whose rollout meets
them last is taken (:meth:`CollisionMonitor._evade`): stopping in an obstacle's path does not
keep it from arriving.

The stop zone is sized by the braking distance so that the robot, decelerating at a from the
speed it is allowed, stops ``stop_margin`` short of the first contact; the simulator applies
commands at once, so there the stop is earlier still. Interventions — the number of times each
zone became the active one, and the time spent in it — are the monitor's :meth:`stats`; the
zone of the latest step is :attr:`intervention` (``none``, ``approach``, ``slow``, ``stop``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ...core.errors import ParameterError
from ...core.params import Invalid, Spec, override, param, params_model, validate
from ...robot.dynamics import SingleIntegrator, unicycle_step
from ..base import Controller, Observation
from ..wrappers import Wrapper
from .arcs import free_arc_length, scan_outline

ACTIONS = ("none", "approach", "slow", "stop", "evade")


@params_model
class SafetyParams(Spec):
    """The collision monitor's zones (``sidestep.CollisionMonitor``, scenario key ``safety``,
    ``--safety`` and ``--set safety.KEY=VALUE`` on the command line)."""

    padding: float = param(
        0.02,
        "added to the robot's radius for the swept disc (m): covers the angular gaps between beams",
        ge=0,
    )
    stop_margin: float = param(
        0.05, "free arc length (m) kept beyond the braking distance: closer, the robot stops", ge=0
    )
    slow_margin: float = param(
        0.3,
        "free arc length (m) beyond the stop zone where the speed is scaled by slow_ratio",
        ge=0,
    )
    slow_ratio: float = param(0.5, "speed fraction in the slow zone", gt=0, le=1)
    time_to_collision: float = param(
        1.0,
        "approach: least time (s) to collision along the "
        "commanded arc; 0 turns the approach zone off",
        ge=0,
    )
    deceleration: float | None = param(
        None, "braking deceleration a (m/s²); None: the robot's max_accel", gt=0
    )
    rotate_in_place: bool = param(
        True, "on a stop keep ω (a disc turning on the spot sweeps nothing)"
    )
    predict_moving: bool = param(
        True,
        "track moving obstacles in the scans and choose the "
        "speed that meets their predicted positions last",
    )
    prediction_time: float = param(2.0, "how far ahead (s) moving obstacles are predicted", ge=0)
    join_gap: float | None = param(
        None,
        "neighbouring returns closer than this are joined "
        "into a wall (m); None: the robot's diameter",
        gt=0,
    )


@dataclass(frozen=True, eq=False, kw_only=True)
class SafetyDecision:
    """What the monitor did at one step."""

    action: str  # none, approach, slow or stop
    scale: float  # the factor applied to (v, ω) (0 on a stop, ω aside)
    free_distance: float  # s*: the free arc length (m) along the commanded arc
    command: np.ndarray  # the wrapped controller's command
    output: np.ndarray  # the command sent on


def safety_params(value: Any, where: str = "safety") -> SafetyParams | None:
    """``value`` as validated :class:`SafetyParams`: None or False (off), True (defaults), a
    mapping of parameters or the parameters themselves."""
    if value is None or value is False:
        return None
    if value is True:
        return SafetyParams()
    if isinstance(value, SafetyParams):
        return value
    try:
        return validate(SafetyParams, value, where)
    except Invalid as e:
        raise ParameterError(f"collision monitor: parameter {e}") from None


class CollisionMonitor(Wrapper):
    """Wraps ``controller`` (a :class:`~sidestep.controllers.wrappers.Wrapper`: ``name``,
    ``params``, ``supports`` and ``info`` are the wrapped controller's); the monitor's own
    parameters are :attr:`safety`, and it reads the scan whatever the inner controller needs.

    >>> monitored = sidestep.CollisionMonitor(sidestep.make("vfh"), {"time_to_collision": 1.5})
    """

    Params = SafetyParams

    def __init__(self, controller: Controller, params: Any = None, **overrides: Any) -> None:
        p = safety_params(True if params is None else params)
        if p is None:
            raise ParameterError(
                "collision monitor: safety parameters of a monitor cannot be False"
            )
        if overrides:
            try:
                p = override(p, overrides, "safety")
            except Invalid as e:
                raise ParameterError(f"collision monitor: parameter {e}") from None
        super().__init__(controller)
        self.safety: SafetyParams = p
        self.goal = controller.goal
        self.robot = controller.robot
        self.intervention = "none"
        self.decision: SafetyDecision | None = None
        self._reset_counts()

    @property
    def needs(self) -> frozenset[str]:
        return self.inner.needs | {"scan"}

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        self.inner.reset(goal, robot)
        self.goal, self.robot = self.inner.goal, self.inner.robot
        self.intervention = "none"
        self.decision = None
        self._reset_counts()
        self._tracker = None
        self._last: np.ndarray | None = None  # the outline in the motion's frame
        self._moving: Any = None  # the moving obstacles of this step
        self._outline: np.ndarray | None = None  # this step's scan outline, robot frame
        if self.safety.predict_moving:
            from ...perception import ObstacleTracker

            self._tracker = ObstacleTracker()

    def _reset_counts(self) -> None:
        self._count = dict.fromkeys(ACTIONS[1:], 0)
        self._time = dict.fromkeys(ACTIONS[1:], 0.0)

    def stats(self) -> dict[str, float]:
        out = dict(self.inner.stats())
        for a in ACTIONS[1:]:
            out[f"safety_{a}_count"] = self._count[a]
            out[f"safety_{a}_time"] = round(self._time[a], 9)
        return out

    # ----------------------------------------------------------------------------- geometry
    @property
    def body_radius(self) -> float:
        """r: the disc's radius, or the circumscribed circle of the footprint (m)."""
        fp = self.robot.footprint
        r = self.robot.radius
        return max(r, float(np.max(np.hypot(*np.asarray(fp, dtype=float).T)))) if fp else r

    def _obstacles(self, obs: Observation, heading: float) -> np.ndarray:
        """The scan's outline (N, 2) in the frame of the motion (x along ``heading``, a world
        angle)."""
        self._outline_of(obs)
        return self._outline_in(heading, float(obs.pose[2]))

    def _outline_of(self, obs: Observation) -> None:
        """This step's scan outline in the robot frame, once per step."""
        if self._outline is None:
            p, scan = self.safety, obs.scan
            assert scan is not None, "the monitor needs the scan"
            R = self.body_radius + p.padding
            self._outline = scan_outline(scan, p.join_gap or 2 * R, 0.25 * R)

    def _outline_in(self, heading: float, theta: float) -> np.ndarray:
        """This step's outline turned into the frame of a motion along ``heading``."""
        rot = heading - theta
        c, s = math.cos(rot), math.sin(rot)
        return self._outline @ np.array([[c, -s], [s, c]])

    def _contact(self, obs: Observation, heading: float, v: float, w: float) -> float:
        """First time (s) the robot, moving at (v, ω) from its pose with x along ``heading``,
        meets a predicted moving obstacle c + u τ (τ ≤ ``prediction_time``); inf: never."""
        from ...perception import MovingObstacles, contact_time

        m, p = self._moving, self.safety
        c, s = math.cos(heading), math.sin(heading)
        rot = np.array([[c, -s], [s, c]])
        rel = MovingObstacles(
            (m.centre - obs.pose[:2]) @ rot, m.radius, m.velocity @ rot, m.moving_hits
        )
        tau = np.arange(0, int(np.ceil(p.prediction_time / 0.05)) + 1) * 0.05
        xy = unicycle_step(np.zeros((len(tau), 3)), v, w, tau)[:, :2]
        return float(contact_time(xy[None], tau, rel, self.body_radius + p.padding, math.inf)[0])

    def _evade(
        self, obs: Observation, v: float, w: float, heading: float, scale: float
    ) -> tuple[str, float, float, float]:
        """Against the predicted moving obstacles: (action, v, ω, heading) of the command
        that meets them last, of the zones' command (v, ω scaled by ``scale``), the same arc
        at half that speed, a stop, and — when all of those are met within
        ``prediction_time`` — escape arcs at the top speed turning either way or straight,
        each one kept only if the static zones let it through unchanged. Stopping in an
        obstacle's path does not keep it from arriving."""
        holo = isinstance(self.dynamics, SingleIntegrator)
        cands = [
            (scale * v, 0.0 if holo else scale * w, heading, "keep"),
            (0.5 * scale * v, 0.0 if holo else 0.5 * scale * w, heading, "slow"),
            (0.0, w, heading, "stop"),
        ]
        best, t_best = cands[0], -1.0
        for cand in cands:
            t_c = self._contact(obs, cand[2], cand[0], cand[1])
            if t_c > t_best + 1e-9:
                best, t_best = cand, t_c
        if math.isinf(t_best) or self._outline is None:
            return (best[3], *best[:3])
        top = float(getattr(self.dynamics, "max_speed", 1.0))
        w_top = 0.0 if holo else float(getattr(self.dynamics, "max_omega", 1.0))
        th = float(obs.pose[2])
        turns = (
            [(0.0, th + a) for a in np.linspace(-np.pi, np.pi, 12, endpoint=False)]
            if holo
            else [(k * w_top, th) for k in (-1.0, -0.5, 0.0, 0.5, 1.0)]
        )
        for ww, hd in turns:
            pts = self._outline_in(hd, th)
            if self._check(obs, pts, top, ww)[0] != "none":
                continue
            t_c = self._contact(obs, hd, top, ww)
            if t_c > t_best + 1e-9:
                best, t_best = (top, ww, hd, "evade"), t_c
        return (best[3], *best[:3])

    def braking_distance(self, v: float, dt: float) -> float:
        """d_b(v) = |v| dt + v² / (2a) (m)."""
        a = self.safety.deceleration or float(getattr(self.dynamics, "max_accel", math.inf))
        return abs(v) * dt + (v * v / (2 * a) if math.isfinite(a) else 0.0)

    # ------------------------------------------------------------------------------ compute
    def compute(self, obs: Observation) -> np.ndarray:
        inner_obs = obs if "scan" in self.inner.needs else replace(obs, scan=None)
        u = np.asarray(self.inner.compute(inner_obs), dtype=float)
        if obs.scan is None:
            raise ValueError("the collision monitor needs a RangeFinder scan")
        holonomic = isinstance(self.dynamics, SingleIntegrator)
        if holonomic:
            v, w = float(np.hypot(u[0], u[1])), 0.0
            heading = math.atan2(u[1], u[0]) if v > 0 else float(obs.pose[2])
        else:
            v, w = self.dynamics.to_unicycle(obs.pose, u)
            heading = float(obs.pose[2])
        self._moving, self._outline = None, None
        if self._tracker is not None:
            moving = self._tracker.update(obs.scan, obs.pose, obs.t)
            self._moving = moving if len(moving) and self.safety.prediction_time > 0 else None
        action, scale, s_free = self._zones(obs, v, w, heading)
        evade = None
        if self._moving is not None:
            self._outline_of(obs)
            kind, ve, we, he = self._evade(obs, v, w, heading, scale)
            if kind == "slow":
                action, scale = "slow", 0.5 * scale
            elif kind == "stop" and abs(v) > 1e-9:
                action, scale = "stop", 0.0
            elif kind == "evade":
                action, evade = "evade", (ve, we, he)
        if action == "none" or not np.all(np.isfinite(u)):
            out = u
        elif evade is not None:
            ve, we, he = evade
            out = (
                self.dynamics.clip(ve * np.array([math.cos(he), math.sin(he)]))
                if holonomic
                else self.dynamics.from_unicycle(obs.pose, ve, we)
            )
        elif holonomic:
            out = self.dynamics.clip(scale * u)
        elif action == "stop":
            keep = self.safety.rotate_in_place and not self.robot.footprint
            out = self.dynamics.from_unicycle(obs.pose, 0.0, w if keep else 0.0)
        else:
            out = self.dynamics.from_unicycle(
                obs.pose, scale * v, self._turn(obs, scale * v, w, scale)
            )
        if action != "none":
            if action != self.intervention:
                self._count[action] += 1
            self._time[action] += obs.dt
        self.intervention = action
        self.decision = SafetyDecision(
            action=action,
            scale=scale,
            free_distance=s_free,
            command=u.copy(),
            output=np.asarray(out, dtype=float).copy(),
        )
        return out

    def _turn(self, obs: Observation, v: float, w: float, scale: float) -> float:
        """ω for the slowed speed ``v``: the controller's own when the tighter arc of (v, ω)
        passes the zones at that speed (so a slowed robot can still steer away), else the
        scaled one, which keeps the controller's arc."""
        if (
            not np.isfinite(w)
            or w == 0.0
            or self._last is None
            or float(getattr(self.dynamics, "min_turning_radius", 0.0)) > 0
        ):  # arcs clipped
            return scale * w
        _action, f, _ = self._check(obs, self._last, v, w)
        return w if f >= 1.0 else scale * w

    def _zones(
        self, obs: Observation, v: float, w: float, heading: float
    ) -> tuple[str, float, float]:
        """(action, scale of (v, ω), s*) for the command (v, ω) moving along ``heading``."""
        self._last = None
        if abs(v) < 1e-9:
            return "none", 1.0, math.inf
        pts = self._obstacles(obs, heading)
        self._last = pts
        return self._check(obs, pts, v, w)

    def _check(
        self, obs: Observation, pts: np.ndarray, v: float, w: float
    ) -> tuple[str, float, float]:
        """The zones for the command (v, ω) against obstacle points in the motion's frame."""
        p = self.safety
        R = self.body_radius + p.padding
        if v < 0:
            pts = pts * np.array([-1.0, 1.0])  # reversing: the same arc, mirrored
        speed = abs(v)
        reach = (
            speed * max(p.time_to_collision, obs.dt)
            + self.braking_distance(speed, obs.dt)
            + p.stop_margin
            + p.slow_margin
            + R
        )
        s = free_arc_length(pts, R, w / v, reach)
        action, f = "none", 1.0
        if p.time_to_collision > 0 and s < speed * p.time_to_collision:
            action, f = "approach", s / (speed * p.time_to_collision)
        d_b = self.braking_distance(f * speed, obs.dt)
        if s < d_b + p.stop_margin + p.slow_margin and p.slow_ratio < f:
            action, f = "slow", p.slow_ratio
            d_b = self.braking_distance(f * speed, obs.dt)
        if s < d_b + p.stop_margin:
            action, f = "stop", 0.0
        return action, f, s


def monitored(controller: Controller, safety: Any) -> Controller:
    """``controller`` wrapped in a :class:`CollisionMonitor` with ``safety`` (see
    :func:`safety_params`), or ``controller`` itself when ``safety`` is None or False."""
    p = safety_params(safety)
    return controller if p is None else CollisionMonitor(controller, p)


__all__ = [
    "ACTIONS",
    "CollisionMonitor",
    "SafetyDecision",
    "SafetyParams",
    "monitored",
    "safety_params",
]
