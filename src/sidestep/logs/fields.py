"""What the recorders share: the LaserScan fields of a scan (:class:`ScanFields`) and how many
candidate arcs a step draws (``MAX_ARCS`` of ``ARC_POINTS`` points each)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..sensors.range import Scan

MAX_ARCS = 16  # candidate arcs drawn per step (the velocity grid subsampled)
ARC_POINTS = 4


class ScanFields:
    """The float32 LaserScan fields of scans, the beam-angle header worked out once per
    angle array (a sensor's beams do not change between its scans)."""

    def __init__(self) -> None:
        self._angles: np.ndarray | None = None
        self._header: dict[str, Any] = {}

    def __call__(self, scan: Scan) -> dict[str, Any]:
        from ..ros2.messages import laserscan_fields

        a = scan.angles
        if (
            self._angles is not None
            and (
                a is self._angles
                or (a.shape == self._angles.shape and np.array_equal(a, self._angles))
            )
            and self._header["range_max"] == np.float32(scan.max_range)
        ):
            ranges = np.where(scan.hit, scan.ranges, np.inf).astype(np.float32)
            return {**self._header, "ranges": ranges}
        f = laserscan_fields(scan, float32=True)
        self._angles, self._header = a, {k: v for k, v in f.items() if k != "ranges"}
        return f


__all__ = ["ARC_POINTS", "MAX_ARCS", "ScanFields"]
