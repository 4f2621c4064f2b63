"""Moving obstacles tracked in the robot's scans, and their predicted positions (the dynamic
window for moving obstacles, Seder & Petrović, ICRA 2007).

The arcs of the dynamic window assume a static world; a disc crossing the path then hits the
robot from the side. Following Seder & Petrović, every candidate trajectory is checked against
where each moving obstacle will be over the horizon, with the obstacles' velocities estimated
from the robot's own scans (the controller never sees the world):

1. **Segment.** The hits of one scan are cut into clusters: runs of neighbouring beams whose
   consecutive hits lie at most ``split_gap`` apart (:func:`.segments.scan_clusters`).
2. **Fit.** Each cluster of at least four hits gets the algebraic (Kåsa) least-squares circle
   (:func:`.circles.fit_circles`); clusters that fit no circle within ``tol`` RMS, or only one
   wider than ``max_radius`` (walls, corners), are not tracked and stay static. A disc's fitted
   centre does not move when the robot does, unlike the centroid of its visible side. With
   ``split``, a cluster that fits no circle is first tried as two discs seen as one run (two
   cylinders overlapping in the scan, :func:`.circles.split_pairs`), each piece then fitted;
   a cut is kept only where both pieces are discs of at least ``split_radius`` (cylinders,
   not the corners of a block).
3. **Associate.** Circles are matched to the tracks' predicted centres c + u Δt by mutual
   nearest neighbours within ``gate``; unmatched circles start tracks, tracks unseen for
   ``forget`` s are dropped.
4. **Estimate.** A track's velocity u is the least-squares slope of its last ``history``
   centres over time; it counts as moving once it has at least ``history // 2`` of them and
   |u| ≥ ``min_speed``.
5. **Predict.** A moving obstacle at time τ ahead is the disc of centre c + u τ and radius ρ
   (constant velocity). Poses along each arc are sampled every ``step`` s; the first sample
   within ρ + the robot's collision radius of a predicted centre is the contact time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..sensors.range import Scan
from .circles import fit_circles, split_pairs
from .segments import scan_clusters


@dataclass
class Tracks:
    """The tracked circles: centres (T, 2) at their last sighting, radii (T,), the last
    ``history`` centres (T, H, 2) with their times (T, H) (NaN where not yet filled)."""

    history: int
    centre: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    seen: np.ndarray = field(default_factory=lambda: np.zeros(0))
    past: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))
    times: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    def __len__(self) -> int:
        return len(self.radius)

    def samples(self) -> np.ndarray:
        return np.isfinite(self.times).sum(axis=1)


@dataclass(frozen=True)
class MovingObstacles:
    """Moving obstacles as seen now: world centres (M, 2), radii (M,), velocities (M, 2) (m/s),
    and ``moving_hits`` (N,) marking the scan hits that belong to them; from a filter
    (:class:`~.kalman.KalmanTracker`) also the covariance ``cov`` (M, 4, 4) of each state
    [x, y, ẋ, ẏ] and its model's white-noise acceleration ``accel_psd`` (m²/s³)."""

    centre: np.ndarray
    radius: np.ndarray
    velocity: np.ndarray
    moving_hits: np.ndarray
    cov: np.ndarray | None = None
    accel_psd: float = 0.0

    def __len__(self) -> int:
        return len(self.radius)

    def spread(self, tau: np.ndarray, speed_std: float = 0.0) -> np.ndarray:
        """σ_j(τ) (M, K) (m): the standard deviation of each predicted centre c_j + u_j τ at
        times ``tau`` (K,) ahead, σ² = tr Σ_j(τ)/2 + (α |u_j| τ)²: the position block Σ_j(τ)
        of F(τ) P_j Fᵀ(τ) (the estimate's own uncertainty, :mod:`.kalman`; none without a
        covariance) and a velocity that may be off by the fraction α (``speed_std``) of the
        speed — a turn or a change of speed the constant-velocity model does not know."""
        t = np.asarray(tau, dtype=float)[None]
        speed = np.hypot(self.velocity[:, 0], self.velocity[:, 1])[:, None]
        var = (speed_std * speed * t) ** 2
        if self.cov is not None:
            P = self.cov

            def tr(a: int, b: int) -> np.ndarray:
                return (P[:, a, b] + P[:, a + 1, b + 1])[:, None]

            var = var + np.maximum(tr(0, 0) + 2 * t * tr(0, 2) + t * t * tr(2, 2), 0.0) / 2
        return np.sqrt(var)


