"""The dynamic window approach (Fox, Burgard & Thrun 1997) and the global dynamic window
(Brock & Khatib 1999): search the velocity space (v, ω) of circular arcs (seed §1.2.5).

The robot moves on arcs of curvature κ = ω/v. Three sets of velocities are intersected:

    V_s = {(v, ω) | 0 ≤ v ≤ v_max, |ω| ≤ ω_max}                                   (limits)
    V_d = {(v, ω) | v ∈ [v_a − v̇ Δt, v_a + v̇ Δt], ω ∈ [ω_a − ω̇ Δt, ω_a + ω̇ Δt]}   (window)
    V_a = {(v, ω) | v Δt + v² / (2 v̇) ≤ dist(v, ω)}                             (admissible)

with (v_a, ω_a) the current velocity, Δt the control period and dist(v, ω) the arc length to
the first obstacle point on the curvature (capped at ``dist_cap``). V_a is Fox's "can still stop
before the obstacle", with the one period of latency before braking starts. Among the pairs of
V_r = V_s ∩ V_d ∩ V_a the robot takes the maximum of the objective (seed eq. 1.2)

    G(v, ω) = σ(α · heading(v, ω) + β · dist(v, ω) + γ · velocity(v, ω))

each term normalised to [0, 1] over the admissible window and σ a Gaussian smoothing over the
sampled window. heading = π − |∠(θ_end, goal − p_end)| at the pose p_end reached after the
horizon T on the arc (or where the arc meets an obstacle), velocity = v.

The sum is a list of small weighted *critics* (as Navigation2's DWB scores trajectories): any
object with ``name``, ``weight`` and ``score(ctx) -> array`` over the window grid can be added
to a controller (``add_critic``) or reweighed (``reweigh``).

The distance to collision is exact and vectorised over all pairs and all scan points. For a
point p = (x, y) in the robot frame and a disc robot of radius r, the arc of curvature κ meets
p iff |κ a − y| ≤ r with a = (|p|² − r²)/2 (p lies in the annulus of width 2r about the arc),
i.e. iff κ ∈ [(y − r)/a, (y + r)/a], an interval found by bisection in the sorted κ; then, with y' = y·sgn κ and k = |κ|,

    θ_p = atan2(k x, 1 − k y') mod 2π,   cos Δ = (1 − k y' + k² a) / √(k²|p|² − 2 k y' + 1),
    s(κ, p) = ((θ_p − Δ) mod 2π) / k           (s = x − √(r² − y²) on a straight line)

The global dynamic window replaces the heading term by progress along NF1, the grassfire
navigation function from the goal over an occupancy grid of what the robot has sensed so far
(and an optional prior ``Observation.map``):

    nf1(v, ω) = NF1(p) − min_k NF1(p_k)        (p_k: poses along the arc)

so the window follows the free-space distance to the goal and leaves concave traps (a U-shaped
obstacle) the plain window cannot see out of. The grid is the robot's configuration space: a
cell is occupied iff its centre lies within the robot's radius of a sensed hit (exact, on
``resolution`` = 0.05 m cells, so every gap the robot fits through keeps free cells), and the
8-connected wave never steps diagonally between two occupied cells.

Choices beyond the papers (measured on the 20 ``forest`` scenarios, whose gaps leave the robot
a few centimetres): dist is capped at ``dist_cap`` = 1 m (Fox's "large constant" for a free
arc, Simmons' L), so a long free arc does not outweigh the goal; the global window's velocity
term spans the whole speed range (``VelocityCritic(absolute=True)``) and its progress term
half the horizon's reach, so a few centimetres between arcs are not blown up to full weight by
the normalisation; and the NF1 is redone at most every ``nf1_period`` s.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Literal, Protocol, Sequence, runtime_checkable

import numpy as np

from ..params import Spec, param, params_model
from ..dynamics import unicycle_step
from ..geometry import wrap_angle
from ..planning import NavigationFunction, OccupancyGrid, configuration_space, nf1
from .base import Controller, Observation, register
from ..perception import MovingObstacles, ObstacleTracker, contact_time

TWO_PI = 2.0 * np.pi
STRAIGHT = 1e-4  # |κ| (1/m) below which an arc is treated as a straight line


# ------------------------------------------------------------------------- the window
@dataclass(frozen=True, eq=False)
class Window:
    """The sampled velocity space: V_d (``dynamic``), V_s (``limits``), the search region
    V_s ∩ V_d (``bounds``: v_lo, v_hi, ω_lo, ω_hi) and its grid ``v``, ``w`` (n_v, n_ω)."""

    dynamic: tuple[float, float, float, float]
    limits: tuple[float, float, float, float]
    bounds: tuple[float, float, float, float]
    v: np.ndarray
    w: np.ndarray


def limits_of(dynamics: Any) -> tuple[float, float, float, float, float, float]:
    """(v_min, v_max, ω_min, ω_max, v̇, ω̇) of a dynamics model; missing accelerations are unbounded.
    Only forward arcs are searched, so v_min is at least 0."""
    v_max = float(dynamics.max_speed)
    v_min = max(0.0, float(getattr(dynamics, "min_speed", 0.0)))
    w_max = float(getattr(dynamics, "max_omega", np.pi))
    acc = float(getattr(dynamics, "max_accel", np.inf))
    w_acc = float(getattr(dynamics, "max_angular_accel", np.inf))
    return v_min, v_max, -w_max, w_max, acc, w_acc


def dynamic_window(
    velocity: np.ndarray, dynamics: Any, period: float, n_v: int, n_w: int
) -> Window:
    """V_s ∩ V_d around the current ``velocity`` (v_a, ω_a), sampled on an n_v × n_ω grid."""
    v_min, v_max, w_min, w_max, acc, w_acc = limits_of(dynamics)
    va = float(np.clip(velocity[0], v_min, v_max))
    wa = float(np.clip(velocity[1], w_min, w_max))
    dyn = (va - acc * period, va + acc * period, wa - w_acc * period, wa + w_acc * period)
    lo_v, hi_v = max(dyn[0], v_min), min(dyn[1], v_max)
    lo_w, hi_w = max(dyn[2], w_min), min(dyn[3], w_max)
    v, w = np.meshgrid(np.linspace(lo_v, hi_v, n_v), np.linspace(lo_w, hi_w, n_w), indexing="ij")
    return Window(dyn, (v_min, v_max, w_min, w_max), (lo_v, hi_v, lo_w, hi_w), v, w)


# -------------------------------------------------------------- distance along the arcs
def curvature(v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """κ = ω / v (1/m); +inf where v = 0 (turning on the spot sweeps no area)."""
    v, w = np.asarray(v, dtype=float), np.asarray(w, dtype=float)
    k = np.full(np.broadcast_shapes(v.shape, w.shape), np.inf)
    np.divide(w, v, out=k, where=v > 0)
    return k


def arc_distance(
    kappa: np.ndarray, points: np.ndarray, radius: float | np.ndarray, cap: float
) -> np.ndarray:
    """Arc length (m) from the robot (origin, heading +x) along each curvature ``kappa`` (P,)
    until a disc of ``radius`` first touches one of ``points`` (N, 2, robot frame), capped at
    ``cap``. A per-point ``radius`` (N,) makes the points circles (the curvature-velocity
    method's obstacles, grown by the robot's radius). Vectorised over all P × N pairs: the
    pairs passing the annulus test are found by bisection in the sorted curvatures
    (:func:`annulus_pairs`, O(N log P + hits)), the trigonometry runs only on them.
    A point already inside its disc counts at the robot's present distance from it: an arc
    that brings the robot closer meets it at once, an arc that takes the robot away is free.
    """
    kappa = np.asarray(kappa, dtype=float).ravel()
    out = np.full(kappa.shape, float(cap))
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(pts) or not len(kappa):
        return out
    r = np.broadcast_to(np.asarray(radius, dtype=float), (len(pts),))
    x, y = pts[:, 0], pts[:, 1]
    rho2 = x * x + y * y
    near = rho2 <= (cap + r) ** 2  # farther points cannot be met within the cap
    x, y, r, rho2 = x[near], y[near], r[near], rho2[near]
    if not len(x):
        return out
    inside = rho2 <= r * r
    if inside.any():
        # a point already within the disc (a grazing pass between two beams, a margin eaten
        # by rounding) shrinks to the robot's present distance: the arcs that move the robot
        # closer to it meet it at once, those that move away stay free — otherwise no arc
        # would be admissible and the robot could never back away from it
        if np.any(rho2[inside] <= 1e-12):  # at the robot's centre: every arc is blocked
            return np.where(np.isinf(kappa), out, 0.0)
        r = np.where(inside, np.sqrt(rho2) * (1.0 - 1e-6), r)
    a = 0.5 * (rho2 - r * r)
    i, j = annulus_pairs(kappa, a, y, r)
    if not len(i):
        return out
    k, xj, yj, aj, rj = kappa[i], x[j], y[j], a[j], r[j]
    straight = np.abs(k) < STRAIGHT
    kk = np.abs(k)
    yy = np.where(k < 0, -yj, yj)
    denom = np.sqrt(np.maximum(kk * kk * rho2[j] - 2.0 * kk * yy + 1.0, 1e-300))
    delta = np.arccos(np.clip((1.0 - kk * yy + kk * kk * aj) / denom, -1.0, 1.0))
    theta = np.mod(np.arctan2(kk * xj, 1.0 - kk * yy), TWO_PI)
    with np.errstate(divide="ignore", invalid="ignore"):
        s_arc = np.mod(theta - delta, TWO_PI) / kk
    s_line = xj - np.sqrt(np.maximum(rj * rj - yj * yj, 0.0))
    s = np.where(straight, np.where(s_line >= 0, s_line, np.inf), s_arc)
    np.minimum.at(out, i, s)
    return out


def annulus_pairs(
    kappa: np.ndarray, a: np.ndarray, y: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """All pairs (i, j) with |κ_i a_j − y_j| ≤ r_j (a_j > 0), without the P × N test: the
    curvatures meeting point j form the interval κ ∈ [(y_j − r_j)/a_j, (y_j + r_j)/a_j], found by
    bisection in the sorted κ. The interval is widened by 10⁻⁹ (relative) against rounding and
    its candidates are then put to the exact test, so the pairs are exactly those of the test."""
    order = np.argsort(kappa, kind="stable")
    ks = kappa[order]
    lo_k, hi_k = (y - r) / a, (y + r) / a
    lo = np.searchsorted(ks, lo_k - 1e-9 * (1.0 + np.abs(lo_k)), "left")
    hi = np.searchsorted(ks, hi_k + 1e-9 * (1.0 + np.abs(hi_k)), "right")
    cnt = hi - lo
    total = int(cnt.sum())
    if not total:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    j = np.repeat(np.arange(len(a)), cnt)
    start = np.cumsum(cnt) - cnt
    i = order[np.arange(total) - np.repeat(start - lo, cnt)]
    with np.errstate(invalid="ignore"):
        exact = np.abs(kappa[i] * a[j] - y[j]) <= r[j]
    return i[exact], j[exact]


def ray_distance(
    phi: np.ndarray, points: np.ndarray, radius: float | np.ndarray, cap: float
) -> np.ndarray:
    """Distance (m) a disc of ``radius`` can move straight along robot-frame directions
    ``phi`` (M,) before touching one of ``points`` (N, 2), capped at ``cap``."""
    phi = np.asarray(phi, dtype=float).ravel()
    out = np.full(phi.shape, float(cap))
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(pts) or not len(phi):
        return out
    r = np.broadcast_to(np.asarray(radius, dtype=float), (len(pts),))
    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    along = c * pts[None, :, 0] + s * pts[None, :, 1]
    across = -s * pts[None, :, 0] + c * pts[None, :, 1]
    gap = r[None] ** 2 - across**2
    d = np.where((gap >= 0) & (along >= 0), along - np.sqrt(np.maximum(gap, 0.0)), np.inf)
    return np.minimum(out, np.maximum(d.min(axis=1), 0.0))


def arc_pose(pose: np.ndarray, v: np.ndarray, w: np.ndarray, t: np.ndarray | float) -> np.ndarray:
    """The pose (…, 3) after time ``t`` on each arc (v, ω) from ``pose`` (exact)."""
    return unicycle_step(pose, v, w, t)


def arc_points(pose: np.ndarray, v: float, w: float, t: float, n: int = 20) -> np.ndarray:
    """``n`` poses (n, 3) along one arc, from ``pose`` to time ``t``."""
    ts = np.linspace(0.0, t, n)
    return arc_pose(np.asarray(pose, dtype=float), np.full(n, v), np.full(n, w), ts)


# ------------------------------------------------------------------------------ critics
@dataclass(frozen=True, eq=False)
class WindowContext:
    """What a critic sees: the window grid (``v``, ``w``, κ), the distance to collision ``dist``
    (m) and the ``admissible`` mask on it, the poses ``end`` (n_v, n_ω, 3) reached after the
    horizon (or at the obstacle), the observation, the robot's radius, and — for the global
    window — the ``navigation`` function (NF1 sampled at world points)."""

    obs: Observation
    goal: np.ndarray
    window: Window
    kappa: np.ndarray
    dist: np.ndarray
    admissible: np.ndarray
    end: np.ndarray
    t_end: np.ndarray
    horizon: float
    radius: float | np.ndarray
    cap: float
    points: np.ndarray
    navigation: "NavigationFunction | None" = None

    @property
    def v(self) -> np.ndarray:
        return self.window.v

    @property
    def w(self) -> np.ndarray:
        return self.window.w


@runtime_checkable
class Critic(Protocol):
    """One term of the objective: ``score(ctx)`` gives an array over the window grid, higher
    is better. It is normalised to [0, 1] over the admissible pairs (unless the critic sets
    ``normalise = False``) and added with its ``weight``."""

    name: str
    weight: float

    def score(self, ctx: WindowContext) -> np.ndarray: ...


@dataclass(frozen=True)
class HeadingCritic:
    """heading(v, ω) = π − |∠(θ_end, goal − p_end)| (rad): faces the goal at the arc's end."""

    weight: float = 1.0
    name: str = "heading"

    def score(self, ctx: WindowContext) -> np.ndarray:
        e = ctx.end
        to_goal = np.arctan2(ctx.goal[1] - e[..., 1], ctx.goal[0] - e[..., 0])
        return np.pi - np.abs(wrap_angle(to_goal - e[..., 2]))

    def span(self, ctx: WindowContext) -> float:
        return float(np.pi / 2)


