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
:func:`arrive_batch` applies it to N unicycles at once (the same law, elementwise).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core import kernels
from ..robot.dynamics import SingleIntegrator, Unicycle
from ..world.geometry import wrap_angle

ARRIVAL_DECEL = 1.0  # m/s²: the braking deceleration assumed at most
ARRIVAL_GAIN = 2.0  # 1/s: v ≤ k·(d − d₀) in the last stretch


def arrival_speed(d: float, tolerance: float, max_accel: float) -> float:
    """v_arrive(d) (m/s): the fastest speed from which the robot still stops at d₀ = tol/2."""
    x = d - 0.5 * tolerance
    if x <= 0:
        return 0.0
    a = min(float(max_accel), ARRIVAL_DECEL) if np.isfinite(max_accel) else ARRIVAL_DECEL
    return float(min(np.sqrt(2 * a * x), ARRIVAL_GAIN * x))


def arrive(
    dynamics: Any, pose: np.ndarray, goal: np.ndarray, tolerance: float, u: np.ndarray
) -> np.ndarray:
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
    if abs(alpha) > np.pi / 2 and not hasattr(
        dynamics, "max_steer"
    ):  # a car cannot turn on the spot
        v, w = 0.0, float(np.sign(alpha)) * float(dynamics.max_omega)
    else:
        v, w = cap, 2.0 * cap * np.sin(alpha) / d
    return dynamics.clip(np.asarray(dynamics.from_unicycle(pose, v, w), dtype=float))


def arrival_speeds(d: np.ndarray, tolerance: np.ndarray, max_accel: float) -> np.ndarray:
    """v_arrive(d) of :func:`arrival_speed` for arrays of distances and tolerances."""
    x = d - 0.5 * tolerance
    a = min(float(max_accel), ARRIVAL_DECEL) if np.isfinite(max_accel) else ARRIVAL_DECEL
    xp = np.maximum(x, 0.0)
    return np.where(x <= 0, 0.0, np.minimum(np.sqrt(2 * a * xp), ARRIVAL_GAIN * xp))


def arrive_batch(
    dynamics: Unicycle,
    pose: np.ndarray,
    goal: np.ndarray,
    tolerance: np.ndarray,
    u: np.ndarray,
    *,
    checked: bool = False,
    backend: str | None = None,
) -> np.ndarray:
    """:func:`arrive` for N unicycles sharing ``dynamics``: poses (N, 3), goals (N, 2),
    tolerances (N,) and commands u = [v, ω] (N, 2); a new (N, 2) array. Row by row the law of
    :func:`arrive`: where |v| ≤ v_arrive(d) the command stands; else v = 0 = ω at d ≤ d₀, the
    turn on the spot (v = 0, ω = sign(α)·ω_max) for |α| > π/2, else the arc through the goal
    v = v_arrive, ω = 2·v·sin α / d; then saturated. ``checked``: a row that is not finite
    or lies outside the bounds (by more than 1e-9) passes as it is, as :meth:`Controller.compute`
    passes such a command. ``backend``: the compiled kernel (:mod:`sidestep.controllers._arrival_jit`) or
    ``"numpy"``; None: as :mod:`sidestep.core.kernels` chooses."""
    if type(dynamics) is not Unicycle:
        raise TypeError(f"arrive_batch drives unicycles, not {type(dynamics).__name__}")
    jit = kernels.compiled("sidestep.controllers._arrival_jit", backend)
    if jit is not None:
        a = (
            min(float(dynamics.max_accel), ARRIVAL_DECEL)
            if np.isfinite(dynamics.max_accel)
            else ARRIVAL_DECEL
        )
        return jit.arrive_compiled(pose, goal, tolerance, u, a, ARRIVAL_GAIN, dynamics, checked)
    if checked:
        u = np.asarray(u, dtype=float)
        ok = np.isfinite(u).all(axis=1) & (np.abs(dynamics.clip(u) - u) <= 1e-9).all(axis=1)
        if not ok.all():
            out = u.copy()
            if ok.any():
                i = np.flatnonzero(ok)
                out[i] = arrive_batch(
                    dynamics, pose[i], goal[i], tolerance[i], u[i], backend="numpy"
                )
            return out
    delta = np.asarray(goal, dtype=float)[:, :2] - pose[:, :2]
    d = np.hypot(delta[:, 0], delta[:, 1])
    cap = arrival_speeds(d, np.asarray(tolerance, dtype=float), dynamics.max_accel)
    u = np.array(u, dtype=float)
    over = ~(np.abs(u[:, 0]) <= cap)
    if not over.any():
        return u
    i = np.flatnonzero(over)
    c, di = cap[i], d[i]
    alpha = wrap_angle(np.arctan2(delta[i, 1], delta[i, 0]) - pose[i, 2])
    behind = np.abs(alpha) > np.pi / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        arc_w = 2.0 * c * np.sin(alpha) / di
    v = np.where(behind, 0.0, c)
    w = np.where(behind, np.sign(alpha) * float(dynamics.max_omega), arc_w)
    stop = c == 0.0
    v, w = np.where(stop, 0.0, v), np.where(stop, 0.0, w)
    u[i] = dynamics.clip(np.column_stack([v, w]))
    return u


__all__ = [
    "ARRIVAL_DECEL",
    "ARRIVAL_GAIN",
    "arrival_speed",
    "arrival_speeds",
    "arrive",
    "arrive_batch",
]
