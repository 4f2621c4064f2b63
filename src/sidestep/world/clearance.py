"""Distances to the obstacles of a :class:`~.primitives.Geometry`: signed distances and closest
points (:func:`closest_points`), the clearance of points (:func:`clearance`, with its compiled
twin :mod:`._clearance_jit`) and of discs among discs (:func:`disc_clearance`), and exact
point-to-segment and segment-to-segment distances (the swept collision check's)."""

from __future__ import annotations

import numpy as np

from ..core import kernels
from .primitives import Geometry


def _point_segment_sqdist(px: np.ndarray, py: np.ndarray, seg: np.ndarray) -> np.ndarray:
    ax, ay, bx, by = seg[..., 0], seg[..., 1], seg[..., 2], seg[..., 3]
    ex, ey = bx - ax, by - ay
    ll = ex * ex + ey * ey
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.clip(((px - ax) * ex + (py - ay) * ey) / ll, 0.0, 1.0)
    u = np.where(ll > 0, u, 0.0)
    qx, qy = ax + u * ex - px, ay + u * ey - py
    return qx * qx + qy * qy


def _inside_polygons(px: np.ndarray, py: np.ndarray, geom: Geometry) -> np.ndarray:
    """(K, n_owners) crossing-number test of points against every polygon owner."""
    K = len(px)
    res = np.zeros((K, geom.n_owners), dtype=bool)
    if not len(geom.segments):
        return res
    s = geom.segments
    ay, by = s[None, :, 1], s[None, :, 3]
    ax, bx = s[None, :, 0], s[None, :, 2]
    pyc = py[:, None]
    straddle = (ay > pyc) != (by > pyc)
    with np.errstate(divide="ignore", invalid="ignore"):
        xcross = ax + (pyc - ay) * (bx - ax) / (by - ay)
    crossing = straddle & (px[:, None] < xcross)
    starts, owners = geom.seg_groups
    res[:, owners] = (np.add.reduceat(crossing, starts, axis=1, dtype=np.int64) % 2) == 1
    return res


