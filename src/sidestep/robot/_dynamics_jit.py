"""The compiled exact unicycle step of N robots (numba, the ``fast`` extra), with the formulas of
:func:`sidestep.robot.dynamics._unicycle_step_scalar` (the one-robot path) in the same order:

    dθ = ω dt;  s₁ = sin(dθ)/dθ, s₂ = (1 − cos dθ)/dθ  (1 − dθ²/6 and dθ/2 for |dθ| < 1e-9)
    x⁺ = x + v dt (cos θ s₁ − sin θ s₂),  y⁺ = y + v dt (sin θ s₁ + cos θ s₂),
    θ⁺ = wrap(θ + dθ) into (−π, π]

so that the simulator's batch of unicycles moves as each would alone. Imported only by the
compiled backend (:mod:`sidestep.core.kernels`); cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _step(x: np.ndarray, u: np.ndarray, dt: float, out: np.ndarray) -> None:  # pragma: no cover
    for k in range(x.shape[0]):
        th, dth = x[k, 2], u[k, 1] * dt
        if abs(dth) < 1e-9:
            s1, s2 = 1.0 - dth * dth / 6.0, dth / 2.0
        else:
            s1, s2 = math.sin(dth) / dth, (1.0 - math.cos(dth)) / dth
        c, s, d = math.cos(th), math.sin(th), u[k, 0] * dt
        th2 = math.pi - np.fmod(math.pi - (th + dth), 2 * math.pi)
        if th2 > math.pi:
            th2 -= 2 * math.pi
        elif th2 <= -math.pi:
            th2 += 2 * math.pi
        out[k, 0] = x[k, 0] + d * (c * s1 - s * s2)
        out[k, 1] = x[k, 1] + d * (s * s1 + c * s2)
        out[k, 2] = th2


def unicycle_steps_compiled(x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """States (N, 3) after one step of ``dt`` under inputs u = [v, ω] (N, 2)."""
    out = np.empty((len(x), 3))
    _step(
        np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(u, dtype=float), float(dt), out
    )
    return out


__all__ = ["unicycle_steps_compiled"]
