"""Artificial potential field (Khatib 1986), as Mitjans 2014 writes it (§2.3 and paper eqs. 3–5, 25).

    U_t(q) = U_att(q) + Σ_i U_rep,i(q)
    U_att(q) = ½ k_att ρ_t(q)²
    U_rep,i(q) = ½ k_rep (1/ρ_i − 1/ρ_0)²   if ρ_i ≤ ρ_0,   0 otherwise

with ρ_t the distance to the target, ρ_i the closest distance to obstacle O_i and ρ_0 the
distance of influence. The analytic gradient gives the force F_t = −∇U_t (Mitjans 2014 eqs. 2.4, 2.5):

    F_att = −k_att (q − q_t)
    F_rep,i = k_rep (1/ρ_i − 1/ρ_0) (1/ρ_i²) (q − q_i)/ρ_i   if ρ_i ≤ ρ_0

where q_i is the closest point of O_i. U_rep and F_rep are those of :mod:`.potential`, which
continues U_rep along its tangent below a clearance of 5 mm, so the force stays bounded at an
obstacle's edge. On a unicycle (paper eq. 25):

    v = k ‖F_att + F_rep‖,    ω = k_ω ∠(θ, −∇U_t).

By default v is also scaled by max(0, cos ∠(θ, −∇U_t)) (``heading_gate``): eq. 25 alone keeps
v > 0 while the robot turns round, so it drives on toward an obstacle that pushes it back.

Two sensing modes, as in Mitjans 2014: ``proximity`` sums the repulsion of every obstacle from a
``ProximitySensor`` (minSense); ``scan`` uses one repulsion from the closest ``RangeFinder``
return. Distances are taken from the robot's boundary (its radius is subtracted), i.e. in the
configuration space of a disc robot. The method stops where F_t = 0: a local minimum, where
the attraction and the repulsion are parallel and equal (paper eqs. 6, 7).

With scan sensing the law vectorises over robots (:meth:`PotentialField.vectorised_compute`):
the closest return of every scan, F_att, F_rep and eq. 25 of N unicycles in one pass of array
operations, which the simulator uses for a crowd that shares the parameters.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, cast

import numpy as np

from ...core import kernels
from ...core.params import Spec, param, params_model
from ...robot.dynamics import Unicycle
from ...world.geometry import wrap_angle
from ..base import Controller, Observation, ObservationBatch, register
from .potential import repulsive_force, repulsive_potential, repulsive_slope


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
    k_att: float = param(
        1.0, "attractive gain k_att (1/s²·unit mass)", gt=0, tune=(0.1, 5.0), log=True
    )
    k_rep: float = param(0.5, "repulsive gain k_rep (m³/s²)", gt=0, tune=(0.02, 5.0), log=True)
    rho_0: float = param(1.0, "distance of influence ρ_0 (m)", gt=0, tune=(0.3, 3.0))
    k_v: float = param(
        1.0, "speed gain k of eq. 25 (s): v = k·‖F‖", gt=0, tune=(0.2, 5.0), log=True
    )
    k_omega: float = param(
        2.0, "heading gain k_ω (1/s): ω = k_ω·∠(θ, −∇U)", gt=0, tune=(0.5, 8.0), log=True
    )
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
    summary = (
        "Khatib potential field; stops in local minima (Mitjans 2014 §2.3, paper eqs. 3-5, 25)"
    )
    Params = PotentialFieldParams

    # info is a property: after a batched compute it is built from the batch's row on first read
    _info: Any = None
    _info_row: tuple[dict[str, np.ndarray], int] | None = None

    @property
    def info(self) -> Any:
        if self._info_row is not None:
            b, i = self._info_row
            n = b["n"][i]
            self._info = PotentialFieldInfo(
                f_att=b["f_att"][i],
                f_rep=b["f_rep"][i],
                force=b["force"][i],
                heading=float(b["heading"][i]),
                u_att=float(b["u_att"][i]),
                u_rep=float(b["u_rep"][i]),
                obstacle_points=b["q_i"][i : i + 1, :][:n],
            )
            self._info_row = None
        return self._info

    @info.setter
    def info(self, value: Any) -> None:
        self._info, self._info_row = value, None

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
            f_att=f_att,
            f_rep=f_rep,
            force=force,
            heading=heading,
            u_att=0.5 * p.k_att * float(np.sum((q - self.goal) ** 2)),
            u_rep=float(np.sum(repulsive_potential(rho_i, p.k_rep, p.rho_0))),
            obstacle_points=q_i,
        )
        speed = p.k_v * float(np.linalg.norm(force))
        if p.heading_gate:
            speed *= max(0.0, float(np.cos(heading - obs.pose[2])))
        return self.steer(obs, speed, heading, p.k_omega)

    @classmethod
    def vectorised_compute(
        cls, controllers: Sequence[Controller], obs: ObservationBatch, backend: str | None = None
    ) -> np.ndarray | None:
        """:meth:`compute` of N unicycles with scan sensing at once (None otherwise): per row
        the closest return i* = argmin over hits of r_i, q_i = q + r_i* (cos, sin)(θ + φ_i*),
        ρ = r_i* − radius, F_att = −k_att (q − q_t), F_rep = −U'_rep(ρ) (q − q_i)/‖q − q_i‖
        (0 without a hit), F = F_att + F_rep, v = k‖F‖·max(0, cos(∠F − θ)) (with the heading
        gate), ω = k_ω·wrap(∠F − θ), saturated. ``backend``: the compiled kernel
        (:mod:`sidestep.controllers.field._field_jit`) or ``"numpy"``; None: as :mod:`sidestep.core.kernels` chooses."""
        c0 = controllers[0]
        p, dyn = c0.params, c0.dynamics
        if p.sensing != "scan" or obs.scan is None or type(dyn) is not Unicycle:
            return None
        n = len(controllers)
        pose = np.asarray(obs.pose, dtype=float)
        goal = np.concatenate([c.goal for c in controllers]).reshape(n, 2)
        radius = np.fromiter((c.robot.radius for c in controllers), dtype=float, count=n)
        sc = obs.scan
        jit = kernels.compiled("sidestep.controllers.field._field_jit", backend)
        if jit is not None:
            u, batch = jit.field_scan_compiled(
                pose, goal, radius, sc.ranges, sc.hit, sc.angles, p, dyn
            )
        else:
            u, batch = cls._field_numpy(pose, goal, radius, sc, p, dyn)
        for k, c in enumerate(controllers):  # all of this class (batch_key)
            cast(PotentialField, c)._info_row = (batch, k)
        return u

    @staticmethod
    def _field_numpy(
        pose: np.ndarray, goal: np.ndarray, radius: np.ndarray, sc: Any, p: Any, dyn: Unicycle
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The numpy path of :meth:`vectorised_compute`: the commands and each row's internals."""
        n = len(pose)
        q, th = pose[:, :2], pose[:, 2]
        masked = np.where(sc.hit, sc.ranges, np.inf)
        i = np.argmin(masked, axis=1)
        rows = np.arange(n)
        any_hit = np.isfinite(masked[rows, i])
        r_i = sc.ranges[rows, i]
        a = th + sc.angles[i]
        q_i = q + r_i[:, None] * np.column_stack([np.cos(a), np.sin(a)])
        rho = r_i - radius
        f_att = -p.k_att * (q - goal)
        diff = q - q_i
        norm = np.hypot(diff[:, 0], diff[:, 1])
        unit = np.divide(diff, norm[:, None], out=np.zeros_like(diff), where=norm[:, None] > 0)
        mag = np.where(any_hit, -repulsive_slope(rho, p.k_rep, p.rho_0), 0.0)
        f_rep = mag[:, None] * unit
        force = f_att + f_rep
        heading = np.arctan2(force[:, 1], force[:, 0])
        u_att = 0.5 * p.k_att * ((q - goal) ** 2).sum(axis=1)
        u_rep = np.where(any_hit, repulsive_potential(rho, p.k_rep, p.rho_0), 0.0)
        speed = p.k_v * np.hypot(force[:, 0], force[:, 1])
        if p.heading_gate:
            speed = speed * np.maximum(0.0, np.cos(heading - th))
        err = wrap_angle(heading - th)
        u = dyn.clip(np.column_stack([speed, p.k_omega * err]))
        batch = {
            "f_att": f_att,
            "f_rep": f_rep,
            "force": force,
            "heading": heading,
            "u_att": u_att,
            "u_rep": u_rep,
            "q_i": q_i,
            "n": any_hit.astype(np.int64),
        }
        return u, batch
