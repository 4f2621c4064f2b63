"""Odometry at a scan's time: the poses and twists of a bag interpolated to a stamp.

Between samples i and i+1 (stamps t_i ≤ t ≤ t_{i+1}, s = (t − t_i)/(t_{i+1} − t_i)) the
position and the twist are linear in s and the heading turns the short way,

    θ(t) = wrap(θ_i + s · wrap(θ_{i+1} − θ_i)),

which is the planar case of quaternion slerp (a rotation about z alone). A stamp equal to a
sample's returns that sample exactly, so a bag whose scans and odometry share their stamps
(a simulated run) replays the very poses the controller saw. Stamps outside the samples are
not extrapolated.
"""

from __future__ import annotations

import numpy as np

from ..world.geometry import wrap_angle


def interpolate_odometry(
    t: np.ndarray, stamps: np.ndarray, poses: np.ndarray, twists: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses (n, 3) and twists (n, 2) at times ``t`` (n,) from samples at increasing ``stamps``
    (m,) with ``poses`` (m, 3) [x, y, θ] and ``twists`` (m, 2) [v, ω]; and a mask (n,) of the
    times within [stamps[0], stamps[-1]] (elsewhere the rows are NaN)."""
    t = np.asarray(t, dtype=float)
    inside = (t >= stamps[0]) & (t <= stamps[-1])
    i = np.clip(np.searchsorted(stamps, t, side="right") - 1, 0, len(stamps) - 1)
    j = np.minimum(i + 1, len(stamps) - 1)
    span = stamps[j] - stamps[i]
    s = np.where(span > 0, (t - stamps[i]) / np.where(span > 0, span, 1.0), 0.0)
    exact = s == 0.0
    p0, p1 = poses[i], poses[j]
    pose = np.empty((len(t), 3))
    pose[:, :2] = p0[:, :2] + s[:, None] * (p1[:, :2] - p0[:, :2])
    pose[:, 2] = wrap_angle(p0[:, 2] + s * wrap_angle(p1[:, 2] - p0[:, 2]))
    twist = twists[i] + s[:, None] * (twists[j] - twists[i])
    pose[exact], twist[exact] = p0[exact], twists[i][exact]  # a sample's own stamp: itself
    pose[~inside], twist[~inside] = np.nan, np.nan
    return pose, twist, inside


__all__ = ["interpolate_odometry"]
