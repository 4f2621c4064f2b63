"""What a controller sees — an :class:`Observation` — and the one function that builds it.

Every producer of observations (the simulator, one robot at a time or a batch, a ROS 2 node,
a log replay, the learning environments) calls :func:`observe` (or :func:`observe_batch` for
N robots at one time), so a controller gets the same fields, with the same defaults, whoever
produced them:

    Observation(t, pose, velocity, goal, dt, goal_tolerance,
                scan      = the reading named ``scan``, else the first range scan   if needed
                proximity = the first proximity reading                             if needed
                map       = the prior map                                           if needed
                obstacles = the moving obstacles' true states (ground truth)         if needed,
                plant     = what the robot's plant declares of itself (:class:`PlantModel`),
                pose_stamp = the time of the pose estimate)

"if needed": a controller sees only what its :attr:`Controller.needs
<sidestep.controllers.base.Controller.needs>` declares. ``goal_tolerance`` defaults to
:data:`GOAL_TOLERANCE` everywhere (a scenario's agent, a ROS node's setting or a replay's
argument gives its own). ``obstacles`` is the simulator's own knowledge, not a sensor's: the
centres, radii and velocities of the moving discs (:func:`sidestep.sim.sense.moving_states`),
for a controller asked to plan on ground truth — the comparison point that separates what
tracking loses from what planning loses; no robot has it, and other producers leave it None.
``plant`` is what a robot's description tells its controller (as Navigation2's controllers are
given their robot's parameters): the command latency and the actuators' limits; the ideal loop
gives none. ``pose_stamp`` is the estimate's own time (a ROS pose's header stamp): the
estimate is ``t − pose_stamp`` s old (None: it is of ``t``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, TypeGuard

import numpy as np

from ..perception import MovingObstacles
from ..sensors.range import Proximity, Scan, ScanBatch

GOAL_TOLERANCE = 0.1  # m: the goal counts as reached within this distance, unless told otherwise
INF = float("inf")


@dataclass(frozen=True)
class PlantModel:
    """What a robot's plant declares to its controller: a command computed at t applies at
    t + ``latency`` (s), one control period later still where ``charged`` (the computation's
    own time is paid, at least one step); the pose estimate is ``pose_delay`` s old; the
    velocity follows the command through a first-order lag ``time_constant`` (s) within the
    acceleration limits ``max_accel`` (m/s²), ``max_angular_accel`` (rad/s²) and the jerk
    limits, integrated in steps of ``substep`` (s) (:mod:`sidestep.robot.actuators`); the pose
    estimate's white noise has the standard deviations ``pose_noise_xy`` (m) and
    ``pose_noise_theta`` (rad), as a localiser declares its estimate's covariance."""

    latency: float = 0.0
    pose_delay: float = 0.0
    charged: bool = False
    time_constant: float = 0.0
    max_accel: float = INF
    max_angular_accel: float = INF
    max_jerk: float = INF
    max_angular_jerk: float = INF
    substep: float = 0.01
    pose_noise_xy: float = 0.0
    pose_noise_theta: float = 0.0

    def command_delay(self, dt: float) -> float:
        """When a command computed now applies (s from now), at a control period ``dt``."""
        return self.latency + (dt if self.charged else 0.0)

    @property
    def noisy(self) -> bool:
        """Whether the plant declares noise on the pose estimate: successive scans, each placed
        at its own estimate, then disagree on where a surface is."""
        return self.pose_noise_xy > 0 or self.pose_noise_theta > 0

    @property
    def late(self) -> bool:
        """Whether the plant declares any delay (the command's or the pose's)."""
        return self.latency > 0 or self.pose_delay > 0 or self.charged


@dataclass(frozen=True, eq=False)
class Observation:
    """What the robot knows at time ``t`` (s).

    ``pose`` [x, y, θ] (m, rad); ``velocity`` [v, ω] (m/s, rad/s), the last applied command in
    unicycle terms; ``goal`` [x, y]; ``goal_tolerance`` (m), the distance within which the goal
    counts as reached (the goal checker's, which Navigation2 also hands its controllers);
    ``scan`` from a RangeFinder, ``proximity`` from a ProximitySensor, ``map`` (a prior
    world or grid) and ``obstacles`` (the moving discs' true states, ground truth; their
    ``moving_hits`` empty) when the controller declared them. Build one with :func:`observe`.
    """

    t: float
    pose: np.ndarray
    velocity: np.ndarray
    goal: np.ndarray
    dt: float = 0.1
    scan: Scan | None = None
    proximity: Proximity | None = None
    map: Any = None
    goal_tolerance: float = GOAL_TOLERANCE
    obstacles: MovingObstacles | None = None
    plant: PlantModel | None = None
    pose_stamp: float | None = None


