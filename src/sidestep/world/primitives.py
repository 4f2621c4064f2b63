"""The flat arrays of primitives every vectorised query reads: :class:`Geometry`.

Obstacles are simple polygons and circles. A polygon inflated by a safety margin m (Mitjans 2014's
"safety contour") is the Minkowski sum of the polygon and a disc of radius m: the union of one
*capsule* per edge. Its boundary is made of edges offset by ±m along their normals and of discs
of radius m at the vertices, so ray casting against an inflated polygon is exact with segments
and circles only (:mod:`.raycast`); circles are inflated to r + m. Worlds with many primitives
get a k-d tree of them (:attr:`Geometry.circle_index`, :attr:`Geometry.segment_index`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .shapes import Polygon, Shape

# above this many primitives of a kind, a k-d tree selects those within sensor range
_INDEX_LIMIT = 1500


def _kdtree(points: np.ndarray) -> object:
    from scipy.spatial import cKDTree

    return cKDTree(points)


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
        return np.column_stack(
            [
                np.minimum.reduceat(lo, starts),
                np.maximum.reduceat(hi, starts),
                np.maximum.reduceat(m, starts),
            ]
        )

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
    ) -> Geometry:
        """Flatten ``shapes`` (inflated by ``margins``) into primitive arrays."""
        n = len(shapes)
        m_arr = np.broadcast_to(np.asarray(margins, dtype=float), (n,))
        agent_of = (
            np.full(n, -1, dtype=np.int64) if circle_agent is None else np.asarray(circle_agent)
        )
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
    def discs(
        centres: np.ndarray, radii: np.ndarray, agent_ids: np.ndarray | None = None
    ) -> Geometry:
        """Uninflated discs straight from arrays (no shape objects): the agents' bodies."""
        c = np.asarray(centres, dtype=float).reshape(-1, 2)
        n = len(c)
        circ = np.column_stack([c, np.broadcast_to(np.asarray(radii, dtype=float), (n,))])
        agent = (
            np.full(n, -1, dtype=np.int64)
            if agent_ids is None
            else np.asarray(agent_ids, dtype=np.int64)
        )
        owner = np.arange(n, dtype=np.int64)
        return Geometry(
            segments=np.zeros((0, 4)),
            seg_owner=np.zeros(0, np.int64),
            seg_margin=np.zeros(0),
            circles=circ,
            circle_owner=owner,
            circle_margin=np.zeros(n),
            ray_segments=np.zeros((0, 4)),
            ray_circles=circ.copy(),
            ray_circle_agent=agent,
            circle_agent=agent.copy(),
            n_owners=n,
            is_polygon_owner=np.zeros(n, dtype=bool),
        )

    @staticmethod
    def concat(parts: Sequence[Geometry]) -> Geometry:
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

__all__ = ["EMPTY", "Geometry"]
