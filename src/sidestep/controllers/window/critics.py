"""The critics of the window methods: the objective is a sum of small weighted terms (as
Navigation2's DWB scores trajectories), each normalised to [0, 1] over the admissible window.

Any object with ``name``, ``weight`` and ``score(ctx) -> array`` over the window grid is a
critic: it can be added to a controller (``add_critic``) or reweighed (``reweigh``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ...planning import NavigationFunction
from ...world.geometry import wrap_angle
from ..base import Observation
from .arcs import arc_pose
from .velocity_window import Window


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
    navigation: NavigationFunction | None = None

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


__all__ = ["WindowContext", "Critic", "HeadingCritic", "DistCritic", "VelocityCritic", "NF1Critic",
           "normalised", "smooth"]