@dataclass(frozen=True)
class DistCritic:
    """dist(v, ω): the arc length (m) to the first obstacle on the curvature (capped)."""

    weight: float = 1.0
    name: str = "dist"

    def score(self, ctx: WindowContext) -> np.ndarray:
        return ctx.dist

    def span(self, ctx: WindowContext) -> float:
        return 0.5 * ctx.cap


@dataclass(frozen=True)
class VelocityCritic:
    """velocity(v, ω) = v (m/s): fast progress. With ``absolute`` the spread that counts as a
    full unit is the whole speed range v_max − v_min, not just the window's (the window is
    only 2 v̇ Δt tall, so a renormalised velocity term would weigh a 0.2 m/s difference as
    much as the full range and keep the robot at top speed where it cannot turn)."""

    weight: float = 1.0
    name: str = "velocity"
    absolute: bool = False

    def score(self, ctx: WindowContext) -> np.ndarray:
        return ctx.v

    def span(self, ctx: WindowContext) -> float:
        lo, hi = ctx.window.limits[:2]
        return float(hi - lo) if self.absolute else 0.0


@dataclass(frozen=True)
class NF1Critic:
    """nf1(v, ω) = NF1(p) − min_k NF1(p_k) (m): progress along the navigation function, the
    best value reached at ``samples`` poses p_k along the arc (so an arc through the goal
    scores its full distance; Brock & Khatib's replacement for the heading term). A full unit
    after normalisation is half the way the robot can go in the horizon, v_max T / 2, so that
    a small difference between arcs (a few cells) is not blown up to the whole weight α."""

    weight: float = 1.0
    name: str = "nf1"
    samples: int = 12

    def score(self, ctx: WindowContext) -> np.ndarray:
        if ctx.navigation is None:
            raise ValueError("the nf1 critic needs a navigation function (global_dwa)")
        here = ctx.navigation.value(ctx.obs.pose[None, :2])[0]
        f = np.linspace(1.0 / self.samples, 1.0, self.samples)
        t = ctx.t_end[..., None] * f
        pk = arc_pose(ctx.obs.pose, ctx.v[..., None], ctx.w[..., None], t)
        return here - ctx.navigation.value(pk[..., :2]).min(axis=-1)

    def span(self, ctx: WindowContext) -> float:
        return 0.5 * ctx.horizon * ctx.window.limits[1]


