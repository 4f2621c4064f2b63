"""Artificial potential field (Khatib 1986), as the seed writes it (§2.3 and paper eqs. 3–5, 25).

    U_t(q) = U_att(q) + Σ_i U_rep,i(q)
    U_att(q) = ½ k_att ρ_t(q)²
    U_rep,i(q) = ½ k_rep (1/ρ_i − 1/ρ_0)²   if ρ_i ≤ ρ_0,   0 otherwise

with ρ_t the distance to the target, ρ_i the closest distance to obstacle O_i and ρ_0 the
distance of influence. The analytic gradient gives the force F_t = −∇U_t (seed eqs. 2.4, 2.5):

    F_att = −k_att (q − q_t)
    F_rep,i = k_rep (1/ρ_i − 1/ρ_0) (1/ρ_i²) (q − q_i)/ρ_i   if ρ_i ≤ ρ_0

where q_i is the closest point of O_i. U_rep and F_rep are those of :mod:`.potential`, which
continues U_rep along its tangent below a clearance of 5 mm, so the force stays bounded at an
obstacle's edge. On a unicycle (paper eq. 25):

    v = k ‖F_att + F_rep‖,    ω = k_ω ∠(θ, −∇U_t).

By default v is also scaled by max(0, cos ∠(θ, −∇U_t)) (``heading_gate``): eq. 25 alone keeps
v > 0 while the robot turns round, so it drives on toward an obstacle that pushes it back.

Two sensing modes, as in the seed: ``proximity`` sums the repulsion of every obstacle from a
``ProximitySensor`` (minSense); ``scan`` uses one repulsion from the closest ``RangeFinder``
return. Distances are taken from the robot's boundary (its radius is subtracted), i.e. in the
configuration space of a disc robot. The method stops where F_t = 0: a local minimum, where
the attraction and the repulsion are parallel and equal (paper eqs. 6, 7).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ...params import Spec, param, params_model
from ..base import Controller, Observation, register
from .potential import repulsive_force, repulsive_potential


def attractive_force(q: np.ndarray, q_t: np.ndarray, k_att: float) -> np.ndarray:
    """F_att = −∇U_att = −k_att (q − q_t)."""
    return -k_att * (q - q_t)


@dataclass(frozen=True, eq=False)
class PotentialFieldInfo:
    """``controller.info`` of :class:`PotentialField` at one step (world frame; forces per unit
    mass, m/s²)."""

    f_att: np.ndarray  # (2,) F_att = −k_att (q − q_t)
    f_rep: np.ndarray  # (2,) Σ_i F_rep,i
    force: np.ndarray  # (2,) F_t = F_att + F_rep = −∇U_t
    heading: float  # ∠F_t (rad), the direction the robot steers to
    u_att: float  # U_att(q) = ½ k_att ρ_t²
    u_rep: float  # Σ_i U_rep,i(q)
    obstacle_points: np.ndarray  # (M, 2) the closest obstacle points q_i used (m)


@params_model
class PotentialFieldParams(Spec):
    k_att: float = param(1.0, "attractive gain k_att (1/s²·unit mass)", gt=0,
                         tune=(0.1, 5.0), log=True)
    k_rep: float = param(0.5, "repulsive gain k_rep (m³/s²)", gt=0, tune=(0.02, 5.0), log=True)
    rho_0: float = param(1.0, "distance of influence ρ_0 (m)", gt=0, tune=(0.3, 3.0))
    k_v: float = param(1.0, "speed gain k of eq. 25 (s): v = k·‖F‖", gt=0, tune=(0.2, 5.0),
                       log=True)
    k_omega: float = param(2.0, "heading gain k_ω (1/s): ω = k_ω·∠(θ, −∇U)", gt=0,
                           tune=(0.5, 8.0), log=True)
    heading_gate: bool = param(
        True,
        "scale v by max(0, cos θ_err) so a unicycle never drives away from −∇U while it turns "
        "(false: eq. 25 as written, which overshoots and can drive into an obstacle)",
    )
    sensing: Literal["proximity", "scan"] = param(
        "proximity", "'proximity': sum over every obstacle; 'scan': closest range return"
    )


@register
class PotentialField(Controller):
    """Khatib's potential field with the paper's unicycle law (eq. 25)."""

    name = "potential_field"
    summary = "Khatib potential field; stops in local minima (seed §2.3, paper eqs. 3-5, 25)"
    Params = PotentialFieldParams
    @property
    def needs(self) -> frozenset[str]:
        return frozenset({self.params.sensing})  # "proximity" or "scan"

    def obstacle_points(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        """Closest obstacle points and their distances from the robot's boundary."""
        r = self.robot.radius
        if self.params.sensing == "proximity":
            if obs.proximity is None:
                raise ValueError("sensing='proximity' needs a ProximitySensor reading")
            return obs.proximity.points, obs.proximity.distances - r
        if obs.scan is None:
            raise ValueError("sensing='scan' needs a RangeFinder scan")
        scan = obs.scan
        if not scan.hit.any():
            return np.zeros((0, 2)), np.zeros(0)
        i = int(np.argmin(np.where(scan.hit, scan.ranges, np.inf)))
        a = obs.pose[2] + scan.angles[i]
        q_i = obs.pose[:2] + scan.ranges[i] * np.array([np.cos(a), np.sin(a)])
        return q_i[None, :], np.array([scan.ranges[i] - r])

    def compute(self, obs: Observation) -> np.ndarray:
        p = self.params
        q = obs.pose[:2]
        q_i, rho_i = self.obstacle_points(obs)
        f_att = attractive_force(q, self.goal, p.k_att)
        f_rep = repulsive_force(q, q_i, rho_i, p.k_rep, p.rho_0)
        force = f_att + f_rep
        heading = float(np.arctan2(force[1], force[0]))
        self.info = PotentialFieldInfo(
            f_att=f_att, f_rep=f_rep, force=force, heading=heading,
            u_att=0.5 * p.k_att * float(np.sum((q - self.goal) ** 2)),
            u_rep=float(np.sum(repulsive_potential(rho_i, p.k_rep, p.rho_0))),
            obstacle_points=q_i,
        )
        speed = p.k_v * float(np.linalg.norm(force))
        if p.heading_gate:
            speed *= max(0.0, float(np.cos(heading - obs.pose[2])))
        return self.steer(obs, speed, heading, p.k_omega)
