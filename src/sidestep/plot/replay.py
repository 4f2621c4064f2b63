"""The figure of a bag replay: recorded against computed commands over time, and the path
with the scans drawn at chosen instants (reads a :class:`~sidestep.logs.replay.ReplayResult`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _plt


def replay_figure(result: Any, scans_at: Sequence[float] | None = None, n_scans: int = 4) -> Any:
    """Path (odometry, interpolated to the scans) with the scan returns at ``scans_at`` (s;
    default ``n_scans`` instants evenly spread), beside v and ω, recorded and computed."""
    plt = _plt()
    fig = plt.figure(figsize=(12, 5))
    gs = fig.add_gridspec(2, 2, width_ratios=[1.2, 1])
    ax = fig.add_subplot(gs[:, 0])
    bag = result.bag
    ax.plot(bag.odom_pose[:, 0], bag.odom_pose[:, 1], "-", color="0.6", lw=1, label="odometry")
    t = result.t
    at: Sequence[float] | np.ndarray = []
    if scans_at is not None:
        at = scans_at
    elif len(t):
        at = np.linspace(t[0], t[-1], n_scans + 2)[1:-1]
    for i, ts in enumerate(at):
        row = int(np.argmin(np.abs(t - ts)))
        pose = result.pose[row]
        s = bag.scans[int(result.index[row])]
        a = pose[2] + s.angles
        pts = pose[:2] + s.ranges[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1)
        c = f"C{i % 10}"
        ax.plot(*pts[s.hit].T, ".", ms=2.5, color=c, label=f"scan at t={t[row]:.1f} s")
        ax.plot(*pose[:2], "o", color=c, mec="k", ms=6)
        ax.arrow(
            pose[0], pose[1], 0.3 * np.cos(pose[2]), 0.3 * np.sin(pose[2]), color=c, width=0.01
        )
    ax.plot(*result.goal, "*", color="gold", ms=14, mec="k", label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{bag.path.rstrip('/').split('/')[-1]}: {result.controller}, open loop")
    ax.legend(loc="best", fontsize=7)
    a1 = fig.add_subplot(gs[0, 1])
    a2 = fig.add_subplot(gs[1, 1], sharex=a1)
    for j, (axj, unit) in enumerate(((a1, "v (m/s)"), (a2, "ω (rad/s)"))):
        axj.plot(t, result.recorded[:, j], "-", color="0.3", lw=2.2, alpha=0.6, label="recorded")
        axj.plot(
            t,
            result.computed[:, j],
            "--",
            color="tab:red" if j else "tab:blue",
            lw=1.1,
            label=f"{result.controller} (replay)",
        )
        axj.set_ylabel(unit)
        axj.grid(alpha=0.3)
    a1.legend(loc="best", fontsize=8)
    a2.set_xlabel("t (s)")
    fig.tight_layout()
    return fig


__all__ = ["replay_figure"]
