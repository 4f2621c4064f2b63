"""Geometry of the collision monitor: how far the robot's disc can go along a circular arc
before it touches a point, and the scan's outline as points dense enough to stand for it.

Conventions: robot frame (x forward, y left), the robot at the origin. A constant command
(v, ω) moves the centre on the arc of signed curvature κ = ω / v (a straight line for κ = 0),
forward for v > 0; a reversing robot's arc is the same arc mirrored (x → −x, κ unchanged).
"""

from __future__ import annotations

import numpy as np

from ...sensors.range import Scan

_STRAIGHT = 1e-6  # |κ|·L below this: the arc is taken as its chord (sagitta < L·1e-6 / 8)


def free_arc_length(
    points: np.ndarray, reach: np.ndarray | float, kappa: float, length: float
) -> float:
    """The arc length s* ∈ [0, ``length``] the centre travels along the arc of curvature
    ``kappa`` (1/m) before it first comes within ``reach`` (m, per point: the robot's radius
    plus the point's own) of one of ``points`` (N, 2, robot frame, x ahead).

    Straight (κ = 0): a point (x, y) with |y| < R is met at s = x − √(R² − y²).
    Arc: with ρ = 1/κ the centre moves on the circle of radius |ρ| about c = (0, ρ); a point at
    distance d from c is met iff | d − |ρ| | < R, at the angle ψ − δ about c, where
    ψ = atan2(x, |ρ| − sign(ρ)·y) mod 2π is the point's angle from the start in the direction
    of travel and δ = arccos((ρ² + d² − R²) / (2|ρ|d)) (the law of cosines); s = |ρ|(ψ − δ).
    A point already within R gives s* = 0; the arc is followed for at most one turn.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(pts) or length <= 0:
        return float(max(length, 0.0))
    R = np.broadcast_to(np.asarray(reach, dtype=float), (len(pts),))
    x, y = pts[:, 0], pts[:, 1]
    if np.any(x * x + y * y < R * R):
        return 0.0
    if abs(kappa) * length < _STRAIGHT:
        ahead = (np.abs(y) < R) & (x > 0)
        if not ahead.any():
            return float(length)
        s = x[ahead] - np.sqrt(R[ahead] ** 2 - y[ahead] ** 2)
        return float(np.clip(s.min(), 0.0, length))
    rho = 1.0 / kappa
    r = abs(rho)
    d = np.hypot(x, y - rho)
    meet = np.abs(d - r) < R
    if not meet.any():
        return float(length)
    d, R, x, y = d[meet], R[meet], x[meet], y[meet]
    psi = np.mod(np.arctan2(x, r - np.sign(rho) * y), 2 * np.pi)
    cos_delta = np.clip((r * r + d * d - R * R) / (2 * r * np.maximum(d, 1e-12)), -1.0, 1.0)
    s = r * np.maximum(psi - np.arccos(cos_delta), 0.0)
    return float(min(s.min(), length, 2 * np.pi * r) if len(s) else length)


def scan_outline(scan: Scan, max_gap: float, spacing: float) -> np.ndarray:
    """The scan's hits (robot frame, (N, 2)) with points added every ``spacing`` m along the
    segment between two neighbouring beams' hits that lie less than ``max_gap`` apart.

    Between two returns closer than the robot's diameter the robot cannot pass, whatever lies
    there, so joining them hides no way through; it closes the gaps between beams through which
    a disc tested against points alone would seem to slip (a point set with spacing σ misses a
    segment by at most σ²/(8R) for a disc of radius R)."""
    pts_all = np.stack(
        [scan.ranges * np.cos(scan.angles), scan.ranges * np.sin(scan.angles)], axis=1
    )
    hit = np.asarray(scan.hit, dtype=bool)
    n = len(hit)
    if n < 2 or spacing <= 0:
        return pts_all[hit]
    full = bool(np.ptp(scan.angles) + 2 * np.pi / n >= 2 * np.pi - 1e-9)
    i = np.arange(n if full else n - 1)
    j = (i + 1) % n
    pair = hit[i] & hit[j]
    a, b = pts_all[i[pair]], pts_all[j[pair]]
    gap = np.hypot(*(b - a).T)
    join = gap < max_gap
    a, b, gap = a[join], b[join], gap[join]
    k = np.maximum(np.ceil(gap / spacing).astype(int) - 1, 0)  # interior points per segment
    if not k.sum():
        return pts_all[hit]
    seg = np.repeat(np.arange(len(k)), k)
    start = np.cumsum(k) - k
    frac = (np.arange(k.sum()) - np.repeat(start, k) + 1) / np.repeat(k + 1, k)
    inner = a[seg] + frac[:, None] * (b[seg] - a[seg])
    return np.vstack([pts_all[hit], inner])


__all__ = ["free_arc_length", "scan_outline"]
