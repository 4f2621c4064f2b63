"""The compiled form of :func:`sidestep.planning.astar` (numba, the optional ``fast`` extra).

The same search in the same order: the open list is a binary heap ordered by the triple
(f, g, cell) — f = g + h with the octile distance h, ties broken by the lower g, then by the
lower (row, col) — which is the order of the tuples the Python version pushes on ``heapq``; the
8 moves are tried in the same order and a cell's parent changes only on a strictly shorter g.
Two searches that pop the same keys in the same order assign the same parents, so the path is
the same cell for cell (the tests compare them on random grids).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SQRT2 = math.sqrt(2.0)


@njit(cache=True, inline="always")
def _less(f: np.ndarray, g: np.ndarray, k: np.ndarray, i: int, j: int) -> bool:
    if f[i] != f[j]:
        return f[i] < f[j]
    if g[i] != g[j]:
        return g[i] < g[j]
    return k[i] < k[j]  # row-major index: (row, col) order


@njit(cache=True)
def _push(
    f: np.ndarray, g: np.ndarray, k: np.ndarray, n: int, fv: float, gv: float, kv: int
) -> int:
    f[n], g[n], k[n] = fv, gv, kv
    i = n
    while i > 0:
        p = (i - 1) >> 1
        if not _less(f, g, k, i, p):
            break
        f[i], f[p] = f[p], f[i]
        g[i], g[p] = g[p], g[i]
        k[i], k[p] = k[p], k[i]
        i = p
    return n + 1


@njit(cache=True)
def _pop(f: np.ndarray, g: np.ndarray, k: np.ndarray, n: int) -> int:
    """Move the heap's least entry to position n − 1 and restore the heap over [0, n − 1)."""
    n -= 1
    f[0], f[n] = f[n], f[0]
    g[0], g[n] = g[n], g[0]
    k[0], k[n] = k[n], k[0]
    i = 0
    while True:
        a, b, m = 2 * i + 1, 2 * i + 2, i
        if a < n and _less(f, g, k, a, m):
            m = a
        if b < n and _less(f, g, k, b, m):
            m = b
        if m == i:
            return n
        f[i], f[m] = f[m], f[i]
        g[i], g[m] = g[m], g[i]
        k[i], k[m] = k[m], k[i]
        i = m


@njit(cache=True)
def search(occ: np.ndarray, sr: int, sc: int, gr: int, gc: int) -> np.ndarray:
    """A* from cell (sr, sc) to (gr, gc) on the 8-connected grid of free cells, no diagonal
    move past an occupied cell: the path's cells (K, 2) from start to goal, or (0, 2)."""
    h, w = occ.shape
    dr = np.array([-1, 1, 0, 0, -1, -1, 1, 1])
    dc = np.array([0, 0, -1, 1, -1, 1, -1, 1])
    cost = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2])
    best = np.full(h * w, np.inf)
    parent = np.full(h * w, -1, dtype=np.int64)
    closed = np.zeros(h * w, dtype=np.bool_)
    cap = 8 * h * w + 1
    hf, hg, hk = np.empty(cap), np.empty(cap), np.empty(cap, dtype=np.int64)
    s, goal = sr * w + sc, gr * w + gc
    best[s] = 0.0
    ar, ac = abs(sr - gr), abs(sc - gc)
    n = _push(hf, hg, hk, 0, (ar + ac) + (SQRT2 - 2.0) * min(ar, ac), 0.0, s)
    while n > 0:
        n = _pop(hf, hg, hk, n)
        cur, gcur = hk[n], hg[n]
        if closed[cur]:
            continue
        if cur == goal:
            m = 1
            j = cur
            while parent[j] >= 0:
                j = parent[j]
                m += 1
            out = np.empty((m, 2), dtype=np.int64)
            j = cur
            for i in range(m - 1, -1, -1):
                out[i, 0], out[i, 1] = j // w, j % w
                j = parent[j]
            return out
        closed[cur] = True
        r, c = cur // w, cur % w
        for q in range(8):
            nr, nc = r + dr[q], c + dc[q]
            if nr < 0 or nr >= h or nc < 0 or nc >= w or occ[nr, nc]:
                continue
            if dr[q] != 0 and dc[q] != 0 and (occ[r + dr[q], c] or occ[r, c + dc[q]]):
                continue
            ng = gcur + cost[q]
            j = nr * w + nc
            if ng < best[j]:
                best[j] = ng
                parent[j] = cur
                ar, ac = abs(nr - gr), abs(nc - gc)
                n = _push(hf, hg, hk, n, ng + ((ar + ac) + (SQRT2 - 2.0) * min(ar, ac)), ng, j)
    return np.zeros((0, 2), dtype=np.int64)


__all__ = ["search"]
