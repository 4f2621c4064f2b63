"""Optimal Reciprocal Collision Avoidance, ORCA (van den Berg, Guy, Lin & Manocha, "Reciprocal
n-body collision avoidance", ISRR 2009 / STAR 70, 2011).

For robot A (position p_A, velocity v_A, radius r_A) and a neighbour B, the velocity obstacle
for the time horizon τ is the truncated cone VO^τ_{A|B} = {v : ∃t ∈ [0, τ], t·v ∈ D(p_B − p_A,
r_A + r_B)} (eq. 3). With u the smallest change of the relative velocity v_A − v_B that takes it
out of VO^τ (onto the nearest point of its boundary, the cut-off circle of centre
(p_B − p_A)/τ or one of the two legs) and n the outward normal there (eq. 5),

    ORCA^τ_{A|B} = { v : (v − (v_A + ½·u)) · n ≥ 0 }                    (eq. 6)

A takes half of the change (the "reciprocal" ½: ``responsibility``), trusting B to take the
other half. Overlapping robots use the cut-off circle of horizon dt, the step, instead (§5.3).
The new velocity is the one closest to the preferred velocity v_pref (toward the goal at
``max_speed``, turned right by ``keep_right``: robots meeting head-on in perfect symmetry stand
still otherwise, which the paper's implementation breaks with a small random perturbation of
v_pref; a common turn to the right does it deterministically, as a roundabout does) in the speed
disc ‖v‖ ≤ v_max and every half-plane (eq. 9), a 2-D linear program
(:mod:`.lp`); where the half-planes leave nothing, the velocity that violates them least.

What a robot has here, and what it assumes:

- **Neighbours** are the discs tracked in its own scans (:mod:`sidestep.perception`: circle
  fits, association, least-squares velocities), so a neighbour must look like a disc of radius
  ≤ ``max_neighbour_radius`` to at least four beams; its velocity is the track's estimate once
  it has been seen three times (zero before). One that moves (≥ 0.1 m/s) is assumed to run ORCA
  too and takes its half (``responsibility``); one standing still is avoided alone. The
  ``max_neighbours`` nearest within ``neighbour_distance`` are used.
- **Everything else the scan hits** is static: each return within reach (r_A +
  ``time_horizon_obst``·v_max) is a point obstacle of velocity 0 that A avoids alone (the whole
  u, horizon ``time_horizon_obst``). Those half-planes come first and are kept hard when the
  program is infeasible, as the paper's implementation does for obstacles.
- A unicycle tracks the holonomic velocity v* (its heading error α = ∠v* − θ):
  v = ‖v*‖·max(0, cos α), ω = k_ω·α; a single integrator takes v* itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.params import Spec, param, params_model
from ...perception import ObstacleTracker
from ...robot.dynamics import SingleIntegrator
from ...world.geometry import wrap_angle
from ..base import Controller, Observation, register
from .lp import orca_program


def orca_lines(
    p: np.ndarray,
    v: np.ndarray,
    r: float,
    pos: np.ndarray,
    vel: np.ndarray,
    rad: np.ndarray,
    tau: float,
    dt: float,
    share: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The half-planes ORCA^τ_{A|B} (eq. 6) of robot A (p, v, r) against neighbours B at
    ``pos`` (K, 2) moving at ``vel`` (K, 2) with radii ``rad`` (K,): their points (K, 2) and
    unit directions (K, 2), the permitted side on the left. ``share`` is A's part of u."""
    rel_p = np.asarray(pos, dtype=float) - p
    rel_v = v - np.asarray(vel, dtype=float)
    R = r + np.asarray(rad, dtype=float)
    dist2 = np.einsum("ij,ij->i", rel_p, rel_p)
    apart = dist2 > R * R
    # the cut-off circle: of horizon τ when apart, of the step dt when overlapping (§5.3)
    inv = np.where(apart, 1.0 / tau, 1.0 / dt)[:, None]
    w = rel_v - inv * rel_p
    w2 = np.einsum("ij,ij->i", w, w)
    dot1 = np.einsum("ij,ij->i", w, rel_p)
    cutoff = ~apart | ((dot1 < 0.0) & (dot1 * dot1 > R * R * w2))
    wl = np.sqrt(np.maximum(w2, 1e-300))[:, None]
    unit_w = w / wl
    d_cut = np.c_[unit_w[:, 1], -unit_w[:, 0]]
    u_cut = (R[:, None] * inv - wl) * unit_w
    # the legs: left when w turns left of rel_p, right otherwise
    leg = np.sqrt(np.maximum(dist2 - R * R, 0.0))
    x, y = rel_p[:, 0], rel_p[:, 1]
    left = x * w[:, 1] - y * w[:, 0] > 0.0
    d_left = np.c_[x * leg - y * R, x * R + y * leg]
    d_right = -np.c_[x * leg + y * R, -x * R + y * leg]
    with np.errstate(invalid="ignore", divide="ignore"):
        d_leg = np.where(left[:, None], d_left, d_right) / dist2[:, None]
    u_leg = np.einsum("ij,ij->i", rel_v, d_leg)[:, None] * d_leg - rel_v
    D = np.where(cutoff[:, None], d_cut, d_leg)
    u = np.where(cutoff[:, None], u_cut, u_leg)
    return v + share * u, D


