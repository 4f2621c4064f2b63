"""MPPI among moving obstacles: what its occupancy memory forgets and what it predicts.

MPPI remembers every range return (:class:`~.mppi.MPPI`), which suits a static world; a robot
or person walking past would leave a trail of remembered hits that the rollouts then avoid for
ever. Two things keep the memory to what is there now:

- **Free-space clearing** (as Navigation2's costmap clears along each ray): a remembered cell
  that a beam of the current scan passes through, short of its return by two cells, is free
  again; cells within ``protect`` of a current return are kept, so a beam grazing a wall does not
  thin it.
- **Moving obstacles are predicted, not remembered**: the discs tracked in the scans
  (:mod:`sidestep.perception`; circle fits and least-squares velocities, Seder & Petrović 2007)
  move at constant velocity over the rollout, c_j(t) = c_j + u_j t, and every rollout step pays
  the same obstacle and collision terms on its clearance from them,
  ρ_j(x_t) = ‖p_t − c_j(t)‖ − ρ_j − r; their returns are left out of the memory.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ...perception import MovingObstacles
from ...sensors import Scan
from ..field.potential import repulsive_potential


def free_cells(scan: Scan, pose: np.ndarray, origin: np.ndarray, res: float,
               shape: tuple[int, ...], protect: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices (i, j) of the grid cells the beams of ``scan`` pass through, up to two cells
    short of each beam's range and farther than ``protect`` (m) from every current return."""
    ranges = np.where(scan.hit, scan.ranges, scan.max_range) - 2 * res
    step = 0.5 * res
    n = int(np.ceil(max(float(ranges.max(initial=0.0)), 0.0) / step))
    if n == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    s = (np.arange(n) + 0.5) * step
    a = scan.angles + pose[2]
    keep = s[None, :] < ranges[:, None]  # (B, S)
    px = pose[0] + np.cos(a)[:, None] * s[None, :]
    py = pose[1] + np.sin(a)[:, None] * s[None, :]
    pts = np.c_[px[keep], py[keep]]
    idx = np.floor((pts - origin) / res).astype(int)
    ok = np.all((idx >= 0) & (idx < np.asarray(shape)), axis=1)
    pts, idx = pts[ok], idx[ok]  # beyond the grid nothing is remembered: test only what is in it
    hits = scan.points(pose)
    if len(hits) and len(pts):
        # the nearest return of each point within ``protect`` (a k-d tree: no points x returns array)
        d, _ = cKDTree(hits).query(pts, k=1, distance_upper_bound=protect)
        idx = idx[~(d <= protect)]
    return idx[:, 0], idx[:, 1]


def moving_cost(x: np.ndarray, y: np.ndarray, dt: float, moving: MovingObstacles, radius: float,
                k_rep: float, rho_0: float, w_o: float, w_c: float) -> np.ndarray:
    """Σ_t Σ_j [w_o U_rep(ρ_j(x_t)) + w_c 1{ρ_j < 0}(1 − ρ_j/5 cm)] of every rollout, from its
    positions ``x``, ``y`` (K, T) at t = dt, 2dt, … against the predicted discs (K,)."""
    K, T = x.shape
    out = np.zeros(K)
    if not len(moving):
        return out
    ts = (np.arange(T) + 1) * dt
    for c, u, rho in zip(moving.centre, moving.velocity, moving.radius):
        cx = (c[0] + u[0] * ts).astype(np.float32)
        cy = (c[1] + u[1] * ts).astype(np.float32)
        r = np.hypot(x - cx[None], y - cy[None]) - np.float32(rho + radius)
        cost = w_o * repulsive_potential(r, k_rep, rho_0)
        cost += w_c * np.where(r < 0, 1.0 - r / 0.05, 0.0)
        out += cost.sum(axis=1, dtype=np.float64)
    return out


__all__ = ["free_cells", "moving_cost"]
