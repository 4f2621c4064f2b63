"""The bubble band's distance field D: a conservative signed distance (m) to the nearest
obstacle, the signed Euclidean distance transform of the prior map, updated every step with the
live scan — returns the map does not explain, and the shadow of ``shadow_depth`` m behind each,
since what is behind a surface is unknown; each return stands for its beam's angular sector.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...planning import SQRT2, OccupancyGrid
from ...sensors.range import Scan
from ...world.obstacles import World


class BandField:
    """D over the cells of ``grid`` (the prior map rasterised), less ``slack``; the live part is a
    window of the scan's cells around the robot (:meth:`update_scan`)."""

    def __init__(self, grid: OccupancyGrid) -> None:
        res = grid.resolution
        self.grid = grid
        self.slack = res * (SQRT2 + 0.25)
        self.d_map = grid.signed_distance_field() - self.slack
        self.d_map[~np.isfinite(self.d_map)] = 1e3
        self.hits = np.zeros((0, 2))
        self._scan_occ: np.ndarray | None = None

    @staticmethod
    def of_map(prior: Any, pose: np.ndarray, goal: np.ndarray, res: float, pad: float) -> BandField:
        """Rasterise the prior map (a World or an OccupancyGrid of cell size ``res``) over the
        robot and the goal grown by ``pad``: a cell is occupied when its centre lies within
        res·√2/2 of an obstacle, so D(p) ≥ true distance − res·(√2 + ¼) for every p."""
        if isinstance(prior, OccupancyGrid):
            if not np.isclose(prior.resolution, res):
                raise ValueError(
                    f"bubble_band: the map's resolution {prior.resolution} m differs "
                    f"from the parameter resolution {res} m"
                )
            grid = prior.grown(np.array([pose[:2], goal]), pad)
        elif isinstance(prior, World):
            x0, y0, x1, y1 = prior.extent()
            pts = np.array([pose[:2], goal])
            bounds = (
                min(x0, pts[:, 0].min()) - pad,
                min(y0, pts[:, 1].min()) - pad,
                max(x1, pts[:, 0].max()) + pad,
                max(y1, pts[:, 1].max()) + pad,
            )
            grid = OccupancyGrid.from_world(prior, res, bounds, inflate=res * SQRT2 / 2)
        else:
            raise TypeError(
                f"bubble_band: Observation.map must be a World or an OccupancyGrid, got {type(prior).__name__}"
            )
        return BandField(grid)

    def update_scan(
        self,
        scan: Scan | None,
        pose: np.ndarray,
        shadow_depth: float,
        rho_max: float,
        body_radius: float,
    ) -> None:
        """Rasterise the scan returns that the map does not explain — each spread over its beam's
        sector, with the shadow behind it — into a window around them, wide enough for a bubble
        of ``rho_max`` around a body of ``body_radius`` beyond them, and take its signed distance
        transform: the live part of D, exact wherever it is below rho_max + body_radius."""
        grid = self.grid
        res = grid.resolution
        self.hits = np.zeros((0, 2))
        self._scan_occ = None
        if scan is None or not scan.hit.any():
            return
        a = pose[2] + scan.angles
        u = np.stack([np.cos(a), np.sin(a)], axis=1)
        pts = pose[:2] + scan.ranges[:, None] * u
        unmapped = scan.hit & (self.map_distance(pts) > res)
        if not unmapped.any():
            return
        self.hits = pts[unmapped]
        step = 0.5 * res
        # a return stands for its beam's sector (half the beam spacing either side), and the
        # unknown shadow behind it for shadow_depth m
        spacing = float(np.min(np.diff(np.sort(scan.angles)))) if len(scan.angles) > 1 else 0.0
        n_lat = int(np.ceil(scan.max_range * spacing / step)) + 1
        lat = np.linspace(-0.5, 0.5, n_lat) * spacing
        depth = np.arange(0.0, shadow_depth + 1e-9, step)
        a_s = a[unmapped][:, None, None] + lat[None, :, None]
        r_s = scan.ranges[unmapped][:, None, None] + depth[None, None, :]
        parts = [
            np.stack([pose[0] + r_s * np.cos(a_s), pose[1] + r_s * np.sin(a_s)], axis=-1).reshape(
                -1, 2
            )
        ]
        cells = grid.cell(np.concatenate(parts))
        half = int(np.ceil((scan.max_range + shadow_depth + rho_max + body_radius + 2 * res) / res))
        rc = grid.cell(pose[:2])
        h, w = grid.shape
        r0, c0 = max(0, rc[0] - half), max(0, rc[1] - half)
        r1, c1 = min(h, rc[0] + half + 1), min(w, rc[1] + half + 1)
        ok = (cells[:, 0] >= r0) & (cells[:, 0] < r1) & (cells[:, 1] >= c0) & (cells[:, 1] < c1)
        if not ok.any():
            return
        cells = cells[ok]
        # the transform is taken over the marked cells' bounding box grown by m cells: every
        # value inside is the one over the whole window (the nearest marked cell lies in the box)
        # and every value left out is at least (m + 1)·res − slack ≥ rho_max + body_radius,
        # beyond what a bubble (capped at rho_max) reads
        m = int(np.ceil((rho_max + body_radius + self.slack) / res)) + 2
        lo, hi = cells.min(axis=0), cells.max(axis=0)
        r0, c0 = max(r0, lo[0] - m), max(c0, lo[1] - m)
        r1, c1 = min(r1, hi[0] + m + 1), min(c1, hi[1] + m + 1)
        occ = np.zeros((r1 - r0, c1 - c0), dtype=bool)
        occ[cells[:, 0] - r0, cells[:, 1] - c0] = True
        window = OccupancyGrid(occ, res)
        self._scan_occ = occ
        self._window = (r0, c0, r1, c1)
        self.d_scan = window.signed_distance_field() - self.slack

    def map_distance(self, pts: np.ndarray, rc: np.ndarray | None = None) -> np.ndarray:
        """D of the prior map alone at points (…, 2) (their cells ``rc`` when known)."""
        g = self.grid
        res, (x0, y0) = g.resolution, g.origin
        if rc is None:
            rc = g.cell(pts)
        h, w = g.shape
        r = np.minimum(np.maximum(rc[..., 0], 0), h - 1)
        c = np.minimum(np.maximum(rc[..., 1], 0), w - 1)
        d = self.d_map[r, c]
        out = (r != rc[..., 0]) | (c != rc[..., 1])
        if out.any():  # outside the grid: a lower bound from the nearest border cell
            dx = pts[..., 0] - (x0 + (c + 0.5) * res)
            dy = pts[..., 1] - (y0 + (r + 0.5) * res)
            d = d - np.hypot(dx, dy) * out
        return d

    def distance(self, pts: np.ndarray) -> np.ndarray:
        """D(p): the conservative signed distance (m) from points (…, 2) to the nearest obstacle
        of the map or the scan."""
        rc = self.grid.cell(pts)
        d = self.map_distance(pts, rc)
        if self._scan_occ is not None:
            r0, c0, r1, c1 = self._window
            rr, cc = rc[..., 0] - r0, rc[..., 1] - c0
            inw = (rr >= 0) & (rr < r1 - r0) & (cc >= 0) & (cc < c1 - c0)
            if inw.any():
                d = d.copy()
                d[inw] = np.minimum(d[inw], self.d_scan[rr[inw], cc[inw]])
        return d

    def cells(self) -> np.ndarray:
        """D at every cell centre of the grid, the scan's window included (a copy)."""
        d = self.d_map.copy()
        if self._scan_occ is not None:
            r0, c0, r1, c1 = self._window
            d[r0:r1, c0:c1] = np.minimum(d[r0:r1, c0:c1], self.d_scan)
        return d


__all__ = ["BandField"]
