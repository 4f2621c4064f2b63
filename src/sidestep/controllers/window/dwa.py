"""The dynamic window approach (Fox, Burgard & Thrun 1997): search the velocity space (v, ω)
of circular arcs (Mitjans 2014 §1.2.5).

The robot moves on arcs of curvature κ = ω/v. Three sets of velocities are intersected:

    V_s = {(v, ω) | 0 ≤ v ≤ v_max, |ω| ≤ ω_max}                                   (limits)
    V_d = {(v, ω) | v ∈ [v_a − v̇ Δt, v_a + v̇ Δt], ω ∈ [ω_a − ω̇ Δt, ω_a + ω̇ Δt]}   (window)
    V_a = {(v, ω) | v Δt + v² / (2 v̇) ≤ dist(v, ω)}                             (admissible)

with (v_a, ω_a) the current velocity, Δt the control period and dist(v, ω) the arc length to
the first obstacle point on the curvature (capped at ``dist_cap``) of a disc of radius
r + ``clearance``: the robot's radius r grown by the least clearance it keeps. V_a is Fox's "can still stop
before the obstacle", with the one period of latency before braking starts. Among the pairs of
V_r = V_s ∩ V_d ∩ V_a the robot takes the maximum of the objective (Mitjans 2014 eq. 1.2)

    G(v, ω) = σ(α · heading(v, ω) + β · dist(v, ω) + γ · velocity(v, ω))

each term normalised to [0, 1] over the admissible window and σ a Gaussian smoothing over the
sampled window. heading = π − |∠(θ_end, goal − p_end)| at the pose p_end reached after the
horizon T on the arc (or where the arc meets an obstacle), velocity = v.

The pieces: the parameters and ``info`` (:mod:`.params`), the window V_s ∩ V_d
(:mod:`.velocity_window`), the exact distance along the arcs (:mod:`.arcs`), the sum as a list
of small weighted critics (:mod:`.critics`), and the check against moving obstacles tracked in
the scans (:mod:`.moving`). The global dynamic window (:mod:`.global_dwa`) and the
curvature-velocity method (:mod:`.cvm`) are this controller with other critics and obstacles.

A choice beyond the paper (measured on the 20 ``forest`` scenarios, whose gaps leave the robot
a few centimetres): dist is capped at ``dist_cap`` = 1 m (Fox's "large constant" for a free
arc, Simmons' L), so a long free arc does not outweigh the goal.

A scan that declares a range noise σ (``Scan.noise_std``) is read through the running median of
``scan_median`` = w beams (:func:`sidestep.perception.denoise`), whose noise left is
σ_w = σ·√(π/(2w)), and the clearance kept from it is c' = max(c − k·σ_w, 0), k =
``noise_allowance``: the nearest of many noisy returns reads short, and against c itself it
closes every gap with less than a few σ to spare (BARN under the ``jackal_late`` plant,
docs/dwa.md "Range noise"). An exact scan (σ = 0) is used as it is, with c.
Where a plant declares itself, a free circle closing within the cap is scored as the turn on the
spot it tends to, and a robot wedged against a point ahead turns away from it (:mod:`.recovery`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any, ClassVar

import numpy as np

from ...core.errors import ParameterError
from ...core.params import Spec
from ...perception import MovingObstacles, ObstacleTracker, denoise
from ...planning import NavigationFunction
from ..base import Controller, Observation, override_params, register
from ..latency import Compensation
from .arcs import arc_distance, arc_points, arc_pose, curvature, ray_distance
from .critics import WINDOW_CRITICS, Critic, WindowContext, normalised, smooth
from .moving import moving_obstacle_check
from .params import CriticNames, DynamicWindowParams, WindowInfo, WindowParams  # noqa: F401
from .recovery import Escape, closed_circles, wanted, window_stop
from .velocity_window import Window, dynamic_window, held_choice, limits_of


@register
class DynamicWindow(Controller):
    """Fox, Burgard & Thrun's dynamic window on a range scan (Mitjans 2014 §1.2.5, eq. 1.2)."""

    name = "dwa"
    summary = "dynamic window: admissible (v, ω) arcs scored by heading, dist, velocity (Fox 1997)"
    Params: ClassVar[type[Spec]] = DynamicWindowParams

    @property
    def needs(self) -> frozenset[str]:
        return frozenset({"scan"})

    def __init__(
        self, params: Any = None, *, critics: Sequence[Critic] | None = None, **overrides: Any
    ) -> None:
        """The critics are made from the ``critics`` parameter, or ``critics`` are given as
        objects; either way every weight is kept in the parameters (:meth:`weight`)."""
        super().__init__(params, **overrides)
        # the critics are configuration (made from the parameters, or given), not run state:
        # reset keeps them
        self.critics: list[Critic] = []
        if critics is None:
            for spec in self.params.critics:
                c = self.make_critic(spec)
                own = getattr(c, "weight", None)
                if own is not None and c.name not in self.params.weights:
                    self._set_weight(c.name, own)  # a user's class brings its weight
                self._append(c)
        else:
            for c in critics:
                self.add_critic(c)
        names = [c.name for c in self.critics]
        for name in self.params.weights:
            if name not in names:
                raise ParameterError(
                    f"controller {self.name!r}: parameter weights: no critic "
                    f"{name!r} among the critics ({', '.join(names)})"
                )

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        """Start a run: a new moving-obstacle tracker (when tracking), nothing tracked yet."""
        super().reset(goal, robot)
        p = self.params
        self.tracker = ObstacleTracker(min_speed=p.moving_speed) if p.track_moving else None
        self._moving: MovingObstacles | None = None
        self.compensation = Compensation(p.latency_compensation)
        self.escaper = Escape()
        self._noise = 0.0  # m: the range noise σ the last scan declared (after the filter)

    # ------------------------------------------------------------------------- critics
    def make_critic(self, spec: str) -> Critic:
        """The critic ``spec`` names (:data:`~.critics.WINDOW_CRITICS`, or
        ``package.module:Class``), made with no arguments and configured for this method
        (:meth:`configure`)."""
        return self.configure(WINDOW_CRITICS.get(spec)())

    def configure(self, critic: Critic) -> Critic:
        """A named critic as this method uses it (the plain window: as it is)."""
        return critic

    def default_critics(self) -> list[Critic]:
        """The critics of the ``critics`` parameter's default."""
        field = type(self.params).__pydantic_fields__["critics"]
        return [self.make_critic(spec) for spec in field.default]

    def weight(self, name: str) -> float:
        """The weight of critic ``name``: its own parameter (α, β, γ of ``dwa``), else
        ``weights[name]``, else 1."""
        p = self.params
        own = type(p).weight_params.get(name)
        return float(getattr(p, own)) if own else float(p.weights.get(name, 1.0))

    def weights(self) -> dict[str, float]:
        """Every critic's weight, by name (in the order of the sum)."""
        return {c.name: self.weight(c.name) for c in self.critics}

    def _set_weight(self, name: str, weight: float) -> None:
        own = type(self.params).weight_params.get(name)
        change = {own: weight} if own else {"weights": {**self.params.weights, name: weight}}
        self.params = override_params(type(self), self.params, change)

    def _append(self, critic: Critic) -> None:
        if not isinstance(critic, Critic):
            raise TypeError(f"{critic!r} is not a critic (needs name and score(ctx))")
        if any(c.name == critic.name for c in self.critics):
            raise ValueError(f"a critic named {critic.name!r} is already there")
        self.critics.append(critic)

    def add_critic(self, critic: Critic | str) -> None:
        """Add a term to the objective: an object, or a name as the ``critics`` parameter takes
        it; its ``name`` must be new. An object's ``weight`` (when not None) is written to the
        parameters (:meth:`reweigh`)."""
        if isinstance(critic, str):
            critic = self.make_critic(critic)
        self._append(critic)
        own = getattr(critic, "weight", None)
        if own is not None:
            self._set_weight(critic.name, own)

    def remove_critic(self, name: str) -> Critic:
        c = self.critic(name)
        self.critics.remove(c)
        if name in self.params.weights:
            rest = {k: w for k, w in self.params.weights.items() if k != name}
            self.params = override_params(type(self), self.params, {"weights": rest})
        return c

    def critic(self, name: str) -> Critic:
        for c in self.critics:
            if c.name == name:
                return c
        known = ", ".join(c.name for c in self.critics)
        raise KeyError(f"no critic named {name!r} (known: {known})")

    def reweigh(self, name: str, weight: float) -> None:
        """Set critic ``name``'s weight in the parameters: its own (``dwa.alpha``) or
        ``weights``."""
        self.critic(name)
        self._set_weight(name, float(weight))

    # ---------------------------------------------------------------------------- steps
    def navigation(self, obs: Observation) -> NavigationFunction | None:
        """The navigation function for the critics (none for the plain window)."""
        return None

    def obstacles(
        self, obs: Observation, static: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | float]:
        """Obstacle points in the robot frame (N, 2) and the radius (m) at which the robot's
        centre touches them: the scan hits (those marked ``static``, a mask over the hits),
        grown by the robot's radius and the margin."""
        if obs.scan is None:
            raise ValueError(f"{self.name} needs a RangeFinder scan")
        pts = obs.scan.points()
        return (pts if static is None else pts[static]), self.collision_radius

    def safety_obstacles(
        self, obs: Observation, static: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | float] | None:
        """The obstacles of the admissibility test when they differ from :meth:`obstacles`'
        (none: the same)."""
        return None

    @property
    def collision_radius(self) -> float:
        return self.robot.radius + self.kept_clearance

    @property
    def kept_clearance(self) -> float:
        """The clearance (m) kept from this step's scan points: ``clearance``, less
        ``noise_allowance``·σ where the scan declares a range noise σ."""
        c = self.params.clearance
        return max(c - self.params.noise_allowance * self._noise, 0.0) if self._noise else c

    def moving(self, obs: Observation) -> MovingObstacles | None:
        """The moving obstacles tracked in the scans so far (none when tracking is off)."""
        if self.tracker is None or obs.scan is None:
            return None
        return self.tracker.update(obs.scan, obs.pose, obs.t)

    def cap(self, obs: Observation) -> float:
        if self.params.dist_cap is not None:
            return self.params.dist_cap
        return float(obs.scan.max_range) if obs.scan is not None else 5.0

    def context(self, obs: Observation) -> WindowContext:
        """The window, dist(v, ω), V_a and the predicted poses for one observation."""
        p = self.params
        win = dynamic_window(obs.velocity, self.dynamics, obs.dt, p.n_v, p.n_omega, obs.plant)
        moving = self.moving(obs)
        points, radius = self.obstacles(obs, None if moving is None else ~moving.moving_hits)
        kappa = curvature(win.v, win.w)
        cap = self.cap(obs)
        dist = arc_distance(kappa, points, radius, cap).reshape(win.v.shape)
        turn = win.v <= 0
        spin = turn.copy()  # the pairs scored by the way they open
        if wanted(p.turn_circles, obs):  # circles that turn in place: as turns (recovery.py)
            spin |= closed_circles(win.v, win.w, dist, cap)
        if spin.any():  # a turn on the spot sweeps nothing: score the way it opens instead
            dist[spin] = ray_distance(win.w[spin] * p.horizon, points, radius, cap)
        acc = limits_of(self.dynamics, obs.plant)[4]
        brake = win.v**2 / (2.0 * acc) if np.isfinite(acc) else np.zeros_like(win.v)
        # the headway is kept beyond the braking distance except on the hardest braking row
        headway = np.where(win.v <= win.bounds[0], 0.0, p.headway)
        stop = win.v * (obs.dt + headway) + brake
        safety = self.safety_obstacles(obs, None if moving is None else ~moving.moving_hits)
        if safety is None:
            admissible = (stop <= dist) | spin  # a closed circle met nothing
        else:
            admissible = (stop <= arc_distance(kappa, *safety, cap).reshape(win.v.shape)) | turn
        if moving is not None and len(moving):
            dist, safe = self.moving_check(obs, win, moving, dist, acc)
            admissible &= safe
        self._moving = moving
        with np.errstate(divide="ignore", invalid="ignore"):
            t_end = np.where(spin, p.horizon, np.minimum(p.horizon, dist / win.v))
        end = arc_pose(obs.pose, win.v, win.w, t_end)
        return WindowContext(
            obs,
            self.goal,
            win,
            kappa,
            dist,
            admissible,
            end,
            t_end,
            p.horizon,
            radius,
            cap,
            points,
            self.navigation(obs),
        )

    def moving_check(
        self, obs: Observation, win: Window, moving: MovingObstacles, dist: np.ndarray, acc: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Seder & Petrović's test of each arc against the moving obstacles' predicted discs
        (:func:`.moving.moving_obstacle_check`): dist(v, ω) becomes v·τ_c when the robot,
        staying on the arc, meets one at τ_c; a pair is safe when the robot, keeping it for
        Δt + headway and then braking at v̇ along the arc, meets none within ``moving_horizon``."""
        p = self.params
        return moving_obstacle_check(
            obs.pose,
            win,
            moving,
            dist,
            self.collision_radius,
            t0=obs.dt + p.headway,
            acc=acc,
            horizon=p.moving_horizon,
            step=p.moving_step,
        )

    def evaluate(
        self, ctx: WindowContext, weights: dict[str, float] | None = None
    ) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Every critic's normalised score and the smoothed objective over the window,

            G(v, ω) = σ(Σ_c w_c · ŝ_c(v, ω)),   ŝ_c = the critic's score normalised over V_r

        (Fox, Burgard & Thrun 1997: G = σ(α·heading + β·dist + γ·velocity)), with the weights
        ``weights`` (default: :meth:`weights`)."""
        weights = self.weights() if weights is None else weights
        scores: dict[str, np.ndarray] = {}
        total = np.zeros(ctx.v.shape)
        for c in self.critics:
            s = np.broadcast_to(np.asarray(c.score(ctx), dtype=float), ctx.v.shape)
            if getattr(c, "normalise", True):
                span = c.span(ctx) if hasattr(c, "span") else 0.0
                s = normalised(s, ctx.admissible, span)
            scores[c.name] = s
            total = total + weights[c.name] * s
        g = smooth(np.where(ctx.admissible, total, 0.0), self.params.sigma)
        return scores, g

    def compute(self, obs: Observation) -> np.ndarray:
        """The chosen pair for the state the command will act on: ``obs`` predicted over the
        plant's declared latency (:mod:`..latency`; ``obs`` itself in the ideal loop)."""
        seen = obs
        obs = self.compensation.predict(self.denoised(obs), self.dynamics)
        ctx = self.context(obs)
        weights = self.weights()
        scores, g = self.evaluate(ctx, weights)
        found = bool(ctx.admissible.any())
        k: tuple[Any, ...]
        escape = self.escape_choice(ctx, obs) if found else None
        if escape is not None:
            k = escape
        elif found:
            k = held_choice(ctx.window, np.where(ctx.admissible, g, -np.inf), *self.hold(obs))
        else:  # nothing is safe: brake hardest on the longest free arc
            lowest = ctx.v == ctx.v.min()
            k = np.unravel_index(int(np.argmax(np.where(lowest, ctx.dist, -np.inf))), g.shape)
        v, w = float(ctx.v[k]), float(ctx.w[k])
        self.info = self.step_info(
            ctx,
            window=ctx.window.bounds,
            dynamic_window=ctx.window.dynamic,
            limits=ctx.window.limits,
            v=ctx.v,
            w=ctx.w,
            dist=ctx.dist,
            admissible=ctx.admissible,
            scores=scores,
            weights=weights,
            objective=g,
            choice=(v, w),
            choice_index=(int(k[0]), int(k[1])),
            admissible_found=found,
            pose=obs.pose.copy(),
            horizon=ctx.horizon,
            arc_end=ctx.end,
            arc=arc_points(
                obs.pose, v, w, float(min(ctx.horizon, ctx.dist[k] / v)) if v > 0 else ctx.horizon
            ),
            points=ctx.points,
            moving=self._moving,
            escaping=escape is not None,
        )
        u = self.drive(obs, v, w)
        self.compensation.record(seen, u)
        return u

    def escape_choice(self, ctx: WindowContext, obs: Observation) -> tuple[int, int] | None:
        """The turn away from a wedge (:class:`.recovery.Escape`) where ``escape`` acts, or None."""
        if not wanted(self.params.escape, obs):
            return None
        acc = limits_of(self.dynamics, obs.plant)[4]
        return self.escaper.choice(ctx, window_stop(ctx.v, obs.dt, self.params.headway, acc))

    def hold(self, obs: Observation) -> tuple[np.ndarray, float]:
        """The last command sent and the hysteresis ``hold`` on the next: where the plant
        declares a delay and a command was sent, else none (0)."""
        h = float(getattr(self.params, "hold", 0.0))
        if obs.plant is None or not obs.plant.late or not self.compensation.sent:
            h = 0.0
        return (self.compensation.sent[-1][1] if h else np.zeros(2)), h

    def denoised(self, obs: Observation) -> Observation:
        """``obs`` with its scan's range noise filtered where the scan declares one
        (:func:`~sidestep.perception.denoise`, a running median of ``scan_median`` beams);
        ``obs`` itself for an exact scan."""
        if obs.scan is None:
            return obs
        scan = denoise(obs.scan, self.params.scan_median)
        self._noise = float(scan.noise_std)
        return obs if scan is obs.scan else replace(obs, scan=scan)

    def step_info(self, ctx: WindowContext, **fields: Any) -> WindowInfo:
        """This step's info from the fields every window method has (a member that reports
        more returns its own subclass)."""
        return WindowInfo(**fields)


__all__ = ["DynamicWindow", "DynamicWindowParams", "WindowInfo", "WindowParams"]
