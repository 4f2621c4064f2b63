"""Mitjans 2014's own Vector Field Histogram (Mitjans 2014 §2.2, with the cost of eq. 1.1).

The histogram is the range finder's own: the minimum distance to collision r(α_i) for every
sensed angle α_i. A direction is *free* when it "apparently indicates an infinite distance to
collision": no return within range. The robot is not a point, so every return q_j is inflated by a
safety contour r_s = robot radius + ``safety`` (Mitjans 2014 enlarges the obstacles instead), and the
free distance along the unit direction u_i is the first contact with one of those discs,

    D(α_i) = min( R_max,  min_j { s_ij − √(r_s² − e_ij²) : e_ij < r_s } ),
    s_ij = q_j·u_i (along the beam),  e_ij = |q_j × u_i| (across it);

α_i is free when D(α_i) ≥ min(R_max, ‖x_t − x‖) (a return behind the goal does not block the
way to it). Among the free directions Mitjans 2014's eq. 1.1 picks

    G_i = a·|α_i − α_goal| + b·|α_i − θ| + c·|α_i − α_{n−1}|,

and the P controller drives toward it (Mitjans 2014 §2.2): v = k_v·‖x_t − x‖, ω = k_ω·(α* − θ). With
``heading_gate`` v is also scaled by max(0, cos(α* − θ)), so the robot does not drive on at full
speed while it turns toward a new direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.deprecation import renamed_attributes
from ...core.params import Spec, param, params_model
from ...world.geometry import wrap_angle
from ..base import Controller, Observation, register
from .vfh import HistogramInfo


def free_distance(
    angles: np.ndarray, points: np.ndarray, r_s: float, max_range: float
) -> np.ndarray:
    """D(α_i): distance along each direction ``angles`` (robot frame) to the first return of
    ``points`` (M, 2, robot frame) inflated to discs of radius ``r_s``, capped at ``max_range``.

    Only the (direction, return) pairs that can touch are evaluated: a return at distance
    d ≥ 1.5 r_s (> √2 r_s) meets a direction only ahead of it (s > 0) and within
    asin(r_s / d) of its bearing, so each such return is tested against the directions of that
    interval alone (padded by 1e-9 rad); a closer one against every direction."""
    n = len(angles)
    if len(points) == 0 or n == 0:
        return np.full(n, max_range)
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    d = np.hypot(points[:, 0], points[:, 1])
    near = d < 1.5 * r_s
    order = np.argsort(angles, kind="stable")
    srt = angles[order]
    far = np.flatnonzero(~near)
    phi = np.arctan2(points[far, 1], points[far, 0])
    half = np.arcsin(np.minimum(r_s / d[far], 1.0)) + 1e-9
    beams, pts = [], []
    for k in (-1.0, 0.0, 1.0):  # the interval and its copies a turn either way (the ±π seam)
        i0 = np.searchsorted(srt, phi + 2 * np.pi * k - half, "left")
        i1 = np.searchsorted(srt, phi + 2 * np.pi * k + half, "right")
        cnt = np.maximum(i1 - i0, 0)
        if cnt.sum():
            j = np.repeat(far, cnt)
            start = np.repeat(i0 - np.concatenate([[0], np.cumsum(cnt)[:-1]]), cnt)
            beams.append(order[start + np.arange(int(cnt.sum()))])
            pts.append(j)
    close = np.flatnonzero(near)
    if len(close):
        beams.append(np.tile(np.arange(n), len(close)))
        pts.append(np.repeat(close, n))
    out = np.full(n, max_range)
    if not beams:
        return out
    bi, pj = np.concatenate(beams), np.concatenate(pts)
    ub, q = u[bi], points[pj]
    s = ub[:, 0] * q[:, 0] + ub[:, 1] * q[:, 1]
    e = np.abs(ub[:, 0] * q[:, 1] - ub[:, 1] * q[:, 0])
    contact = s - np.sqrt(np.maximum(r_s * r_s - e * e, 0.0))
    ahead = (e < r_s) & (s + r_s > 0)
    contact = np.where(ahead, np.maximum(contact, 0.0), np.inf)
    np.minimum.at(out, bi, contact)
    return out


def free_distance_dense(
    angles: np.ndarray, points: np.ndarray, r_s: float, max_range: float
) -> np.ndarray:
    """:func:`free_distance` over every (direction, return) pair (the reference)."""
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    if len(points) == 0:
        return np.full(len(angles), max_range)
    s = u @ points.T
    e = np.abs(u[:, 0:1] * points[None, :, 1] - u[:, 1:2] * points[None, :, 0])
    contact = s - np.sqrt(np.maximum(r_s * r_s - e * e, 0.0))
    ahead = (e < r_s) & (s + r_s > 0)
    contact = np.where(ahead, np.maximum(contact, 0.0), np.inf)
    return np.minimum(contact.min(axis=1), max_range)


@dataclass(frozen=True, eq=False, kw_only=True)
class MitjansVFHInfo(HistogramInfo):
    """``controller.info`` of :class:`MitjansVFH`: one sector per beam, ``histogram`` the scan's
    ranges (m), ``threshold`` the free distance a direction needs (m)."""

    free_distance: np.ndarray  # (n,) D(α_i) (m) with the safety contour
    costs: np.ndarray  # (m,) G_i of each candidate (eq. 1.1)


@params_model
class MitjansVFHParams(Spec):
    safety: float = param(
        0.1, "safety contour added to the robot radius around every return (m)", ge=0
    )
    a: float = param(5.0, "weight a of the deviation from the goal direction (eq. 1.1)", ge=0)
    b: float = param(2.0, "weight b of the deviation from the heading (eq. 1.1)", ge=0)
    c: float = param(2.0, "weight c of the deviation from the previous direction (eq. 1.1)", ge=0)
    k_v: float = param(1.0, "speed gain k_v (1/s): v = k_v·distance to goal", gt=0)
    k_omega: float = param(3.0, "heading gain k_ω (1/s): ω = k_ω·(α* − θ)", gt=0)
    heading_gate: bool = param(True, "scale v by max(0, cos(α* − θ)) while turning")


@register
class MitjansVFH(Controller):
    """Mitjans 2014's VFH: free sensed directions, eq. 1.1, the P law."""

    name = "vfh_mitjans"
    summary = (
        "Mitjans 2014's VFH: free sensed angles with a safety contour, cost eq. 1.1, P law (§2.2)"
    )
    Params = MitjansVFHParams

    @property
    def needs(self) -> frozenset[str]:
        return frozenset({"scan"})

    def reset(self, goal: np.ndarray, robot: object = None) -> None:
        super().reset(goal, robot)  # type: ignore[arg-type]
        self.previous: float | None = None

    def compute(self, obs: Observation) -> np.ndarray:
        p = self.params
        scan = obs.scan
        if scan is None:
            raise ValueError("vfh_mitjans needs a RangeFinder scan")
        theta = float(obs.pose[2])
        to_goal = self.goal - obs.pose[:2]
        rho = float(np.hypot(*to_goal))
        alpha_goal = float(np.arctan2(to_goal[1], to_goal[0]))
        r_s = self.robot.radius + p.safety
        dist = free_distance(scan.angles, scan.points(), r_s, scan.max_range)
        free = dist >= min(scan.max_range, rho) - 1e-9
        world = np.asarray(wrap_angle(theta + scan.angles))
        cand = np.flatnonzero(free)
        cost = p.a * np.abs(wrap_angle(world[cand] - alpha_goal)) + p.b * np.abs(scan.angles[cand])
        if self.previous is not None:
            cost = cost + p.c * np.abs(wrap_angle(world[cand] - self.previous))
        fields = {
            "sector_angles": world,
            "histogram": scan.ranges.copy(),
            "free_distance": dist,
            "threshold": min(scan.max_range, rho),
            "blocked": ~free,
            "target_sector": int(np.argmin(np.abs(wrap_angle(world - alpha_goal)))),
            "candidates": cand,
            "costs": cost,
        }
        if len(cand) == 0:  # nothing free: stop and turn toward the longest free distance
            i = int(np.argmax(dist))
            self.info = MitjansVFHInfo(**fields, chosen_sector=None, chosen=None, speed=0.0)
            w = float(np.sign(scan.angles[i]) or 1.0) * float(
                getattr(self.dynamics, "max_omega", 2.0)
            )
            return self.drive(obs, 0.0, w)
        i = int(cand[np.argmin(cost)])
        chosen = float(world[i])
        self.previous = chosen
        err = float(wrap_angle(chosen - theta))
        v = p.k_v * rho * (max(0.0, np.cos(err)) if p.heading_gate else 1.0)
        self.info = MitjansVFHInfo(**fields, chosen_sector=i, chosen=chosen, speed=v)
        return self.steer(obs, v, chosen, p.k_omega)


_RENAMED = {
    "SeedVFH": "MitjansVFH",
    "SeedVFHInfo": "MitjansVFHInfo",
    "SeedVFHParams": "MitjansVFHParams",
}
"""The classes' old names (deprecated for one release)."""
__getattr__ = renamed_attributes(__name__, _RENAMED, globals())

__all__ = ["MitjansVFH", "MitjansVFHInfo", "MitjansVFHParams", "free_distance"]