@params_model
class ORCAParams(Spec):
    max_speed: float = param(
        1.0, "preferred speed toward the goal (m/s), saturated by the robot", gt=0
    )
    time_horizon: float = param(2.0, "τ (s): horizon of the velocity obstacles of neighbours", gt=0)
    time_horizon_obst: float = param(
        1.0, "horizon (s) of the velocity obstacles of the static scan returns", gt=0
    )
    neighbour_distance: float = param(3.0, "range (m) within which tracked neighbours count", gt=0)
    max_neighbours: int = param(10, "the nearest this many tracked neighbours are used", ge=0)
    responsibility: float = param(
        0.5,
        "share of the avoidance A takes against a neighbour (½: reciprocal, 1: alone)",
        gt=0,
        le=1,
    )
    safety_margin: float = param(
        0.1,
        "added to the robot's radius in every obstacle (m): room for a unicycle's lag in "
        "tracking v* (as NH-ORCA grows the radius by its tracking error)",
        ge=0,
    )
    max_neighbour_radius: float = param(
        0.6, "largest fitted circle (m) tracked as a neighbour; wider is a wall", gt=0
    )
    k_omega: float = param(3.0, "heading gain k_ω (1/s) of a unicycle tracking v*", gt=0)
    keep_right: float = param(
        0.1,
        "turn (rad) of the preferred velocity to the right, which breaks the deadlocks of "
        "a perfectly symmetric meeting (0: none)",
        ge=0,
        le=0.5,
    )


@dataclass(frozen=True, eq=False)
class ORCAInfo:
    """``controller.info`` of ORCA at one step (world frame)."""

    v_pref: np.ndarray  # (2,) preferred velocity (m/s)
    v_new: np.ndarray  # (2,) the program's velocity v*
    feasible: bool  # every half-plane holds at v*
    points: np.ndarray  # (L, 2) the half-planes' points, static obstacles first
    directions: np.ndarray  # (L, 2) their directions (permitted side on the left)
    n_static: int  # how many of them are static scan returns
    neighbours: np.ndarray  # (K, 2) centres of the tracked neighbours
    neighbour_velocity: np.ndarray  # (K, 2) their estimated velocities (m/s)


