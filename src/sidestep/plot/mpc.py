"""Figures of the model-predictive controllers: the predicted horizon over the trajectory.

Reads ``Episode.info`` (recorded with ``sim={"record_info": True}``): ``predicted`` (N+1, 3) of
``mpc``/``mpc_constrained``/``mppi`` (an :class:`~sidestep.controllers.mpc.MPCInfo` or
:class:`~sidestep.controllers.mpc.MPPIInfo`), and for ``mppi`` the sampled rollouts ``samples``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from . import _axes, plot_episode

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..sim.loop import Episode
    from ..world.obstacles import World


def plot_horizons(
    episode: Episode,
    world: World | None = None,
    at: Sequence[float] = (0.0,),
    ax: Axes | None = None,
    samples: bool = True,
    title: str | None = None,
) -> Axes:
    """The trajectory with the predicted horizon drawn at the instants ``at`` (s): the planned
    states as dots joined by a line, and for MPPI a few sampled rollouts, faintly."""
    if not episode.info:
        raise ValueError("the episode has no recorded info: run with sim={'record_info': True}")
    ax = plot_episode(episode, world, _axes(ax), title=title)
    for i, ts in enumerate(at):
        k = int(np.clip(round(ts / episode.dt), 0, len(episode.info) - 1))
        info = episode.info[k]
        c = f"C{(i + 1) % 10}"
        if samples and getattr(info, "samples", None) is not None:  # mppi's
            for s in info.samples:
                ax.plot(s[:, 0], s[:, 1], "-", color=c, lw=0.4, alpha=0.15)
        pred = info.predicted
        ax.plot(
            pred[:, 0],
            pred[:, 1],
            ".-",
            color=c,
            lw=1.2,
            ms=5,
            label=f"horizon at {k * episode.dt:.1f} s",
        )
        pts = getattr(info, "obstacle_points", None)  # mpc's
        if pts is not None and len(pts):
            ax.plot(pts[:, 0], pts[:, 1], "x", color=c, ms=5)
    ax.legend(loc="best", fontsize=7)
    return ax


def plot_cost_terms(episode: Episode, ax: Axes | None = None) -> Axes:
    """The cost terms of the optimal plan against time (log scale), failed solves marked."""
    if not episode.info:
        raise ValueError("the episode has no recorded info: run with sim={'record_info': True}")
    ax = _axes(ax, figsize=(7, 3))
    t = episode.t[: len(episode.info)]
    names: list[str] = list(episode.info[0].cost)
    for n in names:
        vals = np.array([i.cost.get(n, np.nan) for i in episode.info], dtype=float)
        if np.nanmax(np.abs(vals), initial=0) > 0:
            ax.semilogy(t, np.abs(vals), label=n)
    failed = [tt for tt, i in zip(t, episode.info) if getattr(i, "success", None) is False]
    for tt in failed:
        ax.axvline(tt, color="tab:red", lw=0.5, alpha=0.5)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("cost")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return ax


__all__ = ["plot_cost_terms", "plot_horizons"]
