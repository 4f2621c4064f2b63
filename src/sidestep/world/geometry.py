"""Planar geometry: shapes, exact vectorised ray casting and closest points.

Obstacles are simple polygons (convex or not) and circles. A polygon inflated by a safety margin
m (the seed's "safety contour") is the Minkowski sum of the polygon and a disc of radius m: the
union of one *capsule* per edge. Its boundary is made of edges offset by ±m along their normals and
of discs of radius m at the vertices, so ray casting against an inflated polygon is exact with
segments and circles only; circles are inflated to r + m. Nothing is sampled along a ray.

Ray casting (:func:`cast_scan`) follows the angular-interval idea used by fast lidar simulators:
each primitive subtends an interval of bearings seen from the sensor; only the beams inside it are
intersected exactly. The work is vectorised over sensors x primitives, then over the candidate
(sensor, primitive, beam) triples, with no Python loop over beams or segments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Sequence

import numpy as np

from ..core import kernels

TWO_PI = 2.0 * np.pi
_EPS = 1e-12
# above this many primitives of a kind, a k-d tree selects those within sensor range
_INDEX_LIMIT = 1500


def _kdtree(points: np.ndarray) -> object:
    from scipy.spatial import cKDTree

    return cKDTree(points)


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to (-pi, pi]."""
    if isinstance(a, (float, int)) or (isinstance(a, np.generic) and a.ndim == 0):
        return math.pi - ((math.pi - float(a)) % TWO_PI)
    w = np.pi - np.mod(np.pi - np.asarray(a, dtype=float), TWO_PI)
    return float(w) if np.ndim(w) == 0 else w


# --------------------------------------------------------------------------------------- shapes
@dataclass(frozen=True)
class Circle:
    """A disc of centre ``center`` (m) and radius ``radius`` (m)."""

    center: tuple[float, float]
    radius: float

    def translated(self, dxy: np.ndarray) -> "Circle":
        return Circle((self.center[0] + float(dxy[0]), self.center[1] + float(dxy[1])), self.radius)


@dataclass(frozen=True, eq=False)
class Polygon:
    """A simple polygon; ``vertices`` is an (n, 2) array, stored counter-clockwise."""

    vertices: np.ndarray

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float).reshape(-1, 2)
        if len(v) > 1 and np.allclose(v[0], v[-1]):
            v = v[:-1]
        if signed_area(v) < 0:
            v = v[::-1]
        v = np.ascontiguousarray(v)
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)

    def translated(self, dxy: np.ndarray) -> "Polygon":
        return Polygon(self.vertices + np.asarray(dxy, dtype=float))

    @property
    def edges(self) -> np.ndarray:
        """(n, 4) array of edges (ax, ay, bx, by)."""
        return np.hstack([self.vertices, np.roll(self.vertices, -1, axis=0)])


Shape = Circle | Polygon


def rectangle(center: Sequence[float], size: Sequence[float], angle: float = 0.0) -> Polygon:
    """A rectangle of ``size`` (width along x, height along y) rotated by ``angle`` rad."""
    w, h = float(size[0]) / 2.0, float(size[1]) / 2.0
    corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
    c, s = np.cos(angle), np.sin(angle)
    return Polygon(corners @ np.array([[c, s], [-s, c]]) + np.asarray(center, dtype=float))


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace area: positive for counter-clockwise vertices."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_problem(vertices: np.ndarray) -> str | None:
    """Why ``vertices`` is not a simple polygon, or None when it is (checked with shapely)."""
    import shapely

    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        return "a polygon needs at least 3 vertices given as [x, y] pairs"
    if not np.all(np.isfinite(v)):
        return "polygon vertices must be finite numbers"
    if not shapely.LinearRing(v).is_simple:
        return "polygon is self-intersecting"
    if abs(signed_area(v)) < 1e-12:
        return "polygon has zero area"
    return None


