"""Figures of the VFH family: the polar histogram at an instant beside the trajectory (the
Mitjans 2014's figure 1.3), the rotational command over time (Mitjans 2014's figure 2.6), and VFH*'s
look-ahead tree. They read an :class:`~sidestep.sim.loop.Episode` run with ``record_info`` and the
``controller.info`` (a :class:`~sidestep.controllers.vfh.HistogramInfo`) of
:mod:`sidestep.controllers.vfh`, :mod:`.vfh_star`, :mod:`.vfh_mitjans`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from . import _axes, _plt, plot_episode

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..controllers.vfh import HistogramInfo
    from ..sim.loop import Episode
    from ..world.obstacles import World


def plot_polar_histogram(
    info: HistogramInfo, ax: Axes | None = None, heading: float | None = None
) -> Axes:
    """The polar histogram of one step (bars; blocked sectors red, free grey), its threshold
    (dashed ring), the candidate directions (blue) and the chosen one (green), in world angles."""
    if ax is None:
        plt = _plt()
        ax = plt.figure(figsize=(5, 5)).add_subplot(projection="polar")
    ang = np.asarray(info.sector_angles, dtype=float)
    h = np.asarray(getattr(info, "smoothed", info.histogram), dtype=float)
    blocked = np.asarray(info.blocked, dtype=bool)
    width = 2 * np.pi / max(len(ang), 1)
    ax.bar(ang, h, width=width * 0.9, color=np.where(blocked, "tab:red", "0.6"), alpha=0.75)
    top = max(float(h.max()) if len(h) else 1.0, float(info.threshold)) * 1.15 or 1.0
    ring = np.linspace(0, 2 * np.pi, 181)
    # VFH+ and VFH* have two thresholds (hysteresis), VFH and Mitjans 2014's VFH one
    levels = (
        (("tau_low", ":"), ("tau_high", "--"))
        if hasattr(info, "tau_low")
        else (("threshold", "--"),)
    )
    for key, style in levels:
        ax.plot(
            ring, np.full_like(ring, float(getattr(info, key))), style, color="k", lw=0.9, label=key
        )
    for c in np.asarray(info.candidates, dtype=int):
        ax.plot([ang[c], ang[c]], [0, top], color="tab:blue", lw=1.0, alpha=0.7)
    if info.chosen is not None:
        ax.plot([info.chosen] * 2, [0, top], color="tab:green", lw=2.5, label="chosen")
    if heading is not None:
        ax.plot([heading] * 2, [0, top * 0.6], color="k", lw=1.5, label="heading")
    kt = int(info.target_sector)
    ax.plot([ang[kt]], [top * 0.95], "*", color="gold", ms=12, mec="k", label="goal")
    ax.set_ylim(0, top)
    ax.legend(loc="lower left", fontsize=7, bbox_to_anchor=(-0.15, -0.15))
    return ax


def plot_tree(info: HistogramInfo, ax: Axes) -> Axes:
    """VFH*'s searched look-ahead tree: every projected node, and the chosen branch thick (the
    other members have no tree: nothing is drawn)."""
    tree = getattr(info, "tree", None)
    if tree is None:
        return ax
    xy, parent = tree.xy, tree.parent
    for i in range(1, len(xy)):
        j = parent[i]
        ax.plot([xy[j, 0], xy[i, 0]], [xy[j, 1], xy[i, 1]], color="tab:purple", lw=0.6, alpha=0.5)
    ax.plot(*xy[1:][~tree.expanded[1:]].T, ".", color="tab:purple", ms=3)
    path = np.concatenate([[0], tree.path]).astype(int)
    ax.plot(xy[path, 0], xy[path, 1], "-o", color="tab:green", lw=2.0, ms=3)
    return ax


def plot_omega(episode: Episode, ax: Axes | None = None) -> Axes:
    """The rotational command ω (rad/s) against time (Mitjans 2014's figure 2.6)."""
    ax = _axes(ax, (7, 3))
    t = episode.t[: len(episode.vw)]
    ax.plot(t, episode.vw[:, 1], color="tab:red", lw=1.2)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("ω (rad/s)")
    ax.set_title(f"{episode.controller}: rotational command")
    ax.grid(alpha=0.3)
    return ax


def figure_histogram(episode: Episode, world: World, at: float) -> Any:
    """The trajectory (with the robot, its rays and VFH*'s tree at time ``at`` s) beside the
    polar histogram of that instant: Mitjans 2014's figure 1.3. Needs ``record_info``."""
    if not episode.info:
        raise ValueError(
            "the episode has no controller info: run it with sim={'record_info': True}"
        )
    k = int(np.clip(round(at / episode.dt), 0, len(episode.info) - 1))
    info = episode.info[k]
    plt = _plt()
    fig = plt.figure(figsize=(12, 5))
    ax = fig.add_subplot(1, 2, 1)
    plot_episode(episode, world, ax, rays_at=[k * episode.dt])
    plot_tree(info, ax)
    if info.chosen is not None:
        p = episode.x[k]
        ax.annotate(
            "",
            xy=p[:2] + 0.8 * np.array([np.cos(info.chosen), np.sin(info.chosen)]),
            xytext=p[:2],
            arrowprops={"arrowstyle": "->", "color": "tab:green", "lw": 2},
        )
    ax.set_title(f"{episode.controller}: {episode.status}, histogram at t = {k * episode.dt:.2f} s")
    pax = fig.add_subplot(1, 2, 2, projection="polar")
    plot_polar_histogram(info, pax, heading=float(episode.x[k, 2]))
    fig.tight_layout()
    return fig


__all__ = ["figure_histogram", "plot_omega", "plot_polar_histogram", "plot_tree"]
