"""Grid planning: occupancy grids, the NF1 grassfire navigation function, A*, distance fields,
and the shortest collision-free path of a disc robot (the reference for path-length ratios).

NF1 (Latombe 1991; used by Brock & Khatib's global dynamic window): a wavefront spreads from the
goal cell over free cells, each cell receiving its distance in steps from the goal. Grid rows
are y and columns x: cell (r, c) spans x ∈ x0 + [c, c+1)·res, y ∈ y0 + [r, r+1)·res.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .geometry import Geometry, clearance
from .world import World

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
        return self.occupied.shape  # type: ignore[return-value]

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
            [self.origin[0] + (rc[..., 1] + 0.5) * self.resolution,
             self.origin[1] + (rc[..., 0] + 0.5) * self.resolution],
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
    def empty(bounds: Sequence[float], resolution: float) -> "OccupancyGrid":
        x0, y0, x1, y1 = bounds
        w = max(1, int(np.ceil((x1 - x0) / resolution)))
        h = max(1, int(np.ceil((y1 - y0) / resolution)))
        return OccupancyGrid(np.zeros((h, w), dtype=bool), float(resolution), (float(x0), float(y0)))

    @staticmethod
    def from_world(
        world: World | Geometry,
        resolution: float,
        bounds: Sequence[float] | None = None,
        inflate: float = 0.0,
        t: float = 0.0,
    ) -> "OccupancyGrid":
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

    def with_points(self, points: np.ndarray, inflate: float = 0.0) -> "OccupancyGrid":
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
        if connectivity == 8 and not corner_cutting:
            e = free[R0 - 1 : R1 + 1, C0 - 1 : C1 + 1]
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


def _grid_graph(grid: OccupancyGrid):  # noqa: ANN202 - scipy sparse matrix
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
    return coo_matrix((np.concatenate([v, v]), (np.concatenate([r, c]), np.concatenate([c, r]))),
                      shape=(h * w, h * w)).tocsr()


def geodesic_distance(grid: OccupancyGrid, goal_xy: Sequence[float]) -> np.ndarray:
    """Shortest 8-connected path length (m) from every free cell to the goal (Dijkstra)."""
    from scipy.sparse.csgraph import dijkstra

    g = _nearest_free(grid, grid.cell(np.asarray(goal_xy, dtype=float)))
    if g is None:
        return np.full(grid.shape, np.inf)
    h, w = grid.shape
    d = dijkstra(_grid_graph(grid), indices=g[0] * w + g[1])
    return d.reshape(h, w)


def astar(grid: OccupancyGrid, start_xy: Sequence[float], goal_xy: Sequence[float]) -> np.ndarray | None:
    """A* (Hart, Nilsson & Raphael 1968) on the 8-connected grid, f = g + h with the octile
    distance as the admissible heuristic h. Returns cell-centre waypoints (K, 2) from start to
    goal, or None when no path exists."""
    s = _nearest_free(grid, grid.cell(np.asarray(start_xy, dtype=float)))
    g = _nearest_free(grid, grid.cell(np.asarray(goal_xy, dtype=float)))
    if s is None or g is None:
        return None
    occ = grid.occupied
    h, w = grid.shape
    moves = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
             (-1, -1, SQRT2), (-1, 1, SQRT2), (1, -1, SQRT2), (1, 1, SQRT2)]

    def octile(r: int, c: int) -> float:
        dr, dc = abs(r - g[0]), abs(c - g[1])
        return (dr + dc) + (SQRT2 - 2.0) * min(dr, dc)

    best = {s: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    heap = [(octile(*s), 0.0, s)]
    closed: set[tuple[int, int]] = set()
    while heap:
        _, gc, cur = heapq.heappop(heap)
        if cur in closed:
            continue
        if cur == g:
            path = [cur]
            while path[-1] in parent:
                path.append(parent[path[-1]])
            return grid.center(np.array(path[::-1]))
        closed.add(cur)
        r, c = cur
        for dr, dc, cost in moves:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < h and 0 <= nc < w) or occ[nr, nc]:
                continue
            if dr and dc and (occ[r + dr, c] or occ[r, c + dc]):
                continue
            ng = gc + cost
            if ng < best.get((nr, nc), np.inf):
                best[(nr, nc)] = ng
                parent[(nr, nc)] = cur
                heapq.heappush(heap, (ng + octile(nr, nc), ng, (nr, nc)))
    return None


def descend(values: np.ndarray, grid: OccupancyGrid, start_xy: Sequence[float], max_steps: int = 100000) -> np.ndarray | None:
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


# --------------------------------------------------------------------- shortest disc path
def segment_clearance(p: np.ndarray, q: np.ndarray, geom: Geometry) -> np.ndarray:
    """Exact distance from each segment p_k q_k (S, 2), (S, 2) to the nearest inflated obstacle
    (0 when it crosses one)."""
    from .geometry import _inside_polygons, _point_segment_sqdist, ray_segment_distance

    p, q = np.atleast_2d(p).astype(float), np.atleast_2d(q).astype(float)
    S = len(p)
    best = np.full(S, np.inf)
    seg = np.concatenate([p, q], axis=1)
    if len(geom.segments):
        e = geom.segments
        d = np.minimum.reduce([
            _point_segment_sqdist(p[:, 0:1], p[:, 1:2], e[None]),
            _point_segment_sqdist(q[:, 0:1], q[:, 1:2], e[None]),
            _point_segment_sqdist(e[None, :, 0], e[None, :, 1], seg[:, None]),
            _point_segment_sqdist(e[None, :, 2], e[None, :, 3], seg[:, None]),
        ])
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
        d = np.sqrt(_point_segment_sqdist(c[None, :, 0], c[None, :, 1], seg[:, None])) - c[:, 2] - geom.circle_margin
        best = np.minimum(best, d.min(axis=1))
    return np.maximum(best, 0.0) if np.all(np.isfinite(best)) else best


SHORTEST_PATH_CELLS = 500_000
"""The most cells of the grid of :func:`shortest_path` (a 35 m square at 5 cm)."""


def shortest_path(
    world: World,
    start: Sequence[float],
    goal: Sequence[float],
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
    b = (min(x0, start[0], goal[0]) - 1, min(y0, start[1], goal[1]) - 1,
         max(x1, start[0], goal[0]) + 1, max(y1, start[1], goal[1]) + 1)
    resolution = max(resolution, float(np.sqrt((b[2] - b[0]) * (b[3] - b[1]) / SHORTEST_PATH_CELLS)))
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
