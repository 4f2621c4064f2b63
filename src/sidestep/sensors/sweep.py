"""A scanner with its own clock: time-stamped sweeps and the motion distortion of a rotating
one.

A range finder with ``rate`` f (Hz) completes a sweep every T = 1/f s, at t = m·T; the
controller stepping at t is handed the latest sweep completed by t, stamped with that time
(a scanner slower than the control loop hands the same scan to several steps; a faster one
has swept several times, of which only the latest is read).

A rotating scanner fires its beams one after another while the mirror turns at 2π/T rad/s, in
the order of its beam angles (counter-clockwise, as the Hokuyo URG/UTM series: Hokuyo, *SCIP
2.0 communication protocol specification* C-42-03320B, §5, "the scanner rotates in an
anti-clockwise direction"). The beam at angle a_i of a sweep completed at t_s is fired at

    t_i = t_s − T (a_last − a_i) / 2π

from the pose x(t_i) the robot had then, along the world bearing θ(t_i) + a_i, while the scan
reports it at the robot-frame angle a_i: a robot that moves during the sweep sees the world
distorted (the effect that lidar odometry "de-skews"; Zhang & Singh, *LOAM: Lidar Odometry and
Mapping in Real-time*, RSS 2014, §V). The poses between the simulator's samples are
interpolated linearly (θ unwrapped).
"""

from __future__ import annotations

import math

import numpy as np

from ..world.geometry import Geometry
from ..world.raycast import cast_rays
from .range import RangeFinder, Scan


def latest_sweep(rate: float, t: float) -> float:
    """The completion time (s) of the latest sweep at ``rate`` (Hz) done by ``t``."""
    return math.floor(t * rate + 1e-9) / rate


def beam_times(sensor: RangeFinder, stamp: float) -> np.ndarray:
    """The firing time (s) of each beam of ``sensor``'s sweep completed at ``stamp``."""
    assert sensor.rate is not None, "a sweep has a rate"
    a = sensor.angles
    return stamp - (a[-1] - a) / (2 * math.pi * sensor.rate)


def poses_at(times: np.ndarray, states: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The poses (len(t), 3) at times ``t`` of a trajectory sampled at ``times`` (M,) as
    ``states`` (M, 3): linear in x, y and the unwrapped θ, held beyond its ends."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    th = np.unwrap(states[:, 2])
    out = np.column_stack(
        [
            np.interp(t, times, states[:, 0]),
            np.interp(t, times, states[:, 1]),
            np.interp(t, times, th),
        ]
    )
    out[:, 2] = np.arctan2(np.sin(out[:, 2]), np.cos(out[:, 2]))
    return out


def cast_sweep(
    sensor: RangeFinder,
    geom: Geometry,
    poses: np.ndarray,
    stamp: float,
    rng: np.random.Generator | None = None,
    agent_id: int = -1,
) -> Scan:
    """The scan of ``sensor`` whose beam i is cast from ``poses[i]`` (B, 3), stamped
    ``stamp``: every beam exactly from its own pose, then the sensor's noise and dropouts."""
    poses = np.asarray(poses, dtype=float)
    world = poses[:, 2] + sensor.angles
    own = None if agent_id < 0 else np.full(len(poses), agent_id)
    r = cast_rays(poses[:, :2], world, sensor.max_range, geom, own)[None]
    r, hit = sensor.degrade(r, rng)
    return Scan(sensor.angles, r[0], sensor.max_range, hit[0], stamp, sensor.noise_std)


__all__ = ["beam_times", "cast_sweep", "latest_sweep", "poses_at"]
