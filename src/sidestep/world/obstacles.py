"""World: static obstacles, moving obstacles, bounds, and occupancy-grid import.

How an obstacle moves is an extension point: the :class:`MotionModel` protocol and the
:data:`MOTIONS` registry (``linear``, ``loop``, ``keyframes`` of :mod:`.keyframes`, and a user's
class named ``package.module:Class`` as a scenario's ``motion: {type: ...}``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..core.params import Spec, param, params_model
from ..core.registry import Registry
from .geometry import Circle, Geometry, Polygon, Shape, rectangle


class MotionModel:
    """Base of every obstacle motion. An entry defines:

    - ``name`` (class attribute): its registered name (a scenario's ``motion: {type: NAME}``);
    - ``offset(t)``: the obstacle's displacement (2,) (m) from its start position at time
      ``t`` ≥ 0 (s): finite, zero at t = 0, continuous in t but at the instants ``jump``
      reports (where ``offset_side`` gives the two pieces);
    - ``speed``: a bound (m/s) on how fast the offset changes, which the swept collision
      check relies on (an obstacle faster than its ``speed`` can pass through a robot unseen);
    - ``velocity``: its constant velocity (vx, vy) (m/s), or None for any other motion;
    - ``period``: the time (s) after which the motion repeats (offset(t + period) = offset(t)),
      or None for one that does not loop.

    An entry named in scenario files is a ``@params_model`` class over :class:`Spec` and this
    base (``class Spiral(Spec, MotionModel)``), its fields validated from the ``motion``
    mapping; ``example()`` gives the instance the contract test (``tests/test_registries.py``)
    checks, by default the class with its defaults.
    """

    name: ClassVar[str] = ""
    velocity: tuple[float, float] | None = None
    speed: float = 0.0

    def offset(self, t: float) -> np.ndarray:
        raise NotImplementedError

    @property
    def period(self) -> float | None:
        return None

    def velocity_at(self, t: float, h: float = 1e-4) -> np.ndarray:
        return (self.offset(t + h) - self.offset(t)) / h

    def jump(self, t0: float, t1: float) -> float | None:
        """The first instant in (t0, t1] at which the offset jumps (a loop that starts again
        elsewhere, :mod:`.keyframes`), or None: continuous (every motion but those)."""
        return None

    def offset_side(self, t: float, tj: float, after: bool) -> np.ndarray:
        """The offset at ``t`` on the continuous piece that ends at the jump ``tj`` (``after``
        False) or starts at it (True), held beyond it; only called about a jump."""
        return self.offset(t)

    @classmethod
    def example(cls) -> MotionModel:
        return cls()


MOTIONS: Registry[MotionModel] = Registry("motion", MotionModel)
"""Every obstacle motion by name (``linear``, ``loop``, and those registered with
``@MOTIONS.register``)."""


def _loop_offset(waypoints: np.ndarray, speed: float, t: float) -> np.ndarray:
    """The offset at ``t`` along the closed loop start → ``waypoints`` → start at ``speed``."""
    wp = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    loop = np.vstack([np.zeros((1, 2)), wp, np.zeros((1, 2))])
    seg = np.diff(loop, axis=0)
    lens = np.linalg.norm(seg, axis=1)
    total = float(lens.sum())
    if total <= 0 or speed <= 0:
        return np.zeros(2)
    s = (speed * t) % total
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1))
    u = (s - cum[i]) / lens[i] if lens[i] > 0 else 0.0
    return loop[i] + u * seg[i]


def _loop_period(waypoints: np.ndarray, speed: float) -> float | None:
    wp = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    loop = np.vstack([np.zeros((1, 2)), wp, np.zeros((1, 2))])
    total = float(np.linalg.norm(np.diff(loop, axis=0), axis=1).sum())
    return total / speed if total > 0 and speed > 0 else None


@MOTIONS.register
@params_model
class Linear(Spec, MotionModel):
    """A constant ``velocity`` (m/s), forever."""

    velocity: tuple[float, float] = param((0.0, 0.0), "constant velocity [vx, vy] (m/s)")

    name: ClassVar[str] = "linear"

    @property
    def speed(self) -> float:  # type: ignore[override]
        return float(np.hypot(*self.velocity))

    def offset(self, t: float) -> np.ndarray:
        return np.asarray(self.velocity, dtype=float) * t

    @classmethod
    def example(cls) -> Linear:
        return cls(velocity=(0.4, -0.3))


@MOTIONS.register
@params_model
class Loop(Spec, MotionModel):
    """A closed loop from the start through ``waypoints`` (offsets from the start, m) and back,
    travelled at ``speed`` (m/s), again and again."""

    waypoints: tuple[tuple[float, float], ...] = param(
        ..., "a loop of offsets from the start (m)", min_length=1
    )
    speed: float = param(0.0, "speed along the waypoint loop (m/s)", ge=0)

    name: ClassVar[str] = "loop"

    def offset(self, t: float) -> np.ndarray:
        return _loop_offset(np.array(self.waypoints, dtype=float), self.speed, t)

    @property
    def period(self) -> float | None:
        return _loop_period(np.array(self.waypoints, dtype=float), self.speed)

    @classmethod
    def example(cls) -> Loop:
        return cls(waypoints=((1.0, 0.0), (1.0, 1.0)), speed=0.5)


@dataclass(frozen=True, eq=False)
class Motion(MotionModel):
    """How a moving obstacle moves: a constant ``velocity`` (m/s), or a closed loop of
    ``waypoints`` (offsets from the start position, m) travelled at ``speed`` (m/s) (the two
    built-in motions, :class:`Linear` and :class:`Loop`, in one class)."""

    velocity: tuple[float, float] | None = None
    waypoints: np.ndarray | None = None
    speed: float = 0.0

    def offset(self, t: float) -> np.ndarray:
        """Displacement from the initial position at time ``t``."""
        if self.velocity is not None:
            return np.asarray(self.velocity, dtype=float) * t
        return _loop_offset(self._loop(), self.speed, t)

    @property
    def period(self) -> float | None:
        return None if self.velocity is not None else _loop_period(self._loop(), self.speed)

    def _loop(self) -> np.ndarray:
        """The waypoints of a motion without a velocity."""
        assert self.waypoints is not None, "a motion has a velocity or waypoints"
        return self.waypoints

    @classmethod
    def example(cls) -> Motion:
        return cls(waypoints=np.array([[2.0, 0.0]]), speed=1.0)


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A shape with a safety margin (m) and, for moving obstacles, a motion (a
    :class:`MotionModel`: :class:`Motion`, :class:`Linear`, :class:`Loop`, a user's)."""

    shape: Shape
    margin: float = 0.0
    motion: MotionModel | None = None

    def at(self, t: float) -> Shape:
        if self.motion is None:
            return self.shape
        return self.shape.translated(self.motion.offset(t))


@dataclass(frozen=True, eq=False)
class World:
    """Obstacles in the plane, with optional ``bounds`` (xmin, ymin, xmax, ymax) in m.

    Two views of the same world: the *true* shapes, for collision checks, and the *sensed*
    shapes inflated by their margins, which is what the sensors report (Mitjans 2014's safety
    contour deceives the sensor so that a point robot keeps its distance).
    """

    obstacles: tuple[Obstacle, ...] = ()
    bounds: tuple[float, float, float, float] | None = None
    _static: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def static(self) -> tuple[Obstacle, ...]:
        return tuple(o for o in self.obstacles if o.motion is None)

    @property
    def moving(self) -> tuple[Obstacle, ...]:
        if "moving" not in self._static:  # the obstacles are fixed: found once
            self._static["moving"] = tuple(o for o in self.obstacles if o.motion is not None)
        return self._static["moving"]

    def geometry(self, t: float = 0.0, inflated: bool = True) -> Geometry:
        """Primitive arrays of the world at time ``t``: inflated (sensed) or true shapes."""
        key = bool(inflated)
        if key not in self._static:
            st = self.static
            self._static[key] = Geometry.build(
                [o.shape for o in st], [o.margin if inflated else 0.0 for o in st]
            )
        mv = self.moving
        if not mv:
            return self._static[key]
        dyn = Geometry.build([o.at(t) for o in mv], [o.margin if inflated else 0.0 for o in mv])
        return Geometry.concat([self._static[key], dyn])

    def shapes_at(self, t: float = 0.0) -> list[Shape]:
        return [o.at(t) for o in self.obstacles]

    def extent(self, pad: float = 1.0) -> tuple[float, float, float, float]:
        """The bounds, or a box around every obstacle."""
        if self.bounds is not None:
            return self.bounds
        pts = []
        for o in self.obstacles:
            if isinstance(o.shape, Circle):
                c, r = np.asarray(o.shape.center), o.shape.radius + o.margin
                pts += [c - r, c + r]
            else:
                pts += [o.shape.vertices.min(0) - o.margin, o.shape.vertices.max(0) + o.margin]
        if not pts:
            return (-5.0, -5.0, 5.0, 5.0)
        p = np.array(pts)
        lo, hi = p.min(0) - pad, p.max(0) + pad
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    # ---------------------------------------------------------------------------- builders
    @staticmethod
    def from_shapes(
        shapes: Sequence[Shape], margin: float = 0.0, bounds: tuple | None = None
    ) -> World:
        return World(tuple(Obstacle(s, margin) for s in shapes), bounds)

    @staticmethod
    def from_occupancy(
        grid: np.ndarray,
        resolution: float,
        origin: Sequence[float] = (0.0, 0.0),
        margin: float = 0.0,
    ) -> World:
        """A world of boxes from an occupancy grid.

        ``grid[r, c]`` true means occupied; cell (r, c) spans x ∈ origin_x + [c, c + 1)·res and
        y ∈ origin_y + [r, r + 1)·res (row = y, the image convention of ROS maps). Runs of
        occupied cells along each row are merged, then identical runs on consecutive rows are
        merged into one box, so a solid block costs four segments rather than four per cell.
        """
        occ = np.asarray(grid).astype(bool)
        boxes: list[tuple[int, int, int, int]] = []  # r0, r1 (exclusive), c0, c1 (exclusive)
        open_runs: dict[tuple[int, int], int] = {}
        for r in range(occ.shape[0] + 1):
            row = occ[r] if r < occ.shape[0] else np.zeros(occ.shape[1], dtype=bool)
            padded = np.concatenate([[False], row, [False]])
            edges = np.flatnonzero(padded[1:] != padded[:-1])
            runs = set(zip(edges[0::2].tolist(), edges[1::2].tolist()))
            for run in list(open_runs):
                if run not in runs:
                    boxes.append((open_runs.pop(run), r, run[0], run[1]))
            for run in runs:
                open_runs.setdefault(run, r)
        ox, oy = float(origin[0]), float(origin[1])
        shapes = [
            rectangle(
                (ox + (c0 + c1) / 2 * resolution, oy + (r0 + r1) / 2 * resolution),
                ((c1 - c0) * resolution, (r1 - r0) * resolution),
            )
            for r0, r1, c0, c1 in boxes
        ]
        h, w = occ.shape
        return World(
            tuple(Obstacle(s, margin) for s in shapes),
            (ox, oy, ox + w * resolution, oy + h * resolution),
        )


__all__ = [
    "MOTIONS",
    "Circle",
    "Linear",
    "Loop",
    "Motion",
    "MotionModel",
    "Obstacle",
    "Polygon",
    "World",
    "rectangle",
]
