"""Mitjans 2014's own Bug (§2.1.1–2.1.2): a Bug2-like machine of two states on a sonar ring.

goal tracking:       ψ = ∠(q_goal − q),  v = min(v_max, ‖q_goal − q‖)
                     → obstacle following when a return lies in front (in the band of
                       half-width r + d_f/2 along the heading) closer than ``detect_distance``;
                       the side is the half of the scan with *fewer* obstructed beams.
obstacle following:  with φ the bearing of the closest return in the robot frame and σ = +1
                     for an obstacle kept on the left (−1 on the right), the robot turns until
                     φ = σ·π/2, then goes straight; when closer than d_f it turns away:
                         e = σ·min(0, σφ − (π/2 + γ)),   γ = clip(k_away (d_f − ρ), 0, γ_max)
                     → goal tracking once it has passed the edge it was following (the closest
                       return falls behind the beam, σφ > π/2 + ``edge_angle``, and the robot
                       is not closer than d_f: moving away comes first), or as soon as the
                       goal is closer than the nearest obstacle.
rotation:            ω = k_ω·e with Mitjans 2014's strong gain k_ω = 10 (fig. 2.4), e the angle
                     error; v is scaled by max(0, cos e) on a unicycle.

Mitjans 2014 leaves at every edge. Its §2.1.2 notes the price: unlike Bug2 the variant is not
complete. In a U-shaped trap, leaving at the tip of an arm turns the robot straight back in,
and a sonar of 1.5 m cannot see the bottom of the U from there. ``leave_closer`` (default on)
keeps the one condition of Bug2 that closes that loop: a passed edge is a leave point only if
the robot is closer to the goal than at the hit point, ‖q − q_goal‖ < ‖H − q_goal‖; otherwise
it goes on round the edge (turning to bring the closest return back abeam). Switch it off for
Mitjans 2014's literal machine.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.deprecation import renamed_attributes
from ...core.params import param, params_model
from ...world.geometry import wrap_angle
from ..base import Observation, register
from .follow import BugBase, BugInfo, FollowParams
from .geometry import corridor_distance

GOAL_TRACKING = "goal_tracking"
OBSTACLE_FOLLOWING = "obstacle_following"


@params_model
class BugMitjansParams(FollowParams):
    k_omega: float = param(10.0, "Mitjans 2014's P gain k_ω (1/s): ω = k_ω·(ψ − θ)", gt=0)
    detect_distance: float = param(
        0.5, "clearance (m) at which an obstacle in front starts the following", gt=0
    )
    edge_angle: float = param(
        0.5,
        "how far (rad) behind the beam the closest return must fall to pass the edge",
        gt=0,
    )
    k_away: float = param(4.0, "gain k_away (rad/m) of the turn away when closer than d_f", gt=0)
    gamma_max: float = param(0.4, "largest turn away γ_max (rad)", gt=0)
    leave_closer: bool = param(
        True,
        "leave at a passed edge only if closer to the goal than at the hit point (Bug2's "
        "condition; false: Mitjans 2014's literal rule, which loops in a U-shaped trap)",
    )


@dataclass(frozen=True, eq=False, kw_only=True)
class BugMitjansInfo(BugInfo):
    """:class:`~.follow.BugInfo` and, while following, the closest return's bearing."""

    bearing: float | None = None  # φ (rad) of the closest return from the reference heading


@register
class BugMitjans(BugBase):
    """Mitjans 2014's Bug: goal tracking and obstacle following, closest return kept at ±90°."""

    name = "bug_mitjans"
    summary = "Mitjans 2014's Bug (§2.1.1-2.1.2): track the goal, keep the obstacle at ±90°, leave at edges"
    Params = BugMitjansParams
    Info = BugMitjansInfo
    free_modes = frozenset({GOAL_TRACKING})
    boundary_passes = 1  # it never goes round an obstacle by design: a second pass is a loop

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        self.mode = GOAL_TRACKING
        self.heading_ref = 0.0
        self.d_hit = float("inf")

    def choose_side(self, obs: Observation) -> int:
        """σ: follow with the obstacle on the side of the scan with *more* obstructed beams,
        i.e. turn toward the side with fewer (Mitjans 2014 §2.1.2)."""
        scan = obs.scan
        assert scan is not None
        a = wrap_angle(scan.angles)
        left = int(np.count_nonzero(scan.hit & (a > 0) & (a < np.pi)))
        right = int(np.count_nonzero(scan.hit & (a < 0) & (a > -np.pi)))
        return 1 if left > right else -1

    def step(self, obs: Observation, q: np.ndarray, pts: np.ndarray) -> np.ndarray:
        p, r = self.params, self.robot.radius
        delta = self.goal - q
        d = float(np.hypot(*delta))
        to_goal = float(np.arctan2(delta[1], delta[0]))
        dist = np.hypot(*(pts - q).T) if len(pts) else np.zeros(0)
        nearest = float(dist.min()) if len(dist) else float("inf")
        moving = float(obs.pose[2])
        if self.mode == GOAL_TRACKING:
            ahead = corridor_distance(
                q, pts, moving if not self.holonomic else to_goal, r + 0.5 * p.follow_distance
            )
            if ahead - r < p.detect_distance and d > nearest:
                self.sigma = self.choose_side(obs)
                self.hit(q)
                self.d_hit = d
                self.mode = OBSTACLE_FOLLOWING
                self.heading_ref = moving
            else:
                return self.go(obs, pts, to_goal, min(p.speed, d))
        # obstacle following
        if d < nearest:
            return self._track(q, obs, pts, to_goal, d)
        k = int(np.argmin(dist))
        phi = float(wrap_angle(np.arctan2(*(pts[k] - q)[::-1]) - self.heading_ref))
        rho = float(dist[k]) - r
        s = self.sigma
        gamma = float(np.clip(p.k_away * (p.follow_distance - rho), 0.0, p.gamma_max))
        passed = s * phi > np.pi / 2 + p.edge_angle
        if passed and rho >= p.follow_distance:
            if not p.leave_closer or d < self.d_hit:
                return self._track(q, obs, pts, to_goal, d)
            # farther from the goal than where it hit: go on round the edge, closest return abeam
            err = s * (s * phi - np.pi / 2)
        elif passed:  # past the edge but too close (a moving obstacle): keep moving away first
            err = 0.0
        else:
            err = s * min(0.0, s * phi - (np.pi / 2 + gamma))
        self.heading_ref = float(wrap_angle(self.heading_ref + err))
        self.now.update(closest=pts[k], bearing=phi, boundary_clearance=rho)
        return self.go(obs, pts, self.heading_ref, p.follow_speed)

    def _track(
        self, q: np.ndarray, obs: Observation, pts: np.ndarray, to_goal: float, d: float
    ) -> np.ndarray:
        self.leave(q)
        self.mode = GOAL_TRACKING
        return self.go(obs, pts, to_goal, min(self.params.speed, d))


_RENAMED = {
    "BugSeed": "BugMitjans",
    "BugSeedInfo": "BugMitjansInfo",
    "BugSeedParams": "BugMitjansParams",
}
"""The classes' old names (deprecated for one release)."""
__getattr__ = renamed_attributes(__name__, _RENAMED, globals())

__all__ = [
    "GOAL_TRACKING",
    "OBSTACLE_FOLLOWING",
    "BugMitjans",
    "BugMitjansInfo",
    "BugMitjansParams",
]
