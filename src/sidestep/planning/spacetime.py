"""Obstacles through space-time, as the oracle (:mod:`.oracle`) checks a robot's motion against
them: the static shapes exactly, each moving disc as one bounding disc per time bin.

Time is cut into bins of width h from t = 0. For moving circle i (true radius R_i, no margin)
and bin b = [b·h, (b + 1)·h], :class:`MovingDiscs` holds a disc (c_ib, R_i + ρ_ib) that holds
the obstacle during the whole bin:

- c_ib is the centre at the bin's middle, (b + ½)·h;
- ρ_ib = max_j |P_i(t_j) − c_ib| + s_i·h_f, over the ``fine`` + 1 samples t_j = b·h + j·h_f,
  h_f = h / ``fine``, where s_i is the motion's largest speed (its ``speed``, exact for the
  ``keyframes`` motion). A point of the path between two samples of one continuous piece lies
  within s_i·h_f / 2 of one of them, and next to a jump of a looping motion (the return to its
  first key frame, which is no sweep) within s_i·h_f of the last sample before it or the first
  after it, so the disc bounds the obstacle over the bin with every jump in it.

The robot moving at speed v on any path stays within v·h / 2 of its position at the bin's
middle, so a bin is free when, at that position p,

    |p − c_ib| > r + v·h / 2 + R_i + ρ_ib   for every moving disc i, and
    clearance(p, static shapes) > r + v·h / 2.

This is sufficient, never necessary: a motion it accepts touches nothing at any time of the
bin, and it refuses some that would pass within ρ_ib + v·h / 2 of contact (a few cm for the
DynaBARN cylinders at h = 0.025 s: 1.4 m/s → ρ ≈ 0.02 m, the robot 2 m/s → 0.025 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..world.clearance import clearance
from ..world.obstacles import World
from ..world.primitives import Geometry
from ..world.shapes import Circle


def _centres(obstacle: object, ts: np.ndarray) -> np.ndarray:
    """The centre (len(ts), 2) of a moving circle at the times ``ts``: the motion's vectorised
    ``positions`` where it has one (the ``keyframes`` motion), else its ``offset`` one by one."""
    shape, motion = obstacle.shape, obstacle.motion  # type: ignore[attr-defined]
    positions = getattr(motion, "positions", None)
    origin = getattr(motion, "origin", None)
    if positions is not None and origin is not None:
        return np.asarray(positions(ts)) - np.asarray(origin) + np.asarray(shape.center)
    off = np.array([motion.offset(float(t)) for t in ts]).reshape(-1, 2)
    return off + np.asarray(shape.center)


def _top_speed(obstacle: object, ts: np.ndarray, p: np.ndarray) -> float:
    """The motion's largest speed (its ``speed``), else twice the largest one seen between the
    samples (a motion that does not state its speed)."""
    s = getattr(obstacle.motion, "speed", None)  # type: ignore[attr-defined]
    if isinstance(s, int | float) and np.isfinite(s) and s > 0:
        return float(s)
    if len(ts) < 2:
        return 0.0
    step = np.hypot(*np.diff(p, axis=0).T) / np.diff(ts)
    return 2.0 * float(step.max())


@dataclass(frozen=True, eq=False)
class MovingDiscs:
    """Bounding discs of the moving circles per time bin: ``centres`` (n_bins, n, 2) and
    ``radii`` (n_bins, n), R_i + ρ_ib; bin b spans [b·h, (b + 1)·h]."""

    h: float
    centres: np.ndarray
    radii: np.ndarray

    @classmethod
    def build(cls, world: World, h: float, t_max: float, fine: int = 10) -> MovingDiscs:
        """The discs of ``world``'s moving circles over [0, t_max] (a moving polygon is an
        error: the oracle knows moving discs only)."""
        n_bins = int(np.ceil(t_max / h)) + 1
        moving = world.moving
        if not moving:
            return cls(h, np.zeros((n_bins, 0, 2)), np.zeros((n_bins, 0)))
        hf = h / fine
        ts = np.arange(n_bins * fine + 1) * hf
        mids = (np.arange(n_bins) + 0.5) * h
        centres = np.empty((n_bins, len(moving), 2))
        radii = np.empty((n_bins, len(moving)))
        for i, o in enumerate(moving):
            if not isinstance(o.shape, Circle):
                raise ValueError("the oracle knows moving circles only, not moving polygons")
            p = _centres(o, ts)
            c = _centres(o, mids)
            # samples j·h_f, j = 0..fine, of each bin: (n_bins, fine + 1, 2)
            idx = np.arange(n_bins)[:, None] * fine + np.arange(fine + 1)[None, :]
            spread = np.hypot(*(p[idx] - c[:, None, :]).transpose(2, 0, 1)).max(axis=1)
            centres[:, i] = c
            radii[:, i] = o.shape.radius + spread + _top_speed(o, ts, p) * hf
        return cls(h, centres, radii)

    @property
    def n_bins(self) -> int:
        return len(self.radii)


@dataclass(frozen=True, eq=False)
class SpaceTime:
    """A world for a disc robot of radius ``radius``: the static shapes (true, no margins) and
    the moving discs per bin. :meth:`free` checks robot positions at bins' middles."""

    radius: float
    static: Geometry  # the static obstacles' true shapes
    has_static: bool
    discs: MovingDiscs

    @classmethod
    def build(
        cls, world: World, radius: float, h: float, t_max: float, fine: int = 10
    ) -> SpaceTime:
        static = World(world.static, world.bounds)
        return cls(
            radius,
            static.geometry(inflated=False),
            bool(world.static),
            MovingDiscs.build(world, h, t_max, fine),
        )

    def static_clearance(self, points: np.ndarray) -> np.ndarray:
        """Distance from each point (k, 2) to the static shapes (inf in a world without)."""
        if not self.has_static:
            return np.full(len(points), np.inf)
        return clearance(points, self.static)

    def free(self, points: np.ndarray, bins: np.ndarray, slack: np.ndarray) -> np.ndarray:
        """Whether the robot, at ``points`` (k, 2) at the middle of the bins ``bins`` (k,)
        and within ``slack`` (k,) of there over the bin (v·h / 2), touches nothing: the
        condition of the module's docstring. Bins beyond the table are not free."""
        bins = np.asarray(bins)
        inside = bins < self.discs.n_bins
        b = np.minimum(bins, self.discs.n_bins - 1)
        need = self.radius + slack
        ok = inside & (self.static_clearance(points) > need)
        if self.discs.radii.shape[1]:
            c, r = self.discs.centres[b], self.discs.radii[b]  # (k, n, 2), (k, n)
            d = np.hypot(points[:, None, 0] - c[..., 0], points[:, None, 1] - c[..., 1])
            ok &= (d > r + need[:, None]).all(axis=1)
        return ok


__all__ = ["MovingDiscs", "SpaceTime"]
