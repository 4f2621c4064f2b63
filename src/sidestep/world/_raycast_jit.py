"""The compiled form of :func:`sidestep.world.raycast.cast_scan` (numba, the optional ``fast`` extra).

Same method, same answers as the numpy path (to rounding; both are tested against the
brute-force cast to 1e-9 m): every circle and segment within range of a sensor subtends an
interval of bearings from it, and only the beams inside that interval are intersected exactly
(ray-circle: the smaller root of t² + 2 (f·d) t + |f|² − r² = 0, f = o − c; ray-segment: the
2×2 solve of o + t·d = a + s·(b − a)). The interval of a circle (c, r) at distance d > r runs
between its two tangents, the direction c − o turned by ∓α with sin α = r/d; that of a segment
between its ends, counter-clockwise from the end on the right (cross product < 0 swaps them).

Bearings are compared as *diamond angles* ψ(x, y) ∈ [0, 4) (ψ = y/(x + y) in the first
quadrant, and so on round: a function of the direction that increases with its angle), so the
interval needs square roots and divisions, no atan2 or asin. The beams' ψ (robot frame, of
any spacing, sorted) are unrolled twice round the circle, and an interval is found in them by
bisection, so one crossing the seam of the beams wraps; it is padded by 1e-7 in ψ against
rounding. A segment through the sensor, or all but through it (|a × b| ≤ 1e-12 |a||b| with
a·b ≤ 0: the side it passes is lost in rounding), and a circle the sensor all but touches are
cast against every beam. A sensor inside a circle (not its own body) reads 0 on every beam.
A beam already nearer than a primitive's nearest point is not intersected with it. Beam
directions are the beams' cosines and sines turned by the heading (equal to cos(θ + b),
sin(θ + b) to rounding).

Imported only when a scan is cast with the compiled backend (``import sidestep`` does not
import numba); the kernels are cached on disk (``cache=True``), so only the first run on a
machine pays the compilation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_PAD = 1e-7  # pseudo-angle added to each side of an interval: a beam on its edge is tested
_EPS = 1e-12  # |d × e| below which a ray is parallel to a segment (as the numpy path)
TWO_PI = 2.0 * math.pi
_NO_AGENTS = np.zeros(0, dtype=np.int64)


@njit(cache=True, inline="always")
def _bisect_left(a: np.ndarray, x: float) -> int:
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True, inline="always")
def _bisect_right(a: np.ndarray, x: float) -> int:
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True, inline="always")
def _ray_circle(
    ox: float, oy: float, dx: float, dy: float, cx: float, cy: float, r: float
) -> float:
    """First crossing of the unit ray o + t·d with the circle (sensor outside it); inf: none."""
    fx, fy = ox - cx, oy - cy
    b = fx * dx + fy * dy
    disc = b * b - (fx * fx + fy * fy - r * r)
    if disc < 0.0:
        return math.inf
    t = -b - math.sqrt(disc)
    return t if t >= 0.0 else math.inf


@njit(cache=True, inline="always")
def _ray_segment(
    ox: float, oy: float, dx: float, dy: float, ax: float, ay: float, bx: float, by: float
) -> float:
    """t of o + t·d = a + s·(b − a) with t ≥ 0, 0 ≤ s ≤ 1; inf: a miss or parallel."""
    ex, ey = bx - ax, by - ay
    wx, wy = ax - ox, ay - oy
    denom = dx * ey - dy * ex
    sgn = -1.0 if denom < 0 else 1.0
    ad = denom * sgn
    nt = (wx * ey - wy * ex) * sgn
    ns = (wx * dy - wy * dx) * sgn
    if ad > _EPS and nt >= 0.0 and ns >= 0.0 and ns <= ad:
        return nt / ad
    return math.inf


@njit(cache=True, inline="always")
def _psi(x: float, y: float) -> float:
    """The diamond angle of (x, y) ≠ 0: a number in [0, 4) increasing with atan2(y, x) taken
    in [0, 2π) (0, 1, 2, 3 at 0, π/2, π, 3π/2), with no trigonometric function."""
    if y >= 0.0:
        return y / (x + y) if x >= 0.0 else 1.0 - x / (y - x)
    return 2.0 - y / (-x - y) if x < 0.0 else 3.0 + x / (x - y)


@njit(cache=True, inline="always")
def _span(psi0: float, lx: float, ly: float, hx: float, hy: float) -> tuple[float, float]:
    """The pseudo-angle interval [s, e] swept counter-clockwise from direction l to h (robot
    frame), with s in [ψ₀, ψ₀ + 4) so that it can be searched in the unrolled beams."""
    pl = _psi(lx, ly)
    x = pl - psi0
    if x < 0.0:
        x += 4.0
    w = _psi(hx, hy) - pl
    if w < 0.0:
        w += 4.0
    s = psi0 + x
    return s - _PAD, s + w + _PAD


@njit(cache=True)
def _scan(
    o: np.ndarray,
    hd: np.ndarray,
    ext: np.ndarray,
    cb: np.ndarray,
    sb: np.ndarray,
    max_range: float,
    segs: np.ndarray,
    circs: np.ndarray,
    circ_agent: np.ndarray,
    agent_ids: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Fill ``out`` (A, B) with the ranges from sensors at ``o`` (A, 2) with headings ``hd``
    (A,); ``cb``/``sb`` (B,) are those of the sorted beams and
    ``ext`` (2B,) their pseudo-angles unrolled twice round the circle; ``agent_ids`` (A,) each
    sensor's agent (−1: none; none given: no sensor is an agent's)."""
    A, B = out.shape
    nc, ns = circs.shape[0], segs.shape[0]
    psi0 = ext[0]
    near = np.empty(nc + ns)  # distance from the sensor to the primitive's nearest point
    lo = np.empty(nc + ns)  # the interval in pseudo-angles; lo > hi: every beam
    hi = np.empty(nc + ns)
    prim = np.empty(nc + ns, dtype=np.int64)  # j < nc: circle j; else segment j - nc
    dx, dy = np.empty(B), np.empty(B)
    for i in range(A):
        ox, oy, me = o[i, 0], o[i, 1], agent_ids[i] if agent_ids.shape[0] else -1
        c, s = math.cos(hd[i]), math.sin(hd[i])
        row = out[i]
        row[:] = max_range
        n, inside = 0, False
        for j in range(nc):
            if me >= 0 and circ_agent[j] == me:
                continue  # its own body
            wx, wy, r = circs[j, 0] - ox, circs[j, 1] - oy, circs[j, 2]
            d = math.sqrt(wx * wx + wy * wy)
            if d - r > max_range:
                continue
            if d <= r:
                inside = True
                break
            near[n], prim[n] = d - r, j
            sa = r / d
            ca2 = 1.0 - sa * sa
            if ca2 < 1e-8:  # the sensor all but on the circle: half the beams; test them all
                lo[n], hi[n] = 1.0, 0.0
            else:  # the two tangents, rotated into the robot frame
                ca = math.sqrt(ca2)
                vx, vy = wx * c + wy * s, wy * c - wx * s
                lo[n], hi[n] = _span(
                    psi0, vx * ca + vy * sa, vy * ca - vx * sa, vx * ca - vy * sa, vy * ca + vx * sa
                )
            n += 1
        if inside:
            row[:] = 0.0
            continue
        for j in range(ns):
            ax, ay, bx, by = segs[j, 0] - ox, segs[j, 1] - oy, segs[j, 2] - ox, segs[j, 3] - oy
            ex, ey = bx - ax, by - ay
            ll = ex * ex + ey * ey
            u = 0.0
            if ll > 0:
                u = min(max(-(ax * ex + ay * ey) / ll, 0.0), 1.0)
            qx, qy = ax + u * ex, ay + u * ey
            d2 = qx * qx + qy * qy
            if d2 > max_range * max_range:
                continue
            near[n], prim[n] = math.sqrt(d2), nc + j
            cross, dot = ax * by - ay * bx, ax * bx + ay * by
            tol = 1e-12 * math.sqrt((ax * ax + ay * ay) * (bx * bx + by * by))
            if dot <= 0.0 and abs(cross) <= tol:  # through (or all but through) the sensor
                lo[n], hi[n] = 1.0, 0.0
            else:
                if cross < 0.0:
                    ax, ay, bx, by = bx, by, ax, ay
                lo[n], hi[n] = _span(
                    psi0, ax * c + ay * s, ay * c - ax * s, bx * c + by * s, by * c - bx * s
                )
            n += 1
        for q in range(B):  # the beams' world-frame directions
            dx[q], dy[q] = cb[q] * c - sb[q] * s, sb[q] * c + cb[q] * s
        for k in range(n):
            dk, j = near[k], prim[k]
            if lo[k] > hi[k]:
                i0, i1 = 0, B
            else:
                i0, i1 = _bisect_left(ext, lo[k]), _bisect_right(ext, hi[k])
            for m in range(i0, i1):
                b = m if m < B else m - B
                if row[b] <= dk:
                    continue  # no hit of this primitive can be nearer
                if j < nc:
                    t = _ray_circle(ox, oy, dx[b], dy[b], circs[j, 0], circs[j, 1], circs[j, 2])
                else:
                    g = j - nc
                    t = _ray_segment(
                        ox, oy, dx[b], dy[b], segs[g, 0], segs[g, 1], segs[g, 2], segs[g, 3]
                    )
                row[b] = min(row[b], t)


