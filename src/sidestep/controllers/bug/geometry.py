"""The geometry of the Bug family's scan follower (:mod:`.follow`): the scan's returns as world
points, how far a disc's swept band runs free along a ray, the closest return on the followed
side, the first free heading turning away from the boundary, and the robot's offset from the
m-line. Plain functions of the pose and the returns, with no state.
"""

from __future__ import annotations

import numpy as np

from ...world.geometry import wrap_angle
from ..base import Observation


def scan_points(obs: Observation) -> np.ndarray:
    """World-frame points (K, 2) of the scan's returns (dropped and missed beams excluded)."""
    if obs.scan is None:
        raise ValueError("the Bug controllers need a RangeFinder scan")
    return obs.scan.points(obs.pose)


def corridor_distance(q: np.ndarray, pts: np.ndarray, direction: float, half_width: float) -> float:
    """Distance (m) from q along ``direction`` to the first return inside the corridor of
    ``half_width`` m around that ray (the swept band of a disc); inf when the band is free."""
    if len(pts) == 0:
        return float("inf")
    u = np.array([np.cos(direction), np.sin(direction)])
    d = pts - q
    along = d @ u
    across = d[:, 0] * u[1] - d[:, 1] * u[0]
    inside = (along > 0) & (np.abs(across) < half_width)
    if not inside.any():
        return float("inf")
    return float(np.min(along[inside]))


def closest_return(
    q: np.ndarray, pts: np.ndarray, sigma: int, heading: float, slack: float
) -> tuple[np.ndarray, float] | None:
    """The closest return on the side σ of the line through q along ``heading`` (or within
    ``slack`` m across it, which keeps returns straight ahead); None when there is none."""
    if len(pts) == 0:
        return None
    d = pts - q
    cross = np.cos(heading) * d[:, 1] - np.sin(heading) * d[:, 0]  # > 0: left of heading
    keep = sigma * cross > -slack
    cand = pts[keep] if keep.any() else pts
    dist = np.hypot(*(cand - q).T)
    i = int(np.argmin(dist))
    return cand[i], float(dist[i])


def free_heading(
    q: np.ndarray,
    pts: np.ndarray,
    n: float,
    sigma: int,
    half_width: float,
    lookahead: float,
    step: float = np.pi / 36,
) -> float | None:
    """ψ = n − σ·j·Δψ for the least j whose band of ``half_width`` m is free for ``lookahead`` m
    (the law of :mod:`.follow`); None when every direction is blocked."""
    psi = n - sigma * step * np.arange(int(np.ceil(2 * np.pi / step)))
    if len(pts) == 0:
        return float(wrap_angle(psi[0]))
    d = pts - q
    # a return blocks a band only within lookahead + half_width of q: the others are left out
    d = d[np.hypot(d[:, 0], d[:, 1]) < lookahead + half_width + 1e-6]
    c, s = np.cos(psi), np.sin(psi)
    along = d[:, :1] * c + d[:, 1:] * s  # (P, K)
    across = d[:, :1] * s - d[:, 1:] * c
    blocked = ((along > 0) & (along < lookahead) & (np.abs(across) < half_width)).any(axis=0)
    free = np.flatnonzero(~blocked)
    return float(wrap_angle(psi[free[0]])) if len(free) else None


def mline_offset(q: np.ndarray, start: np.ndarray, goal: np.ndarray) -> tuple[float, float]:
    """(signed distance of q from the m-line through start and goal, position along it in
    units of its length: 0 at the start, 1 at the goal)."""
    g = goal - start
    length = float(np.hypot(*g))
    if length < 1e-12:
        return float(np.hypot(*(q - start))), 0.0
    d = q - start
    return float((g[0] * d[1] - g[1] * d[0]) / length), float(d @ g / length**2)


__all__ = ["closest_return", "corridor_distance", "free_heading", "mline_offset", "scan_points"]
