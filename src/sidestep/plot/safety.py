"""Figures of the collision monitor: where and when it intervened.

Reads ``Episode.interventions`` (the zone of every step under a
:class:`~sidestep.controllers.safety.CollisionMonitor`: ``none``, ``approach``, ``slow``,
``stop``, ``evade``); :func:`~sidestep.plot.plot_episode` and
:func:`~sidestep.plot.plot_controls` call these when an episode has them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..sim.episode import Episode

ZONE_COLOURS = {"approach": "gold", "slow": "darkorange", "stop": "red", "evade": "magenta"}


def mark_interventions(episode: Episode, ax: Axes) -> None:
    """Dots on the path at every step where the monitor changed the command, by zone."""
    acts = episode.interventions
    if acts is None:
        return
    for zone, colour in ZONE_COLOURS.items():
        k = np.flatnonzero(acts == zone)
        if len(k):
            ax.plot(
                episode.x[k, 0],
                episode.x[k, 1],
                "o",
                color=colour,
                ms=3.5,
                mec="none",
                label=f"monitor: {zone} ({len(k) * episode.dt:.1f} s)",
            )


def shade_interventions(episode: Episode, axes: list[Axes]) -> None:
    """Spans over the time axes where the monitor changed the command, by zone."""
    acts = episode.interventions
    if acts is None:
        return
    t = episode.t[: len(acts)]
    for zone, colour in ZONE_COLOURS.items():
        on = np.r_[False, acts == zone, False]
        edges = np.flatnonzero(np.diff(on.astype(int)))
        for a, b in zip(edges[::2], edges[1::2]):
            for ax in axes:
                ax.axvspan(t[a], t[b - 1] + episode.dt, color=colour, alpha=0.2, lw=0)


__all__ = ["ZONE_COLOURS", "mark_interventions", "shade_interventions"]
