"""Benchmark figures from run records: outcome rates per controller, time-to-goal
distributions, and a grid of trajectories (scenarios × controllers)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from . import STATUS_COLOURS, _axes, _plt, plot_world

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..world.obstacles import World

OUTCOMES = ("reached", "collided", "stuck", "timeout", "unreachable", "error")


def _by_controller(
    records: Sequence[Mapping[str, Any]], controllers: Sequence[str] | None
) -> dict[str, list[Mapping[str, Any]]]:
    names = (
        list(controllers) if controllers else list(dict.fromkeys(r["controller"] for r in records))
    )
    out: dict[str, list[Mapping[str, Any]]] = {c: [] for c in names}
    for r in records:
        if r["controller"] in out:
            out[r["controller"]].append(r)
    return out


def _tight(ax: Axes) -> None:
    """Tight layout of the figure that holds ``ax``."""
    from matplotlib.figure import Figure

    if isinstance(ax.figure, Figure):
        ax.figure.tight_layout()


def plot_success(
    records: Sequence[Mapping[str, Any]],
    controllers: Sequence[str] | None = None,
    ax: Axes | None = None,
    title: str | None = None,
) -> Axes:
    """Stacked bars: the fraction of episodes of each controller ending in each outcome."""
    ax = _axes(ax, (max(5.0, 1.1 * len(controllers or []) + 3), 4))
    groups = _by_controller(records, controllers)
    x = np.arange(len(groups))
    bottom = np.zeros(len(groups))
    for st in OUTCOMES:
        frac = np.array(
            [np.mean([r.get("status") == st for r in g]) if g else 0.0 for g in groups.values()]
        )
        if not frac.any():
            continue
        ax.bar(x, frac, bottom=bottom, color=STATUS_COLOURS.get(st, "0.5"), label=st, width=0.7)
        bottom += frac
    success = [
        np.mean([r.get("status") == "reached" for r in g]) if g else 0.0 for g in groups.values()
    ]
    for xi, s in zip(x, success):
        ax.text(float(xi), 1.01, f"{s:.2f}", ha="center", va="bottom", fontsize=8)
    ax.set_xticks(x, list(groups), rotation=30, ha="right")
    ax.set_ylim(0, 1.1)
    ax.set_ylabel("fraction of runs")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    ax.set_title(title or "outcome per controller (success rate above each bar)")
    _tight(ax)
    return ax


def plot_times(
    records: Sequence[Mapping[str, Any]],
    controllers: Sequence[str] | None = None,
    ax: Axes | None = None,
    title: str | None = None,
) -> Axes:
    """Time to goal (s) of the successful runs of each controller: box plots over the points."""
    ax = _axes(ax, (max(5.0, 1.1 * len(controllers or []) + 3), 4))
    groups = _by_controller(records, controllers)
    data = [
        np.array(
            [
                r["time_to_goal"]
                for r in g
                if r.get("status") == "reached" and r.get("time_to_goal") is not None
            ],
            dtype=float,
        )
        for g in groups.values()
    ]
    pos = np.arange(len(groups))
    filled = [i for i, d in enumerate(data) if len(d)]
    if filled:
        ax.boxplot([data[i] for i in filled], positions=pos[filled], widths=0.5, showfliers=False)
    rng = np.random.default_rng(0)
    for i, d in enumerate(data):
        ax.plot(i + rng.uniform(-0.15, 0.15, len(d)), d, ".", color=f"C{i % 10}", alpha=0.5, ms=3)
    ax.set_xticks(pos, list(groups), rotation=30, ha="right")
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_ylabel("time to goal (s)")
    ax.set_title(title or "time to goal of the successful runs")
    _tight(ax)
    return ax


def plot_trajectory_grid(
    records: Sequence[Mapping[str, Any]],
    worlds: Mapping[str, World],
    controllers: Sequence[str] | None = None,
    fig: Any = None,
) -> Any:
    """One row per scenario of ``worlds``, one column per controller: the world and the
    recorded path (``record['path']``) coloured by outcome, the goal and its tolerance."""
    from matplotlib.patches import Circle as CirclePatch

    plt = _plt()
    groups = _by_controller(records, controllers)
    names = list(worlds)
    nr, nc = len(names), max(len(groups), 1)
    if fig is None:
        fig = plt.figure(figsize=(2.6 * nc + 0.5, 3.0 * nr + 0.3))
    axes = np.atleast_2d(fig.subplots(nr, nc, squeeze=False))
    for i, name in enumerate(names):
        for j, (ctrl, recs) in enumerate(groups.items()):
            ax = axes[i, j]
            plot_world(worlds[name], ax, inflated=False)
            mine = [r for r in recs if r.get("scenario") == name]
            for r in mine[:1] if mine else []:
                path = np.asarray(r.get("path") or [], dtype=float).reshape(-1, 2)
                c = STATUS_COLOURS.get(r.get("status", ""), "tab:blue")
                if len(path):
                    ax.plot(path[:, 0], path[:, 1], "-", color=c, lw=1.5)
                    ax.plot(*path[0], "o", color=c, ms=4, mec="k")
                if r.get("goal") is not None:
                    ax.plot(*r["goal"], "*", color="gold", ms=10, mec="k")
                ax.text(
                    0.02,
                    0.98,
                    r.get("status", ""),
                    transform=ax.transAxes,
                    va="top",
                    fontsize=8,
                    color=c,
                    bbox={"fc": "white", "alpha": 0.7, "lw": 0},
                )
                if r.get("goal") is not None and r.get("goal_tolerance"):
                    ax.add_patch(
                        CirclePatch(
                            r["goal"], r["goal_tolerance"], fill=False, ec="goldenrod", ls=":"
                        )
                    )
            ax.set_xlabel("")
            ax.set_ylabel(name if j == 0 else "")
            ax.tick_params(labelsize=6)
            if i == 0:
                ax.set_title(ctrl, fontsize=9)
    fig.tight_layout()
    return fig


__all__ = ["plot_success", "plot_times", "plot_trajectory_grid"]