@njit(cache=True)
def _psi_all(x: np.ndarray, y: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = _psi(x[i], y[i])
    return out


def beam_table(beams: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pseudo-angles unrolled twice (2B,), cosines (B,), sines (B,)) of sorted robot-frame
    beams spanning less than 2π: what :func:`cast_scan_compiled` searches and rotates."""
    cb, sb = np.cos(beams), np.sin(beams)
    psi = _psi_all(cb, sb)
    # the turns from the first beam, read off the angles (ψ is within 0.05 of 2θ/π + ψ₀)
    turns = np.round(((beams - beams[0]) * (2.0 / math.pi) + psi[0] - psi) / 4.0)
    psi = np.maximum.accumulate(psi + 4.0 * turns)
    return np.concatenate([psi, psi + 4.0]), cb, sb


def cast_scan_compiled(
    o: np.ndarray,
    hd: np.ndarray,
    table: tuple[np.ndarray, ...],
    max_range: float,
    segs: np.ndarray,
    circs: np.ndarray,
    circ_agent: np.ndarray,
    agent_ids: np.ndarray | None,
) -> np.ndarray:
    """Ranges (A, B) from sensors at ``o`` (A, 2) with headings ``hd`` (A,) along the beams of
    ``table`` (:func:`beam_table`), against ray segments (M, 4) and circles (C, 3) whose
    owners are ``circ_agent`` (C,)."""
    ext, cb, sb = table
    ids = _NO_AGENTS if agent_ids is None else np.ascontiguousarray(agent_ids, dtype=np.int64)
    out = np.empty((len(o), len(cb)))
    _scan(
        np.ascontiguousarray(o, dtype=float),
        np.ascontiguousarray(hd, dtype=float),
        ext,
        cb,
        sb,
        float(max_range),
        np.ascontiguousarray(segs, dtype=float),
        np.ascontiguousarray(circs, dtype=float),
        np.ascontiguousarray(circ_agent, dtype=np.int64),
        ids,
        out,
    )
    return out


__all__ = ["beam_table", "cast_scan_compiled"]
