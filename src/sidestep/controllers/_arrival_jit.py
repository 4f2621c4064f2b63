"""The compiled form of the batched arrival law (:func:`sidestep.controllers.arrival.arrive_batch`;
numba, the ``fast`` extra): the same law in the same order as the numpy path, robot by robot,
with the check that a command is finite and within the bounds (a command that is not leaves
the law as it is). With d = ‖q_goal − q‖, d₀ = tol/2, x = d − d₀:

    v_arrive = min(√(2·a·x), k·x) for x > 0, else 0
    |v| ≤ v_arrive: u stands;  v_arrive = 0: u = (0, 0);  |α| > π/2: (0, sign(α)·ω_max);
    else (v_arrive, 2·v_arrive·sin α / d);  then saturated

Imported only by the compiled backend (:mod:`sidestep.core.kernels`); cached on disk.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _arrive(
    pose: np.ndarray,
    goal: np.ndarray,
    tol: np.ndarray,
    u: np.ndarray,
    a: float,
    gain: float,
    v_lo: float,
    v_hi: float,
    w_hi: float,
    check: bool,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for k in range(pose.shape[0]):
        v, w = u[k, 0], u[k, 1]
        out[k, 0], out[k, 1] = v, w
        if check:
            if not (math.isfinite(v) and math.isfinite(w)):
                continue
            if abs(min(max(v, v_lo), v_hi) - v) > 1e-9 or abs(min(max(w, -w_hi), w_hi) - w) > 1e-9:
                continue
        dx, dy = goal[k, 0] - pose[k, 0], goal[k, 1] - pose[k, 1]
        d = math.hypot(dx, dy)
        x = d - 0.5 * tol[k]
        cap = 0.0 if x <= 0 else min(math.sqrt(2 * a * x), gain * x)
        if abs(v) <= cap:
            continue
        if cap == 0.0:
            v, w = 0.0, 0.0
        else:
            alpha = math.pi - ((math.pi - (math.atan2(dy, dx) - pose[k, 2])) % TWO_PI)
            if abs(alpha) > math.pi / 2:
                v, w = 0.0, (1.0 if alpha > 0 else -1.0 if alpha < 0 else 0.0) * w_hi
            else:
                v, w = cap, 2.0 * cap * math.sin(alpha) / d
        out[k, 0] = min(max(v, v_lo), v_hi)
        out[k, 1] = min(max(w, -w_hi), w_hi)


def arrive_compiled(
    pose: np.ndarray,
    goal: np.ndarray,
    tol: np.ndarray,
    u: np.ndarray,
    decel: float,
    gain: float,
    dyn,
    check: bool,
) -> np.ndarray:
    """The law for N unicycles (``dyn``): braking deceleration ``decel``, gain ``gain``;
    ``check``: rows not finite or outside the bounds pass unchanged."""
    out = np.empty((len(u), 2))
    _arrive(
        np.ascontiguousarray(pose, dtype=float),
        np.ascontiguousarray(goal, dtype=float),
        np.ascontiguousarray(tol, dtype=float),
        np.ascontiguousarray(u, dtype=float),
        float(decel),
        float(gain),
        float(dyn.min_speed),
        float(dyn.max_speed),
        float(dyn.max_omega),
        bool(check),
        out,
    )
    return out


__all__ = ["arrive_compiled"]
