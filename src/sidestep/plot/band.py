"""Bubble-band figures: the band (bubble discs and their centres) at chosen instants over the
trajectory, as in Mitjans 2014's figure 1.4. Reads ``controller.info`` (a
:class:`~sidestep.controllers.band.BandInfo`) recorded in the episode (run with
``sim={"record_info": True}``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from . import _axes, plot_episode

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..controllers.band import BandInfo
    from ..sim.loop import Episode
    from ..world.obstacles import World


def plot_band(
    info: BandInfo,
    ax: Axes | None = None,
    colour: str = "tab:blue",
    forces: bool = False,
    label: str | None = None,
) -> Axes:
    """One band: every bubble as a disc of its free radius, the centres joined; with
    ``forces`` the contraction (green) and repulsion (red) force arrows."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    ax = _axes(ax)
    band, radii = info.band, info.radii
    if band is None or len(band) == 0:
        return ax
    discs = [Circle(tuple(c), r) for c, r in zip(band, np.maximum(radii, 0.0))]
    ax.add_collection(
        PatchCollection(discs, facecolor=colour, edgecolor=colour, alpha=0.12, lw=0.6)
    )
    ax.plot(band[:, 0], band[:, 1], ".-", color=colour, lw=1.0, ms=3, label=label)
    if forces:
        for f, c in ((info.f_contraction, "tab:green"), (info.f_repulsion, "tab:red")):
            if len(f) == len(band):
                ax.quiver(
                    band[:, 0],
                    band[:, 1],
                    f[:, 0],
                    f[:, 1],
                    color=c,
                    angles="xy",
                    scale_units="xy",
                    scale=8.0,
                    width=0.003,
                )
    return ax


def plot_band_episode(
    episode: Episode,
    world: World | None = None,
    at: Sequence[float] = (0.0,),
    ax: Axes | None = None,
    forces: bool = False,
    title: str | None = None,
) -> Axes:
    """The trajectory with the band drawn at the instants ``at`` (s)."""
    if not episode.info:
        raise ValueError("the episode has no controller info: run with sim={'record_info': True}")
    ax = plot_episode(episode, world, ax, title=title)
    for i, ts in enumerate(at):
        k = int(np.clip(round(ts / episode.dt), 0, len(episode.info) - 1))
        plot_band(
            episode.info[k],
            ax,
            colour=f"C{i % 10}",
            forces=forces,
            label=f"band at t={k * episode.dt:.1f} s",
        )
    ax.legend(loc="best", fontsize=8)
    return ax


__all__ = ["plot_band", "plot_band_episode"]
