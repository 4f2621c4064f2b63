"""The velocity window of the dynamic window approach (Fox, Burgard & Thrun 1997): the pairs
(v, ω) the robot can reach within one control period, sampled on a grid.

    V_s = {(v, ω) | 0 ≤ v ≤ v_max, |ω| ≤ ω_max}                                   (limits)
    V_d = {(v, ω) | v ∈ [v_a − v̇ Δt, v_a + v̇ Δt], ω ∈ [ω_a − ω̇ Δt, ω_a + ω̇ Δt]}   (window)

with (v_a, ω_a) the current velocity and Δt the control period.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..latency import accel_limits
from ..observation import PlantModel


@dataclass(frozen=True, eq=False)
class Window:
    """The sampled velocity space: V_d (``dynamic``), V_s (``limits``), the search region
    V_s ∩ V_d (``bounds``: v_lo, v_hi, ω_lo, ω_hi) and its grid ``v``, ``w`` (n_v, n_ω)."""

    dynamic: tuple[float, float, float, float]
    limits: tuple[float, float, float, float]
    bounds: tuple[float, float, float, float]
    v: np.ndarray
    w: np.ndarray


def limits_of(
    dynamics: Any, plant: PlantModel | None = None
) -> tuple[float, float, float, float, float, float]:
    """(v_min, v_max, ω_min, ω_max, v̇, ω̇) of a dynamics model; missing accelerations are unbounded,
    and a ``plant`` that declares tighter ones than the robot's lowers them. Only forward arcs
    are searched, so v_min is at least 0."""
    v_max = float(dynamics.max_speed)
    v_min = max(0.0, float(getattr(dynamics, "min_speed", 0.0)))
    w_max = float(getattr(dynamics, "max_omega", np.pi))
    acc, w_acc = accel_limits(dynamics, plant)
    return v_min, v_max, -w_max, w_max, acc, w_acc


def dynamic_window(
    velocity: np.ndarray,
    dynamics: Any,
    period: float,
    n_v: int,
    n_w: int,
    plant: PlantModel | None = None,
) -> Window:
    """V_s ∩ V_d around the current ``velocity`` (v_a, ω_a), sampled on an n_v × n_ω grid
    (the accelerations the plant declares where tighter than the robot's)."""
    v_min, v_max, w_min, w_max, acc, w_acc = limits_of(dynamics, plant)
    va = float(np.clip(velocity[0], v_min, v_max))
    wa = float(np.clip(velocity[1], w_min, w_max))
    dyn = (va - acc * period, va + acc * period, wa - w_acc * period, wa + w_acc * period)
    lo_v, hi_v = max(dyn[0], v_min), min(dyn[1], v_max)
    lo_w, hi_w = max(dyn[2], w_min), min(dyn[3], w_max)
    v, w = np.meshgrid(np.linspace(lo_v, hi_v, n_v), np.linspace(lo_w, hi_w, n_w), indexing="ij")
    return Window(dyn, (v_min, v_max, w_min, w_max), (lo_v, hi_v, lo_w, hi_w), v, w)


def held_choice(win: Window, g: np.ndarray, last: np.ndarray, hold: float) -> tuple[int, ...]:
    """The index of the pair chosen with hysteresis: of the pairs whose objective ``g`` (−∞
    where inadmissible) is within ``hold``·|G*| of the best G*, the nearest to the ``last``
    command (v, ω), distances in widths of the window's (v, ω) bounds; the best itself at
    ``hold`` = 0. Navigation2's controllers smooth their commands in the same spirit: a pair
    barely better than the one in flight is not worth a switch whose effect lands a latency
    late."""
    k = _index(int(np.argmax(g)), g.shape)
    if hold <= 0:
        return k
    best = float(g[k])
    near = g >= best - hold * abs(best)
    lo_v, hi_v, lo_w, hi_w = win.bounds
    dv = (win.v - float(last[0])) / max(hi_v - lo_v, 1e-9)
    dw = (win.w - float(last[1])) / max(hi_w - lo_w, 1e-9)
    return _index(int(np.argmin(np.where(near, dv**2 + dw**2, np.inf))), g.shape)


def _index(flat: int, shape: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(int(i) for i in np.unravel_index(flat, shape))


__all__ = ["Window", "dynamic_window", "held_choice", "limits_of"]
