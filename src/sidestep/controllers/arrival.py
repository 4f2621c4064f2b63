"""Arriving at the goal: the speed law that every controller's command goes through.

A controller that keeps its cruising speed up to the goal overshoots it, and a unicycle whose
turning circle v/ω_max is wider than the goal tolerance then circles it for ever. So every
command is capped by the speed from which the robot can still stop at the goal, as
Navigation2's controllers slow in the goal's approach. With d = ‖q_goal − q‖ and
d₀ = tol/2 (the robot stops in the middle half of the tolerance disc):

    v_arrive(d) = min( √(2·a·(d − d₀)), k·(d − d₀) )   for d > d₀,   0 otherwise,

a the robot's braking deceleration (its ``max_accel``, at most ``ARRIVAL_DECEL``) and
k = ``ARRIVAL_GAIN`` (1/s): constant deceleration from afar, an exponential approach in the
last metre. Where the controller's speed exceeds v_arrive the law takes over:

- a robot that turns (unicycle, differential drive, bicycle) drives the arc through the goal,
  v = v_arrive, ω = 2·v·sin α / d (pure pursuit of the goal point; α the goal's bearing from
  the heading), and turns toward the goal on the spot (v = 0, |ω| = ω_max) while it lies
  behind (|α| > π/2; a bicycle, which cannot, keeps to the arc);
- a single integrator moves straight at the goal at v_arrive.

Below v_arrive the command is the controller's own. Applying the law twice changes nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..dynamics import SingleIntegrator
from ..geometry import wrap_angle

ARRIVAL_DECEL = 1.0  # m/s²: the braking deceleration assumed at most
ARRIVAL_GAIN = 2.0  # 1/s: v ≤ k·(d − d₀) in the last stretch


def arrival_speed(d: float, tolerance: float, max_accel: float) -> float:
    """v_arrive(d) (m/s): the fastest speed from which the robot still stops at d₀ = tol/2."""
    x = d - 0.5 * tolerance
    if x <= 0:
        return 0.0
    a = min(float(max_accel), ARRIVAL_DECEL) if np.isfinite(max_accel) else ARRIVAL_DECEL
    return float(min(np.sqrt(2 * a * x), ARRIVAL_GAIN * x))


def arrive(dynamics: Any, pose: np.ndarray, goal: np.ndarray, tolerance: float,
           u: np.ndarray) -> np.ndarray:
    """The command ``u`` of a robot with ``dynamics`` at ``pose``, capped by the arrival law."""
    delta = np.asarray(goal, dtype=float)[:2] - pose[:2]
    d = float(np.hypot(*delta))
    cap = arrival_speed(d, tolerance, getattr(dynamics, "max_accel", np.inf))
    if isinstance(dynamics, SingleIntegrator):
        if float(np.hypot(*u)) <= cap:
            return u
        return dynamics.clip(cap * delta / d) if d > 0 else np.zeros(2)
    v, w = dynamics.to_unicycle(pose, u)
    if abs(v) <= cap:
        return u
    if cap == 0.0:
        return np.asarray(dynamics.from_unicycle(pose, 0.0, 0.0), dtype=float)
    alpha = float(wrap_angle(np.arctan2(delta[1], delta[0]) - pose[2]))
    if abs(alpha) > np.pi / 2 and not hasattr(dynamics, "max_steer"):  # a car cannot turn on the spot
        v, w = 0.0, float(np.sign(alpha)) * float(dynamics.max_omega)
    else:
        v, w = cap, 2.0 * cap * np.sin(alpha) / d
    return dynamics.clip(np.asarray(dynamics.from_unicycle(pose, v, w), dtype=float))


__all__ = ["arrive", "arrival_speed", "ARRIVAL_DECEL", "ARRIVAL_GAIN"]
