"""Localisation: the pose estimate a robot's controller is given, as a robot has one.

Odometry integrates the robot's motion increments with noise proportional to them (the
odometry motion model of Thrun, Burgard & Fox, *Probabilistic Robotics* (2005), §5.4: the error
of a translation δ_trans and of a rotation δ_rot grows with their size). Over one step the true
motion, expressed in the frame of the pose before it, is (Δx, Δy, Δθ); odometry measures

    (Δx, Δy) · (1 + ε_d),  ε_d ~ N(0, α_d²)        α_d: error per metre travelled (fraction)
    Δθ + ε_θ,              ε_θ ~ N(0, (α_θ |Δθ|)²)  α_θ: error per radian turned (fraction)

and composes them onto its own pose, so its error drifts without bound. The estimate handed to
the controller is that odometry pose with white noise of σ_xy (m) and σ_θ (rad) (what a
localiser such as AMCL leaves), and it arrives ``delay`` s late: at time t the controller sees
the estimate of the pose at t − delay. Where every figure is zero the estimate is the truth.
"""

from __future__ import annotations

import numpy as np


def compose(x: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Pose ``x`` [x, y, θ] moved by ``d`` [Δx, Δy, Δθ] given in ``x``'s frame (x ⊕ d)."""
    c, s = np.cos(x[2]), np.sin(x[2])
    th = np.arctan2(np.sin(x[2] + d[2]), np.cos(x[2] + d[2]))
    return np.array([x[0] + c * d[0] - s * d[1], x[1] + s * d[0] + c * d[1], th])


def relative(x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
    """The motion from ``x0`` to ``x1`` in ``x0``'s frame (x0 ⊖ x1 such that x0 ⊕ d = x1)."""
    c, s = np.cos(x0[2]), np.sin(x0[2])
    dx, dy = x1[0] - x0[0], x1[1] - x0[1]
    dth = np.arctan2(np.sin(x1[2] - x0[2]), np.cos(x1[2] - x0[2]))
    return np.array([c * dx + s * dy, -s * dx + c * dy, dth])


class Localiser:
    """The pose estimate of one robot starting at ``start`` (see the module): odometry noise
    ``odom_noise`` (α_d) and ``odom_turn_noise`` (α_θ), white noise ``pose_noise_xy`` (m) and
    ``pose_noise_theta`` (rad), ``delay`` (s)."""

    def __init__(
        self,
        start: np.ndarray,
        odom_noise: float = 0.0,
        odom_turn_noise: float = 0.0,
        pose_noise_xy: float = 0.0,
        pose_noise_theta: float = 0.0,
        delay: float = 0.0,
    ) -> None:
        self.alpha = (float(odom_noise), float(odom_turn_noise))
        self.sigma = (float(pose_noise_xy), float(pose_noise_theta))
        self.delay = float(delay)
        self.odom = np.array(start, dtype=float)
        self.history: list[tuple[float, np.ndarray]] = [(0.0, self.odom.copy())]

    @property
    def exact(self) -> bool:
        return not any(self.alpha) and not any(self.sigma) and self.delay == 0

    def update(
        self, t: float, x0: np.ndarray, x1: np.ndarray, rng: np.random.Generator | None
    ) -> None:
        """The robot moved from ``x0`` to ``x1`` (true poses) in the step ending at ``t``:
        odometry integrates the noisy increment, and the estimate of ``t`` is stored."""
        a_d, a_th = self.alpha
        if (a_d > 0 or a_th > 0) and rng is not None:
            d = relative(x0, x1)
            d[:2] *= 1.0 + rng.normal(0.0, a_d) if a_d > 0 else 1.0
            d[2] += rng.normal(0.0, a_th * abs(d[2])) if a_th > 0 else 0.0
            self.odom = compose(self.odom, d)
        else:
            self.odom = np.array(x1, dtype=float)
        est = self.odom.copy()
        s_xy, s_th = self.sigma
        if rng is not None and (s_xy > 0 or s_th > 0):
            est[:2] += rng.normal(0.0, s_xy, 2) if s_xy > 0 else 0.0
            if s_th > 0:
                th = est[2] + rng.normal(0.0, s_th)
                est[2] = np.arctan2(np.sin(th), np.cos(th))
        self.history.append((t, est))
        keep = t - self.delay - 1.0  # a second beyond the delay is enough to answer
        while len(self.history) > 2 and self.history[1][0] < keep:
            self.history.pop(0)

    def estimate(self, t: float) -> np.ndarray:
        """The estimate the controller has at ``t``: the latest stamped no later than
        t − delay (the start pose before the first)."""
        due = t - self.delay + 1e-9
        best = self.history[0][1]
        for s, e in self.history:
            if s > due:
                break
            best = e
        return best.copy()

    def stamp(self, t: float) -> float:
        """The time (s) of the estimate the controller has at ``t`` (:meth:`estimate`'s)."""
        due = t - self.delay + 1e-9
        best = self.history[0][0]
        for s, _ in self.history:
            if s > due:
                break
            best = s
        return best


__all__ = ["Localiser", "compose", "relative"]
