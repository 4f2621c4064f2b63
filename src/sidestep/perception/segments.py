"""Scan segmentation: clusters of neighbouring hits, and circles covering them.

A scan's hits are cut into runs of neighbouring beams: a run breaks where two hits in beam order
are not on neighbouring beams or lie more than ``split_gap`` apart.
"""

from __future__ import annotations

import numpy as np


def _breaks(
    points: np.ndarray, beams: np.ndarray, split_gap: float
) -> tuple[np.ndarray, np.ndarray]:
    """The distances between consecutive hits (N − 1,) and where a new run starts (N − 1,)."""
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return step, (np.diff(beams) != 1) | (step > split_gap)


def scan_clusters(points: np.ndarray, beams: np.ndarray, split_gap: float) -> np.ndarray:
    """Cluster label (N,) of each hit ``points`` (N, 2) taken on beam indices ``beams`` (N,):
    a new cluster starts where beams are not neighbours or hits lie over ``split_gap`` apart."""
    if not len(points):
        return np.zeros(0, dtype=int)
    _, brk = _breaks(points, beams, split_gap)
    return np.concatenate([[0], np.cumsum(brk)]).astype(int)


def scan_circles(
    points: np.ndarray,
    beams: np.ndarray,
    split_gap: float,
    max_radius: float,
    reach: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Circles (centres (M, 2), radii (M,)) covering robot-frame scan hits ``points`` (N, 2)
    taken on beam indices ``beams`` (N,), in beam order (the curvature-velocity method's
    obstacles). The runs of :func:`scan_clusters` are cut into pieces of at most 2·ρ_max of
    path length, ρ_max = min(``max_radius``, (d − ``reach``)/2) with d the run's nearest hit,
    so that a circle grown by ``reach`` (the robot's radius and margin) stays clear of the
    robot."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(pts):
        return np.zeros((0, 2)), np.zeros(0)
    step, brk = _breaks(pts, beams, split_gap)
    run = np.concatenate([[0], np.cumsum(brk)])
    along = np.concatenate([[0.0], np.cumsum(np.where(brk, 0.0, step))])
    start = along[np.r_[True, brk]]  # where each run begins, in path length
    near = np.full(run.max() + 1, np.inf)
    np.minimum.at(near, run, np.hypot(pts[:, 0], pts[:, 1]))
    limit = np.clip(0.5 * (near - reach), 1e-3, max_radius)
    piece = np.floor((along - start[run]) / (2.0 * limit[run])).astype(int)
    _, group = np.unique(np.stack([run, piece], axis=1), axis=0, return_inverse=True)
    group = group.ravel()
    m = group.max() + 1
    count = np.bincount(group, minlength=m)
    centre: np.ndarray = np.stack(
        [np.bincount(group, pts[:, 0], m), np.bincount(group, pts[:, 1], m)], 1
    )
    centre /= count[:, None]
    radius = np.zeros(m)
    np.maximum.at(radius, group, np.linalg.norm(pts - centre[group], axis=1))
    return centre, radius


__all__ = ["scan_circles", "scan_clusters"]
