"""What a robot measures: range finders (a lidar or a sonar ring: :class:`Scan`, exact ray
casting, noise and dropouts) and proximity sensors (the nearest point of each obstacle).

May import: :mod:`sidestep.core`, :mod:`sidestep.world`.
"""

from __future__ import annotations

from .range import Proximity, ProximitySensor, RangeFinder, Scan, ScanBatch, Sensor

__all__ = ["Proximity", "ProximitySensor", "RangeFinder", "Scan", "ScanBatch", "Sensor"]
