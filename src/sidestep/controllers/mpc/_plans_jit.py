"""The compiled form of the MPC's per-call geometry outside the solver (numba, the ``fast``
extra): the braking test :func:`.plans.enters_within` and the obstacle memory's update
:meth:`.obstacles.PointMemory.update`, by the same formulas in the same order as the numpy
path, looped in machine code (a few dozen points against a few dozen discs at every control
step, where numpy's per-call overhead is most of the time).

Braking test: the path of the inputs u_0 … u_{k−1} (k = ⌈d_b / (v h)⌉ + 1) sampled n = ⌈h v / 2 cm⌉
times per step by exact arcs (x += d (cos θ s₁ − sin θ s₂), y += d (sin θ s₁ + cos θ s₂),
s₁ = sin Δθ / Δθ, s₂ = (1 − cos Δθ) / Δθ, their series below |Δθ| = 10⁻⁶), its points up to the first
at path length d_b; it enters when min_{i,j} ‖p_i − q_j‖ − r_j < radius.

Memory (:func:`remember`): the points of the last ``memory`` s and this reading, sorted by 5 cm cell (a stable
sort, so by time within a cell), the last of each cell kept, in time order.

Sectors (:func:`sector_pick`): the closest disc of each sector, then the closest of the rest,
by stable sorts, as the numpy path.

Imported only by the compiled backend (:mod:`sidestep.core.kernels`); cached on disk
(``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def enters_within(
    pose: np.ndarray,
    us: np.ndarray,
    h: float,
    holonomic: bool,
    q: np.ndarray,
    r: np.ndarray,
    radius: float,
    distance: float,
) -> bool:  # pragma: no cover - compiled
    """:func:`.plans.enters_within` (the non-finite discs left out)."""
    J = q.shape[0]
    if holonomic:
        v = math.hypot(us[0, 0], us[0, 1])
    else:
        v = abs(us[0, 0])
    n_ok = 0
    for j in range(J):
        if math.isfinite(q[j, 0]) and math.isfinite(q[j, 1]) and math.isfinite(r[j]):
            n_ok += 1
    if n_ok == 0 or v < 1e-9:
        return False
    n = max(int(math.ceil(h * v / 0.02)), 1)
    k = min(int(math.ceil(distance / (v * h))) + 1, us.shape[0])
    hs = h / n
    m = k * n
    px = np.empty(m + 1)
    py = np.empty(m + 1)
    px[0], py[0] = pose[0], pose[1]
    sth, th = 0.0, pose[2]
    sx, sy = 0.0, 0.0  # the running sums of the displacements and turns, as numpy's cumsum
    length = 0.0
    upto = m + 1
    for i in range(m):
        u0, u1 = us[i // n, 0], us[i // n, 1]
        if holonomic:
            sx += hs * u0
            sy += hs * u1
        else:
            dth = u1 * hs
            if abs(dth) < 1e-6:
                s1, s2 = 1 - dth**2 / 6, dth / 2
            else:
                s1, s2 = math.sin(dth) / dth, (1 - math.cos(dth)) / dth
            d = u0 * hs
            c, sn = math.cos(th), math.sin(th)
            sx += d * (c * s1 - sn * s2)
            sy += d * (sn * s1 + c * s2)
            sth += dth
            th = sth + pose[2]
        px[i + 1], py[i + 1] = sx + pose[0], sy + pose[1]
        length += math.hypot(px[i + 1] - px[i], py[i + 1] - py[i])
        if length >= distance and upto == m + 1:
            upto = i + 2  # the points up to the first at path length ≥ distance
    for j in range(J):
        if not (math.isfinite(q[j, 0]) and math.isfinite(q[j, 1]) and math.isfinite(r[j])):
            continue
        for i in range(upto):
            if math.hypot(px[i] - q[j, 0], py[i] - q[j, 1]) - r[j] < radius:
                return True
    return False


@njit(cache=True)
def latest_per_cell(P: np.ndarray, resolution: float) -> np.ndarray:  # pragma: no cover - compiled
    """Indices of the last point of each ``resolution`` cell of the points P (K, 2), in order."""
    K = P.shape[0]
    cx = np.empty(K, dtype=np.int64)
    cy = np.empty(K, dtype=np.int64)
    for i in range(K):
        cx[i] = np.int64(math.floor(P[i, 0] / resolution))
        cy[i] = np.int64(math.floor(P[i, 1] / resolution))
    order = np.argsort(cy, kind="mergesort")  # stable: by cy, then by index
    order = order[np.argsort(cx[order], kind="mergesort")]  # by cx, then cy, then index
    keep = np.zeros(K, dtype=np.bool_)
    for t in range(K):
        i = order[t]
        if t == K - 1:
            keep[i] = True
        else:
            nxt = order[t + 1]
            if cx[nxt] != cx[i] or cy[nxt] != cy[i]:
                keep[i] = True
    return np.flatnonzero(keep)


@njit(cache=True)
def remember(
    points: np.ndarray,
    radii: np.ndarray,
    times: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    t: float,
    memory: float,
    resolution: float,
) -> tuple:  # pragma: no cover - compiled
    """:meth:`.obstacles.PointMemory.update` on finite points: the remembered points seen at
    ``times`` ≥ t − memory and this reading's (seen at t), the last of each cell kept."""
    K0 = 0
    for i in range(points.shape[0]):
        if times[i] >= t - memory:
            K0 += 1
    K = K0 + q.shape[0]
    P = np.empty((K, 2))
    R = np.empty(K)
    T = np.empty(K)
    k = 0
    for i in range(points.shape[0]):
        if times[i] >= t - memory:
            P[k, 0], P[k, 1], R[k], T[k] = points[i, 0], points[i, 1], radii[i], times[i]
            k += 1
    for i in range(q.shape[0]):
        P[k, 0], P[k, 1], R[k], T[k] = q[i, 0], q[i, 1], r[i], t
        k += 1
    idx = latest_per_cell(P, resolution)
    return P[idx], R[idx], T[idx]


