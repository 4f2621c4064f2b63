"""MPPI among moving obstacles: what its occupancy memory forgets and what it predicts.

MPPI remembers every range return (:class:`~.mppi.MPPI`), which suits a static world; a robot
or person walking past would leave a trail of remembered hits that the rollouts then avoid for
ever. Two things keep the memory to what is there now:

- **Free-space clearing** (as Navigation2's costmap clears along each ray): a remembered cell
  that a beam of the current scan passes through, short of its return by two cells, is free
  again; cells within ``protect`` of a current return are kept, so a beam grazing a wall does not
  thin it. The test runs over the remembered cells (each against the beams inside the angular
  interval it subtends), not along the beams.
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
from ...sensors.range import Scan
from ..field.potential import repulsive_potential


def free_cells(scan: Scan, pose: np.ndarray, origin: np.ndarray, res: float,
               occupied: np.ndarray, protect: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices (i, j) of the remembered cells (``occupied``, a boolean grid of cell size ``res``
    from ``origin``) that a beam of ``scan`` passes through at least two cells short of its
    return, and whose centre lies farther than ``protect`` (m) from every current return.

    Tested cell by cell, not beam by beam: a square cell seen from the sensor at p subtends the
    angular interval [β + δ_min, β + δ_max] of its corners (β: the bearing of its centre c, δ the
    corners' bearings relative to β); a beam of direction α passes through the cell iff α lies
    in that interval,
    and it does so short of its return by two cells iff its range r_α exceeds the distance to
    the cell's farthest corner plus 2·``res``. So a cell is free again iff

        max{ r_α : α ∈ [β + δ_min, β + δ_max] } > ‖c − p‖ + res/√2 + 2·res,

    a running maximum over the (sorted) beams in the interval: the work grows with the remembered
    cells, not with the beams' length (a 30 m lidar's beams cross thousands of cells each)."""
    i, j = np.nonzero(occupied)
    if not len(i) or not len(scan.ranges):
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    cx = origin[0] + (i + 0.5) * res - pose[0]
    cy = origin[1] + (j + 0.5) * res - pose[1]
    dist = np.hypot(cx, cy)
    far = dist + res * (0.5 * np.sqrt(2.0) + 2.0)
    beta = np.arctan2(cy, cx) - pose[2]
    beta = (beta + np.pi) % (2 * np.pi) - np.pi
    # the corners' bearings relative to the centre's: the interval [β + δ_min, β + δ_max]
    half = 0.5 * res
    delta = np.stack([np.arctan2(cy + sy * half, cx + sx * half)
                      for sx in (-1, 1) for sy in (-1, 1)]) - np.arctan2(cy, cx)
    delta = (delta + np.pi) % (2 * np.pi) - np.pi
    ok = dist > res * np.sqrt(2.0)  # a cell under the sensor is not crossed by a beam
    # the beams sorted by angle, and copied one turn either way so that an interval across ±π
    # is one contiguous run
    order = np.argsort(scan.angles)
    a = scan.angles[order]
    r = np.where(scan.hit, scan.ranges, scan.max_range)[order]
    a3 = np.concatenate([a - 2 * np.pi, a, a + 2 * np.pi])
    r3 = np.concatenate([r, r, r])
    lo = np.searchsorted(a3, beta + delta.min(axis=0), side="left")
    hi = np.searchsorted(a3, beta + delta.max(axis=0), side="right")
    ok &= hi > lo
    if not ok.any():
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    i, j, lo, hi, far = i[ok], j[ok], lo[ok], hi[ok], far[ok]
    # the largest range of each run [lo, hi): a sparse table of maxima over the beams
    table = [r3]
    while (1 << len(table)) <= len(r3):
        prev, w = table[-1], 1 << (len(table) - 1)
        table.append(np.maximum(prev[:-w], prev[w:]))
    k = np.floor(np.log2(hi - lo)).astype(int)
    best = np.empty(len(lo))
    for level in np.unique(k):
        m = k == level
        t = table[level]
        best[m] = np.maximum(t[lo[m]], t[hi[m] - (1 << level)])
    cleared = best > far
    i, j = i[cleared], j[cleared]
    hits = scan.points(pose)
    if len(hits) and len(i):
        # the nearest return of each cleared cell's centre within ``protect`` (a k-d tree)
        centres = np.c_[origin[0] + (i + 0.5) * res, origin[1] + (j + 0.5) * res]
        d, _ = cKDTree(hits).query(centres, k=1, distance_upper_bound=protect)
        keep = ~(d <= protect)
        i, j = i[keep], j[keep]
    return i, j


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
