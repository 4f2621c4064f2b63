"""Shortest paths: the geodesic distance over the free cells, descent along a navigation
function, and the shortest collision-free path of a disc robot (the reference for path-length
ratios), checked exactly against the world's shapes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..world.geometry import Geometry
from ..world.obstacles import World
from .grids import SQRT2, OccupancyGrid, _nearest_free


def _grid_graph(grid: OccupancyGrid):
    """The 8-connected graph of free cells with edge lengths in m (diagonals √2·res)."""
    from scipy.sparse import coo_matrix

    h, w = grid.shape
    free = ~grid.occupied
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, vals = [], [], []
    for dr, dc, cost in ((0, 1, 1.0), (1, 0, 1.0), (1, 1, SQRT2), (1, -1, SQRT2)):
        r0, r1 = 0, h - dr
        c0, c1 = max(0, -dc), w - max(0, dc)
        a = idx[r0:r1, c0:c1]
        b = idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        ok = free[r0:r1, c0:c1] & free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        if dr and dc:  # no corner cutting past an occupied cell
            ok &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        rows.append(a[ok])
        cols.append(b[ok])
        vals.append(np.full(int(ok.sum()), cost * grid.resolution))
    r, c, v = (np.concatenate(x) for x in (rows, cols, vals))
    return coo_matrix(
        (np.concatenate([v, v]), (np.concatenate([r, c]), np.concatenate([c, r]))),
        shape=(h * w, h * w),
    ).tocsr()


def geodesic_distance(grid: OccupancyGrid, goal_xy: Sequence[float] | np.ndarray) -> np.ndarray:
    """Shortest 8-connected path length (m) from every free cell to the goal (Dijkstra)."""
    from scipy.sparse.csgraph import dijkstra

    g = _nearest_free(grid, grid.cell(np.asarray(goal_xy, dtype=float)))
    if g is None:
        return np.full(grid.shape, np.inf)
    h, w = grid.shape
    d = dijkstra(_grid_graph(grid), indices=g[0] * w + g[1])
    return d.reshape(h, w)


def descend(
    values: np.ndarray,
    grid: OccupancyGrid,
    start_xy: Sequence[float] | np.ndarray,
    max_steps: int = 100000,
) -> np.ndarray | None:
    """Follow a navigation function (NF1 or geodesic distance) downhill from ``start_xy`` to the
    goal; the waypoints (K, 2), or None when the start cannot reach the goal."""
    s = _nearest_free(grid, grid.cell(np.asarray(start_xy, dtype=float)))
    if s is None or not np.isfinite(values[s]):
        return None
    h, w = grid.shape
    path = [s]
    cur = s
    for _ in range(max_steps):
        if values[cur] == 0:
            break
        r, c = cur
        best, nxt = values[cur], None
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                nr, nc = r + dr, c + dc
                if (dr or dc) and 0 <= nr < h and 0 <= nc < w and values[nr, nc] < best:
                    best, nxt = values[nr, nc], (nr, nc)
        if nxt is None:
            break
        cur = nxt
        path.append(cur)
    return grid.center(np.array(path))


def segment_clearance(p: np.ndarray, q: np.ndarray, geom: Geometry) -> np.ndarray:
    """Exact distance from each segment p_k q_k (S, 2), (S, 2) to the nearest inflated obstacle
    (0 when it crosses one)."""
    from ..world.geometry import _inside_polygons, _point_segment_sqdist
    from ..world.raycast import ray_segment_distance

    p, q = np.atleast_2d(p).astype(float), np.atleast_2d(q).astype(float)
    S = len(p)
    best = np.full(S, np.inf)
    seg = np.concatenate([p, q], axis=1)
    if len(geom.segments):
        e = geom.segments
        d = np.minimum.reduce(
            [
                _point_segment_sqdist(p[:, 0:1], p[:, 1:2], e[None]),
                _point_segment_sqdist(q[:, 0:1], q[:, 1:2], e[None]),
                _point_segment_sqdist(e[None, :, 0], e[None, :, 1], seg[:, None]),
                _point_segment_sqdist(e[None, :, 2], e[None, :, 3], seg[:, None]),
            ]
        )
        d = np.sqrt(d)
        L = np.linalg.norm(q - p, axis=1, keepdims=True)
        u = (q - p) / np.where(L > 0, L, 1.0)
        t = ray_segment_distance(p[:, 0:1], p[:, 1:2], u[:, 0:1], u[:, 1:2], e[None])
        d = np.where(t <= L, 0.0, d) - geom.seg_margin
        best = np.minimum(best, d.min(axis=1))
        inside = _inside_polygons(p[:, 0], p[:, 1], geom).any(axis=1)
        best = np.where(inside, 0.0, best)
    if len(geom.circles):
        c = geom.circles
        d = (
            np.sqrt(_point_segment_sqdist(c[None, :, 0], c[None, :, 1], seg[:, None]))
            - c[:, 2]
            - geom.circle_margin
        )
        best = np.minimum(best, d.min(axis=1))
    return np.maximum(best, 0.0) if np.all(np.isfinite(best)) else best


SHORTEST_PATH_CELLS = 500_000
"""The most cells of the grid of :func:`shortest_path` (a 35 m square at 5 cm)."""


def shortest_path(
    world: World,
    start: Sequence[float] | np.ndarray,
    goal: Sequence[float] | np.ndarray,
    radius: float,
    resolution: float = 0.05,
    bounds: Sequence[float] | None = None,
) -> tuple[np.ndarray | None, float]:
    """The shortest collision-free path of a disc of ``radius`` m from start to goal in the
    inflated world: a geodesic on a fine 8-connected grid, then pulled taut (each waypoint
    joined to the farthest later one it sees with clearance ≥ radius, checked exactly).
    Returns (waypoints, length in m); (None, inf) when the goal is unreachable. The grid has at
    most ``SHORTEST_PATH_CELLS`` cells: in a larger area its cells are coarser than ``resolution``."""
    start, goal = np.asarray(start, dtype=float)[:2], np.asarray(goal, dtype=float)[:2]
    b = bounds or world.extent(pad=1.5)
    x0, y0, x1, y1 = b
    b = (
        min(x0, start[0], goal[0]) - 1,
        min(y0, start[1], goal[1]) - 1,
        max(x1, start[0], goal[0]) + 1,
        max(y1, start[1], goal[1]) + 1,
    )
    resolution = max(
        resolution, float(np.sqrt((b[2] - b[0]) * (b[3] - b[1]) / SHORTEST_PATH_CELLS))
    )
    grid = OccupancyGrid.from_world(world, resolution, b, inflate=radius)
    dist = geodesic_distance(grid, goal)
    raw = descend(dist, grid, start)
    if raw is None:
        return None, float("inf")
    geom = world.geometry(0.0, inflated=True)
    pts = np.vstack([start, raw[1:-1], goal]) if len(raw) > 2 else np.vstack([start, goal])
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        js = np.arange(i + 1, len(pts))
        ok = segment_clearance(np.repeat(pts[i][None], len(js), 0), pts[js], geom) >= radius - 1e-9
        ok[0] = True  # neighbouring grid cells are always joined
        i = int(js[np.flatnonzero(ok)[-1]])
        out.append(pts[i])
    path = np.array(out)
    return path, float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
