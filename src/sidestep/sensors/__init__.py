"""What a robot measures: range finders (a lidar or a sonar ring: :class:`Scan`, exact ray
casting, noise and dropouts) and proximity sensors (the nearest point of each obstacle),
registered by name in :data:`~sidestep.sensors.base.SENSORS` over the
:class:`~sidestep.sensors.base.SensorModel` protocol.

May import: :mod:`sidestep.core`, :mod:`sidestep.world`.
"""

from __future__ import annotations

from .base import SENSORS, SensorModel, sensor_for_key
from .range import Proximity, ProximitySensor, RangeFinder, Scan, ScanBatch, Sensor

__all__ = [
    "SENSORS",
    "Proximity",
    "ProximitySensor",
    "RangeFinder",
    "Scan",
    "ScanBatch",
    "Sensor",
    "SensorModel",
    "sensor_for_key",
]