@njit(cache=True)
def sector_pick(
    rho: np.ndarray, sector: np.ndarray, M: int
) -> np.ndarray:  # pragma: no cover - compiled
    """The selection of :func:`.obstacles.sectors` from the clearances and sector indices: the
    closest disc of each sector, then the closest of the rest, at most M, closest first (ties
    by index: stable sorts throughout)."""
    K = rho.shape[0]
    by_rho = np.argsort(rho, kind="mergesort")
    order = by_rho[np.argsort(sector[by_rho], kind="mergesort")]  # by sector, clearance, index
    taken = np.zeros(K, dtype=np.bool_)
    chosen = np.empty(K, dtype=np.int64)
    n = 0
    for t in range(K):
        if t == 0 or sector[order[t]] != sector[order[t - 1]]:
            taken[order[t]] = True
            chosen[n] = order[t]
            n += 1
    for t in range(K):
        if not taken[by_rho[t]]:
            chosen[n] = by_rho[t]
            n += 1
    pick = chosen[: min(M, K)]
    return pick[np.argsort(rho[pick], kind="mergesort")]


@njit(cache=True)
def sectors(
    pose: np.ndarray, q: np.ndarray, r: np.ndarray, radius: float, M: int
) -> np.ndarray:  # pragma: no cover - compiled
    """:func:`.obstacles.sectors` of finite discs, more than M: the clearance ρ_i = ‖q_i − x‖ − r_i
    − radius and the sector ⌊(atan2(d_y, d_x) + π) / 2π · M⌋ mod M of each disc, then
    :func:`sector_pick`."""
    K = q.shape[0]
    rho = np.empty(K)
    sector = np.empty(K, dtype=np.int64)
    for i in range(K):
        dx, dy = q[i, 0] - pose[0], q[i, 1] - pose[1]
        rho[i] = np.hypot(dx, dy) - r[i] - radius
        sector[i] = np.int64(np.floor((np.arctan2(dy, dx) + np.pi) / (2 * np.pi) * M)) % M
    return sector_pick(rho, sector, M)