def closest_points(points: np.ndarray, geom: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance and closest boundary point from each point to each inflated obstacle.

    Returns ``dist`` (K, n_owners) — negative inside, the inflation margin subtracted — and
    ``closest`` (K, n_owners, 2), the nearest point of each inflated obstacle.
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    K, O = len(p), geom.n_owners
    dist = np.full((K, O), np.inf)
    closest = np.full((K, O, 2), np.nan)
    if O == 0:
        return dist, closest
    px, py = p[:, 0:1], p[:, 1:2]
    if len(geom.segments):
        s = geom.segments
        ex, ey = s[:, 2] - s[:, 0], s[:, 3] - s[:, 1]
        ll = ex * ex + ey * ey
        u = np.clip(((px - s[:, 0]) * ex + (py - s[:, 1]) * ey) / np.where(ll > 0, ll, 1.0), 0, 1)
        qx, qy = s[:, 0] + u * ex, s[:, 1] + u * ey
        d = np.hypot(qx - px, qy - py)
        # the nearest edge of each polygon: sort by (owner, distance) and take each group's first
        order = np.lexsort((d, np.broadcast_to(geom.seg_owner, d.shape)), axis=1)
        owner_sorted = geom.seg_owner[order]
        first = np.ones_like(owner_sorted, dtype=bool)
        first[:, 1:] = owner_sorted[:, 1:] != owner_sorted[:, :-1]
        kk, jj = np.nonzero(first)
        src = order[kk, jj]
        own = owner_sorted[kk, jj]
        dist[kk, own] = d[kk, src]
        closest[kk, own, 0] = qx[kk, src]
        closest[kk, own, 1] = qy[kk, src]
        inside = _inside_polygons(p[:, 0], p[:, 1], geom)
        poly = geom.is_polygon_owner
        sign = np.where(inside[:, poly], -1.0, 1.0)
        dist[:, poly] *= sign
        margin = np.zeros(O)
        margin[geom.seg_owner] = geom.seg_margin
        # move the closest point outward onto the inflated boundary
        if np.any(margin > 0):
            dx = closest[:, :, 0] - p[:, 0:1]
            dy = closest[:, :, 1] - p[:, 1:2]
            n = np.hypot(dx, dy)
            sgn = np.sign(dist)
            with np.errstate(invalid="ignore", divide="ignore"):
                f = np.where(n > 0, margin / n, 0.0) * np.where(sgn == 0, 1, sgn)
            m = poly[None, :] & (margin[None, :] > 0)
            closest[:, :, 0] = np.where(m, closest[:, :, 0] - dx * f, closest[:, :, 0])
            closest[:, :, 1] = np.where(m, closest[:, :, 1] - dy * f, closest[:, :, 1])
            dist[:, poly] -= margin[poly]
    if len(geom.circles):
        c = geom.circles
        r = c[:, 2] + geom.circle_margin
        vx, vy = px - c[:, 0], py - c[:, 1]
        n = np.hypot(vx, vy)
        safe = np.where(n > 0, n, 1.0)
        ux, uy = np.where(n > 0, vx / safe, 1.0), np.where(n > 0, vy / safe, 0.0)
        dist[:, geom.circle_owner] = n - r
        closest[:, geom.circle_owner, 0] = c[:, 0] + ux * r
        closest[:, geom.circle_owner, 1] = c[:, 1] + uy * r
    return dist, closest


def clearance(points: np.ndarray, geom: Geometry, backend: str | None = None) -> np.ndarray:
    """Signed distance from each point to the nearest obstacle (inf in an empty world).

    ``backend``: the compiled kernel (``"numba"``, :mod:`sidestep.world._clearance_jit`) or
    ``"numpy"``; None: as :mod:`sidestep.core.kernels` chooses (numba where it imports)."""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    if geom.n_owners == 0:
        return np.full(len(p), np.inf)
    jit = kernels.compiled("sidestep.world._clearance_jit", backend)
    if jit is not None:
        return jit.clearance_compiled(
            p,
            geom.segments,
            geom.seg_margin,
            geom.seg_groups[0],
            geom.circles,
            geom.circle_margin,
            geom.seg_boxes,
        )
    best = np.full(len(p), np.inf)
    px, py = p[:, 0:1], p[:, 1:2]
    if len(geom.segments):
        d = np.sqrt(_point_segment_sqdist(px, py, geom.segments[None]))
        best = (d - geom.seg_margin).min(axis=1)
        inside = _inside_polygons(p[:, 0], p[:, 1], geom)
        row_in = inside.any(axis=1)
        if row_in.any():
            # inside a polygon: minus the depth below the boundary of the polygon it is in
            depth = np.where(inside[:, geom.seg_owner], d + geom.seg_margin, np.inf).min(axis=1)
            best = np.where(row_in, -depth, best)
    if len(geom.circles):
        c = geom.circles
        d = np.hypot(px - c[:, 0], py - c[:, 1]) - c[:, 2] - geom.circle_margin
        best = np.minimum(best, d.min(axis=1))
    return best


def disc_clearance(
    points: np.ndarray,
    radii: np.ndarray,
    own: np.ndarray,
    centres: np.ndarray,
    centre_radii: np.ndarray,
    backend: str | None = None,
) -> np.ndarray:
    """The clearance between discs: for each disc k at ``points[k]`` of radius ``radii[k]``,
    min over the discs j ≠ ``own[k]`` of ``centres`` (radii ``centre_radii``) of
    ‖p_k − c_j‖ − r_j − r_k (inf where there is none); own[k] = −1 leaves none out.
    ``backend``: as :func:`clearance`'s."""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    c = np.atleast_2d(np.asarray(centres, dtype=float))
    own = np.asarray(own, dtype=np.int64)
    jit = kernels.compiled("sidestep.world._clearance_jit", backend)
    if jit is not None:
        return jit.disc_clearance_compiled(p, radii, own, c, centre_radii)
    if not len(c):
        return np.full(len(p), np.inf)
    d = np.hypot(p[:, None, 0] - c[None, :, 0], p[:, None, 1] - c[None, :, 1])
    d = d - np.asarray(centre_radii, dtype=float)[None, :] - np.asarray(radii, dtype=float)[:, None]
    k = np.flatnonzero(own >= 0)
    d[k, own[k]] = np.inf
    return d.min(axis=1)


# ------------------------------------------------------------------------- segment distances
def point_segment_distance(p: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distance from points ``p`` (..., 2) to segments ``seg`` (..., 4) = (ax, ay, bx, by),
    broadcast elementwise; a segment with a = b is the point a."""
    p = np.asarray(p, dtype=float)
    return np.sqrt(_point_segment_sqdist(p[..., 0], p[..., 1], np.asarray(seg, dtype=float)))


def segment_segment_distance(p: np.ndarray, q: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Exact distance between the segments [p, q] (``p``, ``q``: (..., 2)) and ``seg`` (..., 4),
    broadcast elementwise; degenerate segments (a point) are allowed on either side.

    Two segments that cross properly are at distance 0 (strict orientation test). Otherwise the
    closest pair of points has an endpoint of one of them, so the distance is the least of the
    four endpoint-to-segment distances (which also covers touching and collinear overlaps).
    """
    p, q, seg = np.asarray(p, dtype=float), np.asarray(q, dtype=float), np.asarray(seg, dtype=float)
    a, b = seg[..., :2], seg[..., 2:]
    pq = np.concatenate(np.broadcast_arrays(p, q), axis=-1)
    d = np.minimum(
        np.minimum(point_segment_distance(p, seg), point_segment_distance(q, seg)),
        np.minimum(point_segment_distance(a, pq), point_segment_distance(b, pq)),
    )

    def cross(o: np.ndarray, u: np.ndarray, w: np.ndarray) -> np.ndarray:
        return (u[..., 0] - o[..., 0]) * (w[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (
            w[..., 0] - o[..., 0]
        )

    crosses = (cross(p, q, a) * cross(p, q, b) < 0) & (cross(a, b, p) * cross(a, b, q) < 0)
    return np.where(crosses, 0.0, d)


__all__ = [
    "clearance",
    "closest_points",
    "disc_clearance",
    "point_segment_distance",
    "segment_segment_distance",
]