# ------------------------------------------------------------------------------------ geometry
@dataclass(frozen=True, eq=False)
class Geometry:
    """Flat arrays of primitives for vectorised queries.

    ``segments`` (M, 4) are polygon edges, ``circles`` (C, 3) are (cx, cy, r); each primitive has an
    ``owner`` (the obstacle index) and a ``margin`` (its inflation). ``ray_segments`` and
    ``ray_circles`` are the boundary primitives of the *inflated* shapes, used for ray casting.
    ``circle_agent`` marks circles that stand for agents (-1 otherwise) so that a sensor does not
    see its own body.
    """

    segments: np.ndarray
    seg_owner: np.ndarray
    seg_margin: np.ndarray
    circles: np.ndarray
    circle_owner: np.ndarray
    circle_margin: np.ndarray
    ray_segments: np.ndarray
    ray_circles: np.ndarray
    ray_circle_agent: np.ndarray
    circle_agent: np.ndarray
    n_owners: int
    is_polygon_owner: np.ndarray = field(repr=False)

    @cached_property
    def seg_groups(self) -> tuple[np.ndarray, np.ndarray]:
        """(first segment index, owner) of each polygon; a polygon's edges are contiguous."""
        o = self.seg_owner
        if not len(o):
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        starts = np.flatnonzero(np.r_[True, o[1:] != o[:-1]])
        return starts, o[starts]

    @cached_property
    def seg_boxes(self) -> np.ndarray:
        """(G, 5): each polygon's bounding box of its edges (x_min, y_min, x_max, y_max) and the
        largest margin of its edges, in the order of :attr:`seg_groups`."""
        starts = self.seg_groups[0]
        if not len(starts):
            return np.zeros((0, 5))
        s, m = self.segments, self.seg_margin
        lo = np.minimum(s[:, :2], s[:, 2:])
        hi = np.maximum(s[:, :2], s[:, 2:])
        return np.column_stack([np.minimum.reduceat(lo, starts), np.maximum.reduceat(hi, starts),
                                np.maximum.reduceat(m, starts)])

    @cached_property
    def segment_spans(self) -> tuple[np.ndarray, np.ndarray]:
        """Midpoints and half-lengths of the ray segments (their bounding discs)."""
        s = self.ray_segments
        return 0.5 * (s[:, :2] + s[:, 2:]), 0.5 * np.hypot(s[:, 2] - s[:, 0], s[:, 3] - s[:, 1])

    @cached_property
    def circle_index(self) -> object:
        """A k-d tree of the ray circles' centres, in worlds large enough to need one."""
        return _kdtree(self.ray_circles[:, :2]) if len(self.ray_circles) > _INDEX_LIMIT else None

    @cached_property
    def segment_index(self) -> object:
        return _kdtree(self.segment_spans[0]) if len(self.ray_segments) > _INDEX_LIMIT else None

    @staticmethod
    def build(
        shapes: Sequence[Shape],
        margins: Sequence[float] | float = 0.0,
        circle_agent: Sequence[int] | None = None,
    ) -> "Geometry":
        """Flatten ``shapes`` (inflated by ``margins``) into primitive arrays."""
        n = len(shapes)
        m_arr = np.broadcast_to(np.asarray(margins, dtype=float), (n,))
        agent_of = np.full(n, -1, dtype=np.int64) if circle_agent is None else np.asarray(circle_agent)
        segs, seg_owner, seg_margin = [], [], []
        circs, circ_owner, circ_margin, circ_agent = [], [], [], []
        ray_segs, ray_circs = [], []
        ray_circ_agent: list[np.ndarray | list[int]] = []
        is_poly = np.zeros(n, dtype=bool)
        for i, (shape, m) in enumerate(zip(shapes, m_arr)):
            if isinstance(shape, Polygon):
                is_poly[i] = True
                e = shape.edges
                segs.append(e)
                seg_owner.append(np.full(len(e), i))
                seg_margin.append(np.full(len(e), m))
                if m > 0:
                    d = e[:, 2:] - e[:, :2]
                    nrm = np.stack([d[:, 1], -d[:, 0]], axis=1)
                    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
                    off = np.hstack([nrm, nrm]) * m
                    ray_segs += [e + off, e - off]
                    ray_circs.append(np.hstack([shape.vertices, np.full((len(e), 1), m)]))
                    ray_circ_agent.append(np.full(len(e), -1))
                else:
                    ray_segs.append(e)
            else:
                c = np.array([[shape.center[0], shape.center[1], shape.radius]], dtype=float)
                circs.append(c)
                circ_owner.append([i])
                circ_margin.append([m])
                circ_agent.append([agent_of[i]])
                ray_circs.append(c + np.array([0.0, 0.0, m]))
                ray_circ_agent.append([agent_of[i]])

        def cat(parts: list, width: int | None, dtype: type = float) -> np.ndarray:
            if not parts:
                return np.zeros((0, width) if width else (0,), dtype=dtype)
            return np.concatenate([np.asarray(p, dtype=dtype) for p in parts], axis=0)

        return Geometry(
            segments=cat(segs, 4),
            seg_owner=cat(seg_owner, None, np.int64),
            seg_margin=cat(seg_margin, None),
            circles=cat(circs, 3),
            circle_owner=cat(circ_owner, None, np.int64),
            circle_margin=cat(circ_margin, None),
            ray_segments=cat(ray_segs, 4),
            ray_circles=cat(ray_circs, 3),
            ray_circle_agent=cat(ray_circ_agent, None, np.int64),
            circle_agent=cat(circ_agent, None, np.int64),
            n_owners=n,
            is_polygon_owner=is_poly,
        )

    @staticmethod
    def discs(centres: np.ndarray, radii: np.ndarray, agent_ids: np.ndarray | None = None) -> "Geometry":
        """Uninflated discs straight from arrays (no shape objects): the agents' bodies."""
        c = np.asarray(centres, dtype=float).reshape(-1, 2)
        n = len(c)
        circ = np.column_stack([c, np.broadcast_to(np.asarray(radii, dtype=float), (n,))])
        agent = np.full(n, -1, dtype=np.int64) if agent_ids is None else np.asarray(agent_ids, dtype=np.int64)
        owner = np.arange(n, dtype=np.int64)
        return Geometry(
            segments=np.zeros((0, 4)), seg_owner=np.zeros(0, np.int64), seg_margin=np.zeros(0),
            circles=circ, circle_owner=owner, circle_margin=np.zeros(n),
            ray_segments=np.zeros((0, 4)), ray_circles=circ.copy(), ray_circle_agent=agent,
            circle_agent=agent.copy(), n_owners=n, is_polygon_owner=np.zeros(n, dtype=bool),
        )

    @staticmethod
    def concat(parts: Sequence["Geometry"]) -> "Geometry":
        """Join geometries; owners of later parts are renumbered after earlier ones."""
        parts = [p for p in parts if p is not None]
        if len(parts) == 1:
            return parts[0]
        offs = np.cumsum([0] + [p.n_owners for p in parts[:-1]])
        return Geometry(
            segments=np.concatenate([p.segments for p in parts]),
            seg_owner=np.concatenate([p.seg_owner + o for p, o in zip(parts, offs)]),
            seg_margin=np.concatenate([p.seg_margin for p in parts]),
            circles=np.concatenate([p.circles for p in parts]),
            circle_owner=np.concatenate([p.circle_owner + o for p, o in zip(parts, offs)]),
            circle_margin=np.concatenate([p.circle_margin for p in parts]),
            ray_segments=np.concatenate([p.ray_segments for p in parts]),
            ray_circles=np.concatenate([p.ray_circles for p in parts]),
            ray_circle_agent=np.concatenate([p.ray_circle_agent for p in parts]),
            circle_agent=np.concatenate([p.circle_agent for p in parts]),
            n_owners=int(sum(p.n_owners for p in parts)),
            is_polygon_owner=np.concatenate([p.is_polygon_owner for p in parts]),
        )


EMPTY = Geometry.build([])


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
        return jit.clearance_compiled(p, geom.segments, geom.seg_margin, geom.seg_groups[0],
                                      geom.circles, geom.circle_margin, geom.seg_boxes)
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


def disc_clearance(points: np.ndarray, radii: np.ndarray, own: np.ndarray, centres: np.ndarray,
                   centre_radii: np.ndarray, backend: str | None = None) -> np.ndarray:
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
        return ((u[..., 0] - o[..., 0]) * (w[..., 1] - o[..., 1])
                - (u[..., 1] - o[..., 1]) * (w[..., 0] - o[..., 0]))

    crosses = (cross(p, q, a) * cross(p, q, b) < 0) & (cross(a, b, p) * cross(a, b, q) < 0)
    return np.where(crosses, 0.0, d)

