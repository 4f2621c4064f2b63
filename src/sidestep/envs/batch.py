"""One simulator step of many single-robot lanes at once (the vector environment's step).

Each lane keeps its own :class:`~sidestep.sim.loop.Simulator` — world, clock, generator, continuous
collision check, the per-step records its episode and metrics are built from — and this module
advances all of them by one ``dt`` as :meth:`Simulator.step` does, through the same functions,
with what costs most batched over the lanes:

    x⁺     = sim.step.step(tracks, u, dt)                   the one plant step, over the lanes
    c      = clearance(x⁺, true world) − r                  one call, the lanes side by side
    swept  = sim.sweep.contacts(...)                        only for lanes its screen may flag
    status = sim.outcomes.judge(track, c, contact, t, cfg)  the simulator's own outcome rule

The lanes' true worlds are laid side by side along x as their sensed worlds are for the one
ray cast (:mod:`sidestep.envs.vector`): a robot's nearest obstacle is then one of its own
world's, so the batched clearance is the lane's own. A lane whose robot left its band is
checked alone. ``tests/envs/test_envs.py`` pins this step to :meth:`Simulator.step` (the same
observations, rewards and ends for the same actions).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..sim.agent import Track
from ..sim.loop import Simulator
from ..sim.outcomes import judge
from ..sim.step import step
from ..world.geometry import Geometry, clearance
from .core import Lane


@dataclass(frozen=True, eq=False)
class Layout:
    """The lanes' worlds side by side along x: lane i moved by ``offsets[i]`` (m) within
    x ∈ ``bands[i]``; ``sensed`` and ``true`` geometries, and the lane of each true circle."""

    sensed: Geometry
    true: Geometry
    offsets: np.ndarray
    bands: np.ndarray
    circle_lane: np.ndarray


def step_lanes(
    lanes: Sequence[Lane], commands: np.ndarray, running: np.ndarray, layout: Layout
) -> None:
    """Advance every lane with ``running`` true by one step of its ``dt`` under ``commands``
    (N, n_u). The end clearances come from ``layout.true``: in a world of discs each robot
    against its own lane's; otherwise against all, which is lane i's own where it does not
    exceed the robot's distance to its band's edge (the others are measured alone)."""
    true_world, offsets, bands = layout.true, layout.offsets, layout.bands
    idx = np.flatnonzero(running)
    if not len(idx):
        return
    sims = [lanes[int(i)].sim for i in idx]
    tracks = [sim.tracks[0] for sim in sims]
    x = np.array([tr.x for tr in tracks])
    u = np.asarray(commands, dtype=float)[idx]
    # the lanes share the robot: one plant step for the lanes of one dynamics and dt (all, but
    # where a reset switched a lane's world to one of another dt)
    dts = np.array([sim.config.dt for sim in sims])
    groups: dict[tuple[int, float], list[int]] = {}
    for k, (tr, dt) in enumerate(zip(tracks, dts.tolist())):
        groups.setdefault((id(tr.agent.dynamics), dt), []).append(k)
    for (_, dt), ks in groups.items():
        step([tracks[k] for k in ks], u[ks], dt, x=x[ks])
    for sim in sims:
        sim.tick()
    x1 = np.array([tr.x for tr in tracks])
    vw = np.array([tr.vw for tr in tracks])
    radius = np.array([tr.agent.radius for tr in tracks])
    p = x1[:, :2].copy()
    p[:, 0] += offsets[idx]
    if not len(true_world.segments):  # discs only: each robot against its own lane's
        d = np.full(len(lanes), np.inf)
        c = true_world.circles
        lane = layout.circle_lane
        q = np.zeros((len(lanes), 2))
        q[idx] = p
        np.minimum.at(
            d,
            lane,
            np.hypot(q[lane, 0] - c[:, 0], q[lane, 1] - c[:, 1])
            - c[:, 2]
            - true_world.circle_margin,
        )
        d = d[idx]
    else:
        d = clearance(p, true_world)
        edge = np.minimum(p[:, 0] - bands[idx, 0], bands[idx, 1] - p[:, 0])
        for k in np.flatnonzero(
            ~(d <= edge)
        ).tolist():  # the nearest may lie beyond the band: alone
            sim = sims[k]
            d[k] = clearance(x1[k, :2], sim.world.geometry(sim.t, inflated=False))[0]
    c = d - radius
    # SweptCheck.contacts' own first screen (chord, obstacle motion, arc deviation), loosened
    # by 1e-6 m so that rounding never skips a call it would make
    chord = np.hypot(x1[:, 0] - x[:, 0], x1[:, 1] - x[:, 1])
    shift = np.array([sim.sweep.max_shift for sim in sims])
    loop = np.array([sim.sweep.max_loop_speed for sim in sims])
    slack = shift * dts + loop * dts / 2 + 2 * np.abs(vw[:, 0] * vw[:, 1]) * dts**2 / 8
    near = c - chord - slack <= 1e-6
    for k, sim in enumerate(sims):
        _check(sim, tracks[k], float(c[k]), bool(near[k]))


def _check(sim: Simulator, tr: Track, c: float, near: bool) -> None:
    """The end-of-step checks of :meth:`Simulator.step` for a lane's one robot: end
    clearance ``c``; ``near``: the swept check may flag it (else it is not called)."""
    contact = None
    if near:
        cfg = sim.config
        g1 = sim.world.geometry(sim.t, inflated=False)
        t0 = round((sim.k - 1) * cfg.dt, 12)
        contact = sim.sweep.contacts(sim.tracks, [tr], t0, cfg.dt, g1, np.array([c])).get(0)
    judge(tr, c, contact, sim.t, sim.config)


__all__ = ["Layout", "step_lanes"]
