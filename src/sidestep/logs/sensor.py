"""A range finder whose scans are what its LaserScan messages carry.

A real robot's controller reads the driver's ``sensor_msgs/msg/LaserScan``: float32 ranges and
float32 ``angle_min`` / ``angle_increment``. :class:`LaserScanRangeFinder` casts its beams as
:class:`~sidestep.sensors.range.RangeFinder` does and hands the controller the scan that message
holds (:func:`sidestep.ros2.messages.scan_as_sent`), so a run recorded as a bag and replayed gives
the controller the very same numbers (the round trip of ``tests/logs/test_logs.py``).
"""

from __future__ import annotations

import numpy as np

from ..core.params import params_model
from ..ros2.messages import scan_as_sent
from ..sensors.range import RangeFinder, Scan
from ..world.geometry import Geometry


@params_model
class LaserScanRangeFinder(RangeFinder):
    """:class:`~sidestep.sensors.range.RangeFinder` with float32 message fields (ranges off by at
    most half a float32 ulp, about 1e-7 m; beam angles by about 1.5e-7 rad)."""

    def measure_batch(
        self,
        geom: Geometry,
        poses: np.ndarray,
        rng: np.random.Generator | None = None,
        agent_ids: list[int] | np.ndarray | None = None,
    ) -> list[Scan]:
        return [scan_as_sent(s) for s in super().measure_batch(geom, poses, rng, agent_ids)]


__all__ = ["LaserScanRangeFinder"]