class ObstacleTracker:
    """Clusters, circle fits, association and velocity estimates over successive scans."""

    def __init__(
        self,
        split_gap: float = 0.25,
        max_radius: float = 0.6,
        gate: float = 0.3,
        history: int = 10,
        forget: float = 0.5,
        min_speed: float = 0.1,
        split: bool = False,
        split_radius: float = 0.3,
    ) -> None:
        self.split_gap, self.max_radius, self.gate = split_gap, max_radius, gate
        self.split, self.split_radius = split, split_radius
        self.forget, self.min_speed = forget, min_speed
        self.tracks = Tracks(history)

    def update(self, scan: Scan, pose: np.ndarray, t: float) -> MovingObstacles:
        """Take one scan (robot at ``pose``, time ``t`` s) and return the moving obstacles."""
        beams = np.flatnonzero(scan.hit)
        pts = scan.points(pose)
        label = scan_clusters(pts, beams, self.split_gap)
        centre, radius, ok = fit_circles(pts, label)
        if self.split and len(ok) and not ok.all():
            label = split_pairs(pts, label, ~ok, self.max_radius, min_radius=self.split_radius)
            if label.max() + 1 > len(ok):
                centre, radius, ok = fit_circles(pts, label)
        ok &= radius <= self.max_radius
        idx = np.flatnonzero(ok)
        track_of = self._associate(centre[idx], radius[idx], t)
        tr = self.tracks
        moving = np.zeros(len(radius), dtype=bool)
        if len(idx):
            k = track_of
            spd = np.hypot(*tr.velocity[k].T)
            moving[idx] = (tr.samples()[k] >= max(3, tr.history // 2)) & (spd >= self.min_speed)
        hits = moving[label] if len(label) else np.zeros(0, dtype=bool)
        sel = idx[moving[idx]] if len(idx) else idx
        vel = tr.velocity[track_of[moving[idx]]] if len(idx) else np.zeros((0, 2))
        return MovingObstacles(centre[sel], radius[sel], vel, hits)

    def _associate(self, centre: np.ndarray, radius: np.ndarray, t: float) -> np.ndarray:
        """Match circles to tracks, update or start tracks; the track index of each circle."""
        tr = self.tracks
        keep = t - tr.seen <= self.forget
        if not keep.all():
            for name in ("centre", "radius", "velocity", "seen", "past", "times"):
                setattr(tr, name, getattr(tr, name)[keep])
        n, h = len(centre), tr.history
        out = np.full(n, -1, dtype=int)
        if len(tr) and n:
            pred = tr.centre + tr.velocity * (t - tr.seen)[:, None]
            d = np.hypot(
                centre[:, None, 0] - pred[None, :, 0], centre[:, None, 1] - pred[None, :, 1]
            )
            d = np.where(np.abs(radius[:, None] - tr.radius[None]) <= self.gate, d, np.inf)
            j = np.argmin(d, axis=1)
            i = np.argmin(d, axis=0)
            mutual = (i[j] == np.arange(n)) & (d[np.arange(n), j] <= self.gate)
            out[mutual] = j[mutual]
        new = np.flatnonzero(out < 0)
        if len(new):
            out[new] = len(tr) + np.arange(len(new))
            tr.centre = np.vstack([tr.centre, centre[new]])
            tr.radius = np.concatenate([tr.radius, radius[new]])
            tr.velocity = np.vstack([tr.velocity, np.zeros((len(new), 2))])
            tr.seen = np.concatenate([tr.seen, np.full(len(new), t)])
            tr.past = np.concatenate([tr.past.reshape(-1, h, 2), np.full((len(new), h, 2), np.nan)])
            tr.times = np.concatenate([tr.times.reshape(-1, h), np.full((len(new), h), np.nan)])
        if n:
            tr.centre[out], tr.radius[out], tr.seen[out] = centre, radius, t
            tr.past[out] = np.concatenate([tr.past[out, 1:], centre[:, None]], axis=1)
            tr.times[out] = np.concatenate([tr.times[out, 1:], np.full((n, 1), t)], axis=1)
            tr.velocity[out] = slope(tr.times[out], tr.past[out])
        return out


def with_hits(states: MovingObstacles, points: np.ndarray, pad: float) -> MovingObstacles:
    """``states`` (discs known otherwise, e.g. the simulator's ground truth) with the scan hits
    ``points`` (N, 2, world) that lie within ρ_j + ``pad`` (m) of a disc j's centre marked as
    theirs (``moving_hits``), as the tracker marks the hits of the discs it tracks."""
    if not len(states) or not len(points):
        return MovingObstacles(
            states.centre, states.radius, states.velocity, np.zeros(len(points), dtype=bool)
        )
    d = np.hypot(
        points[:, None, 0] - states.centre[None, :, 0],
        points[:, None, 1] - states.centre[None, :, 1],
    )
    hits = (d <= states.radius[None] + pad).any(axis=1)
    return MovingObstacles(states.centre, states.radius, states.velocity, hits)


def slope(times: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Least-squares velocity (K, 2) of K tracks' samples ``xy`` (K, H, 2) at ``times`` (K, H),
    NaN samples ignored; zero for fewer than two samples."""
    ok = np.isfinite(times)
    n = ok.sum(axis=1)
    tt = np.where(ok, times, 0.0)
    tm = tt.sum(axis=1) / np.maximum(n, 1)
    dt = np.where(ok, times - tm[:, None], 0.0)
    xm = np.where(ok[..., None], xy, 0.0).sum(axis=1) / np.maximum(n, 1)[:, None]
    dx = np.where(ok[..., None], xy - xm[:, None], 0.0)
    var = (dt * dt).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        v = (dt[..., None] * dx).sum(axis=1) / var[:, None]
    return np.where((n >= 2)[:, None] & (var > 0)[:, None], v, 0.0)


def poly_velocity(times: np.ndarray, xy: np.ndarray, degree: int = 2) -> np.ndarray:
    """Velocity (K, 2) of K tracks at their latest sample: the derivative at that time of the
    least-squares polynomial of ``degree`` through the samples ``xy`` (K, H, 2) at ``times``
    (K, H) (NaN samples ignored) — the smoothing differentiator of Savitzky & Golay
    (Anal. Chem. 1964) at the window's end. With degree 2 a centre accelerating or turning
    at a constant rate is differentiated without the lag of the straight line's slope
    (:func:`slope`, degree 1, which gives the velocity at the samples' mean time). Tracks with
    no more than ``degree`` samples get :func:`slope`'s velocity."""
    ok = np.isfinite(times)
    n = ok.sum(axis=1)
    last = np.nanmax(np.where(ok, times, -np.inf), axis=1) if times.size else np.zeros(0)
    s = np.where(ok, times - last[:, None], 0.0)
    V = s[..., None] ** np.arange(degree + 1)  # (K, H, d + 1)
    V = V * ok[..., None]
    A = np.einsum("khi,khj->kij", V, V)
    b = np.einsum("khi,khc->kic", V, np.where(ok[..., None], xy, 0.0))
    out = slope(times, xy)
    fit = n > degree
    if fit.any():
        A_f = A[fit] + 1e-12 * np.eye(degree + 1)
        coef = np.linalg.solve(A_f, b[fit])  # (k, d + 1, 2)
        out[fit] = coef[:, 1]
    return out


def poly_acceleration(times: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Acceleration (K, 2) of K tracks: twice the second-order coefficient of the
    least-squares quadratic of :func:`poly_velocity` through the samples ``xy`` (K, H, 2) at
    ``times`` (K, H) (NaN ignored). Zero for tracks of fewer than four samples (three fix a
    quadratic through the noise exactly)."""
    ok = np.isfinite(times)
    out = np.zeros((len(times), 2))
    fit = ok.sum(axis=1) >= 4
    if not fit.any():
        return out
    last = np.nanmax(np.where(ok, times, -np.inf), axis=1)
    s = np.where(ok, times - last[:, None], 0.0)[fit]
    V = (s[..., None] ** np.arange(3)) * ok[fit][..., None]  # (k, H, 3)
    A = np.einsum("khi,khj->kij", V, V) + 1e-12 * np.eye(3)
    b = np.einsum("khi,khc->kic", V, np.where(ok[..., None], xy, 0.0)[fit])
    out[fit] = 2.0 * np.linalg.solve(A, b)[:, 2]
    return out


def turn_rate(velocity: np.ndarray, accel: np.ndarray, min_speed: float = 0.1) -> np.ndarray:
    """Heading rate ω (K,) (rad/s) of a velocity u (K, 2) changing at a (K, 2): the rate of
    the velocity's heading, ω = (u × a)/|u|² = (u_x a_y − u_y a_x)/|u|² — the normal
    acceleration over the speed, as in a constant turn rate and velocity (CTRV) motion. Zero
    where |u| < ``min_speed`` (m/s), whose heading is noise."""
    speed2 = (velocity * velocity).sum(axis=1)
    cross = velocity[:, 0] * accel[:, 1] - velocity[:, 1] * accel[:, 0]
    return np.where(speed2 >= min_speed**2, cross / np.maximum(speed2, 1e-12), 0.0)


def contact_time(
    poses: np.ndarray, times: np.ndarray, moving: MovingObstacles, radius: float, never: float
) -> np.ndarray:
    """First time (s) at which robot positions ``poses`` (..., K, ≥2, world) sampled at
    ``times`` (K,) come within ``radius`` + ρ of a moving obstacle's predicted centre
    c + u τ; ``never`` where they do not within the samples."""
    shape = poses.shape[:-2]
    if not len(moving):
        return np.full(shape, float(never))
    c = moving.centre[None] + times[:, None, None] * moving.velocity[None]  # (K, M, 2)
    dx = poses[..., :, None, 0] - c[..., 0]
    dy = poses[..., :, None, 1] - c[..., 1]
    reach = (radius + moving.radius) ** 2
    touch = (dx * dx + dy * dy <= reach).any(axis=-1)  # (..., K)
    first = np.argmax(touch, axis=-1)
    return np.where(touch.any(axis=-1), times[first], float(never))


__all__ = [
    "MovingObstacles",
    "ObstacleTracker",
    "Tracks",
    "contact_time",
    "poly_acceleration",
    "poly_velocity",
    "slope",
    "turn_rate",
    "with_hits",
]