@register
class ORCA(Controller):
    """ORCA: the velocity nearest the preferred one outside every reciprocal velocity obstacle."""

    name = "orca"
    summary = (
        "ORCA (van den Berg et al. 2011): half-planes of reciprocal velocity obstacles, "
        "a 2-D linear program; neighbours from scan tracks"
    )
    Params = ORCAParams

    @property
    def needs(self) -> frozenset[str]:
        return frozenset({"scan"})

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        self.tracker = ObstacleTracker(max_radius=self.params.max_neighbour_radius)
        self.infeasible = 0

    def stats(self) -> dict[str, float]:
        return {"orca_infeasible": float(getattr(self, "infeasible", 0))}

    def neighbours(
        self, q: np.ndarray, t: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The discs tracked in this scan nearest the robot within ``neighbour_distance``:
        centres (K, 2), radii (K,), velocities (K, 2) (zero until three sightings) and whether
        each moves (≥ the tracker's ``min_speed``)."""
        p, tr = self.params, self.tracker.tracks
        now = np.flatnonzero(tr.seen >= t - 1e-9) if len(tr) else np.zeros(0, dtype=int)
        c, rad = tr.centre[now], tr.radius[now]
        vel = np.where((tr.samples()[now] >= 3)[:, None], tr.velocity[now], 0.0)
        gap = np.hypot(*(c - q).T) - rad
        near = np.flatnonzero(gap <= p.neighbour_distance)
        k = near[np.argsort(gap[near], kind="stable")][: p.max_neighbours]
        moves = np.hypot(*vel[k].T) >= self.tracker.min_speed
        return c[k], rad[k], vel[k], moves

    def compute(self, obs: Observation) -> np.ndarray:
        p = self.params
        if obs.scan is None:
            raise ValueError("orca needs a RangeFinder scan")
        q, th = obs.pose[:2], float(obs.pose[2])
        v_max = min(p.max_speed, float(self.dynamics.max_speed))
        r = self.robot.radius + p.safety_margin
        v_now = float(obs.velocity[0]) * np.array([np.cos(th), np.sin(th)])
        self.tracker.update(obs.scan, obs.pose, obs.t)
        centre, rad, vel, moves = self.neighbours(q, obs.t)
        pts = obs.scan.points(obs.pose).reshape(-1, 2)
        if len(centre):  # the returns of a neighbour's disc are that neighbour, not walls
            gap = np.hypot(
                pts[:, None, 0] - centre[None, :, 0], pts[:, None, 1] - centre[None, :, 1]
            )
            pts = pts[(gap > rad[None] + 0.05).all(axis=1)]
        reach = r + p.time_horizon_obst * v_max
        static = pts[np.hypot(*(pts - q).T) <= reach]
        Ps, Ds = orca_lines(
            q,
            v_now,
            r,
            static,
            np.zeros_like(static),
            np.zeros(len(static)),
            p.time_horizon_obst,
            obs.dt,
            1.0,
        )
        # a neighbour that moves shares the avoidance; one standing still is avoided alone
        share = np.where(moves, p.responsibility, 1.0)[:, None]
        Pm, Dn = orca_lines(q, v_now, r, centre, vel, rad, p.time_horizon, obs.dt, 1.0)
        Pn = v_now + share * (Pm - v_now)
        P, D = np.concatenate([Ps, Pn]), np.concatenate([Ds, Dn])
        delta = self.goal - q
        dist = float(np.hypot(*delta))
        a = float(np.arctan2(delta[1], delta[0])) - p.keep_right
        v_pref = v_max * np.array([np.cos(a), np.sin(a)]) if dist > 1e-9 else np.zeros(2)
        v_new, ok = orca_program(P, D, len(Ps), v_max, v_pref)
        self.infeasible += not ok
        self.info = ORCAInfo(v_pref, v_new, ok, P, D, len(Ps), centre, vel)
        if isinstance(self.dynamics, SingleIntegrator):
            return self.dynamics.clip(v_new)
        speed = float(np.hypot(*v_new))
        if speed < 1e-9:
            return self.drive(obs, 0.0, 0.0)
        alpha = float(wrap_angle(np.arctan2(v_new[1], v_new[0]) - th))
        return self.drive(obs, speed * max(0.0, np.cos(alpha)), p.k_omega * alpha)


__all__ = ["ORCA", "ORCAInfo", "ORCAParams", "orca_lines"]