def normalised(score: np.ndarray, admissible: np.ndarray, span: float = 0.0) -> np.ndarray:
    """(s − min) / max(max − min, span) over the admissible pairs: 0 for the worst pair, 1 for
    the best unless their spread is below ``span`` (a difference the critic deems small is not
    blown up to a full unit); 0 everywhere where the critic cannot decide."""
    s = np.asarray(score, dtype=float)
    if not admissible.any():
        return np.zeros_like(s)
    vals = s[admissible]
    finite = vals[np.isfinite(vals)]
    if not len(finite):
        return np.zeros_like(s)
    lo, hi = float(finite.min()), float(finite.max())
    if hi - lo <= 1e-12:
        return np.zeros_like(s)
    out = (np.nan_to_num(s, nan=lo, posinf=hi, neginf=lo) - lo) / max(hi - lo, span)
    return np.clip(out, 0.0, 1.0)


def smooth(g: np.ndarray, sigma: float) -> np.ndarray:
    """σ of the objective: a Gaussian blur of ``sigma`` samples over the window grid."""
    if sigma <= 0:
        return g
    from scipy.ndimage import gaussian_filter

    return gaussian_filter(g, sigma, mode="nearest")


# --------------------------------------------------------------------------- the params
@params_model
class WindowParams(Spec):
    """The sampled velocity space and the admissibility test, shared by the window methods."""

    n_v: int = param(20, "samples of v across the window", gt=0)
    n_omega: int = param(40, "samples of ω across the window", gt=0)
    horizon: float = param(1.5, "prediction horizon T (s) along each arc", gt=0)
    sigma: float = param(1.0, "smoothing σ of the objective (window samples; 0: none)",
                         ge=0)
    headway: float = param(0.5, "time (s) of travel kept free beyond the braking distance",
                           ge=0)
    safety_margin: float = param(0.02, "added to the robot's radius for collision (m); the "
                                 "scan already sees obstacles grown by the world's margin",
                                 ge=0)
    dist_cap: float | None = param(
        1.0, "dist(v, ω) is capped here (m): an arc free this far counts as free (Simmons' L; "
        "it must exceed the stopping distance at v_max); none: the scan's max range",
        gt=0,
    )
    track_moving: bool = param(True, "track moving obstacles in the scans and check arcs "
                               "against their predicted positions (Seder & Petrović 2007)")
    moving_horizon: float = param(3.0, "how far ahead (s) moving obstacles are predicted",
                                  gt=0)
    moving_step: float = param(0.1, "time step (s) of the moving-obstacle check", gt=0)
    moving_speed: float = param(0.1, "a tracked obstacle faster than this (m/s) is moving",
                                gt=0)


