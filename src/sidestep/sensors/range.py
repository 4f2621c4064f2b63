"""Sensors: what a robot perceives of the world. No sensor holds a reference to a robot.

``RangeFinder`` is a sonar ring or a lidar (Mitjans 2014's sonar: 72 beams over 360°, range 1.5);
``ProximitySensor`` returns the closest point of every obstacle within range (Mitjans 2014's
``minSense``). Both see other agents as discs, and the inflated (safety-contour) shapes.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np
from pydantic import model_validator

from ..core.params import param, params_model
from ..world.geometry import Geometry, closest_points
from ..world.obstacles import World
from ..world.raycast import cast_scan
from .base import SENSORS, SensorModel


@dataclass(frozen=True, eq=False)
class Scan:
    """A range scan: robot-frame beam ``angles`` (rad), ``ranges`` (m), ``max_range`` (m), and
    ``hit`` flags; a beam that hits nothing (or drops out) reads ``max_range`` with hit False.
    ``stamp`` (s): when the sweep was completed, for a range finder with its own ``rate``
    (None: taken at the observation's time). ``noise_std`` (m): the standard deviation of the
    range noise the range finder declares (its ``noise_std``; 0: exact ranges), for a filter
    that allows for it (:mod:`sidestep.perception.scan_filter`)."""

    angles: np.ndarray
    ranges: np.ndarray
    max_range: float
    hit: np.ndarray
    stamp: float | None = None
    noise_std: float = 0.0

    def points(self, pose: np.ndarray | None = None, hits_only: bool = True) -> np.ndarray:
        """Return points in the robot frame, or in the world frame when ``pose`` is given."""
        a, r = self.angles, self.ranges
        if hits_only:
            a, r = a[self.hit], r[self.hit]
        if pose is not None:
            a = a + pose[2]
            return np.stack([pose[0] + r * np.cos(a), pose[1] + r * np.sin(a)], axis=1)
        return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


@dataclass(frozen=True, eq=False)
class ScanBatch:
    """The scans of N robots with the same range finder, side by side: robot-frame beam
    ``angles`` (B,), ``ranges`` (N, B) and ``hit`` (N, B), ``max_range`` (m), and the range
    finder's declared ``noise_std`` (m). Row i is the :class:`Scan` ``scan(i)``; the arrays are
    never changed after the cast."""

    angles: np.ndarray
    ranges: np.ndarray
    max_range: float
    hit: np.ndarray
    noise_std: float = 0.0

    def __len__(self) -> int:
        return len(self.ranges)

    def scan(self, i: int) -> Scan:
        """Robot ``i``'s scan (its rows, not copies)."""
        return Scan(
            self.angles, self.ranges[i], self.max_range, self.hit[i], noise_std=self.noise_std
        )

    def scans(self) -> list[Scan]:
        return [
            Scan(self.angles, r, self.max_range, h, noise_std=self.noise_std)
            for r, h in zip(self.ranges, self.hit)
        ]

    def take(self, rows: np.ndarray) -> ScanBatch:
        """The scans of ``rows`` (in that order)."""
        return ScanBatch(
            self.angles, self.ranges[rows], self.max_range, self.hit[rows], self.noise_std
        )


@dataclass(frozen=True, eq=False)
class Proximity:
    """Closest ``points`` (K, 2, world frame) and ``distances`` (K,) of the obstacles in range;
    ``ids`` are obstacle indices (agents come after the world's obstacles)."""

    points: np.ndarray
    distances: np.ndarray
    ids: np.ndarray


def _geometry(world: World | Geometry, t: float) -> Geometry:
    return world.geometry(t) if isinstance(world, World) else world


@SENSORS.register
@params_model
class RangeFinder(SensorModel):
    """A ring of ``n_beams`` range beams over ``fov`` rad centred on the heading.

    ``max_range`` (m); Gaussian range noise of ``noise_std`` (m); each beam drops out with
    probability ``dropout`` (it then reads ``max_range`` with no hit). Ranges are cast exactly.

    ``rate`` (Hz) gives the scanner its own clock beside the control loop: a sweep is completed
    every 1/rate s and the controller is handed the latest one, time-stamped
    (:mod:`sidestep.sensors.sweep`); ``sweep`` casts each beam of a rotating scanner from the
    pose the robot had when that beam was fired (the motion distortion of a sweep). Both off
    (the default): every control step casts an instantaneous scan from the pose of that step.
    """

    n_beams: int = param(72, "number of beams", ge=1, le=100_000)
    fov: float = param(
        2 * np.pi,
        "field of view centred on the heading (rad), at most 2π",
        gt=0,
        le=2 * np.pi + 1e-12,
    )
    max_range: float = param(1.5, "range (m): a beam that hits nothing reads this", gt=0)
    noise_std: float = param(0.0, "standard deviation of Gaussian range noise (m)", ge=0)
    dropout: float = param(0.0, "probability that a beam returns nothing", ge=0, le=1)
    rate: float | None = param(
        None, "scan rate (Hz): a sweep every 1/rate s; none: one scan per control step", gt=0
    )
    sweep: bool = param(
        False, "cast each beam from the pose at its own time within the sweep (needs rate)"
    )

    name: ClassVar[str] = "scan"
    reading: ClassVar[type] = Scan

    @model_validator(mode="after")
    def _sweep_has_rate(self) -> RangeFinder:
        if self.sweep and self.rate is None:
            raise ValueError("sweep: a sweep takes 1/rate s; give the scanner its rate (Hz)")
        return self

    def shape(self) -> dict[str, tuple[int | None, ...]]:
        return {"angles": (self.n_beams,), "ranges": (self.n_beams,), "hit": (self.n_beams,)}

    @cached_property
    def angles(self) -> np.ndarray:
        if self.fov >= 2 * np.pi - 1e-12:
            a = np.linspace(-np.pi, np.pi, self.n_beams, endpoint=False)
        elif self.n_beams == 1:
            a = np.zeros(1)
        else:
            a = np.linspace(-self.fov / 2, self.fov / 2, self.n_beams)
        a.setflags(write=False)
        return a

    def measure(
        self,
        world: World | Geometry,
        pose: np.ndarray,
        t: float = 0.0,
        rng: np.random.Generator | None = None,
        agent_id: int = -1,
    ) -> Scan:
        return self.measure_batch(_geometry(world, t), np.atleast_2d(pose), rng, [agent_id])[0]

    def measure_batch(
        self,
        geom: Geometry,
        poses: np.ndarray,
        rng: np.random.Generator | None = None,
        agent_ids: list[int] | np.ndarray | None = None,
    ) -> list[Scan]:
        """Scans from several poses at once (vectorised over sensors and beams)."""
        return self.cast_batch(geom, poses, rng, agent_ids).scans()

    def cast_batch(
        self,
        geom: Geometry,
        poses: np.ndarray,
        rng: np.random.Generator | None = None,
        agent_ids: list[int] | np.ndarray | None = None,
    ) -> ScanBatch:
        """The scans of :meth:`measure_batch` as one :class:`ScanBatch` (no per-robot objects):
        one cast of every beam from every pose, then the noise and the dropouts, drawn from
        ``rng`` in the same order."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        ids = None if agent_ids is None else np.asarray(agent_ids)
        r = cast_scan(poses[:, :2], poses[:, 2], self.angles, self.max_range, geom, ids)
        r, hit = self.degrade(r, rng)
        return ScanBatch(self.angles, r, self.max_range, hit, self.noise_std)

    def degrade(
        self, r: np.ndarray, rng: np.random.Generator | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Exact ranges ``r`` as the sensor returns them, and their hit flags: the range
        noise, then the dropouts, drawn from ``rng`` in that order (None: exact)."""
        hit = r < self.max_range
        if rng is not None and self.noise_std > 0:
            r = np.where(hit, r + rng.normal(0.0, self.noise_std, r.shape), r)
            r = np.clip(r, 0.0, self.max_range)
        if rng is not None and self.dropout > 0:
            drop = rng.random(r.shape) < self.dropout
            r = np.where(drop, self.max_range, r)
            hit = hit & ~drop
        return r, hit

    @property
    def timed(self) -> bool:
        """Whether the scanner keeps its own clock (``rate``) or sweeps (``sweep``)."""
        return self.rate is not None or self.sweep


@SENSORS.register
@params_model
class ProximitySensor(SensorModel):
    """The closest point of every obstacle within ``max_range`` (m) of the robot (Mitjans 2014's
    ``minSense``/``distPoly``). Not a physical sensor: an oracle of known obstacles."""

    max_range: float = param(np.inf, "range (m); inf: every obstacle", gt=0, allow_inf=True)

    name: ClassVar[str] = "proximity"
    reading: ClassVar[type] = Proximity

    def shape(self) -> dict[str, tuple[int | None, ...]]:
        return {"points": (None, 2), "distances": (None,), "ids": (None,)}

    def measure(
        self,
        world: World | Geometry,
        pose: np.ndarray,
        t: float = 0.0,
        rng: np.random.Generator | None = None,
        agent_id: int = -1,
    ) -> Proximity:
        geom = _geometry(world, t)
        d, c = closest_points(np.asarray(pose, dtype=float)[:2], geom)
        d, c = d[0], c[0]
        keep = np.isfinite(d) & (d <= self.max_range)
        if agent_id >= 0 and len(geom.circles):
            own = geom.circle_owner[geom.circle_agent == agent_id]
            keep[own] = False
        ids = np.flatnonzero(keep)
        return Proximity(c[ids], d[ids], ids)


Sensor = RangeFinder | ProximitySensor

__all__ = ["Proximity", "ProximitySensor", "RangeFinder", "Scan", "ScanBatch", "Sensor"]