@dataclass(frozen=True, eq=False)
class ObservationBatch:
    """The observations of N robots at one time ``t`` (s), side by side, for
    :meth:`Controller.compute_batch`: ``pose`` (N, 3), ``velocity`` (N, 2), ``goal`` (N, 2),
    ``goal_tolerance`` (N,), and ``scan`` (a :class:`~sidestep.sensors.range.ScanBatch` of the same
    range finder, or None). Row i is the :class:`Observation` ``observation(i)``. Build one
    with :func:`observe_batch`."""

    t: float
    pose: np.ndarray
    velocity: np.ndarray
    goal: np.ndarray
    dt: float = 0.1
    scan: ScanBatch | None = None
    goal_tolerance: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.pose)

    @property
    def tolerances(self) -> np.ndarray:
        """Each row's goal tolerance (N,) (m): :data:`GOAL_TOLERANCE` where none was given."""
        return (
            np.full(len(self), GOAL_TOLERANCE)
            if self.goal_tolerance is None
            else self.goal_tolerance
        )

    def observation(self, i: int) -> Observation:
        """Robot ``i``'s observation (copies of its rows), as :func:`observe` builds it."""
        scan = None if self.scan is None else {"scan": self.scan.scan(i)}
        return observe(
            self.t,
            self.pose[i],
            self.velocity[i],
            self.goal[i],
            self.dt,
            scan,
            goal_tolerance=float(self.tolerances[i]),
        )


def _is_mapping(readings: Any) -> TypeGuard[Mapping[str, Any]]:
    # a dict (what the simulator hands) without the ABC's slower isinstance check
    return type(readings) is dict or isinstance(readings, Mapping)


def _values(readings: Mapping[str, Any] | Iterable[Any] | None) -> Iterable[Any]:
    if readings is None:
        return ()
    return readings.values() if _is_mapping(readings) else readings


def scan_of(readings: Mapping[str, Any] | Iterable[Any] | None) -> Scan | None:
    """The scan a controller reads among a robot's ``readings`` (by sensor name, or a
    sequence): the one named ``scan``, else the first :class:`~sidestep.sensors.range.Scan`."""
    scan = readings.get("scan") if _is_mapping(readings) else None
    if scan is None:
        scan = next((v for v in _values(readings) if isinstance(v, Scan)), None)
    return scan


def proximity_of(readings: Mapping[str, Any] | Iterable[Any] | None) -> Proximity | None:
    """The first :class:`~sidestep.sensors.range.Proximity` reading among ``readings``."""
    return next((v for v in _values(readings) if isinstance(v, Proximity)), None)


def observe(
    t: float,
    pose: Any,
    velocity: Any,
    goal: Any,
    dt: float,
    readings: Mapping[str, Any] | Iterable[Any] | None = None,
    *,
    needs: Iterable[str] | None = None,
    goal_tolerance: float = GOAL_TOLERANCE,
    map: Any = None,
    obstacles: MovingObstacles | None = None,
    plant: PlantModel | None = None,
    pose_stamp: float | None = None,
) -> Observation:
    """The :class:`Observation` at time ``t`` (s) of a robot at ``pose`` [x, y, θ] moving at
    ``velocity`` [v, ω] toward ``goal`` [x, y], stepped every ``dt`` s (float copies of the
    arrays: the observation is the producer's no more).

    ``readings``: the robot's sensor readings, by sensor name (or a sequence of them): the
    scan is the one named ``scan``, else the first :class:`~sidestep.sensors.range.Scan`; the
    proximity reading the first :class:`~sidestep.sensors.range.Proximity`. ``needs``: what
    the controller declares it reads (``scan``, ``proximity``, ``map``, ``obstacles``); the
    observation holds only those (None: whatever is given). ``plant``: what the robot's plant
    declares (:class:`PlantModel`; None: the ideal loop); ``pose_stamp``: the time (s) of the
    pose estimate (None: ``t``)."""
    scan, prox = scan_of(readings), proximity_of(readings)
    if needs is not None:
        needs = frozenset(needs)
        scan = scan if "scan" in needs else None
        prox = prox if "proximity" in needs else None
        map = map if "map" in needs else None
        obstacles = obstacles if "obstacles" in needs else None
    return Observation(
        t=t,
        pose=np.array(pose, dtype=float),
        velocity=np.array(velocity, dtype=float),
        goal=np.array(goal, dtype=float),
        dt=dt,
        scan=scan,
        proximity=prox,
        map=map,
        goal_tolerance=float(goal_tolerance),
        obstacles=obstacles,
        plant=plant,
        pose_stamp=pose_stamp,
    )


def observe_batch(
    t: float,
    pose: np.ndarray,
    velocity: np.ndarray,
    goal: np.ndarray,
    dt: float,
    scan: ScanBatch | None = None,
    goal_tolerance: float | np.ndarray = GOAL_TOLERANCE,
) -> ObservationBatch:
    """The :class:`ObservationBatch` of N robots at time ``t`` (s): ``pose`` (N, 3),
    ``velocity`` (N, 2), ``goal`` (N, 2), their one range finder's ``scan`` (or None) and each
    one's ``goal_tolerance`` (m; one number for all, or (N,)). Row i equals :func:`observe` of
    robot i's values."""
    n = len(pose)
    tol = np.broadcast_to(np.asarray(goal_tolerance, dtype=float), (n,)).copy()
    return ObservationBatch(
        t=t, pose=pose, velocity=velocity, goal=goal, dt=dt, scan=scan, goal_tolerance=tol
    )


__all__ = [
    "GOAL_TOLERANCE",
    "Observation",
    "ObservationBatch",
    "PlantModel",
    "observe",
    "observe_batch",
    "proximity_of",
    "scan_of",
]
