"""An obstacle moved by timed key frames, looping, as Gazebo classic animates a model.

``keyframes`` are rows ``[t, x, y]``: the obstacle's centre (m, world frame) at time t (s),
t ≥ 0 and increasing; ``period`` (s) is the animation's length. The motion repeats forever: at
every multiple of the period the obstacle is back at its first key frame — a jump, unless the
first and last key frames are the same point.

Gazebo's semantics (gazebo-classic 11, ``gazebo/common/Animation.cc``, ``PoseAnimation`` with
``loop = true``; the translations go through ignition-math6 ``src/Spline.cc`` and
``src/SplinePrivate.cc``, the same in every 6.x release from 6.0.0 to 6.15.1):

1. **Time.** τ = t mod period (``Animation::SetTime``: ``fmod``, negative times wrapped).
2. **Segment** (``Animation::GetKeyFramesAtTime``). With key frames at t_0 < … < t_{n-1}: k is
   the last frame with t_k ≤ τ and the fraction is s = (τ − t_k) / (t_{k+1} − t_k). Before the
   first frame (τ < t_0) the obstacle stays at the first frame; from the last one on (τ ≥
   t_{n-1}, when t_{n-1} < period) it stays at the last (``Spline::Interpolate`` of the last
   point's index returns the point itself).
3. **Tangents** (``Spline::RecalcTangents``, Catmull-Rom with tension 0, Gazebo's default):
   m_i = (p_{i+1} − p_{i-1}) / 2 inside; at the ends of an open spline
   m_0 = (p_1 − p_0) / 2 and m_{n-1} = (p_{n-1} − p_{n-2}) / 2; a spline is closed when its
   first and last points agree to 1e-3 m in every coordinate (``Vector3::operator==``), and
   then m_0 = m_{n-1} = (p_1 − p_{n-2}) / 2.
4. **Point** (``IntervalCubicSpline``, the cubic Hermite of segment k):
   P(s) = (2s³ − 3s² + 1) p_k + (−2s³ + 3s²) p_{k+1} + (s³ − 2s² + s) m_k + (s³ − s²) m_{k+1}.
   The fraction s is the Hermite parameter itself: ``PoseAnimation`` calls
   ``Spline::Interpolate(k, s)``, which evaluates segment k's cubic at s. ign-math6 measures arc
   lengths (5-point Gauss-Legendre), but only ``Spline::Interpolate(t)`` over the whole spline
   maps its parameter by arc length (``MapToSegment``), and Gazebo never calls it. So an
   obstacle covers a segment in its time but not at a constant speed.

Velocity: dP/dt = P'(s) / (t_{k+1} − t_k), with
P'(s) = (6s² − 6s) p_k + (−6s² + 6s) p_{k+1} + (3s² − 4s + 1) m_k + (3s² − 2s) m_{k+1};
zero while the obstacle waits at a key frame. ``speed`` is its exact maximum (the roots of
d|P'|²/ds on each segment). ``interpolation: linear`` moves along the straight segments instead,
p_k + s (p_{k+1} − p_k), with the same timing.

Not reproduced: Gazebo takes a fraction within 1e-6 of 0 or 1 as the key frame itself (a
difference below 1e-5 m here).
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import ClassVar, Literal

import numpy as np
from pydantic import field_validator

from ..core.params import Spec, param, params_model
from .obstacles import MOTIONS, MotionModel

CLOSED_TOL = 1e-3
"""First and last key frames closer than this (m, per coordinate) make a closed spline."""


def catmull_rom_tangents(points: np.ndarray) -> np.ndarray:
    """The tangents m_i (n, 2) of ``points`` (n, 2) as ign-math6's ``Spline::RecalcTangents``
    with tension 0 makes them (see the module's equations)."""
    p = np.asarray(points, dtype=float)
    n = len(p)
    m = np.empty_like(p)
    m[1:-1] = 0.5 * (p[2:] - p[:-2])
    if np.all(np.abs(p[0] - p[-1]) <= CLOSED_TOL):
        m[0] = 0.5 * (p[1] - p[n - 2])
        m[-1] = m[0]
    else:
        m[0] = 0.5 * (p[1] - p[0])
        m[-1] = 0.5 * (p[-1] - p[-2])
    return m


def hermite_coefficients(points: np.ndarray, tangents: np.ndarray) -> np.ndarray:
    """(n − 1, 4, 2): segment k's cubic as a s³ + b s² + c s + d, rows (a, b, c, d)."""
    p0, p1, m0, m1 = points[:-1], points[1:], tangents[:-1], tangents[1:]
    return np.stack([2 * p0 - 2 * p1 + m0 + m1, -3 * p0 + 3 * p1 - 2 * m0 - m1, m0, p0], axis=1)


def _max_norm_quadratic(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """max over s ∈ [0, 1] of |a s² + b s + c| (vectors (2,)): the ends and the roots in (0, 1)
    of d/ds |·|² / 2 = 2|a|² s³ + 3 a·b s² + (|b|² + 2 a·c) s + b·c."""
    cand = [0.0, 1.0]
    coef = [2 * a @ a, 3 * a @ b, b @ b + 2 * a @ c, b @ c]
    if any(abs(x) > 0 for x in coef):
        roots = np.roots(np.trim_zeros(np.array(coef), "f"))
        cand += [float(r.real) for r in roots if abs(r.imag) < 1e-9 and 0 < r.real < 1]
    return max(float(np.hypot(*(a * s * s + b * s + c))) for s in cand)


@MOTIONS.register
@params_model
class Keyframes(Spec, MotionModel):
    """Timed key frames ``[t, x, y]`` (the centre, world frame) looping every ``period``, along
    Gazebo classic's Catmull-Rom spline (``spline``) or straight segments (``linear``); the
    obstacle's shape must lie at its first key frame."""

    keyframes: tuple[tuple[float, float, float], ...] = param(
        ...,
        "key frames [[t, x, y], ...]: the centre (m, world frame) at time t (s), t ≥ 0 increasing",
        min_length=2,
    )
    period: float = param(
        ...,
        "the animation's length (s), at least the last key frame's t: "
        "at every multiple of it the obstacle is back at its first key frame",
        gt=0,
    )
    interpolation: Literal["spline", "linear"] = param(
        "spline", "between key frames: Gazebo's Catmull-Rom spline, or straight segments"
    )

    name: ClassVar[str] = "keyframes"

    @field_validator("keyframes")
    @classmethod
    def _times_increase(
        cls, v: tuple[tuple[float, float, float], ...]
    ) -> tuple[tuple[float, float, float], ...]:
        if v and v[0][0] < 0:
            raise ValueError(f"the first key frame's time must be ≥ 0, got {v[0][0]:g}")
        for i in range(1, len(v)):
            if not v[i][0] > v[i - 1][0]:
                raise ValueError(
                    f"times must increase: key frame {i} (t = {v[i][0]:g} s) is not "
                    f"after key frame {i - 1} (t = {v[i - 1][0]:g} s)"
                )
        return v

    @field_validator("period")
    @classmethod
    def _period_covers_frames(cls, v: float, info: object) -> float:
        frames = getattr(info, "data", {}).get("keyframes")
        if frames and v < frames[-1][0]:
            raise ValueError(
                f"must be at least the last key frame's time ({frames[-1][0]:g} s), got {v:g}"
            )
        return v

    # ------------------------------------------------------------------------- the tables
    @cached_property
    def _table(self) -> tuple[list[float], np.ndarray, np.ndarray, list[tuple]]:
        """Times, points (n, 2), power-basis coefficients (n − 1, 4, 2), and the same as
        Python floats per segment (t_k, Δt_k, ax, ay, bx, by, cx, cy, dx, dy)."""
        k = np.array(self.keyframes, dtype=float)
        times, pts = k[:, 0], k[:, 1:]
        if self.interpolation == "spline":
            coef = hermite_coefficients(pts, catmull_rom_tangents(pts))
        else:
            zero = np.zeros((len(pts) - 1, 2))
            coef = np.stack([zero, zero, pts[1:] - pts[:-1], pts[:-1]], axis=1)
        rows = [
            (float(times[i]), float(times[i + 1] - times[i]), *coef[i].ravel().tolist())
            for i in range(len(coef))
        ]
        return times.tolist(), pts, coef, rows

    @property
    def origin(self) -> np.ndarray:
        """The centre at t = 0 (the first key frame): where the obstacle's shape must lie."""
        return self._table[1][0].copy()

    @cached_property
    def _speed(self) -> float:
        _, _, coef, rows = self._table
        out = 0.0
        for (_, dt, *_), (a, b, c, _d) in zip(rows, coef):
            # P'(s) = 3a s² + 2b s + c
            out = max(out, _max_norm_quadratic(3 * a, 2 * b, c) / dt)
        return out

    @property
    def speed(self) -> float:  # type: ignore[override]
        """The largest speed along the path (m/s), exact."""
        return self._speed

    def _locate(self, tau: float) -> tuple[int, float]:
        """(segment k, fraction s) at loop time ``tau``; k = −1 before the first key frame,
        n − 1 from the last one on (the obstacle waits there)."""
        times = self._table[0]
        if tau < times[0]:
            return -1, 0.0
        if tau >= times[-1]:
            return len(times) - 1, 0.0
        lo, hi = 0, len(times) - 1  # times[lo] ≤ tau < times[hi]
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if times[mid] <= tau:
                lo = mid
            else:
                hi = mid
        t0, dt = self._table[3][lo][:2]
        return lo, (tau - t0) / dt

    def _cycle(self, t: float) -> tuple[int, float]:
        """(loop index, loop time τ ∈ [0, period)) of time ``t``."""
        c = math.floor(t / self.period)
        tau = t - c * self.period
        if tau < 0:
            c, tau = c - 1, tau + self.period
        elif tau >= self.period:
            c, tau = c + 1, tau - self.period
        return c, tau

    def _point(self, tau: float) -> tuple[float, float]:
        k, s = self._locate(tau)
        if k < 0:
            return tuple(self._table[1][0])
        rows = self._table[3]
        if k >= len(rows):
            return tuple(self._table[1][-1])
        _, _, ax, ay, bx, by, cx, cy, dx, dy = rows[k]
        return (((ax * s + bx) * s + cx) * s + dx, ((ay * s + by) * s + cy) * s + dy)

    # -------------------------------------------------------------------------- the motion
    def position(self, t: float) -> np.ndarray:
        """The centre (2,) at time ``t`` (s), world frame."""
        return np.array(self._point(self._cycle(float(t))[1]))

    def positions(self, ts: np.ndarray) -> np.ndarray:
        """The centre (len(ts), 2) at every time of ``ts`` (vectorised)."""
        times, pts, coef, _ = self._table
        t = np.asarray(ts, dtype=float)
        tau = np.mod(t, self.period)
        tt = np.asarray(times)
        k = np.searchsorted(tt, tau, side="right") - 1
        inner = (k >= 0) & (k < len(tt) - 1)
        kc = np.clip(k, 0, len(tt) - 2)
        s = np.where(inner, (tau - tt[kc]) / (tt[kc + 1] - tt[kc]), 0.0)[..., None]
        c = coef[kc]
        p = ((c[..., 0, :] * s + c[..., 1, :]) * s + c[..., 2, :]) * s + c[..., 3, :]
        p = np.where((k < 0)[..., None], pts[0], p)
        return np.where((k >= len(tt) - 1)[..., None], pts[-1], p)

    def offset(self, t: float) -> np.ndarray:
        x, y = self._point(self._cycle(float(t))[1])
        x0, y0 = self._table[1][0]
        return np.array([x - x0, y - y0])

    def velocity_at(self, t: float, h: float = 0.0) -> np.ndarray:
        """dP/dt at ``t`` (m/s), from the cubic's derivative (``h`` is not used)."""
        k, s = self._locate(self._cycle(float(t))[1])
        rows = self._table[3]
        if not 0 <= k < len(rows):
            return np.zeros(2)
        _, dt, ax, ay, bx, by, cx, cy, _, _ = rows[k]
        return np.array([(3 * ax * s + 2 * bx) * s + cx, (3 * ay * s + 2 * by) * s + cy]) / dt

    @property
    def jumps(self) -> bool:
        """Whether the loop jumps (its first and last key frames are different points)."""
        pts = self._table[1]
        return bool(np.any(pts[0] != pts[-1]))

    def jump(self, t0: float, t1: float) -> float | None:
        """The first multiple of the period in (t0, t1], where the obstacle jumps back to its
        first key frame (None: no jump then, or a loop that closes on itself)."""
        if not self.jumps:
            return None
        c = self._cycle(float(t0))[0]
        if self._cycle(float(t1))[0] == c:  # the same loop at both ends, as offset() sees them
            return None
        return min((c + 1) * self.period, float(t1))

    def offset_side(self, t: float, tj: float, after: bool) -> np.ndarray:
        """The offset at ``t`` on the loop that ends at the jump ``tj`` (``after`` False) or
        starts at it (True), each held at its end frame beyond it: the two continuous pieces
        of a step that holds the jump."""
        c = round(tj / self.period) - (0 if after else 1)
        tau = min(max(float(t) - c * self.period, 0.0), self.period)
        x, y = self._point(tau)
        x0, y0 = self._table[1][0]
        return np.array([x - x0, y - y0])

    @classmethod
    def example(cls) -> Keyframes:
        """A closed loop of four frames (continuous: the contract's test)."""
        return cls(
            keyframes=(
                (0.0, 0.0, 0.0),
                (2.0, 1.0, 0.0),
                (4.0, 1.0, 1.0),
                (6.0, 0.0, 1.0),
                (8.0, 0.0, 0.0),
            ),
            period=8.0,
        )


__all__ = ["CLOSED_TOL", "Keyframes", "catmull_rom_tangents", "hermite_coefficients"]
