"""The curvature-velocity method (Simmons 1996; Mitjans 2014 §1.2.4, fig. 1.5).

The robot moves on arcs of curvature c = ω/v. Obstacles are circles: the scan's hits are cut
into runs of neighbouring beams, each run into pieces no wider than ``2·max_circle_radius``,
and each piece becomes the circle about its centroid that holds it (radius ≤ 2·max), grown by the
robot's radius and a margin (the configuration space of a disc robot).

An arc through the robot, tangent to its heading, meets a circle (x_o, y_o, ρ) exactly for the
curvatures between the two arcs tangent to it:

    c_min, c_max = 2 (y_o ∓ ρ) / (x_o² + y_o² − ρ²)

and along each curvature c the distance to collision d_c(c) is computed in velocity space (the
arc length to the first circle, exact; :func:`.arcs.arc_distance`), limited to L (``dist_cap``):
D_lim(v, ω) = min(L, min_obs d_c(ω/v, obs)).

The search is over the velocities that satisfy the physical constraints
0 ≤ v ≤ v_max, |ω| ≤ ω_max, the acceleration constraints (reachable within one control period
from the current velocity) and safety (the robot can stop within D_lim), and maximises

    f(v, ω) = α₁ · speed(v) + α₂ · dist(v, ω) + α₃ · head(ω)
    speed(v) = v / v_max,   dist(v, ω) = D_lim(v, ω) / L,   head(ω) = 1 − |θ_goal − ω T_c| / π

with θ_goal the goal's bearing in the robot frame and T_c a time constant. Each term is already
in [0, 1], so the terms are not renormalised over the window (Simmons' objective). The
defaults L = 1 m and α = (0.3, 1.0, 0.3) cross all 20 ``forest`` scenarios; with L the scan's
range (2 m) and α₃ = 0.6, 10 of them (16 with L = 1 m alone): the robot stops nose to a disc
with the goal behind it, where no arc in the small window gains more dist than it loses head.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from ...core.params import param, params_model
from ...perception import scan_circles
from ..base import Observation, register
from .critics import Critic, DistCritic, HeadCritic, SpeedCritic, WindowContext
from .dwa import CriticNames, DynamicWindow, WindowInfo, WindowParams


def tangent_curvatures(centres: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """c_min, c_max (1/m) of the arcs from the robot tangent to each circle (Mitjans 2014 fig. 1.5);
    every curvature between them meets the circle. NaN for a circle holding the robot."""
    x, y = centres[:, 0], centres[:, 1]
    den = x * x + y * y - radii * radii
    with np.errstate(divide="ignore", invalid="ignore"):
        c1 = np.where(den > 0, 2.0 * (y - radii) / den, np.nan)
        c2 = np.where(den > 0, 2.0 * (y + radii) / den, np.nan)
    return c1, c2


@dataclass(frozen=True)
class LimitedDistCritic(DistCritic):
    """dist(v, ω) = D_lim(v, ω) / L: :class:`~.critics.DistCritic` as Simmons weighs it, not
    renormalised (``cvm`` configures its ``dist`` so)."""

    normalise: bool = False


@dataclass(frozen=True, eq=False, kw_only=True)
class CurvatureVelocityInfo(WindowInfo):
    """:class:`~.dwa.WindowInfo` and the circle obstacles (robot frame, m) with their tangent
    curvatures (Mitjans 2014 fig. 1.5)."""

    circles: np.ndarray  # (C, 2) centres of the circles fitted to the scan's runs
    circle_radii: np.ndarray  # (C,) their radii (m)
    grown_radii: np.ndarray  # (C,) grown by the robot's radius and the margin (m)
    c_min: np.ndarray  # (C,) curvature (1/m) of the arc tangent on one side (NaN: holds the robot)
    c_max: np.ndarray  # (C,) and on the other
    curvature: np.ndarray  # (n_v, n_ω) ω/v of each pair (1/m; NaN where v = 0)


@params_model
class CurvatureVelocityParams(WindowParams):
    weight_params: ClassVar[dict[str, str]] = {
        "speed": "alpha_speed",
        "dist": "alpha_dist",
        "head": "alpha_head",
    }

    critics: CriticNames = param(
        ("speed", "dist", "head"),
        "the terms of f(v, ω), by name (dist as D_lim/L, not "
        "renormalised) or as package.module:Class",
    )
    alpha_speed: float = param(0.3, "weight α₁ of speed(v)", ge=0)
    alpha_dist: float = param(1.0, "weight α₂ of dist(v, ω)", ge=0)
    alpha_head: float = param(0.3, "weight α₃ of head(ω)", ge=0)
    t_c: float = param(0.5, "time constant T_c (s) of the heading term", gt=0)
    max_circle_radius: float = param(
        0.3,
        "scan runs are cut every 2× this path length (m), so no circle's radius exceeds 2× it",
        gt=0,
    )
    split_gap: float = param(0.25, "scan hits farther apart start a new obstacle (m)", gt=0)
    sigma: float = param(0.0, "smoothing of the objective (window samples; 0: none)", ge=0)


@register
class CurvatureVelocity(DynamicWindow):
    """Simmons' curvature-velocity method: circle obstacles, distance along each curvature."""

    name = "cvm"
    summary = "curvature-velocity method: circle obstacles, arcs scored by speed, dist, head (Simmons 1996)"
    Params = CurvatureVelocityParams

    def configure(self, critic: Critic) -> Critic:
        """Simmons' terms are not renormalised: dist is D_lim/L; head takes T_c (``t_c``)."""
        if type(critic) is DistCritic:
            return LimitedDistCritic()
        if type(critic) is HeadCritic:
            return replace(critic, t_c=self.params.t_c)
        return critic

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        self._circles = (np.zeros((0, 2)), np.zeros(0))  # the last scan's circles (robot frame)

    def obstacles(
        self, obs: Observation, static: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Scan hits as circles, grown by the robot's radius and the margin (the robot's
        configuration space). No grown circle may hold the robot: a circle is shrunk to keep
        clear of it, and the hits themselves stay obstacles too, so nothing goes uncovered."""
        if obs.scan is None:
            raise ValueError("cvm needs a RangeFinder scan")
        p = self.params
        reach = self.collision_radius
        beams = np.flatnonzero(obs.scan.hit)
        pts = obs.scan.points()
        if static is not None:
            beams, pts = beams[static], pts[static]
        centres, radii = scan_circles(pts, beams, p.split_gap, p.max_circle_radius, reach)
        radii = np.clip(np.minimum(radii, np.hypot(*centres.T) - reach - 1e-3), 0.0, None)
        self._circles = (centres, radii)
        return np.vstack([centres, pts]), np.concatenate([radii, np.zeros(len(pts))]) + reach

    def safety_obstacles(
        self, obs: Observation, static: np.ndarray | None = None
    ) -> tuple[np.ndarray, float]:
        """The admissibility test uses the hits themselves: circles cut afresh every scan can
        jump by up to their radius between scans and leave no pair that stops in time."""
        return DynamicWindow.obstacles(self, obs, static)  # type: ignore[return-value]

    def step_info(self, ctx: WindowContext, **fields: Any) -> CurvatureVelocityInfo:
        centres, radii = self._circles
        grown = radii + self.collision_radius
        c_min, c_max = tangent_curvatures(centres, grown)
        return CurvatureVelocityInfo(
            **fields,
            circles=centres,
            circle_radii=radii,
            grown_radii=grown,
            c_min=c_min,
            c_max=c_max,
            curvature=ctx.w / np.where(ctx.v > 0, ctx.v, np.nan),
        )


__all__ = [
    "CurvatureVelocity",
    "CurvatureVelocityInfo",
    "CurvatureVelocityParams",
    "HeadCritic",
    "LimitedDistCritic",
    "SpeedCritic",
    "tangent_curvatures",
]
