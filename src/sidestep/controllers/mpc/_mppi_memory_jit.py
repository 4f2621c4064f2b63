"""The compiled form of MPPI's cost-to-go (numba, the ``fast`` extra; :meth:`.mppi_memory.Memory._cost_to_go`):
Dijkstra's algorithm (Dijkstra, "A note on two problems in connexion with graphs", Numer. Math.
1959) on the 8-connected grid itself, with a binary heap of (distance, cell) entries and lazy
deletion (an entry whose distance is above the cell's settled one is skipped), instead of a
sparse matrix built and searched by :func:`scipy.sparse.csgraph.dijkstra`.

A step from cell a to its neighbour b weighs s_k (c(a) + c(b)), s_k = ½ |b − a| the half
length of move k (m), and a cell's distance is lowered only to d(a) + w when that is smaller:
the relaxation of the sparse search, term for term, so that both settle every cell at the same
value (the least over its neighbours of d(a) + w, the same floating-point sums; the tests
compare them exactly). Imported only by the compiled backend (:mod:`sidestep.core.kernels`);
cached on disk.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _push(hd: np.ndarray, hk: np.ndarray, n: int, d: float, k: int) -> int:
    hd[n], hk[n] = d, k
    i = n
    while i > 0:
        p = (i - 1) >> 1
        if hd[p] <= hd[i]:
            break
        hd[i], hd[p] = hd[p], hd[i]
        hk[i], hk[p] = hk[p], hk[i]
        i = p
    return n + 1


@njit(cache=True)
def _pop(hd: np.ndarray, hk: np.ndarray, n: int) -> int:
    n -= 1
    hd[0], hk[0] = hd[n], hk[n]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= n:
            break
        c = left
        if left + 1 < n and hd[left + 1] < hd[left]:
            c = left + 1
        if hd[i] <= hd[c]:
            break
        hd[i], hd[c] = hd[c], hd[i]
        hk[i], hk[c] = hk[c], hk[i]
        i = c
    return n


@njit(cache=True)
def cost_to_go(cost: np.ndarray, goal: int, half: np.ndarray) -> np.ndarray:
    """Distances (nx, ny) from the cell ``goal`` (flat, row-major) over the grid of cell costs
    ``cost`` (nx, ny); ``half`` (2,): s_k of the straight and the diagonal moves."""
    nx, ny = cost.shape
    c = cost.ravel()
    out = np.full(nx * ny, np.inf)
    done = np.zeros(nx * ny, dtype=np.bool_)
    size = 8 * nx * ny + 1
    hd = np.empty(size)
    hk = np.empty(size, dtype=np.int64)
    out[goal] = 0.0
    n = _push(hd, hk, 0, 0.0, goal)
    di = (1, -1, 0, 0, 1, 1, -1, -1)
    dj = (0, 0, 1, -1, 1, -1, 1, -1)
    while n:
        d, a = hd[0], hk[0]
        n = _pop(hd, hk, n)
        if done[a]:
            continue
        done[a] = True
        ai, aj = a // ny, a % ny
        for m in range(8):
            bi, bj = ai + di[m], aj + dj[m]
            if bi < 0 or bi >= nx or bj < 0 or bj >= ny:
                continue
            b = bi * ny + bj
            if done[b]:
                continue
            nd = d + half[0 if m < 4 else 1] * (c[a] + c[b])
            if nd < out[b]:
                out[b] = nd
                n = _push(hd, hk, n, nd, b)
    return out.reshape(nx, ny)
