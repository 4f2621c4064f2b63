"""Velocity-space figures of the window methods (dwa, global_dwa, cvm): the (v, ω) plane at one
instant (Mitjans 2014 fig. 1.6) and the predicted arcs over the world. They read ``controller.info``, a
:class:`~sidestep.controllers.window.WindowInfo` (recorded per step with
``sim={"record_info": True}``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from . import _axes

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..controllers.window import WindowInfo
    from ..sim.loop import Episode
    from ..world.obstacles import World


def _rect(ax: Axes, bounds: tuple[float, float, float, float], **kw: Any) -> None:
    from matplotlib.patches import Rectangle

    v0, v1, w0, w1 = bounds
    ax.add_patch(Rectangle((w0, v0), w1 - w0, v1 - v0, fill=False, **kw))


def plot_velocity_space(info: WindowInfo, ax: Axes | None = None, show: str = "objective") -> Axes:
    """The window at one instant: the robot's limits V_s, the dynamic window V_d, each sampled
    pair coloured by the objective (or by critic ``show``), inadmissible pairs crossed out, and
    the chosen pair starred; for cvm, the lines v = ω / c of each obstacle's c_min and c_max."""
    ax = _axes(ax, (6, 5))
    v, w = info.v, info.w
    values = info.objective if show == "objective" else info.scores[show]
    adm = info.admissible
    sc = ax.scatter(w[adm], v[adm], c=values[adm], s=14, cmap="viridis", marker="s")
    ax.scatter(w[~adm], v[~adm], c="tab:red", s=10, marker="x", lw=0.8, label="inadmissible")
    _rect(ax, info.limits, ec="0.4", ls=":", lw=1.2, label="limits $V_s$")
    _rect(ax, info.dynamic_window, ec="tab:blue", lw=1.4, label="dynamic window $V_d$")
    vc, wc = info.choice
    ax.plot(wc, vc, "*", color="gold", mec="k", ms=16, label=f"choice ({vc:.2f}, {wc:.2f})")
    c_min, c_max = getattr(info, "c_min", None), getattr(info, "c_max", None)  # cvm's
    if c_min is not None and c_max is not None:
        wl = np.array(info.limits[2:])
        for c in np.concatenate([c_min, c_max]):
            if np.isfinite(c) and abs(c) > 1e-6:
                ax.plot(wl, wl / c, "-", color="tab:orange", lw=0.6, alpha=0.7)
        ax.plot([], [], "-", color="tab:orange", lw=0.6, label="obstacle $c_{min}$, $c_{max}$")
    v0, v1, w0, w1 = info.limits
    pad_w, pad_v = 0.05 * (w1 - w0), 0.05 * (v1 - v0 or 1.0)
    ax.set_xlim(w0 - pad_w, w1 + pad_w)
    ax.set_ylim(v0 - pad_v, v1 + pad_v)
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("v (m/s)")
    ax.figure.colorbar(sc, ax=ax, label=show)
    ax.legend(loc="lower left", fontsize=7)
    return ax


def plot_arcs(
    info: WindowInfo,
    ax: Axes | None = None,
    world: World | None = None,
    t: float = 0.0,
    every: int = 2,
) -> Axes:
    """The predicted arcs of the window from the robot's pose (every ``every``-th pair),
    admissible ones coloured by the objective, the others red, the chosen arc bold, over the
    sensed points (and the world, when given)."""
    from matplotlib import cm

    from ..controllers.window.arcs import arc_points
    from . import plot_world

    ax = _axes(ax, (6, 5))
    if world is not None:
        plot_world(world, ax, t=t)
    pose = np.asarray(info.pose)
    v, w, adm, g = info.v, info.w, info.admissible, info.objective
    dist, horizon = info.dist, info.horizon
    lo, hi = float(g[adm].min()) if adm.any() else 0.0, float(g.max()) or 1.0
    for i in range(0, v.shape[0], every):
        for j in range(0, v.shape[1], every):
            tt = min(horizon, dist[i, j] / v[i, j]) if v[i, j] > 0 else 0.0
            if tt <= 0:
                continue
            p = arc_points(pose, v[i, j], w[i, j], tt, 12)
            colour = cm.viridis((g[i, j] - lo) / max(hi - lo, 1e-9)) if adm[i, j] else "tab:red"
            ax.plot(p[:, 0], p[:, 1], "-", color=colour, lw=0.6, alpha=0.8 if adm[i, j] else 0.3)
    arc = np.asarray(info.arc)
    ax.plot(arc[:, 0], arc[:, 1], "-", color="k", lw=2.2, label="chosen arc")
    c, s = np.cos(pose[2]), np.sin(pose[2])
    pts = np.asarray(info.points)
    if len(pts):
        world_pts = pose[:2] + pts @ np.array([[c, s], [-s, c]])
        ax.plot(world_pts[:, 0], world_pts[:, 1], ".", color="tab:red", ms=3, label="sensed")
    circles = getattr(info, "circles", None)  # cvm's
    if circles is not None:
        from matplotlib.patches import Circle

        for ctr, r in zip(circles, getattr(info, "circle_radii")):  # noqa: B009 - cvm's
            wc = pose[:2] + np.asarray(ctr) @ np.array([[c, s], [-s, c]])
            ax.add_patch(Circle(wc, r, fill=False, ec="tab:orange", lw=0.8))
    ax.plot(*pose[:2], "o", color="tab:cyan", mec="k")
    ax.set_aspect("equal")
    reach = float(info.horizon) * max(float(np.max(v)), 0.5) + 0.5
    if world is None:
        ax.set_xlim(pose[0] - reach, pose[0] + reach)
        ax.set_ylim(pose[1] - reach, pose[1] + reach)
    ax.legend(loc="best", fontsize=7)
    return ax


def figure(episode: Episode, k: int, world: World | None = None) -> Any:
    """Velocity space and predicted arcs of step ``k`` of a recorded episode, side by side."""
    from . import _plt

    if not episode.info:
        raise ValueError("the episode has no controller info: run with sim={'record_info': True}")
    info = episode.info[k]
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 5))
    plot_velocity_space(info, a)
    a.set_title(f"{episode.controller}: velocity space at t = {episode.t[k]:.2f} s")
    plot_arcs(info, b, world, t=float(episode.t[k]))
    b.set_title("predicted arcs")
    fig.tight_layout()
    return fig


__all__ = ["figure", "plot_arcs", "plot_velocity_space"]
