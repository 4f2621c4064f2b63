"""The robot's motions as the oracle (:mod:`.oracle`) takes them: the lattice's headings, its
primitives (a constant unicycle command over a step, displacements precomputed per heading),
and a path's controls sampled in time.

A primitive from (x, y, θ) with command (v, ω) held for s ∈ [0, τ]:
θ(s) = θ + ω s, x(s) = x + (v/ω)(sin θ(s) − sin θ), y(s) = y − (v/ω)(cos θ(s) − cos θ), and
x(s) = x + v s cos θ, y(s) = y + v s sin θ where ω = 0 (the unicycle's exact integral).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


def _arc(th: np.ndarray, v: float, w: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Displacements (…, len(s)) from headings ``th`` (…, 1) after times ``s``."""
    if w == 0:
        return v * s * np.cos(th), v * s * np.sin(th)
    t1 = th + w * s
    return v / w * (np.sin(t1) - np.sin(th)), -v / w * (np.cos(t1) - np.cos(th))


def n_headings(max_omega: float, step: float) -> int:
    """The least number of headings n with 2π / n ≤ ω_max·τ."""
    return max(4, math.ceil(2 * math.pi / (max_omega * step) - 1e-9))


@dataclass(frozen=True, eq=False)
class Primitives:
    """The primitives from each of the n headings θ_0 + kΔθ: ``mid`` (n, a, substeps, 2) the
    displacement at the bins' middles, ``end`` (n, a, substeps, 2) at their ends, ``turn``
    (a,) the heading steps, ``controls`` (a, 2) the (v, ω) and ``slack`` (a,) v·h/2."""

    mid: np.ndarray
    end: np.ndarray
    turn: np.ndarray
    controls: np.ndarray
    slack: np.ndarray

    @classmethod
    def build(
        cls, theta0: float, n: int, v_max: float, speeds: Sequence[float], step: float, sub: int
    ) -> Primitives:
        dth = 2 * math.pi / n
        acts = [(f * v_max, k) for f in speeds for k in (-1, 0, 1)]
        h = step / sub
        s_mid = (np.arange(sub) + 0.5) * h
        s_end = (np.arange(sub) + 1.0) * h
        th = theta0 + dth * np.arange(n)
        mid = np.zeros((n, len(acts), sub, 2))
        end = np.zeros((n, len(acts), sub, 2))
        for a, (v, k) in enumerate(acts):
            w = k * dth / step
            for out, s in ((mid, s_mid), (end, s_end)):
                out[:, a, :, 0], out[:, a, :, 1] = _arc(th[:, None], v, w, s[None, :])
        controls = np.array([(v, k * dth / step) for v, k in acts])
        turn = np.array([k for _, k in acts])
        return cls(mid, end, turn, controls, controls[:, 0] * h / 2)


def sample_controls(
    start: Sequence[float] | np.ndarray, controls: np.ndarray, step: float, dt: float, t_end: float
) -> tuple[np.ndarray, np.ndarray]:
    """Times (k,) and positions (k, 2) every ``dt`` in (0, t_end] of the commands ``controls``
    (n, 2), each held for ``step`` s from the pose ``start`` (x, y, θ) at t = 0."""
    x, y, th = (float(v) for v in start)
    s = np.arange(1, round(step / dt) + 1) * (step / round(step / dt)) if step > 0 else np.zeros(0)
    ts: list[np.ndarray] = [np.zeros(1)]
    ps: list[np.ndarray] = [np.array([[x, y]])]
    for i, (v, w) in enumerate(np.asarray(controls, dtype=float).reshape(-1, 2)):
        dx, dy = _arc(np.array(th), float(v), float(w), s)
        ts.append(i * step + s)
        ps.append(np.c_[x + dx, y + dy])
        x, y, th = x + float(dx[-1]), y + float(dy[-1]), th + float(w) * step
    t, p = np.concatenate(ts), np.concatenate(ps)
    keep = t <= t_end + 1e-9
    return t[keep], p[keep]


def primitive_poses(pose: np.ndarray, controls: np.ndarray, tau: float) -> np.ndarray:
    """Poses (n + 1, 3) at the ends of the commands ``controls`` (n, 2), each held for ``tau`` s,
    from ``pose`` (x, y, θ): the unicycle's arcs integrated exactly."""
    out = [np.asarray(pose[:3], dtype=float)]
    for v, w in controls:
        x, y, th = out[-1]
        if abs(w) < 1e-12:
            nxt = (x + v * tau * np.cos(th), y + v * tau * np.sin(th), th)
        else:
            t1 = th + w * tau
            nxt = (x + v / w * (np.sin(t1) - np.sin(th)), y - v / w * (np.cos(t1) - np.cos(th)), t1)
        out.append(np.array(nxt))
    return np.array(out)


__all__ = ["Primitives", "n_headings", "primitive_poses", "sample_controls"]
