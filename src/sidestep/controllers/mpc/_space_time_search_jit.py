"""The compiled form of the space-time search's margin to the predicted discs
(:mod:`.space_time_search`; numba, the ``fast`` extra): the same arithmetic as the numpy path,
one pass over points and discs instead of a (points × discs) temporary.

- :func:`disc_margins`: δ_m(p, t_s) = min_j (|p − c_j(t_s)| − R_j(t_s)) for points p
  (N, A, S) at the bins' times t_s, given the predicted centres c_j(t_s) (S, M, 2) and reaches
  R_j(t_s) (S, M) (eqs. (1)–(2) of :mod:`.space_time_search`, worked out once per time step
  of the search by :meth:`~.space_time_search.Discs.at` and :func:`~.space_time_search.reach`).

Imported only by the compiled backend (:mod:`sidestep.core.kernels`); cached on disk.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def disc_margins(
    mx: np.ndarray,
    my: np.ndarray,
    centre: np.ndarray,
    reach: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out`` (N, A, S) ← δ_m at the points ``mx``, ``my`` (N, A, S) against the discs
    predicted at each bin's time: ``centre`` (S, M, 2), ``reach`` (S, M)."""
    N, A, S = mx.shape
    M = reach.shape[1]
    for s in range(S):
        for n in range(N):
            for a in range(A):
                x, y = mx[n, a, s], my[n, a, s]
                best = np.inf
                for j in range(M):
                    dx = x - centre[s, j, 0]
                    dy = y - centre[s, j, 1]
                    d = np.sqrt(dx * dx + dy * dy) - reach[s, j]
                    if d < best:
                        best = d
                out[n, a, s] = best


@njit(cache=True)
def expand(
    px: np.ndarray,
    py: np.ndarray,
    k: np.ndarray,
    mid: np.ndarray,
    end: np.ndarray,
    slack: np.ndarray,
    h: float,
    centre: np.ndarray,
    reach: np.ndarray,
    dist: np.ndarray,
    ox: float,
    oy: float,
    res: float,
    keep: float,
    gx: float,
    gy: float,
    tol: float,
    wm: float,
    bm: float,
    ws: float,
    bs: float,
    ok: np.ndarray,
    pen: np.ndarray,
    arrive: np.ndarray,
    lasting: np.ndarray,
    qx: np.ndarray,
    qy: np.ndarray,
) -> None:
    """The outputs ``ok``, ``pen``, ``arrive``, ``lasting``, ``qx``, ``qy`` (N, A) of
    :func:`sidestep.controllers.mpc.space_time_search.expand` for the nodes (``px``, ``py``,
    ``k`` (N,)) and the primitives' displacements ``mid``, ``end`` (n_θ, A, S, 2), against the
    discs predicted at the bins' times (``centre`` (S, M, 2), ``reach`` (S, M)); ``keep`` is
    r + c_s, ``dist`` (nx, ny) the static distance grid from (``ox``, ``oy``) in ``res`` cells
    (a point off it is not free: δ_s = −1 m)."""
    N = len(px)
    A, S = mid.shape[1], mid.shape[2]
    M = reach.shape[1]
    nx, ny = dist.shape
    for n in range(N):
        kn = k[n]
        for a in range(A):
            free_all = True
            counting = True
            prefix = 0
            p = 0.0
            arr = False
            least = np.inf
            for s in range(S):
                x = px[n] + mid[kn, a, s, 0]
                y = py[n] + mid[kn, a, s, 1]
                best = np.inf
                for j in range(M):
                    dx = x - centre[s, j, 0]
                    dy = y - centre[s, j, 1]
                    dd = np.sqrt(dx * dx + dy * dy) - reach[s, j]
                    if dd < best:
                        best = dd
                dm = best - slack[a]
                i = int(np.floor((x - ox) / res))
                jj = int(np.floor((y - oy) / res))
                if 0 <= i < nx and 0 <= jj < ny:
                    ds = dist[i, jj] - keep - slack[a]
                else:  # off the grid: nothing is known there, nothing is free
                    ds = -1.0
                free = dm > 0 and ds > 0
                if dm < least:
                    least = dm
                zm = 1.0 - dm / bm
                if zm > 0:
                    p += wm * zm * zm
                zs = 1.0 - ds / bs
                if zs > 0:
                    p += ws * zs * zs
                if not free:
                    free_all = False
                    counting = False
                if counting:
                    prefix += 1
                    ex = px[n] + end[kn, a, s, 0] - gx
                    ey = py[n] + end[kn, a, s, 1] - gy
                    if np.sqrt(ex * ex + ey * ey) <= tol:
                        arr = True
            ok[n, a] = free_all
            pen[n, a] = h * p
            arrive[n, a] = arr
            lasting[n, a] = prefix + 1e-3 * min(max(least, -1.0), 1.0)
            qx[n, a] = px[n] + end[kn, a, S - 1, 0]
            qy[n, a] = py[n] + end[kn, a, S - 1, 1]
