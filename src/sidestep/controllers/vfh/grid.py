"""The histogram grid of the VFH family (Borenstein & Koren 1991): certainty values c_ij updated
from every range reading and kept in memory as the robot moves, on a fixed square that scrolls
with the robot so that the memory is bounded."""

from __future__ import annotations

import numpy as np

from ...sensors.range import Scan


class HistogramGrid:
    """The histogram grid C: ``size`` × ``size`` cells of ``cell_size`` m holding certainty
    values in [0, c_max]. It scrolls with the robot by whole cells (what falls off is forgotten),
    so the memory is fixed whatever the distance travelled."""

    def __init__(
        self,
        cell_size: float,
        size: int,
        increment: float,
        decrement: float,
        c_max: float,
        recentre_distance: float,
    ) -> None:
        self.cell_size = cell_size
        self.size = size
        self.increment, self.decrement, self.c_max = increment, decrement, c_max
        self.recentre_distance = recentre_distance
        self.cv = np.zeros((size, size))
        self.origin = np.zeros(2)  # world position of the corner of cell (0, 0)
        self._centred = False

    @property
    def centre(self) -> np.ndarray:
        return self.origin + 0.5 * self.size * self.cell_size

    def recentre(self, xy: np.ndarray) -> None:
        """Scroll so that ``xy`` lies in the middle cell once it strays ``recentre_distance``."""
        if self._centred and np.max(np.abs(xy - self.centre)) < self.recentre_distance:
            return
        cs, n = self.cell_size, self.size
        new_origin = np.floor(xy / cs - 0.5 * n) * cs
        shift = np.rint((new_origin - self.origin) / cs).astype(int)
        if not self._centred or np.any(np.abs(shift) >= n):
            self.cv[:] = 0.0
        else:
            old = self.cv
            self.cv = np.zeros_like(old)
            sx, sy = int(shift[0]), int(shift[1])
            src_x = slice(max(sx, 0), n + min(sx, 0))
            dst_x = slice(max(-sx, 0), n + min(-sx, 0))
            src_y = slice(max(sy, 0), n + min(sy, 0))
            dst_y = slice(max(-sy, 0), n + min(-sy, 0))
            self.cv[dst_x, dst_y] = old[src_x, src_y]
        self.origin = new_origin
        self._centred = True

    def _samples(self, max_range: float) -> np.ndarray:
        """Distances (m) of the samples along a beam: every 0.7 cell from 0.35 cell up to
        ``max_range`` (made once per range)."""
        if getattr(self, "_s_range", None) != max_range:
            step = 0.7 * self.cell_size
            self._s, self._s_range = np.arange(0.5 * step, max_range, step), max_range
        return self._s

    def update(self, pose: np.ndarray, scan: Scan) -> None:
        """Fold one scan in: the beams' free cells lose ``decrement``, their return cells gain
        ``increment`` (each cell once per scan), all clipped to [0, c_max]."""
        self.recentre(pose[:2])
        n, cs = self.size, self.cell_size
        a = pose[2] + scan.angles
        cos, sin = np.cos(a) / cs, np.sin(a) / cs
        # pose in cell units; samples every 0.7 cell along each beam, up to a cell before its return
        gx, gy = (pose[0] - self.origin[0]) / cs, (pose[1] - self.origin[1]) / cs
        s = self._samples(scan.max_range)
        # samples no beam keeps, and those beyond the grid's farthest corner (+ a cell), are
        # left out: the cells updated are the same, in the same order
        reach = cs * (np.hypot(max(gx, n - gx), max(gy, n - gy)) + 1.0)
        s = s[: int(np.searchsorted(s, min(np.max(scan.ranges) - cs, reach)))]
        fx = np.multiply.outer(cos, s)
        fx += gx
        fy = np.multiply.outer(sin, s)
        fy += gy
        keep = s[None, :] < (scan.ranges[:, None] - cs)
        keep &= (fx >= 0) & (fx < n) & (fy >= 0) & (fy < n)
        idx = fx[keep].astype(np.int64) * n + fy[keep].astype(np.int64)
        flat = self.cv.reshape(-1)
        flat[idx] = np.maximum(flat[idx] - self.decrement, 0.0)
        hit = scan.hit
        if np.any(hit):
            hx = gx + cos[hit] * scan.ranges[hit]
            hy = gy + sin[hit] * scan.ranges[hit]
            inside = (hx >= 0) & (hx < n) & (hy >= 0) & (hy < n)
            idx = hx[inside].astype(np.int64) * n + hy[inside].astype(np.int64)
            flat[idx] = np.minimum(flat[idx] + self.increment, self.c_max)

    def active_cells(self, xy: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """The active window around ``xy``: offsets (K, 2) of the occupied cell centres from
        ``xy`` and their certainty values (K,), for the cells within ``radius``."""
        cs, n = self.cell_size, self.size
        c = np.floor((xy - self.origin) / cs).astype(int)
        w = int(np.ceil(radius / cs)) + 1
        x0, x1 = max(c[0] - w, 0), min(c[0] + w + 1, n)
        y0, y1 = max(c[1] - w, 0), min(c[1] + w + 1, n)
        if x0 >= x1 or y0 >= y1:
            return np.zeros((0, 2)), np.zeros(0)
        sub = self.cv[x0:x1, y0:y1]
        ii, jj = np.nonzero(sub)
        off = np.stack([(ii + x0 + 0.5) * cs, (jj + y0 + 0.5) * cs], axis=1) + (self.origin - xy)
        keep = (off[:, 0] ** 2 + off[:, 1] ** 2) <= radius * radius
        return off[keep], sub[ii[keep], jj[keep]]


__all__ = ["HistogramGrid"]
