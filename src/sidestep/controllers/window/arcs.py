"""Arc geometry of the velocity-space methods: the robot moves on arcs of curvature κ = ω/v,
and the distance it can go along each before touching an obstacle is exact and vectorised over
all pairs and all scan points.

For a point p = (x, y) in the robot frame and a disc robot of radius r, the arc of curvature κ
meets p iff |κ a − y| ≤ r with a = (|p|² − r²)/2 (p lies in the annulus of width 2r about the
arc), i.e. iff κ ∈ [(y − r)/a, (y + r)/a], an interval found by bisection in the sorted κ; then,
with y' = y·sgn κ and k = |κ|,

    θ_p = atan2(k x, 1 − k y') mod 2π,   cos Δ = (1 − k y' + k² a) / √(k²|p|² − 2 k y' + 1),
    s(κ, p) = ((θ_p − Δ) mod 2π) / k           (s = x − √(r² − y²) on a straight line)
"""

from __future__ import annotations

import numpy as np

from ...core import kernels
from ...robot.dynamics import unicycle_step

TWO_PI = 2.0 * np.pi
STRAIGHT = 1e-4  # |κ| (1/m) below which an arc is treated as a straight line


def curvature(v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """κ = ω / v (1/m); +inf where v = 0 (turning on the spot sweeps no area)."""
    v, w = np.asarray(v, dtype=float), np.asarray(w, dtype=float)
    k = np.full(np.broadcast_shapes(v.shape, w.shape), np.inf)
    np.divide(w, v, out=k, where=v > 0)
    return k


def arc_distance(
    kappa: np.ndarray,
    points: np.ndarray,
    radius: float | np.ndarray,
    cap: float,
    backend: str | None = None,
) -> np.ndarray:
    """Arc length (m) from the robot (origin, heading +x) along each curvature ``kappa`` (P,)
    until a disc of ``radius`` first touches one of ``points`` (N, 2, robot frame), capped at
    ``cap``. A per-point ``radius`` (N,) makes the points circles (the curvature-velocity
    method's obstacles, grown by the robot's radius). Vectorised over all P × N pairs: the
    pairs passing the annulus test are found by bisection in the sorted curvatures
    (:func:`annulus_pairs`, O(N log P + hits)), the trigonometry runs only on them.
    A point already inside its disc counts at the robot's present distance from it: an arc
    that brings the robot closer meets it at once, an arc that takes the robot away is free.
    ``backend``: the pairs in one compiled loop (``"numba"``, :mod:`._arcs_jit`) or as arrays
    (``"numpy"``); None: as :mod:`sidestep.core.kernels` chooses. Both give the same distances.
    """
    kappa = np.asarray(kappa, dtype=float).ravel()
    out = np.full(kappa.shape, float(cap))
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(pts) or not len(kappa):
        return out
    r = np.broadcast_to(np.asarray(radius, dtype=float), (len(pts),))
    x, y = pts[:, 0], pts[:, 1]
    rho2 = x * x + y * y
    near = rho2 <= (cap + r) ** 2  # farther points cannot be met within the cap
    x, y, r, rho2 = x[near], y[near], r[near], rho2[near]
    if not len(x):
        return out
    inside = rho2 <= r * r
    if inside.any():
        # a point already within the disc (a grazing pass between two beams, a margin eaten
        # by rounding) shrinks to the robot's present distance: the arcs that move the robot
        # closer to it meet it at once, those that move away stay free — otherwise no arc
        # would be admissible and the robot could never back away from it
        if np.any(rho2[inside] <= 1e-12):  # at the robot's centre: every arc is blocked
            return np.where(np.isinf(kappa), out, 0.0)
        r = np.where(inside, np.sqrt(rho2) * (1.0 - 1e-6), r)
    a = 0.5 * (rho2 - r * r)
    jit = kernels.compiled("sidestep.controllers.window._arcs_jit", backend)
    if jit is not None:
        near_first = np.argsort(np.sqrt(rho2) - r, kind="stable")  # nearest first
        jit.arc_min(
            kappa,
            np.argsort(kappa, kind="stable"),
            x[near_first],
            y[near_first],
            a[near_first],
            r[near_first],
            rho2[near_first],
            out,
        )
        return out
    i, j = annulus_pairs(kappa, a, y, r)
    if not len(i):
        return out
    k, xj, yj, aj, rj = kappa[i], x[j], y[j], a[j], r[j]
    straight = np.abs(k) < STRAIGHT
    kk = np.abs(k)
    yy = np.where(k < 0, -yj, yj)
    denom = np.sqrt(np.maximum(kk * kk * rho2[j] - 2.0 * kk * yy + 1.0, 1e-300))
    delta = np.arccos(np.clip((1.0 - kk * yy + kk * kk * aj) / denom, -1.0, 1.0))
    theta = np.mod(np.arctan2(kk * xj, 1.0 - kk * yy), TWO_PI)
    with np.errstate(divide="ignore", invalid="ignore"):
        s_arc = np.mod(theta - delta, TWO_PI) / kk
    s_line = xj - np.sqrt(np.maximum(rj * rj - yj * yj, 0.0))
    s = np.where(straight, np.where(s_line >= 0, s_line, np.inf), s_arc)
    np.minimum.at(out, i, s)
    return out


def annulus_pairs(
    kappa: np.ndarray, a: np.ndarray, y: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """All pairs (i, j) with |κ_i a_j − y_j| ≤ r_j (a_j > 0), without the P × N test: the
    curvatures meeting point j form the interval κ ∈ [(y_j − r_j)/a_j, (y_j + r_j)/a_j], found by
    bisection in the sorted κ. The interval is widened by 10⁻⁹ (relative) against rounding and
    its candidates are then put to the exact test, so the pairs are exactly those of the test."""
    order = np.argsort(kappa, kind="stable")
    ks = kappa[order]
    lo_k, hi_k = (y - r) / a, (y + r) / a
    lo = np.searchsorted(ks, lo_k - 1e-9 * (1.0 + np.abs(lo_k)), "left")
    hi = np.searchsorted(ks, hi_k + 1e-9 * (1.0 + np.abs(hi_k)), "right")
    cnt = hi - lo
    total = int(cnt.sum())
    if not total:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    j = np.repeat(np.arange(len(a)), cnt)
    start = np.cumsum(cnt) - cnt
    i = order[np.arange(total) - np.repeat(start - lo, cnt)]
    with np.errstate(invalid="ignore"):
        exact = np.abs(kappa[i] * a[j] - y[j]) <= r[j]
    return i[exact], j[exact]


def ray_distance(
    phi: np.ndarray, points: np.ndarray, radius: float | np.ndarray, cap: float
) -> np.ndarray:
    """Distance (m) a disc of ``radius`` can move straight along robot-frame directions
    ``phi`` (M,) before touching one of ``points`` (N, 2), capped at ``cap``."""
    phi = np.asarray(phi, dtype=float).ravel()
    out = np.full(phi.shape, float(cap))
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(pts) or not len(phi):
        return out
    r = np.broadcast_to(np.asarray(radius, dtype=float), (len(pts),))
    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    along = c * pts[None, :, 0] + s * pts[None, :, 1]
    across = -s * pts[None, :, 0] + c * pts[None, :, 1]
    gap = r[None] ** 2 - across**2
    d = np.where((gap >= 0) & (along >= 0), along - np.sqrt(np.maximum(gap, 0.0)), np.inf)
    return np.minimum(out, np.maximum(d.min(axis=1), 0.0))


def arc_pose(pose: np.ndarray, v: np.ndarray, w: np.ndarray, t: np.ndarray | float) -> np.ndarray:
    """The pose (…, 3) after time ``t`` on each arc (v, ω) from ``pose`` (exact)."""
    return unicycle_step(pose, v, w, t)


def arc_points(pose: np.ndarray, v: float, w: float, t: float, n: int = 20) -> np.ndarray:
    """``n`` poses (n, 3) along one arc, from ``pose`` to time ``t``."""
    ts = np.linspace(0.0, t, n)
    return arc_pose(np.asarray(pose, dtype=float), np.full(n, v), np.full(n, w), ts)


__all__ = ["annulus_pairs", "arc_distance", "arc_points", "arc_pose", "curvature", "ray_distance"]
