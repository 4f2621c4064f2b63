"""The dynamic window for moving obstacles (Seder & Petrović, ICRA 2007): every arc of the
window is checked against the predicted discs of the obstacles tracked in the scans
(:mod:`sidestep.perception.tracks`), with the robot staying on the arc, and with the robot
keeping the pair for Δt + headway and then braking along the arc.
"""

from __future__ import annotations

import numpy as np

from ...perception import MovingObstacles, contact_time
from .arcs import arc_pose
from .velocity_window import Window


def moving_obstacle_check(
    pose: np.ndarray,
    win: Window,
    moving: MovingObstacles,
    dist: np.ndarray,
    radius: float,
    *,
    t0: float,
    acc: float,
    horizon: float,
    step: float,
) -> tuple[np.ndarray, np.ndarray]:
    """dist(v, ω) and the safe pairs of the window ``win`` from ``pose``: dist becomes v·τ_c
    when the robot, staying on the arc, meets a moving obstacle's predicted disc (grown by the
    collision ``radius``) at τ_c; a pair is safe when the robot, keeping it for ``t0`` s and then
    braking at ``acc`` along the arc (and standing after), meets none within ``horizon`` s,
    sampled every ``step`` s."""
    ts = np.arange(1, int(np.ceil(horizon / step)) + 1) * step
    v, w = win.v[..., None], win.w[..., None]
    go = arc_pose(pose, v, w, ts)
    tau = contact_time(go, ts, moving, radius, np.inf)
    with np.errstate(invalid="ignore"):
        dist = np.where(win.v > 0, np.minimum(dist, win.v * tau), dist)
    if np.isfinite(acc):
        tb = np.clip(ts - t0, 0.0, v / acc)
        s_arc = v * np.minimum(ts, t0) + v * tb - 0.5 * acc * tb**2
    else:
        s_arc = v * np.minimum(ts, t0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_eff = np.where(v > 0, s_arc / v, ts)
    stopping = arc_pose(pose, v, np.where(v > 0, w, 0.0), t_eff)
    safe = np.isinf(contact_time(stopping, ts, moving, radius, np.inf))
    return dist, safe


__all__ = ["moving_obstacle_check"]
