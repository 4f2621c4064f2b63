"""Bug figures: the path coloured by the state machine's mode (Mitjans 2014's fig. 2.1 made
visible), with the hit points H_i, the leave points L_i and, for Bug2, the m-line.

Needs an episode run with ``sim={"record_info": True}`` so that the mode of every step is kept
(each step's :class:`~sidestep.controllers.bug.BugInfo`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _axes, plot_episode

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..sim.loop import Episode
    from ..world.obstacles import World

MODE_COLOURS = {
    "motion_to_goal": "tab:blue",
    "goal_tracking": "tab:blue",
    "boundary_following": "tab:orange",
    "obstacle_following": "tab:orange",
    "returning": "tab:purple",
}


def mode_masks(episode: Episode) -> list[tuple[np.ndarray, str, str]]:
    """(mask over the positions x, colour, mode) for every mode the controller went through: a
    position belongs to a mode when the step leaving it or the step reaching it was in it."""
    if not episode.info:
        raise ValueError("the episode has no recorded info: run it with sim={'record_info': True}")
    modes = np.array([str(i.mode) for i in episode.info])
    n = len(episode.x)
    out = []
    for i, m in enumerate(dict.fromkeys(modes)):
        step = modes == m
        mask = np.zeros(n, dtype=bool)
        mask[: len(step)] |= step
        mask[1 : len(step) + 1] |= step
        out.append((mask, MODE_COLOURS.get(m, f"C{(i + 4) % 10}"), m.replace("_", " ")))
    return out


def plot_bug(
    episode: Episode,
    world: World | None = None,
    ax: Axes | None = None,
    title: str | None = None,
    rays_at: Sequence[float] = (),
) -> Axes:
    """The trajectory coloured by mode, hit points (×) and leave points (◆) marked."""
    ax = _axes(ax)
    plot_episode(episode, world, ax, rays_at=rays_at, title=title, segments=mode_masks(episode))
    last = episode.info[-1] if episode.info else None
    hits = np.array(getattr(last, "hit_points", ()), dtype=float).reshape(-1, 2)
    leaves = np.array(getattr(last, "leave_points", ()), dtype=float).reshape(-1, 2)
    if len(hits):
        ax.plot(*hits.T, "x", color="tab:red", ms=9, mew=2.2, label="hit points")
    if len(leaves):
        ax.plot(*leaves.T, "D", color="tab:green", ms=7, mec="k", label="leave points")
    mline = getattr(last, "m_line", None)  # Bug2's
    if mline is not None and mline[0] is not None:
        (x0, y0), (x1, y1) = mline
        ax.plot([x0, x1], [y0, y1], ":", color="0.4", lw=1, label="m-line")
    ax.legend(loc="best", fontsize=8)
    return ax


def plot_bug_family(
    episodes: Sequence[Episode], world: World | None = None, title: str | None = None
) -> Any:
    """One panel per episode (e.g. the four Bugs on one scenario), side by side."""
    from . import _plt

    plt = _plt()
    n = len(episodes)
    cols = min(n, 2)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 4.5 * rows), squeeze=False)
    for ax, ep in zip(axes.ravel(), episodes):
        plot_bug(
            ep,
            world,
            ax,
            title=f"{ep.controller}: {ep.status}, {ep.metrics()['path_length']:.1f} m",
        )
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


__all__ = ["MODE_COLOURS", "mode_masks", "plot_bug", "plot_bug_family"]
