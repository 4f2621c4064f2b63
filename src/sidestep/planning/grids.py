"""Occupancy grids and the configuration space of a disc robot on them.

Grid rows are y and columns x: cell (r, c) spans x ∈ x0 + [c, c+1)·res, y ∈ y0 + [r, r+1)·res.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..world.geometry import Geometry, clearance
from ..world.obstacles import World

MAX_CELLS = 25_000_000  # 5000 x 5000: 25 MB of booleans, far more than any local map needs

SQRT2 = float(np.sqrt(2.0))


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """A boolean grid ``occupied`` (H, W) of square cells of ``resolution`` m; ``origin`` is the
    (x, y) corner of cell (0, 0)."""

    occupied: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape

    def cell(self, xy: np.ndarray) -> np.ndarray:
        """(row, col) integer indices of world points (…, 2), not clipped."""
        xy = np.asarray(xy, dtype=float)
        c = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(int)
        r = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(int)
        return np.stack([r, c], axis=-1)

    def center(self, rc: np.ndarray) -> np.ndarray:
        """World (x, y) of cell centres for (…, 2) (row, col) indices."""
        rc = np.asarray(rc)
        return np.stack(
            [
                self.origin[0] + (rc[..., 1] + 0.5) * self.resolution,
                self.origin[1] + (rc[..., 0] + 0.5) * self.resolution,
            ],
            axis=-1,
        )

    def inside(self, rc: np.ndarray) -> np.ndarray:
        rc = np.asarray(rc)
        h, w = self.shape
        return (rc[..., 0] >= 0) & (rc[..., 0] < h) & (rc[..., 1] >= 0) & (rc[..., 1] < w)

    def cell_centres(self) -> np.ndarray:
        h, w = self.shape
        rr, cc = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
        return self.center(np.stack([rr, cc], axis=-1))

    @staticmethod
    def empty(bounds: Sequence[float], resolution: float) -> OccupancyGrid:
        x0, y0, x1, y1 = bounds
        w = max(1, int(np.ceil((x1 - x0) / resolution)))
        h = max(1, int(np.ceil((y1 - y0) / resolution)))
        if w * h > MAX_CELLS:
            raise ValueError(
                f"a {w} x {h} grid of {resolution:g} m cells over {x1 - x0:.4g} x "
                f"{y1 - y0:.4g} m exceeds {MAX_CELLS:,} cells: a coarser resolution "
                "or a smaller world"
            )
        return OccupancyGrid(
            np.zeros((h, w), dtype=bool), float(resolution), (float(x0), float(y0))
        )

    @staticmethod
    def from_world(
        world: World | Geometry,
        resolution: float,
        bounds: Sequence[float] | None = None,
        inflate: float = 0.0,
        t: float = 0.0,
    ) -> OccupancyGrid:
        """Rasterise a world: a cell is occupied when its centre is within ``inflate`` m of an
        (inflated) obstacle — the configuration space of a disc of radius ``inflate``."""
        if isinstance(world, World):
            geom = world.geometry(t, inflated=True)
            bounds = bounds or world.extent()
        else:
            geom = world
            if bounds is None:
                raise ValueError("bounds are needed to rasterise a Geometry")
        grid = OccupancyGrid.empty(bounds, resolution)
        pts = grid.cell_centres().reshape(-1, 2)
        d = np.concatenate([clearance(pts[i : i + 4096], geom) for i in range(0, len(pts), 4096)])
        occ = (d <= inflate).reshape(grid.shape)
        return OccupancyGrid(occ, grid.resolution, grid.origin)

    def grown(self, points: np.ndarray, margin: float) -> OccupancyGrid:
        """This grid grown by whole free cells so that every point of ``points`` (K, 2) lies
        ``margin`` m inside it; the lattice is kept (the old cells keep their centres), and the
        grid itself is returned when it already covers them."""
        res, (x0, y0) = self.resolution, self.origin
        h, w = self.occupied.shape
        pts = np.asarray(points, dtype=float)
        lo = np.maximum(0.0, [x0 - pts[:, 0].min() + margin, y0 - pts[:, 1].min() + margin])
        hi = np.maximum(
            0.0,
            [pts[:, 0].max() + margin - (x0 + w * res), pts[:, 1].max() + margin - (y0 + h * res)],
        )
        k0, k1 = np.ceil(lo / res).astype(int), np.ceil(hi / res).astype(int)
        if not (k0.any() or k1.any()):
            return self
        occ = np.pad(self.occupied, ((k0[1], k1[1]), (k0[0], k1[0])))
        return OccupancyGrid(occ, res, (x0 - k0[0] * res, y0 - k0[1] * res))

    def with_points(self, points: np.ndarray, inflate: float = 0.0) -> OccupancyGrid:
        """A copy with every cell within ``inflate`` m of the given points marked occupied."""
        occ = self.occupied.copy()
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts):
            k = int(np.ceil(inflate / self.resolution))
            offs = np.arange(-k, k + 1)
            dr, dc = np.meshgrid(offs, offs, indexing="ij")
            disc = (dr**2 + dc**2) * self.resolution**2 <= (inflate + 0.5 * self.resolution) ** 2
            dr, dc = dr[disc], dc[disc]
            rc = self.cell(pts)
            rr = (rc[:, 0:1] + dr[None]).ravel()
            cc = (rc[:, 1:2] + dc[None]).ravel()
            ok = self.inside(np.stack([rr, cc], axis=-1))
            occ[rr[ok], cc[ok]] = True
        return OccupancyGrid(occ, self.resolution, self.origin)

    def distance_field(self) -> np.ndarray:
        """Euclidean distance (m) from every cell centre to the nearest occupied cell."""
        from scipy.ndimage import distance_transform_edt

        if not self.occupied.any():
            return np.full(self.shape, np.inf)
        return distance_transform_edt(~self.occupied) * self.resolution

    def signed_distance_field(self) -> np.ndarray:
        """Signed distance (m) between cell centres and the occupied/free boundary: the distance
        to the nearest occupied cell outside obstacles, minus the distance to the nearest free
        cell inside them, so its gradient points out of obstacles everywhere."""
        from scipy.ndimage import distance_transform_edt

        occ = self.occupied
        if not occ.any():
            return np.full(self.shape, np.inf)
        if occ.all():
            return np.full(self.shape, -np.inf)
        return (distance_transform_edt(~occ) - distance_transform_edt(occ)) * self.resolution


def _nearest_free(grid: OccupancyGrid, rc: np.ndarray) -> tuple[int, int] | None:
    r, c = int(rc[0]), int(rc[1])
    h, w = grid.shape
    r, c = min(max(r, 0), h - 1), min(max(c, 0), w - 1)
    if not grid.occupied[r, c]:
        return r, c
    free = np.argwhere(~grid.occupied)
    if not len(free):
        return None
    i = int(np.argmin(np.hypot(free[:, 0] - r, free[:, 1] - c)))
    return int(free[i, 0]), int(free[i, 1])


def configuration_space(grid: OccupancyGrid, points: np.ndarray, reach: float) -> OccupancyGrid:
    """A copy of ``grid`` with every cell whose centre lies within ``reach`` (m) of one of
    ``points`` (N, 2, world frame) marked occupied: the configuration space of a disc of
    radius ``reach`` among the points, rasterised exactly (a cell is free iff the disc centred
    on it touches no point), so a gap the disc fits through keeps its free cells."""
    occ = grid.occupied.copy()
    rr, cc = cells_within(grid, points, reach)
    occ[rr, cc] = True
    return OccupancyGrid(occ, grid.resolution, grid.origin)


def cells_within(
    grid: OccupancyGrid, points: np.ndarray, reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """The (rows, cols) of the grid's cells whose centre lies within ``reach`` (m) of one of
    ``points`` (N, 2, world frame), a cell once per point it is near: the cells
    :func:`configuration_space` marks."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(pts):
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    res = grid.resolution
    k = int(np.ceil(reach / res)) + 1
    offs = np.arange(-k, k + 1)
    rc = grid.cell(pts)
    rows, cols = rc[:, 0:1] + offs, rc[:, 1:2] + offs  # (N, 2k + 1) each
    # the squared offsets along each axis once per row and column, summed over the square
    ey = (grid.origin[1] + (rows + 0.5) * res - pts[:, 1:2]) ** 2
    ex = (grid.origin[0] + (cols + 0.5) * res - pts[:, 0:1]) ** 2
    h, w = grid.shape
    near = ex[:, None, :] + ey[:, :, None] <= reach * reach
    near &= ((rows >= 0) & (rows < h))[:, :, None] & ((cols >= 0) & (cols < w))[:, None, :]
    shape = near.shape
    return (
        np.broadcast_to(rows[:, :, None], shape)[near],
        np.broadcast_to(cols[:, None, :], shape)[near],
    )
