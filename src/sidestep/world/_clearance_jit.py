"""The compiled form of :func:`sidestep.world.clearance.clearance` (numba, the ``fast`` extra): the
signed distance from each point to the nearest obstacle, by the same formulas in the same
order as the numpy path, looped in machine code (the simulator asks it for every agent at
every step, a few points against a few primitives, where numpy's per-call overhead is most
of the time).

    d_j = ‖p − closest point of segment j‖,  closest: a + u (b − a), u = clip(((p − a)·e)/‖e‖², 0, 1)
    outside every polygon:  clearance = min_j (d_j − m_j)
    inside polygons P (crossing number, odd):  clearance = −min_{j ∈ edges of P} (d_j + m_j)
    then min with every circle:  ‖p − c‖ − r − m

with m the inflation margin of each primitive. A polygon whose bounding box lies more than
1e-9 m from the point (so the point is outside it) and whose edges, less their largest margin,
are at least 1e-9 m farther than the best so far cannot change the minimum and is skipped (the
same answer, bit for bit). Imported only by the compiled backend
(:mod:`sidestep.core.kernels`); cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _clearance(
    p: np.ndarray,
    segs: np.ndarray,
    seg_margin: np.ndarray,
    starts: np.ndarray,
    circles: np.ndarray,
    circle_margin: np.ndarray,
    boxes: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """``starts`` (G + 1,): the first edge of each polygon (its edges are contiguous), then M;
    ``boxes`` (G, 5): each polygon's bounding box and largest margin (none skipped if empty)."""
    ng = starts.shape[0] - 1
    use_boxes = boxes.shape[0] == ng
    for k in range(p.shape[0]):
        px, py = p[k, 0], p[k, 1]
        best = math.inf
        depth = math.inf
        inside = False
        for g in range(ng):
            if use_boxes:
                bx = max(boxes[g, 0] - px, 0.0, px - boxes[g, 2])
                by = max(boxes[g, 1] - py, 0.0, py - boxes[g, 3])
                dbox = math.sqrt(bx * bx + by * by)
                if dbox > 1e-9 and dbox - boxes[g, 4] >= best + 1e-9:
                    continue
            crossings = 0
            group_depth = math.inf
            for j in range(starts[g], starts[g + 1]):
                ax, ay, bx, by = segs[j, 0], segs[j, 1], segs[j, 2], segs[j, 3]
                ex, ey = bx - ax, by - ay
                ll = ex * ex + ey * ey
                u = 0.0
                if ll > 0:
                    u = min(max(((px - ax) * ex + (py - ay) * ey) / ll, 0.0), 1.0)
                qx, qy = ax + u * ex - px, ay + u * ey - py
                d = math.sqrt(qx * qx + qy * qy)
                best = min(best, d - seg_margin[j])
                group_depth = min(group_depth, d + seg_margin[j])
                if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
                    crossings += 1
            if crossings % 2 == 1:
                inside = True
                depth = min(depth, group_depth)
        if inside:
            best = -depth
        for c in range(circles.shape[0]):
            best = min(
                best,
                math.hypot(px - circles[c, 0], py - circles[c, 1])
                - circles[c, 2]
                - circle_margin[c],
            )
        out[k] = best


def clearance_compiled(
    p: np.ndarray,
    segs: np.ndarray,
    seg_margin: np.ndarray,
    starts: np.ndarray,
    circles: np.ndarray,
    circle_margin: np.ndarray,
    boxes: np.ndarray | None = None,
) -> np.ndarray:
    """Clearance (K,) of the points ``p`` (K, 2): polygon edges ``segs`` (M, 4) with margins
    (M,), grouped by polygon from ``starts`` (G,) (first edge of each), circles (C, 3) with
    margins (C,); ``boxes`` (G, 5): the polygons' bounding boxes and largest margins
    (:attr:`Geometry.seg_boxes`), which let far polygons be skipped (None: none is)."""
    out = np.empty(len(p))
    bounds = np.empty(len(starts) + 1, dtype=np.int64)
    bounds[:-1], bounds[-1] = starts, len(segs)
    _clearance(
        np.ascontiguousarray(p, dtype=float),
        np.ascontiguousarray(segs, dtype=float),
        np.ascontiguousarray(seg_margin, dtype=float),
        bounds,
        np.ascontiguousarray(circles, dtype=float),
        np.ascontiguousarray(circle_margin, dtype=float),
        np.zeros((0, 5)) if boxes is None else np.ascontiguousarray(boxes, dtype=float),
        out,
    )
    return out


@njit(cache=True)
def _disc_clearance(
    p: np.ndarray,
    radius: np.ndarray,
    own: np.ndarray,
    c: np.ndarray,
    c_radius: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for k in range(p.shape[0]):
        best = math.inf
        for j in range(c.shape[0]):
            if j != own[k]:
                best = min(
                    best, math.hypot(p[k, 0] - c[j, 0], p[k, 1] - c[j, 1]) - c_radius[j] - radius[k]
                )
        out[k] = best


def disc_clearance_compiled(
    p: np.ndarray, radius: np.ndarray, own: np.ndarray, c: np.ndarray, c_radius: np.ndarray
) -> np.ndarray:
    """Clearance (K,) between discs at ``p`` (K, 2) of ``radius`` (K,) and the discs ``c``
    (C, 2) of ``c_radius`` (C,), disc ``own[k]`` of ``c`` left out for disc k:
    min_j ‖p_k − c_j‖ − r_j − r_k."""
    out = np.empty(len(p))
    _disc_clearance(
        np.ascontiguousarray(p, dtype=float),
        np.ascontiguousarray(radius, dtype=float),
        np.ascontiguousarray(own, dtype=np.int64),
        np.ascontiguousarray(c, dtype=float),
        np.ascontiguousarray(c_radius, dtype=float),
        out,
    )
    return out


__all__ = ["clearance_compiled", "disc_clearance_compiled"]
