"""A* (Hart, Nilsson & Raphael 1968) on the 8-connected occupancy grid."""

from __future__ import annotations

import heapq
from collections.abc import Sequence

import numpy as np

from ..core import kernels
from .grids import SQRT2, OccupancyGrid, _nearest_free


def astar(
    grid: OccupancyGrid,
    start_xy: Sequence[float] | np.ndarray,
    goal_xy: Sequence[float] | np.ndarray,
    backend: str | None = None,
) -> np.ndarray | None:
    """A* (Hart, Nilsson & Raphael 1968) on the 8-connected grid, f = g + h with the octile
    distance as the admissible heuristic h. Returns cell-centre waypoints (K, 2) from start to
    goal, or None when no path exists. ``backend``: ``numba`` (:mod:`._astar_jit`, the same
    search compiled: the same path), ``python`` (or ``numpy``), ``auto`` (numba where it is
    installed) or None (the default: as ``SIDESTEP_KERNELS`` says, :mod:`sidestep.core.kernels`)."""
    s = _nearest_free(grid, grid.cell(np.asarray(start_xy, dtype=float)))
    g = _nearest_free(grid, grid.cell(np.asarray(goal_xy, dtype=float)))
    if s is None or g is None:
        return None
    occ = grid.occupied
    jit = kernels.compiled(
        "sidestep.planning._astar_jit", "numpy" if backend == "python" else backend
    )
    if jit is not None:
        cells = jit.search(np.ascontiguousarray(occ), s[0], s[1], g[0], g[1])
        return grid.center(cells) if len(cells) else None
    h, w = grid.shape
    moves = [
        (-1, 0, 1.0),
        (1, 0, 1.0),
        (0, -1, 1.0),
        (0, 1, 1.0),
        (-1, -1, SQRT2),
        (-1, 1, SQRT2),
        (1, -1, SQRT2),
        (1, 1, SQRT2),
    ]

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
