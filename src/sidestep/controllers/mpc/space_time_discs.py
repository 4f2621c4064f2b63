"""The moving discs of the space-time search (:mod:`.space_time_search`), predicted ahead, and the
distance the robot's centre keeps from them.

**The prediction.** Disc j, seen now at c_j with velocity u_j, heading rate ω_j and radius ρ_j,
is predicted at a constant turn rate and velocity (CTRV: Schubert, Richter & Wanielik,
"Comparison and evaluation of advanced motion models for vehicle tracking", FUSION 2008), its
velocity turning as u_j(t) = R(ω_j t) u_j, so that

    c_j(t) = c_j + [sin(ω_j t) I + (1 − cos(ω_j t)) J] u_j / ω_j,   J = [[0, −1], [1, 0]],  (1)

the arc of radius |u_j|/|ω_j| through c_j tangent to u_j (:meth:`Discs.at`); with ω_j = 0, its
limit, constant velocity c_j + u_j t. A disc may also be given an acceleration a_j held for
T s ahead (constant acceleration, CA, of the same comparison), adding ½ a_j t² (a_j T (t − T/2)
beyond T). The robot's centre must keep out of

    R_j(t) = ρ_j + r + m_0 + α |u_j| t + ½ a_max t²                              (2)

(:func:`reach`): the robot's radius r, a fixed margin m_0, a margin growing with the look-ahead
t by the fraction α of the disc's speed — the turn or change of speed the prediction does not
know, as a velocity obstacle grown for an uncertain velocity (Fiorini & Shiller, "Motion
planning in dynamic environments using velocity obstacles", IJRR 1998: the robot's velocities
that reach the disc's Minkowski sum with the robot within the horizon are refused; here the sum
is refused along each primitive, bin by bin) — and the reachable set about the predicted centre
of a disc whose acceleration is bounded by a_max (m/s²), ½ a_max t² (a set-based prediction, as
in Althoff & Magdici, "Set-based prediction of traffic participants on arbitrary road
networks", IEEE T-IV 2016; a_max = 0 leaves it out).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.kernels import compiled


@dataclass(frozen=True)
class Discs:
    """Moving discs as seen now: centres (M, 2), velocities (M, 2) (m/s), radii (M,), heading
    rates ``turn`` (M,) (rad/s; none: all 0) and accelerations ``accel`` (M, 2) (m/s²; none:
    all 0) held for ``hold`` s ahead."""

    centre: np.ndarray
    velocity: np.ndarray
    radius: np.ndarray
    turn: np.ndarray | None = None
    accel: np.ndarray | None = None
    hold: float = np.inf

    def __len__(self) -> int:
        return len(self.radius)

    def take(self, keep: np.ndarray) -> Discs:
        """The discs ``keep`` (a mask or indexes) of these."""
        turn = None if self.turn is None else self.turn[keep]
        accel = None if self.accel is None else self.accel[keep]
        c, u, r = self.centre[keep], self.velocity[keep], self.radius[keep]
        return Discs(c, u, r, turn, accel, self.hold)

    def at(self, t: np.ndarray) -> np.ndarray:
        """Centres (len(t), M, 2) predicted at the times ``t`` (s ahead), eq. (1): on the arc
        of each disc's heading rate ω_j, c_j + u_j t where ω_j = 0; plus ½ a_j t² with an
        acceleration, a_j T (t − T/2) beyond T = ``hold``."""
        t = np.asarray(t, dtype=float)
        out = self.centre[None] + t[:, None, None] * self.velocity[None]
        if self.turn is not None and np.any(self.turn):
            w = self.turn[None]  # (1, M)
            wt = w * t[:, None]  # (S, M)
            straight = np.abs(w) < 1e-9
            safe = np.where(straight, 1.0, w)
            along = np.where(straight, t[:, None], np.sin(wt) / safe)  # ∫ cos(ω s) ds
            side = np.where(straight, 0.0, (1.0 - np.cos(wt)) / safe)  # ∫ sin(ω s) ds
            ux, uy = self.velocity[None, :, 0], self.velocity[None, :, 1]
            dx, dy = along * ux - side * uy, along * uy + side * ux
            out = self.centre[None] + np.stack([dx, dy], axis=-1)
        if self.accel is not None:
            T = self.hold
            q = np.where(t <= T, 0.5 * t * t, T * (t - 0.5 * T)) if np.isfinite(T) else 0.5 * t * t
            out = out + q[:, None, None] * self.accel[None]
        return out


def reach(
    discs: Discs,
    t: np.ndarray,
    robot_radius: float,
    margin: float,
    growth: float,
    accel: float = 0.0,
) -> np.ndarray:
    """R_j(t) (len(t), M) of eq. (2): ρ_j + r + m_0 + α |u_j| t + ½ a_max t², the distance
    the robot's centre keeps from disc j's predicted centre at the times ``t`` (s ahead)."""
    t = np.asarray(t, dtype=float)[:, None]
    speed = np.hypot(discs.velocity[:, 0], discs.velocity[:, 1])[None]
    return discs.radius[None] + robot_radius + margin + growth * speed * t + 0.5 * accel * t * t


def disc_margins(
    mx: np.ndarray, my: np.ndarray, t: np.ndarray, discs: Discs, robot_radius: float, cfg: Any
) -> np.ndarray:
    """δ_m (N, A, S): min_j (|p − c_j(t)| − R_j(t)) at the points ``mx``, ``my`` (N, A, S) at
    the times ``t`` (S,) ahead (inf without discs); compiled where numba is (:mod:`._space_time_search_jit`)."""
    if not len(discs):
        return np.full(mx.shape, np.inf)
    c = discs.at(t)  # (S, M, 2)
    R = reach(discs, t, robot_radius, cfg.margin, cfg.growth, cfg.accel)  # (S, M)
    jit = compiled("sidestep.controllers.mpc._space_time_search_jit")
    if jit is not None:
        out = np.empty(mx.shape)
        jit.disc_margins(
            np.ascontiguousarray(mx, dtype=float),
            np.ascontiguousarray(my, dtype=float),
            np.ascontiguousarray(c, dtype=float),
            np.ascontiguousarray(R, dtype=float),
            out,
        )
        return out
    d = np.hypot(mx[..., None] - c[..., 0], my[..., None] - c[..., 1])
    return (d - R).min(axis=-1)


__all__ = ["Discs", "disc_margins", "reach"]
