"""A bag's messages as read, checked and converted: :class:`BagData`, what every reader (the
rosbag2 one in :mod:`.bag`, the Foxglove one in :mod:`.foxglove_read`) returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.errors import SidestepError
from ..sensors.range import Scan


class BagError(SidestepError):
    """A bag that cannot be replayed; names the bag, the topic and the problem."""


@dataclass(eq=False)
class BagData:
    """One robot's messages of a bag, checked and converted (times in s, stamps in ns)."""

    path: str
    topics: dict[str, str]  # the topics read: scan, odom, cmd, goal -> name ('' when absent)
    scan_ns: np.ndarray  # (n,) int
    scans: list[Scan]
    odom_ns: np.ndarray  # (m,) int
    odom_pose: np.ndarray  # (m, 3)
    odom_twist: np.ndarray  # (m, 2)
    cmd_ns: np.ndarray  # (c,) int
    cmd: np.ndarray  # (c, 2) [v, ω]
    goal: np.ndarray | None
    meta: dict[str, Any] = field(default_factory=dict)  # what a sidestep recording adds
    scan_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # scan frame in the base frame
    note: str = ""  # how the scan frame was placed, when it is not the base frame

    @property
    def scan_t(self) -> np.ndarray:
        return self.scan_ns / 1e9

    @property
    def duration(self) -> float:
        return float(self.scan_ns[-1] - self.scan_ns[0]) / 1e9 if len(self.scan_ns) else 0.0


def _increasing(ns: list[int], where: str) -> np.ndarray:
    a = np.asarray(ns, dtype=np.int64)
    d = np.diff(a)
    if (d <= 0).any():
        k = int(np.argmax(d <= 0)) + 1
        what = "repeats the stamp of" if d[k - 1] == 0 else "is stamped before"
        raise BagError(f"{where}: message {k} (t={a[k] / 1e9:.9f} s) {what} message {k - 1}")
    return a


__all__ = ["BagData", "BagError"]
