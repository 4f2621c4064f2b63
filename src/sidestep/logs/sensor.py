"""A range finder whose scans are what its LaserScan messages carry.

A real robot's controller reads the driver's ``sensor_msgs/msg/LaserScan``: float32 ranges and
float32 ``angle_min`` / ``angle_increment``. :class:`LaserScanRangeFinder` casts its beams as
:class:`~sidestep.sensors.RangeFinder` does and hands the controller the scan that message
holds (:func:`sidestep.messages.scan_as_sent`), so a run recorded as a bag and replayed gives
the controller the very same numbers (the round trip of ``tests/test_logs.py``).
"""

from __future__ import annotations

import numpy as np

from ..geometry import Geometry
from ..messages import scan_as_sent
from ..params import params_model
from ..sensors import RangeFinder, Scan


@params_model
class LaserScanRangeFinder(RangeFinder):
    """:class:`~sidestep.sensors.RangeFinder` with float32 message fields (ranges off by at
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