@params_model
class DynamicWindowParams(WindowParams):
    alpha: float = param(0.5, "weight α of the heading (or nf1) term", ge=0)
    beta: float = param(1.0, "weight β of the dist term", ge=0)
    gamma: float = param(0.5, "weight γ of the velocity term", ge=0)


@register
class DynamicWindow(Controller):
    """Fox, Burgard & Thrun's dynamic window on a range scan (seed §1.2.5, eq. 1.2)."""

    name = "dwa"
    summary = "dynamic window: admissible (v, ω) arcs scored by heading, dist, velocity (Fox 1997)"
    Params = DynamicWindowParams
    requires = frozenset({"scan"})

    def __init__(self, params: Any = None, *, critics: Sequence[Critic] | None = None,
                 **overrides: Any) -> None:
        super().__init__(params, **overrides)
        self.critics: list[Critic] = []
        for c in critics if critics is not None else self.default_critics():
            self.add_critic(c)

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        self.tracker: ObstacleTracker | None = None

    # ------------------------------------------------------------------------- critics
    def default_critics(self) -> list[Critic]:
        p = self.params
        return [HeadingCritic(p.alpha), DistCritic(p.beta), VelocityCritic(p.gamma)]

    def add_critic(self, critic: Critic) -> None:
        """Add a term to the objective; its ``name`` must be new."""
        if not isinstance(critic, Critic):
            raise TypeError(f"{critic!r} is not a critic (needs name, weight and score(ctx))")
        if any(c.name == critic.name for c in self.critics):
            raise ValueError(f"a critic named {critic.name!r} is already there")
        self.critics.append(critic)

    def remove_critic(self, name: str) -> Critic:
        c = self.critic(name)
        self.critics.remove(c)
        return c

    def critic(self, name: str) -> Critic:
        for c in self.critics:
            if c.name == name:
                return c
        known = ", ".join(c.name for c in self.critics)
        raise KeyError(f"no critic named {name!r} (known: {known})")

    def reweigh(self, name: str, weight: float) -> None:
        """Set a critic's weight (frozen dataclass critics are replaced by a copy)."""
        i = self.critics.index(self.critic(name))
        c = self.critics[i]
        try:
            self.critics[i] = replace(c, weight=float(weight))  # type: ignore[type-var]
        except TypeError:
            c.weight = float(weight)

    # ---------------------------------------------------------------------------- steps
    def navigation(self, obs: Observation) -> NavigationFunction | None:
        """The navigation function for the critics (none for the plain window)."""
        return None

    def obstacles(self, obs: Observation, static: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray | float]:
        """Obstacle points in the robot frame (N, 2) and the radius (m) at which the robot's
        centre touches them: the scan hits (those marked ``static``, a mask over the hits),
        grown by the robot's radius and the margin."""
        if obs.scan is None:
            raise ValueError(f"{self.name} needs a RangeFinder scan")
        pts = obs.scan.points()
        return (pts if static is None else pts[static]), self.collision_radius

    def safety_obstacles(self, obs: Observation, static: np.ndarray | None = None
                         ) -> tuple[np.ndarray, np.ndarray | float] | None:
        """The obstacles of the admissibility test when they differ from :meth:`obstacles`'
        (none: the same)."""
        return None

    @property
    def collision_radius(self) -> float:
        return self.robot.radius + self.params.safety_margin

    def moving(self, obs: Observation) -> MovingObstacles | None:
        """The moving obstacles tracked in the scans so far (none when tracking is off)."""
        if not self.params.track_moving or obs.scan is None:
            return None
        if getattr(self, "tracker", None) is None:
            self.tracker = ObstacleTracker(min_speed=self.params.moving_speed)
        return self.tracker.update(obs.scan, obs.pose, obs.t)

    def cap(self, obs: Observation) -> float:
        if self.params.dist_cap is not None:
            return self.params.dist_cap
        return float(obs.scan.max_range) if obs.scan is not None else 5.0

    def context(self, obs: Observation) -> WindowContext:
        """The window, dist(v, ω), V_a and the predicted poses for one observation."""
        p = self.params
        win = dynamic_window(obs.velocity, self.dynamics, obs.dt, p.n_v, p.n_omega)
        moving = self.moving(obs)
        points, radius = self.obstacles(obs, None if moving is None else ~moving.moving_hits)
        kappa = curvature(win.v, win.w)
        cap = self.cap(obs)
        dist = arc_distance(kappa, points, radius, cap).reshape(win.v.shape)
        spin = win.v <= 0
        if spin.any():  # a turn on the spot sweeps nothing: score the way it opens instead
            dist[spin] = ray_distance(win.w[spin] * p.horizon, points, radius, cap)
        acc = limits_of(self.dynamics)[4]
        brake = win.v**2 / (2.0 * acc) if np.isfinite(acc) else np.zeros_like(win.v)
        # the headway is kept beyond the braking distance except on the hardest braking row
        headway = np.where(win.v <= win.bounds[0], 0.0, p.headway)
        stop = win.v * (obs.dt + headway) + brake
        safety = self.safety_obstacles(obs, None if moving is None else ~moving.moving_hits)
        if safety is None:
            admissible = (stop <= dist) | spin
        else:
            admissible = (stop <= arc_distance(kappa, *safety, cap).reshape(win.v.shape)) | spin
        if moving is not None and len(moving):
            dist, safe = self.moving_check(obs, win, moving, dist, acc)
            admissible &= safe
        self._moving = moving
        with np.errstate(divide="ignore", invalid="ignore"):
            t_end = np.where(win.v > 0, np.minimum(p.horizon, dist / win.v), p.horizon)
        end = arc_pose(obs.pose, win.v, win.w, t_end)
        return WindowContext(obs, self.goal, win, kappa, dist, admissible, end, t_end, p.horizon,
                             radius, cap, points, self.navigation(obs))

    def moving_check(self, obs: Observation, win: Window, moving: MovingObstacles,
                     dist: np.ndarray, acc: float) -> tuple[np.ndarray, np.ndarray]:
        """Seder & Petrović's test of each arc against the moving obstacles' predicted discs:
        dist(v, ω) becomes v·τ_c when the robot, staying on the arc, meets one at τ_c; a pair
        is safe when the robot, keeping it for Δt + headway and then braking at v̇ along the
        arc (and standing after), meets none within ``moving_horizon``."""
        p = self.params
        ts = np.arange(1, int(np.ceil(p.moving_horizon / p.moving_step)) + 1) * p.moving_step
        v, w = win.v[..., None], win.w[..., None]
        r = self.collision_radius
        go = arc_pose(obs.pose, v, w, ts)
        tau = contact_time(go, ts, moving, r, np.inf)
        with np.errstate(invalid="ignore"):
            dist = np.where(win.v > 0, np.minimum(dist, win.v * tau), dist)
        t0 = obs.dt + p.headway
        if np.isfinite(acc):
            tb = np.clip(ts - t0, 0.0, v / acc)
            s_arc = v * np.minimum(ts, t0) + v * tb - 0.5 * acc * tb**2
        else:
            s_arc = v * np.minimum(ts, t0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_eff = np.where(v > 0, s_arc / v, ts)
        stopping = arc_pose(obs.pose, v, np.where(v > 0, w, 0.0), t_eff)
        safe = np.isinf(contact_time(stopping, ts, moving, r, np.inf))
        return dist, safe

    def evaluate(self, ctx: WindowContext) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Every critic's normalised score and the smoothed objective G over the window."""
        scores: dict[str, np.ndarray] = {}
        total = np.zeros(ctx.v.shape)
        for c in self.critics:
            s = np.broadcast_to(np.asarray(c.score(ctx), dtype=float), ctx.v.shape)
            if getattr(c, "normalise", True):
                span = c.span(ctx) if hasattr(c, "span") else 0.0
                s = normalised(s, ctx.admissible, span)
            scores[c.name] = s
            total = total + c.weight * s
        g = smooth(np.where(ctx.admissible, total, 0.0), self.params.sigma)
        return scores, g

    def compute(self, obs: Observation) -> np.ndarray:
        ctx = self.context(obs)
        scores, g = self.evaluate(ctx)
        found = bool(ctx.admissible.any())
        if found:
            k = np.unravel_index(int(np.argmax(np.where(ctx.admissible, g, -np.inf))), g.shape)
        else:  # nothing is safe: brake hardest on the longest free arc
            lowest = ctx.v == ctx.v.min()
            k = np.unravel_index(int(np.argmax(np.where(lowest, ctx.dist, -np.inf))), g.shape)
        v, w = float(ctx.v[k]), float(ctx.w[k])
        self.info = {
            "window": ctx.window.bounds,
            "dynamic_window": ctx.window.dynamic,
            "limits": ctx.window.limits,
            "v": ctx.v,
            "w": ctx.w,
            "dist": ctx.dist,
            "admissible": ctx.admissible,
            "scores": scores,
            "weights": {c.name: c.weight for c in self.critics},
            "objective": g,
            "choice": (v, w),
            "choice_index": (int(k[0]), int(k[1])),
            "admissible_found": found,
            "pose": obs.pose.copy(),
            "horizon": ctx.horizon,
            "arc_end": ctx.end,
            "arc": arc_points(obs.pose, v, w, float(min(ctx.horizon, ctx.dist[k] / v)) if v > 0
                              else ctx.horizon),
            "points": ctx.points,
            "moving": self._moving,
        }
        if ctx.navigation is not None:
            self.info["nf1"] = ctx.navigation
        return self.drive(obs, v, w)


# ----------------------------------------------------------------- the global window
@params_model
class GlobalDynamicWindowParams(DynamicWindowParams):
    resolution: float = param(0.05, "NF1 grid cell size (m)", gt=0)
    grid_margin: float = param(3.0, "the grid spans the start–goal box grown by this (m)",
                               gt=0)
    inflate: float = param(0.0, "cells whose centre lies within the robot's radius + this (m) "
                           "of a scan hit are occupied (the hits already lie on obstacles "
                           "grown by the world's margin)", ge=0)
    connectivity: Literal[4, 8] = param(8, "NF1 wavefront neighbourhood (4 or 8; 8 never cuts a corner "
                              "between two occupied cells)")
    nf1_period: float = param(0.25, "the NF1 wavefront is redone at most this often (s) when "
                              "new cells were marked (the scan still decides admissibility)",
                              ge=0)


@register
class GlobalDynamicWindow(DynamicWindow):
    """Brock & Khatib's global dynamic window: progress along NF1 over a sensed grid."""

    name = "global_dwa"
    summary = "global dynamic window: NF1 progress over a grid of sensed hits (Brock 1999)"
    Params = GlobalDynamicWindowParams
    requires = frozenset({"scan", "map"})

    @property
    def needs(self) -> frozenset[str]:
        return frozenset({"scan"})

    def default_critics(self) -> list[Critic]:
        p = self.params
        return [NF1Critic(p.alpha), DistCritic(p.beta), VelocityCritic(p.gamma, absolute=True)]

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        self.grid: OccupancyGrid | None = None
        self.nav: NavigationFunction | None = None
        self.updates = 0
        self._stale = False
        self._nf1_t = -np.inf

    def stats(self) -> dict[str, float]:
        return {"nf1_updates": float(getattr(self, "updates", 0))}

    def _bounds(self) -> np.ndarray:
        g = self.grid
        assert g is not None
        lo = np.array(g.origin)
        return np.concatenate([lo, lo + np.array(g.shape[::-1]) * g.resolution])

    def _grid_for(self, pose: np.ndarray, prior: Any, edge: float) -> OccupancyGrid:
        """A grid over the start–goal box grown by ``grid_margin`` and over the robot's
        surroundings grown by ``edge`` (by a further metre when the robot neared the old grid's
        edge, so it is not regrown every step), keeping every cell sensed so far and the prior
        map's."""
        p = self.params
        lo = np.minimum(np.minimum(pose[:2], self.goal) - p.grid_margin,
                        pose[:2] - edge - (1.0 if self.grid is not None else 0.0))
        hi = np.maximum(np.maximum(pose[:2], self.goal) + p.grid_margin,
                        pose[:2] + edge + (1.0 if self.grid is not None else 0.0))
        if self.grid is not None:
            b = self._bounds()
            lo, hi = np.minimum(lo, b[:2]), np.maximum(hi, b[2:])
        grid = OccupancyGrid.empty((lo[0], lo[1], hi[0], hi[1]), p.resolution)
        for known in (self.grid, prior if isinstance(prior, OccupancyGrid) else None):
            if known is not None and known.occupied.any():
                rc = grid.cell(known.cell_centres()[known.occupied])
                ok = grid.inside(rc)
                grid.occupied[rc[ok, 0], rc[ok, 1]] = True
        return grid

    def navigation(self, obs: Observation) -> NavigationFunction:
        """Mark the new scan hits and, when the grid changed, redo the NF1 wavefront."""
        p = self.params
        pose = obs.pose
        changed = False
        edge = 1.0 + (obs.scan.max_range if obs.scan is not None else 0.0)
        if self.grid is None or np.any(pose[:2] - edge < self._bounds()[:2]) or np.any(
            pose[:2] + edge > self._bounds()[2:]
        ):
            self.grid = self._grid_for(pose, obs.map, edge)
            changed = True
        g = self.grid
        if obs.scan is not None and obs.scan.hit.any():
            hits = obs.scan.points(pose)
            moving = getattr(self, "_moving", None)
            if moving is not None and len(moving):  # moving discs would smear over the grid
                hits = hits[~moving.moving_hits]
            new = configuration_space(g, hits, self.robot.radius + p.inflate)
            if np.any(new.occupied != g.occupied):
                self.grid = g = new
                self._stale = True
        due = obs.t - self._nf1_t >= p.nf1_period - 1e-9
        if changed or self.nav is None or (self._stale and due):
            self.nav = NavigationFunction(g, nf1(g, self.goal, p.connectivity,
                                                 corner_cutting=False))
            self.updates += 1
            self._stale, self._nf1_t = False, obs.t
        return self.nav


__all__ = [
    "Window", "WindowContext", "Critic", "HeadingCritic", "DistCritic", "VelocityCritic",
    "NF1Critic", "NavigationFunction", "configuration_space", "DynamicWindow", "DynamicWindowParams",
    "GlobalDynamicWindow", "GlobalDynamicWindowParams", "dynamic_window", "curvature",
    "arc_distance", "ray_distance", "arc_pose", "arc_points", "normalised", "smooth", "limits_of",
]
