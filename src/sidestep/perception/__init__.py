"""Perception on the robot's own range scans, shared by the controllers that need more than raw
hits: scan segmentation and covering circles (:mod:`.segments`), circle fits (:mod:`.circles`),
the range noise filtered where the scan declares one (:mod:`.scan_filter`),
and moving-obstacle tracks with their predicted positions (:mod:`.tracks`; a Kalman filter per
track, :mod:`.kalman`). Everything here
reads a :class:`~sidestep.sensors.range.Scan` and a pose, never the world.

Layer: above sensors and planning. May import: core, world, robot, sensors, planning.
"""

from __future__ import annotations

from .circles import fit_circles, split_pairs
from .kalman import KalmanTracker
from .scan_filter import denoise, median_ranges
from .segments import scan_circles, scan_clusters
from .tracks import (
    MovingObstacles,
    ObstacleTracker,
    Tracks,
    contact_time,
    poly_acceleration,
    poly_velocity,
    slope,
    turn_rate,
    with_hits,
)

__all__ = [
    "KalmanTracker",
    "MovingObstacles",
    "ObstacleTracker",
    "Tracks",
    "contact_time",
    "denoise",
    "fit_circles",
    "median_ranges",
    "poly_acceleration",
    "poly_velocity",
    "scan_circles",
    "scan_clusters",
    "slope",
    "split_pairs",
    "turn_rate",
    "with_hits",
]
