"""Logs in, recordings out: replay a robot's bag through any controller, record runs for
Foxglove or as ROS 2 bags (the ``logs`` extra: ``rosbags``, ``foxglove-sdk``, ``mcap``).

- :func:`replay` runs a controller open loop on each scan of a ROS 2 (sqlite3 or MCAP) or
  ROS 1 bag, or of a sidestep Foxglove MCAP, with the odometry interpolated to the scan's
  stamp (``sidestep replay``);
- :class:`Recorder` and :func:`record_episodes` write a run as a Foxglove MCAP or a rosbag2
  (``sidestep run --record FILE``);
- :class:`LaserScanRangeFinder` simulates a scan as its LaserScan message holds it.

Importing this package imports none of the optional libraries; each is imported where used.

Layer: an adapter above plot and ros2 (whose message conversions it shares). May import:
every layer up to scenarios, plot, ros2.messages.
"""

from __future__ import annotations

from .bag import BagData, BagError, read_bag
from .odometry import interpolate_odometry
from .record import FORMATS, Recorder, record_episodes
from .replay import ReplayResult, replay, write_outputs
from .sensor import LaserScanRangeFinder

__all__ = [
    "FORMATS",
    "BagData",
    "BagError",
    "LaserScanRangeFinder",
    "Recorder",
    "ReplayResult",
    "interpolate_odometry",
    "read_bag",
    "record_episodes",
    "replay",
    "write_outputs",
]
