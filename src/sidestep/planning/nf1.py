"""NF1, the grassfire navigation function (Latombe 1991; used by Brock & Khatib's global dynamic
window): a wavefront spreads from the goal cell over free cells, each cell receiving its
distance in steps from the goal.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .grids import OccupancyGrid, _nearest_free


def nf1(grid: OccupancyGrid, goal_xy: Sequence[float], connectivity: int = 8,
        corner_cutting: bool = True) -> np.ndarray:
    """NF1 grassfire navigation function: the wavefront distance (m) from the goal to every free
    cell (inf where occupied or unreachable).

    The front is a boolean image dilated once per wave with numpy shifts, so each wave costs a
    few array operations instead of one Python step per cell. Each wave works only on the front's
    bounding box grown by one cell (no cell outside it can be reached by that wave), the 3 × 3
    dilation of the 8-neighbourhood is split into a row and a column pass, and the wave index is
    written with a masked copy. With ``connectivity`` 4 the value is the Manhattan wave count;
    with 8 each wave is one king move (Chebyshev count). ``corner_cutting=False`` allows a
    diagonal move only when both cells beside it are free, so the wave never slips between two
    occupied cells that touch at a corner (a gap no disc fits through).
    """
    dist = np.full(grid.shape, np.inf)
    g = _nearest_free(grid, grid.cell(np.asarray(goal_xy, dtype=float)))
    if g is None:
        return dist
    h, w = grid.shape
    # padded by one cell so the shifted views never leave the array
    unseen = np.zeros((h + 2, w + 2), dtype=bool)  # free cells the front has not reached
    unseen[1:-1, 1:-1] = ~grid.occupied
    free = unseen.copy()
    front = np.zeros((h + 2, w + 2), dtype=bool)
    wave_of = np.full((h + 2, w + 2), -1, dtype=np.int64)
    r, c = g[0] + 1, g[1] + 1
    front[r, c], unseen[r, c], wave_of[r, c] = True, False, 0
    r0, r1, c0, c1 = r, r + 1, c, c + 1  # the front's bounding box (padded indices)
    wave = 0
    while True:
        wave += 1
        R0, R1, C0, C1 = max(r0 - 1, 1), min(r1 + 1, h + 1), max(c0 - 1, 1), min(c1 + 1, w + 1)
        f = front[R0 - 1 : R1 + 1, C0 - 1 : C1 + 1]
        e = free[R0 - 1 : R1 + 1, C0 - 1 : C1 + 1]
        grown = _wave(f, e, connectivity, corner_cutting)
        sub = unseen[R0:R1, C0:C1]
        grown &= sub
        hit_rows = np.flatnonzero(grown.any(axis=1))
        if not len(hit_rows):
            break
        hit_cols = np.flatnonzero(grown.any(axis=0))
        sub ^= grown
        np.copyto(wave_of[R0:R1, C0:C1], wave, where=grown)
        front[r0:r1, c0:c1] = False
        front[R0:R1, C0:C1] = grown
        r0, r1 = R0 + hit_rows[0], R0 + hit_rows[-1] + 1
        c0, c1 = C0 + hit_cols[0], C0 + hit_cols[-1] + 1
    waves = wave_of[1:-1, 1:-1]
    reached = waves >= 0
    dist[reached] = waves[reached] * grid.resolution
    return dist


def _wave(f: np.ndarray, e: np.ndarray, connectivity: int, corner_cutting: bool) -> np.ndarray:
    """The cells one wave of the front reaches: ``f`` is the front over a window one cell wider
    than the result on every side, ``e`` the free cells over the same window."""
    if connectivity == 8 and not corner_cutting:
        up, down, left, right = e[:-2, 1:-1], e[2:, 1:-1], e[1:-1, :-2], e[1:-1, 2:]
        grown = f[1:-1, :-2] | f[1:-1, 2:]
        grown |= f[:-2, 1:-1]
        grown |= f[2:, 1:-1]
        grown |= f[:-2, :-2] & up & left
        grown |= f[:-2, 2:] & up & right
        grown |= f[2:, :-2] & down & left
        grown |= f[2:, 2:] & down & right
    elif connectivity == 8:
        rows = f[:, :-2] | f[:, 1:-1]
        rows |= f[:, 2:]
        grown = rows[:-2] | rows[1:-1]
        grown |= rows[2:]
    else:
        grown = f[1:-1, :-2] | f[1:-1, 2:]
        grown |= f[:-2, 1:-1]
        grown |= f[2:, 1:-1]
    return grown


@dataclass(frozen=True, eq=False)
class NavigationFunction:
    """NF1 values (m) on a grid; :meth:`value` samples it bilinearly at world points, with
    occupied or unreached cells read as ``worst`` (the largest finite value plus one cell)."""

    grid: OccupancyGrid
    values: np.ndarray

    def value(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        g = self.grid
        finite = np.isfinite(self.values)
        worst = (float(self.values[finite].max()) if finite.any() else 0.0) + g.resolution
        vals = np.where(finite, self.values, worst)
        h, w = g.shape
        fx = (xy[..., 0] - g.origin[0]) / g.resolution - 0.5
        fy = (xy[..., 1] - g.origin[1]) / g.resolution - 0.5
        c0 = np.clip(np.floor(fx).astype(int), 0, w - 2)
        r0 = np.clip(np.floor(fy).astype(int), 0, h - 2)
        tx = np.clip(fx - c0, 0.0, 1.0)
        ty = np.clip(fy - r0, 0.0, 1.0)
        v00, v01 = vals[r0, c0], vals[r0, c0 + 1]
        v10, v11 = vals[r0 + 1, c0], vals[r0 + 1, c0 + 1]
        out = (1 - ty) * ((1 - tx) * v00 + tx * v01) + ty * ((1 - tx) * v10 + tx * v11)
        outside = (fx < -0.5) | (fx > w - 0.5) | (fy < -0.5) | (fy > h - 0.5)
        return np.where(outside, worst, out)
