"""The elastic band's update (Quinlan & Khatib, "Elastic bands: connecting path planning and
control", ICRA 1993): attach the robot, deform colliding bubbles sideways out of an obstacle,
relax the interior bubbles under the contraction and repulsion forces

    f_c,i = k_c ( (b_{i−1} − b_i)/‖b_{i−1} − b_i‖ + (b_{i+1} − b_i)/‖b_{i+1} − b_i‖ )
    f_r,i = k_r (ρ_0 − ρ_i) ∂ρ/∂b   if ρ_i < ρ_0,   0 otherwise,

insert bubbles where neighbours stop overlapping and delete those whose neighbours overlap
without them, every step vectorised over bubbles. :class:`ElasticBand` is the part of
:class:`~.bubble_band.BubbleBand` that moves the bubbles; the free radius ρ(b)
(``bubble_radius``) is the controller's, read from its distance field.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 1e-12)


class ElasticBand:
    """The band's bubbles ``band`` (N, 2) and radii ``radii`` (N,) and their update; the class
    mixing it in supplies ``params``, ``bubble_radius``, ``_samples`` and ``_robot_heading``."""

    if TYPE_CHECKING:
        params: Any  # the controller's BubbleBandParams (not imported: bubble_band imports this)
        band: Any  # (N, 2); None in the controller until a path is planned
        radii: np.ndarray
        f_c: np.ndarray
        f_r: np.ndarray
        deformations: int
        _deformed: bool
        _head_fixed: bool
        _samples: np.ndarray | None
        _robot_heading: float | None

        def bubble_radius(self, b: np.ndarray, heading: np.ndarray | None = None) -> np.ndarray: ...

    def _headings(self, band: np.ndarray) -> np.ndarray | None:
        if self._samples is None:
            return None
        d = np.empty_like(band)
        d[1:-1] = band[2:] - band[:-2]
        d[0] = band[1] - band[0] if len(band) > 1 else (1.0, 0.0)
        d[-1] = band[-1] - band[-2] if len(band) > 1 else (1.0, 0.0)
        th = np.arctan2(d[:, 1], d[:, 0])
        if self._robot_heading is not None:
            th[0] = self._robot_heading
        return th

    def _radius_gradient(self, b: np.ndarray, heading: np.ndarray | None) -> np.ndarray:
        """∂ρ/∂b by central differences of the field, one cell either side."""
        h = self.params.resolution
        off = np.array([[h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h]])
        pts = (b[:, None, :] + off[None]).reshape(-1, 2)
        hd = None if heading is None else np.repeat(heading, 4)
        r = self.bubble_radius(pts, hd).reshape(-1, 4)
        return np.stack([r[:, 0] - r[:, 1], r[:, 2] - r[:, 3]], axis=1) / (2 * h)

    def _attach(self, p: np.ndarray) -> None:
        """Drop the bubbles the robot has passed and put the robot's own bubble at the head."""
        band, rho = self.band, self.radii
        inside = np.flatnonzero(np.linalg.norm(band - p, axis=1) < rho)
        if len(inside):
            band, rho = band[inside[-1] :], rho[inside[-1] :]
        hd = None if self._robot_heading is None else np.array([self._robot_heading])
        rp = self.bubble_radius(p[None], hd)[0]
        if rp > self.params.rho_min and len(band) > 1:
            band, rho = np.vstack([p, band]), np.concatenate([[rp], rho])
        self.band, self.radii = band, rho
        self._head_fixed = rp > self.params.rho_min

    def _deform(self) -> bool:
        """Push every run of colliding interior bubbles sideways out of the obstacle, the whole
        run to the side that needs the smaller push; False when some run cannot be freed."""
        p = self.params
        band, rho = self.band, self.radii
        bad = rho <= p.rho_min
        bad[0] = bad[0] and not self._head_fixed
        bad[-1] = False
        if not bad.any():
            return True
        idx = np.flatnonzero(bad)
        prev = band[np.maximum(idx - 1, 0)]
        nxt = band[np.minimum(idx + 1, len(band) - 1)]
        t = _unit(nxt - prev)
        n = np.stack([-t[:, 1], t[:, 0]], axis=1)
        k = np.arange(1, int(np.ceil(p.max_deformation / p.resolution)) + 1) * p.resolution
        sides = np.array([1.0, -1.0])
        cand = (
            band[idx][:, None, None, :]
            + sides[None, :, None, None] * k[None, None, :, None] * n[:, None, None, :]
        )
        hd = None if self._samples is None else np.repeat(np.arctan2(t[:, 1], t[:, 0]), 2 * len(k))
        r = self.bubble_radius(cand.reshape(-1, 2), hd).reshape(len(idx), 2, len(k))
        ok = r > 2 * p.rho_min
        first = np.where(ok.any(axis=2), ok.argmax(axis=2), len(k))  # (n_bad, 2)
        run = np.concatenate([[0], np.cumsum(np.diff(idx) > 1)])
        starts = np.flatnonzero(np.r_[True, np.diff(run) > 0])
        worst = np.maximum.reduceat(first, starts, axis=0)  # (runs, 2)
        side = worst.argmin(axis=1)
        if np.any(worst[np.arange(len(side)), side] >= len(k)):
            return False
        s = side[run]
        j = first[np.arange(len(idx)), s]
        band = band.copy()
        rho = rho.copy()
        band[idx] = cand[np.arange(len(idx)), s, j]
        rho[idx] = r[np.arange(len(idx)), s, j]
        self.band, self.radii = band, rho
        self.deformations += 1
        self._deformed = True
        return True

    def _relax(self) -> None:
        """One relaxation iteration of every interior bubble under f_c + f_r."""
        p = self.params
        band, rho = self.band, self.radii
        if len(band) < 3:
            return
        i = np.arange(1, len(band) - 1)  # the head (the robot) and the goal stay put
        prev, b, nxt = band[i - 1], band[i], band[i + 1]
        f_c = p.k_c * (_unit(prev - b) + _unit(nxt - b))
        hd = self._headings(band)
        hdi = None if hd is None else hd[i]
        grad = self._radius_gradient(b, hdi)
        f_r = p.k_r * np.maximum(0.0, p.rho_0 - rho[i])[:, None] * grad
        f = f_c + f_r
        t = _unit(nxt - prev)
        f = f - np.sum(f * t, axis=1, keepdims=True) * t
        step = p.alpha * rho[i][:, None] * f
        ln = np.linalg.norm(step, axis=1, keepdims=True)
        cap = 0.5 * rho[i][:, None]
        step = np.where(ln > cap, step * cap / np.maximum(ln, 1e-12), step)
        new = b + step
        r_new = self.bubble_radius(new, hdi)
        keep = r_new > p.rho_min
        band = band.copy()
        rho = rho.copy()
        band[i[keep]] = new[keep]
        rho[i[keep]] = r_new[keep]
        self.band, self.radii = band, rho
        self.f_c = np.zeros_like(band)
        self.f_r = np.zeros_like(band)
        self.f_c[i], self.f_r[i] = f_c, f_r

    def _insert(self) -> bool:
        """Insert a bubble between neighbours that stop overlapping; False if one cannot be
        placed (the band is broken)."""
        p = self.params
        for _ in range(6):
            band, rho = self.band, self.radii
            gap = np.linalg.norm(np.diff(band, axis=0), axis=1) > p.insert_overlap * (
                rho[:-1] + rho[1:]
            )
            if not gap.any():
                return True
            j = np.flatnonzero(gap)
            mid = 0.5 * (band[j] + band[j + 1])
            hd = None
            if self._samples is not None:
                d = band[j + 1] - band[j]
                hd = np.arctan2(d[:, 1], d[:, 0])
            r = self.bubble_radius(mid, hd)
            self.band = np.insert(band, j + 1, mid, axis=0)
            self.radii = np.insert(rho, j + 1, r)
            if np.any(r <= p.rho_min) and not self._deform():
                return False
        band, rho = self.band, self.radii
        return not np.any(np.linalg.norm(np.diff(band, axis=0), axis=1) >= rho[:-1] + rho[1:])

    def _delete(self) -> None:
        """Delete redundant bubbles: b_i whose neighbours overlap strongly without it (odd and
        even indices in turn, so no two neighbours go at once)."""
        p = self.params
        for parity in (1, 0):
            band, rho = self.band, self.radii
            if len(band) < 3:
                return
            i = np.arange(1, len(band) - 1)
            i = i[i % 2 == parity]
            red = np.linalg.norm(band[i + 1] - band[i - 1], axis=1) < p.delete_overlap * (
                rho[i - 1] + rho[i + 1]
            )
            if red.any():
                keep = np.ones(len(band), dtype=bool)
                keep[i[red]] = False
                self.band, self.radii = band[keep], rho[keep]

    def valid(self) -> bool:
        """Every bubble free and consecutive bubbles overlapping."""
        band, rho = self.band, self.radii
        if band is None or len(band) == 0:
            return False
        return bool(
            np.all(rho > 0)
            and np.all(np.linalg.norm(np.diff(band, axis=0), axis=1) < rho[:-1] + rho[1:])
        )

    def update(self, p: np.ndarray) -> bool:
        """One band update: attach the robot, deform out of new obstacles, relax, insert and
        delete bubbles. Returns False when the band is broken."""
        self._deformed = False
        self.f_c = np.zeros((0, 2))
        self.f_r = np.zeros((0, 2))
        self.radii = self.bubble_radius(self.band, self._headings(self.band))
        self._attach(p)
        self._delete()
        if not self._deform():
            return False
        for _ in range(self.params.iterations):
            self._relax()
            if not self._insert():
                return False
        self._delete()
        if len(self.f_c) != len(self.band):
            self.f_c = np.zeros_like(self.band)
            self.f_r = np.zeros_like(self.band)
        return self.valid()


__all__ = ["ElasticBand"]
